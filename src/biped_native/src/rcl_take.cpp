// A take that says who sent the message: rcl_take_serialized_message with the message info
// rclpy keeps to itself (rclpy's take gives the sequence numbers and timestamps, not rmw's
// publisher_gid). Given the rcl_subscription_t of an rclpy Subscription (its handle's
// ``pointer``), it returns the CDR bytes, the 16-byte GID of the publisher endpoint (what
// rclpy's TopicEndpointInfo.endpoint_gid names) and its sequence number. Built against the
// rcl that rclpy itself loaded (the same shared library, found by soname at run time).
#include <nanobind/nanobind.h>

#include <cstdint>

#include <rcl/error_handling.h>
#include <rcl/subscription.h>
#include <rcutils/allocator.h>
#include <rmw/serialized_message.h>
#include <rmw/types.h>

namespace nb = nanobind;

namespace {

class Taker {
 public:
  Taker() {
    rcutils_allocator_t allocator = rcutils_get_default_allocator();
    if (rmw_serialized_message_init(&message_, 1024, &allocator) != RMW_RET_OK) {
      throw std::runtime_error("cannot allocate a serialized message");
    }
  }
  ~Taker() { rmw_serialized_message_fini(&message_); }
  Taker(const Taker &) = delete;
  Taker &operator=(const Taker &) = delete;

  // (bytes, publisher gid, publication sequence number), or None when the queue is empty
  nb::object take(std::uintptr_t subscription) {
    rmw_message_info_t info = rmw_get_zero_initialized_message_info();
    const rcl_ret_t ret = rcl_take_serialized_message(
        reinterpret_cast<const rcl_subscription_t *>(subscription), &message_, &info, nullptr);
    if (ret == RCL_RET_SUBSCRIPTION_TAKE_FAILED) return nb::none();
    if (ret != RCL_RET_OK) {
      const std::string why = rcl_get_error_string().str;
      rcl_reset_error();
      throw std::runtime_error("rcl_take_serialized_message failed: " + why);
    }
    return nb::make_tuple(
        nb::bytes(reinterpret_cast<const char *>(message_.buffer), message_.buffer_length),
        nb::bytes(reinterpret_cast<const char *>(info.publisher_gid.data),
                  RMW_GID_STORAGE_SIZE),
        info.publication_sequence_number);
  }

 private:
  rmw_serialized_message_t message_ = rmw_get_zero_initialized_serialized_message();
};

}  // namespace

NB_MODULE(_rcl, m) {
  m.doc() = "A take that names the message's publisher (biped_ros.sources)";
  m.attr("GID_SIZE") = static_cast<int>(RMW_GID_STORAGE_SIZE);
  nb::class_<Taker>(m, "Taker")
      .def(nb::init<>())
      .def("take", &Taker::take, nb::arg("subscription_pointer"),
           "(CDR bytes, publisher gid, sequence number) of the next message, or None");
}
