// The simulator bridge's ordinary tick compiled (biped_ros.sim_bridge, its compiled loop):
// what the driver loop (biped_ros.driver_node.DriverNode.run) and the simulated hardware
// (SimHardware, ScenarioSim.act and sense) do in a tick where nothing needs Python: the
// newest command applied (no safe mode, the watchdog fed), the elapsed physics periods
// stepped with it (their trace rows, the fall check), the next state sensed (the IMU's
// model, the encoders), encoded and published (driver_abi.hpp: the command slot, the
// encoder, the outbox of the other modules), the latency booked, the times kept. Python's
// tick is the specification and runs every other tick: the run() call returns NOT_ORDINARY
// before it changes anything when the tick is not an ordinary one.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "driver_abi.hpp"
#include "tick_times.hpp"
#include "sim_period.hpp"
#include "sim_plant.hpp"

namespace nb = nanobind;

namespace {

using biped::sim::PlantReader;
using biped::sim::PyPlantPeriod;
using Buffer = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Counters = nb::ndarray<std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

std::int64_t monotonic_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::steady_clock::now().time_since_epoch()).count();
}

// What run() returns: NOT_ORDINARY (nothing done: Python ticks), else TICKED and the bits
// of what Python publishes after it
enum TickResult : int { NOT_ORDINARY = -1, TICKED = 0, TICK_FELL = 1, TICK_COM = 2,
                        TICK_BASE = 4 };

class SimDriverTick {
 public:
  // ``period``, ``reader``: the plant's (kept alive); the IMU's state 9, constants 11,
  // held sample 10, counters (its tick, its next draw) and draws (ImuModel's arrays,
  // updated in place); ``truth``: where each observed state goes (ScenarioSim's values);
  // ``effort``: every joint's applied torque (the driver's effort_nm), ``actuated`` the
  // actuated joints' places in it; the functions (driver_abi.hpp) with their objects
  SimDriverTick(PyPlantPeriod *period, PlantReader *reader, double resolution, bool imu,
                std::int64_t imu_hold_ticks, Buffer imu_state, In imu_constants, Buffer held,
                Counters imu_counters, In draws, bool noise, In position_std,
                In velocity_std, In noise_draws, Counters noise_counter, Buffer truth,
                Buffer effort,
                std::vector<int> actuated, std::vector<std::uintptr_t> functions,
                std::vector<std::uintptr_t> objects, std::int64_t period_ns,
                std::int64_t watchdog_ns, bool watchdog_on_receipt, int clock_every,
                int com_every, int base_every, bool stop_on_fall, int clock_flag)
      : period_(period), reader_(reader), resolution_(resolution), imu_(imu),
        hold_(imu_hold_ticks), imu_state_(imu_state), constants_(imu_constants), held_(held),
        counters_(imu_counters), draws_(draws), noise_(noise), position_std_(position_std),
        velocity_std_(velocity_std), noise_draws_(noise_draws), noise_counter_(noise_counter),
        truth_(truth), effort_(effort),
        actuated_(std::move(actuated)), period_ns_(period_ns), watchdog_ns_(watchdog_ns),
        on_receipt_(watchdog_on_receipt), clock_every_(clock_every), com_every_(com_every),
        base_every_(base_every), stop_on_fall_(stop_on_fall), clock_flag_(clock_flag) {
    if (!reader_->has_accelerometer()) {
      throw std::invalid_argument("SimDriverTick: the reader must read the accelerometer");
    }
    if (imu_state.shape(0) != 9 || imu_constants.shape(0) != 11 || held.shape(0) != 10 ||
        imu_counters.shape(0) != 2 || hold_ < 1) {
      throw std::invalid_argument("SimDriverTick: the IMU's state 9, constants 11, held 10, "
                                  "counters 2, hold ticks >= 1");
    }
    if (truth.shape(0) != reader_->size()) {
      throw std::invalid_argument("SimDriverTick: the truth buffer has " +
                                  std::to_string(reader_->size()) + " values");
    }
    if (actuated_.size() != period_->actuators()) {
      throw std::invalid_argument("SimDriverTick: one effort place per actuated joint");
    }
    for (int a : actuated_) {
      if (a < 0 || static_cast<std::size_t>(a) >= effort.shape(0)) {
        throw std::invalid_argument("SimDriverTick: an actuated joint outside the efforts");
      }
    }
    if (functions.size() != 4 || objects.size() != 3) {
      throw std::invalid_argument("SimDriverTick: the functions (peek, published, encode, "
                                  "publish) and the objects (slot, encoder, outbox)");
    }
    peek_ = reinterpret_cast<biped::CommandPeek>(functions[0]);
    published_ = reinterpret_cast<biped::StatePublished>(functions[1]);
    encode_ = reinterpret_cast<biped::SensorEncode>(functions[2]);
    publish_ = reinterpret_cast<biped::OutboxPublish>(functions[3]);
    slot_ = reinterpret_cast<void *>(objects[0]);
    encoder_ = reinterpret_cast<void *>(objects[1]);
    outbox_ = reinterpret_cast<void *>(objects[2]);
    frame_.resize(10 + 2 * reader_->joints() + 3 * reader_->feet());
    measured_.resize(reader_->size());
    const std::size_t n = reader_->joints();
    if (noise_ && (position_std.shape(0) != n || velocity_std.shape(0) != n ||
                   noise_counter.shape(0) != 1)) {
      throw std::invalid_argument("SimDriverTick: the noise's standard deviations, one per "
                                  "joint, and its counter");
    }
  }

  // The tick after the state of tick ``tick`` (sensed last; its values in ``sensed``): the
  // driver clock ``clock_ns``, ``periods`` physics periods due, Python's next tick
  // ``python_at`` (a push, the terrain, a progress line, the run's end: each a tick whose
  // period or sensing is Python's). TICKED (with TICK_* bits), or NOT_ORDINARY with
  // nothing done.
  int run(std::int64_t tick, std::int64_t clock_ns, int periods, std::int64_t python_at,
          In sensed) {
    biped::CommandView command;
    if (blocked || budget <= 0 || periods < 1 || tick + periods >= python_at ||
        !peek_(slot_, &command) || command.joints != actuated_.size()) {
      return NOT_ORDINARY;
    }
    // DriverSafety.decide: the watchdog fed at the command's receipt (real time) or at its
    // stamp (lock-step: the simulated clock)
    const std::int64_t fed = on_receipt_ ? command.received_ns : command.stamp_ns;
    if (clock_ns - fed > watchdog_ns_) return NOT_ORDINARY;
    if (imu_) {       // enough draws for every sample of these ticks (else Python refills)
      const std::int64_t *c = counters_.data();
      if (c[1] + 18 * periods > static_cast<std::int64_t>(draws_.shape(0))) {
        return NOT_ORDINARY;
      }
    }
    if (noise_ && noise_counter_.data()[0] + 2 * static_cast<std::int64_t>(reader_->joints()) *
                      periods > static_cast<std::int64_t>(noise_draws_.shape(0))) {
      return NOT_ORDINARY;
    }
    if (sensed.shape(0) != reader_->size()) {
      throw std::invalid_argument("SimDriverTick.run: the sensed state has " +
                                  std::to_string(reader_->size()) + " values");
    }
    const auto start = std::chrono::steady_clock::now();
    int result = TICKED;
    const double *torque = command.torque;
    const double *state = sensed.data();
    std::int64_t k = tick;
    for (int p = 0; p < periods; ++p, ++k) {
      if (p > 0) {
        sense(truth_.data());               // the period came late: sensed, not published
        state = truth_.data();
      }
      if (!period_->step(torque, actuated_.size(), nullptr)) {
        throw std::runtime_error("SimDriverTick: the command's torque is not valid");
      }
      times_.kernel_s.push_back(period_->step_s());
      const bool fallen = period_->finish(static_cast<long>(k), k * period_ns_ * 1e-9, state);
      if (k % com_every_ == 0) com_ticks_.push_back(k);
      if (fallen && fall_tick_ < 0) {
        fall_tick_ = k;
        result |= TICK_FELL;
      }
      if (fall_tick_ >= 0 && stop_on_fall_) {
        ++k;
        break;
      }
    }
    ticks_done_ = k - tick;
    double *effort = effort_.data();
    for (std::size_t i = 0; i < actuated_.size(); ++i) effort[actuated_[i]] = torque[i];
    // the next state: sensed, its latency clock started, encoded, published
    sense(truth_.data());
    const std::int64_t stamp = k * period_ns_;
    published_(slot_, stamp, monotonic_ns());
    const std::size_t n = reader_->joints();
    const double *f = frame_.data();
    std::size_t size = 0;
    const char *joints = encode_(encoder_, stamp, f, f + 4, f + 7, f + 10, f + 10 + n, effort,
                                 f + 10 + 2 * n, f + 13 + 2 * n, &size);
    digest_.append(joints, size);
    const char *error = nullptr;
    if (publish_(outbox_, k % clock_every_ == 0 ? clock_flag_ : 0, &error) != 0) {
      throw std::runtime_error(std::string("publishing the sensor topics: ") + error);
    }
    if (!com_ticks_.empty()) result |= TICK_COM;
    if (k % base_every_ == 0) result |= TICK_BASE;
    times_.compute_s.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    --budget;
    return result;
  }

  // the sensor frame of the last state sensed (a copy; sense_frame's layout)
  std::vector<double> frame() const { return frame_; }
  // the ticks the last run() stepped (fewer than its periods after a fall)
  std::int64_t ticks_done() const { return ticks_done_; }
  std::int64_t fall_tick() const { return fall_tick_; }
  // the ticks whose /sim/com is due since the last call (their trace rows)
  std::vector<std::int64_t> take_com_ticks() {
    std::vector<std::int64_t> out;
    out.swap(com_ticks_);
    return out;
  }
  nb::bytes take_digest() {
    nb::bytes out(digest_.data(), digest_.size());
    digest_.clear();
    return out;
  }
  // LoopStats.attach's ticker: the ticks made here since the last take_times
  std::size_t count() const { return times_.count(); }
  nb::object take_times() { return times_.take(); }

  bool blocked = true;        // Python's: safe mode, a command authority held, not started
  long budget = 0;            // ticks before the statistics are due (LoopStats.attach)

 private:
  // ScenarioSim.sense (no delay) into ``truth`` and the frame: the joints measured with
  // SensorNoise.measure_values's draws
  void sense(double *truth) {
    reader_->observe(truth);
    const double *measured = truth;
    if (noise_) {
      const std::size_t n = reader_->joints();
      std::copy(truth, truth + reader_->size(), measured_.begin());
      std::int64_t *next = noise_counter_.data();
      const double *d = noise_draws_.data() + *next;
      const double *ps = position_std_.data(), *vs = velocity_std_.data();
      for (std::size_t i = 0; i < n; ++i) {
        measured_[13 + i] = truth[13 + i] + ps[i] * d[i];
        measured_[13 + n + i] = truth[13 + n + i] + vs[i] * d[n + i];
      }
      *next += 2 * static_cast<std::int64_t>(n);
      measured = measured_.data();
    }
    const double *sample = nullptr;
    if (imu_) {                              // ImuModel.due
      std::int64_t *c = counters_.data();
      const std::int64_t t = c[0]++;
      if (t == 0 || t % hold_ == 0) {
        sample = draws_.data() + c[1];
        c[1] += 18;
      }
    }
    biped::sim::sense_frame(measured, reader_->joints(), reader_->feet(), resolution_, imu_,
                            imu_state_.data(), constants_.data(), sample, held_.data(),
                            frame_.data());
  }

  PyPlantPeriod *period_;
  PlantReader *reader_;
  double resolution_;
  bool imu_;
  std::int64_t hold_;
  Buffer imu_state_;
  In constants_;
  Buffer held_;
  Counters counters_;
  In draws_;
  bool noise_;
  In position_std_, velocity_std_, noise_draws_;
  Counters noise_counter_;
  Buffer truth_, effort_;
  std::vector<int> actuated_;
  std::int64_t period_ns_, watchdog_ns_;
  bool on_receipt_;
  int clock_every_, com_every_, base_every_;
  bool stop_on_fall_;
  int clock_flag_;
  biped::CommandPeek peek_;
  biped::StatePublished published_;
  biped::SensorEncode encode_;
  biped::OutboxPublish publish_;
  void *slot_, *encoder_, *outbox_;
  std::vector<double> frame_, measured_;
  std::int64_t fall_tick_ = -1, ticks_done_ = 0;
  std::vector<std::int64_t> com_ticks_;
  std::string digest_;
  biped::TickTimes times_;
};

}  // namespace

void bind_driver(nb::module_ &m) {
  m.attr("TICK_NOT_ORDINARY") = static_cast<int>(NOT_ORDINARY);
  m.attr("TICK_FELL") = static_cast<int>(TICK_FELL);
  m.attr("TICK_COM") = static_cast<int>(TICK_COM);
  m.attr("TICK_BASE") = static_cast<int>(TICK_BASE);
  nb::class_<SimDriverTick>(m, "SimDriverTick")
      .def(nb::init<PyPlantPeriod *, PlantReader *, double, bool, std::int64_t, Buffer, In,
                    Buffer, Counters, In, bool, In, In, In, Counters, Buffer, Buffer,
                    std::vector<int>,
                    std::vector<std::uintptr_t>, std::vector<std::uintptr_t>, std::int64_t,
                    std::int64_t, bool, int, int, int, bool, int>(),
           nb::arg("period"), nb::arg("reader"), nb::arg("resolution"), nb::arg("imu"),
           nb::arg("imu_hold_ticks"), nb::arg("imu_state"), nb::arg("imu_constants"),
           nb::arg("held"), nb::arg("imu_counters"), nb::arg("draws"), nb::arg("noise"),
           nb::arg("position_std"), nb::arg("velocity_std"), nb::arg("noise_draws"),
           nb::arg("noise_counter"), nb::arg("truth"),
           nb::arg("effort"), nb::arg("actuated"), nb::arg("functions"), nb::arg("objects"),
           nb::arg("period_ns"), nb::arg("watchdog_ns"), nb::arg("watchdog_on_receipt"),
           nb::arg("clock_every"), nb::arg("com_every"), nb::arg("base_every"),
           nb::arg("stop_on_fall"), nb::arg("clock_flag"),
           nb::keep_alive<1, 2>(), nb::keep_alive<1, 3>())
      .def("run", &SimDriverTick::run, nb::arg("tick"), nb::arg("clock_ns"), nb::arg("periods"),
           nb::arg("python_at"), nb::arg("sensed"),
           "the ordinary tick after the state of ``tick``: TICKED | TICK_* bits, or "
           "TICK_NOT_ORDINARY (nothing done)")
      .def_prop_ro("frame", &SimDriverTick::frame,
                   "the last frame sensed: orientation 4, gyro 3, accel 3, positions n, "
                   "velocities n, forces 3 per foot")
      .def_prop_ro("ticks_done", &SimDriverTick::ticks_done)
      .def_prop_ro("fall_tick", &SimDriverTick::fall_tick)
      .def("take_com_ticks", &SimDriverTick::take_com_ticks)
      .def("take_digest", &SimDriverTick::take_digest,
           "the /joint_states bytes published since the last call, in order")
      .def_prop_ro("count", &SimDriverTick::count)
      .def("take_times", &SimDriverTick::take_times,
           "(compute times, kernel times) [s] since the last call")
      .def_rw("blocked", &SimDriverTick::blocked)
      .def_rw("budget", &SimDriverTick::budget);
}
