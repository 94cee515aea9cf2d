// A take that says who sent the message: rcl_take_serialized_message with the message info
// rclpy keeps to itself (rclpy's take gives the sequence numbers and timestamps, not rmw's
// publisher_gid). Given the rcl_subscription_t of an rclpy Subscription (its handle's
// ``pointer``), it returns the CDR bytes, the 16-byte GID of the publisher endpoint (what
// rclpy's TopicEndpointInfo.endpoint_gid names) and its sequence number. Built against the
// rcl that rclpy itself loaded (the same shared library, found by soname at run time).
//
// A Stream is that take in a loop, for a state stream into a compiled message path
// (biped_native._paths, its ``sink``): every message of the stream's one source goes to the
// path without Python; the loop returns to Python only for what Python decides (a frame
// ready to tick, a message the path refused, a message of another publisher).
//
// A Ticker makes a frame's ordinary tick compiled as well (fast_tick.hpp): the path ticks it
// and the Ticker publishes its messages with rcl_publish_serialized_message, as rclpy's
// publish of bytes does; Python sees only the ticks it must finish, and the times.
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <rcl/error_handling.h>
#include <rcl/publisher.h>
#include <rcl/subscription.h>
#include <rcutils/allocator.h>
#include <rmw/serialized_message.h>
#include <rmw/types.h>

#include "fast_tick.hpp"
#include "tick_times.hpp"

namespace nb = nanobind;

namespace {

std::string rcl_error() {
  const std::string why = rcl_get_error_string().str;
  rcl_reset_error();
  return why;
}

// One serialized take from an rcl subscription into a buffer kept between takes: the
// message info (the publisher's GID among it) with it. Taker and Stream are made of it.
class SerializedTake {
 public:
  SerializedTake() {
    rcutils_allocator_t allocator = rcutils_get_default_allocator();
    if (rmw_serialized_message_init(&message_, 1024, &allocator) != RMW_RET_OK) {
      throw std::runtime_error("cannot allocate a serialized message");
    }
  }
  ~SerializedTake() { rmw_serialized_message_fini(&message_); }
  SerializedTake(const SerializedTake &) = delete;
  SerializedTake &operator=(const SerializedTake &) = delete;

  // false when the queue is empty; ``info`` and bytes()/size() describe the message taken
  bool operator()(std::uintptr_t subscription, rmw_message_info_t *info) {
    *info = rmw_get_zero_initialized_message_info();
    const rcl_ret_t ret = rcl_take_serialized_message(
        reinterpret_cast<const rcl_subscription_t *>(subscription), &message_, info, nullptr);
    if (ret == RCL_RET_SUBSCRIPTION_TAKE_FAILED) return false;
    if (ret != RCL_RET_OK) {
      throw std::runtime_error("rcl_take_serialized_message failed: " + rcl_error());
    }
    return true;
  }
  const char *bytes() const { return reinterpret_cast<const char *>(message_.buffer); }
  std::size_t size() const { return message_.buffer_length; }

 private:
  rmw_serialized_message_t message_ = rmw_get_zero_initialized_serialized_message();
};

class Taker {
 public:
  // (bytes, publisher gid, publication sequence number), or None when the queue is empty
  nb::object take(std::uintptr_t subscription) {
    rmw_message_info_t info;
    if (!take_(subscription, &info)) return nb::none();
    return nb::make_tuple(
        nb::bytes(take_.bytes(), take_.size()),
        nb::bytes(reinterpret_cast<const char *>(info.publisher_gid.data),
                  RMW_GID_STORAGE_SIZE),
        info.publication_sequence_number);
  }

 private:
  SerializedTake take_;
};

// What Stream::drain returns
enum StreamEvent : int { STREAM_EMPTY = 0, STREAM_READY = 1, STREAM_REFUSED = 2,
                         STREAM_SOURCE = 3, STREAM_TICKED = 4 };

// A node's ordinary ticks, compiled (fast_tick.hpp): shared by the node's streams. Python
// sets ``enabled`` (the node may tick without Python: active, no emergency stop, nothing to
// say since its last tick) and ``budget`` (the ticks before its statistics are due, which
// Python builds), and takes the times of the ticks made here (``take_times``).
// ``out``'s messages, each with the publisher of its place (rcl_publisher_t addresses)
void publish_all(const biped::FastOut &out, const std::vector<std::uintptr_t> &publishers) {
  if (out.count > static_cast<int>(publishers.size())) {
    throw std::runtime_error("a compiled encoder has " + std::to_string(out.count) +
                             " messages for " + std::to_string(publishers.size()) +
                             " publishers");
  }
  for (int k = 0; k < out.count; ++k) {
    rcl_serialized_message_t message = rmw_get_zero_initialized_serialized_message();
    message.buffer = reinterpret_cast<std::uint8_t *>(const_cast<char *>(out.data[k]));
    message.buffer_length = out.size[k];
    message.buffer_capacity = out.size[k];
    message.allocator = rcutils_get_default_allocator();
    const rcl_ret_t ret = rcl_publish_serialized_message(
        reinterpret_cast<const rcl_publisher_t *>(publishers[k]), &message, nullptr);
    if (ret != RCL_RET_OK) {
      throw std::runtime_error("rcl_publish_serialized_message failed: " + rcl_error());
    }
  }
}

class Ticker {
 public:
  // What run() returns
  enum Result : int { CONTINUE = 0, READY = 1, TICKED = 2 };

  Ticker(std::uintptr_t tick, std::uintptr_t path, std::vector<std::uintptr_t> publishers)
      : tick_(reinterpret_cast<biped::FastTickFunction>(tick)),
        path_(reinterpret_cast<void *>(path)), publishers_(std::move(publishers)) {}

  // After a put completed a frame: tick every frame the path has while enabled and within
  // the budget, publishing each ordinary tick's messages. CONTINUE: no frame is left;
  // READY: Python ticks the rest (disabled, or the budget spent); TICKED: a frame was
  // ticked whose outcome Python finishes (``status``: the path's tick status).
  int run(int *status) {
    while (true) {
      if (!enabled || budget <= 0) return READY;
      const int got = tick_(path_, &out_);
      if (got == biped::FAST_NONE) return CONTINUE;
      if (got != biped::FAST_DONE) {
        *status = got;
        return TICKED;
      }
      publish_all(out_, publishers_);
      times_.compute_s.push_back(out_.compute_s);
      times_.kernel_s.push_back(out_.kernel_s);
      --budget;
    }
  }

  std::size_t count() const { return times_.count(); }
  nb::object take_times() { return times_.take(); }

  bool enabled = false;
  long budget = 0;

 private:
  biped::FastTickFunction tick_;
  void *path_;
  std::vector<std::uintptr_t> publishers_;
  biped::FastOut out_;
  biped::TickTimes times_;
};

// A compiled encoder's messages published with rcl in one call (the driver's sensor
// topics: biped_ros.driver_io.StatePublisher), in the order of ``publishers``.
class Outbox {
 public:
  Outbox(std::uintptr_t function, std::uintptr_t encoder, std::vector<std::uintptr_t> publishers)
      : function_(reinterpret_cast<biped::OutboxFunction>(function)),
        encoder_(reinterpret_cast<void *>(encoder)), publishers_(std::move(publishers)) {}

  void publish(int flags) {
    function_(encoder_, flags, &out_);
    publish_all(out_, publishers_);
  }

  // driver_abi.hpp OutboxPublish: publish without throwing across the modules
  static int publish_function(void *outbox, int flags, const char **error) {
    auto *self = static_cast<Outbox *>(outbox);
    try {
      self->publish(flags);
      return 0;
    } catch (const std::exception &exc) {
      self->error_ = exc.what();
      *error = self->error_.c_str();
      return -1;
    }
  }

 private:
  std::string error_;
  biped::OutboxFunction function_;
  void *encoder_;
  std::vector<std::uintptr_t> publishers_;
  biped::FastOut out_;
};

using PutFunction = int (*)(void *, int, const char *, std::size_t);

class Stream {
 public:
  // ``put``, ``path``: a compiled path's sink; ``index``: the path's input of this stream;
  // ``ready``: the put status of a message that completes a frame (negative: refused)
  Stream(std::uintptr_t put, std::uintptr_t path, int index, int ready)
      : put_(reinterpret_cast<PutFunction>(put)), path_(reinterpret_cast<void *>(path)),
        index_(index), ready_(ready) {}

  // Take and put until the queue is empty (STREAM_EMPTY) or Python has to decide: a frame
  // is ready (STREAM_READY), the path refused a message (STREAM_REFUSED: ``status``,
  // ``data``), a message not of the source (STREAM_SOURCE: ``data``, ``gid``; the first
  // message too, until ``source`` is set). ``subscription``: the rcl_subscription_t of the
  // stream's rclpy Subscription (its handle's ``pointer``, read at each call: a destroyed
  // subscription's handle raises there).
  int drain(std::uintptr_t subscription) {
    rmw_message_info_t info;
    while (take_(subscription, &info)) {
      ++taken_;
      const char *bytes = take_.bytes();
      if (source_.empty() ||
          std::memcmp(info.publisher_gid.data, source_.data(), RMW_GID_STORAGE_SIZE) != 0) {
        data_.assign(bytes, take_.size());
        gid_.assign(reinterpret_cast<const char *>(info.publisher_gid.data),
                    RMW_GID_STORAGE_SIZE);
        return STREAM_SOURCE;
      }
      status_ = put_(path_, index_, bytes, take_.size());
      if (status_ < 0) {
        data_.assign(bytes, take_.size());
        return STREAM_REFUSED;
      }
      if (status_ == ready_) {
        if (ticker_ == nullptr) return STREAM_READY;
        const int ran = ticker_->run(&status_);
        if (ran == Ticker::READY) return STREAM_READY;
        if (ran == Ticker::TICKED) return STREAM_TICKED;
      }
    }
    return STREAM_EMPTY;
  }

  nb::bytes data() const { return nb::bytes(data_.data(), data_.size()); }
  nb::bytes gid() const { return nb::bytes(gid_.data(), gid_.size()); }
  int status() const { return status_; }
  std::uint64_t taken() const { return taken_; }
  void set_source(const std::string &gid) {
    if (gid.size() != RMW_GID_STORAGE_SIZE) {
      throw std::invalid_argument("a publisher gid has " +
                                  std::to_string(RMW_GID_STORAGE_SIZE) + " bytes, got " +
                                  std::to_string(gid.size()));
    }
    source_ = gid;
  }
  // ``ticker`` (kept alive by its Python owner): the frames this stream completes
  void set_ticker(Ticker *ticker) { ticker_ = ticker; }

 private:
  Ticker *ticker_ = nullptr;
  PutFunction put_;
  void *path_;
  int index_, ready_;
  int status_ = 0;
  std::uint64_t taken_ = 0;
  std::string source_, data_, gid_;
  SerializedTake take_;
};

// The streams of a process in one compiled loop (biped_ros.executor.TakeExecutor.drain):
// each stream drained in turn, from where the last event left off, returning to Python
// only for an event. The subscriptions must outlive the set: the executor builds a new
// one whenever its nodes' subscriptions change, before it drains again.
class StreamSet {
 public:
  // ``stream`` (kept alive by the set's Python object) taking from the rcl_subscription_t
  // ``subscription``, its events for ``group`` (0-63: the stream's owner); its index
  int add(Stream *stream, std::uintptr_t subscription, int group) {
    if (group < 0 || group > 63) {
      throw std::invalid_argument("StreamSet.add: group " + std::to_string(group) +
                                  " is not in 0-63");
    }
    streams_.push_back(stream);
    subscriptions_.push_back(subscription);
    groups_.push_back(group);
    taken_.push_back(stream->taken());
    return static_cast<int>(streams_.size()) - 1;
  }
  // The next event of any stream (a STREAM_* code, ``index`` its stream's), or
  // STREAM_EMPTY once every stream is empty; ``took`` then has a bit for each group whose
  // streams took a message since the last STREAM_EMPTY.
  int drain() {
    while (cursor_ < streams_.size()) {
      Stream *stream = streams_[cursor_];
      const int event = stream->drain(subscriptions_[cursor_]);
      if (stream->taken() != taken_[cursor_]) {
        taken_[cursor_] = stream->taken();
        took_ |= std::uint64_t{1} << groups_[cursor_];
      }
      if (event != STREAM_EMPTY) {
        index_ = static_cast<int>(cursor_);
        return event;
      }
      ++cursor_;
    }
    cursor_ = 0;
    last_took_ = took_;
    took_ = 0;
    return STREAM_EMPTY;
  }
  int index() const { return index_; }
  std::uint64_t took() const { return last_took_; }
  std::size_t size() const { return streams_.size(); }

 private:
  std::vector<Stream *> streams_;
  std::vector<std::uintptr_t> subscriptions_;
  std::vector<int> groups_;
  std::vector<std::uint64_t> taken_;
  std::size_t cursor_ = 0;
  int index_ = -1;
  std::uint64_t took_ = 0, last_took_ = 0;
};

}  // namespace

void bind_requests(nb::module_ &m);   // rcl_requests.cpp

NB_MODULE(_rcl, m) {
  m.doc() = "A take that names the message's publisher (biped_ros.sources)";
  m.attr("GID_SIZE") = static_cast<int>(RMW_GID_STORAGE_SIZE);
  nb::class_<Taker>(m, "Taker")
      .def(nb::init<>())
      .def("take", &Taker::take, nb::arg("subscription_pointer"),
           "(CDR bytes, publisher gid, sequence number) of the next message, or None");
  m.attr("STREAM_EMPTY") = static_cast<int>(STREAM_EMPTY);
  m.attr("STREAM_READY") = static_cast<int>(STREAM_READY);
  m.attr("STREAM_REFUSED") = static_cast<int>(STREAM_REFUSED);
  m.attr("STREAM_SOURCE") = static_cast<int>(STREAM_SOURCE);
  m.attr("STREAM_TICKED") = static_cast<int>(STREAM_TICKED);
  nb::class_<Ticker>(m, "Ticker")
      .def(nb::init<std::uintptr_t, std::uintptr_t, std::vector<std::uintptr_t>>(),
           nb::arg("tick"), nb::arg("path"), nb::arg("publishers"),
           "A path's fast tick (its ``fast_tick``) and the rcl_publisher_t of each of its "
           "messages, in order (rclpy publishers' handle ``pointer``)")
      .def_rw("enabled", &Ticker::enabled, "the node may tick without Python")
      .def_rw("budget", &Ticker::budget, "ticks it may make before Python's next")
      .def_prop_ro("count", &Ticker::count, "ticks made since the last take_times")
      .def("take_times", &Ticker::take_times,
           "(compute times, kernel times) [s] of the ticks made since the last call");
  nb::class_<Outbox>(m, "Outbox")
      .def(nb::init<std::uintptr_t, std::uintptr_t, std::vector<std::uintptr_t>>(),
           nb::arg("function"), nb::arg("encoder"), nb::arg("publishers"),
           "A compiled encoder's messages (its ``outbox``) and the rcl_publisher_t of each, "
           "in order (rclpy publishers' handle ``pointer``); keep the encoder alive")
      .def("publish", &Outbox::publish, nb::arg("flags"),
           "publish the messages of the encoder's last encode (``flags``: its optional ones)")
      .def_prop_ro("publish_function", [](nb::handle self) {
             return nb::make_tuple(reinterpret_cast<std::uintptr_t>(&Outbox::publish_function),
                                   reinterpret_cast<std::uintptr_t>(&nb::cast<Outbox &>(self)));
           }, "(function, outbox) addresses for the compiled driver tick (OutboxPublish)");
  nb::class_<Stream>(m, "Stream")
      .def(nb::init<std::uintptr_t, std::uintptr_t, int, int>(), nb::arg("put"),
           nb::arg("path"), nb::arg("index"), nb::arg("ready"))
      .def("drain", &Stream::drain, nb::arg("subscription_pointer"),
           "Take and put until empty or an event: a STREAM_* code")
      .def_prop_ro("data", &Stream::data, "the event's message (CDR bytes)")
      .def_prop_ro("gid", &Stream::gid, "the publisher of a STREAM_SOURCE message")
      .def_prop_ro("status", &Stream::status, "the path's put status of the last message")
      .def_prop_ro("taken", &Stream::taken, "messages taken so far")
      .def("set_source", [](Stream &s, nb::bytes gid) {
             s.set_source(std::string(gid.c_str(), gid.size()));
           }, nb::arg("gid"), "the publisher whose messages go to the path")
      .def("set_ticker", &Stream::set_ticker, nb::arg("ticker").none(), nb::keep_alive<1, 2>(),
           "the Ticker that ticks the frames this stream completes (None: Python does)");
  nb::class_<StreamSet>(m, "StreamSet")
      .def(nb::init<>())
      .def("add", &StreamSet::add, nb::arg("stream"), nb::arg("subscription_pointer"),
           nb::arg("group"), nb::keep_alive<1, 2>(),
           "a stream and its rcl_subscription_t (which must outlive the set); its index")
      .def("drain", &StreamSet::drain,
           "the next event of any stream (STREAM_*; index: its stream), or STREAM_EMPTY")
      .def_prop_ro("index", &StreamSet::index, "the stream of the last event")
      .def_prop_ro("took", &StreamSet::took,
                   "after STREAM_EMPTY: a bit for each group whose streams took a message")
      .def("__len__", &StreamSet::size);
  bind_requests(m);
}
