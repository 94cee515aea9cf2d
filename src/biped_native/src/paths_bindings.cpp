// Python bindings of the nodes' compiled message paths (nanobind): CDR bytes in, CDR bytes
// out, one call per message (biped_wire.paths).
#include <cstdint>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <pinocchio/config.hpp>

#include "controller_path.hpp"
#include "core_cycle.hpp"
#include "driver_path.hpp"
#include "estimator_path.hpp"
#include "fast_tick.hpp"
#include "planner_path.hpp"

namespace nb = nanobind;
using namespace biped;

namespace {

nb::bytes as_bytes(const std::string &s) { return nb::bytes(s.data(), s.size()); }

template <class T>
nb::ndarray<nb::numpy, const double, nb::ndim<1>> view(const T &values, nb::handle owner) {
  return nb::ndarray<nb::numpy, const double, nb::ndim<1>>(values.data(), {values.size()},
                                                           owner);
}

// A path as a message sink for biped_native._rcl's Stream (a take loop in C++ that hands
// each message's bytes to the path without Python): the address of a function that puts
// one message and the address of the path it puts into (kept alive by its Python owner).
template <class Path>
int put_into(void *path, int stream, const char *data, std::size_t size) {
  return static_cast<Path *>(path)->put(stream, data, size);
}

template <class Path>
nb::object sink(nb::handle self) {
  auto *path = &nb::cast<Path &>(self);
  return nb::make_tuple(reinterpret_cast<std::uintptr_t>(&put_into<Path>),
                        reinterpret_cast<std::uintptr_t>(path));
}

// The ordinary ticks (fast_tick.hpp): what the nodes' _tick_native does when nothing is to
// be said, the path's status otherwise (the node's Python then finishes that tick).
int estimator_fast(void *p, FastOut *out) {
  auto &path = *static_cast<EstimatorPath *>(p);
  const int status = path.tick(true);
  if (status == TICK_NONE) return FAST_NONE;
  if (status != TICK_DONE || !path.cause().empty() || path.slipped(0) || path.slipped(1)) {
    return status;
  }
  out->count = 0;
  out->put(path.odom());
  out->compute_s = path.compute_time_s();
  out->kernel_s = path.kernel_time_s();
  return FAST_DONE;
}

int controller_fast(void *p, FastOut *out) {
  static const std::string no_refusal;
  auto &path = *static_cast<ControllerPath *>(p);
  const int status = path.tick(true, no_refusal);
  if (status == TICK_NONE) return FAST_NONE;
  if (status != TICK_DONE || path.entered() || path.left_safe()) return status;
  out->count = 0;
  out->put(path.command());
  if (path.introspection_due()) {       // the Ticker's publishers: command, then these
    for (const std::string *m : {&path.task_reference(), &path.task_state(), &path.com(),
                                 &path.grf(), &path.status()}) {
      out->put(*m);
    }
  }
  out->compute_s = path.compute_time_s();
  out->kernel_s = path.kernel_time_s();
  return FAST_DONE;
}

int planner_fast(void *p, FastOut *out) {
  return static_cast<PlannerPath *>(p)->fast_tick(out);
}

template <class Path>
nb::object fast(nb::handle self, FastTickFunction function) {
  auto *path = &nb::cast<Path &>(self);
  return nb::make_tuple(reinterpret_cast<std::uintptr_t>(function),
                        reinterpret_cast<std::uintptr_t>(path));
}

template <class Path>
nb::object waiting(const Path &p) {
  std::int64_t stamp;
  unsigned missing;
  if (!p.waiting_for(&stamp, &missing)) return nb::none();
  return nb::make_tuple(stamp, missing);
}

}  // namespace

NB_MODULE(_paths, m) {
  m.doc() = "The nodes' message paths compiled: CDR in, kernel, CDR out (biped_wire.paths)";
  nb::set_leak_warnings(false);
  m.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;
  m.attr("PUT_OK") = static_cast<int>(PUT_OK);
  m.attr("PUT_READY") = static_cast<int>(PUT_READY);
  m.attr("PUT_MALFORMED") = static_cast<int>(PUT_MALFORMED);
  m.attr("PUT_STALE") = static_cast<int>(PUT_STALE);
  m.attr("PUT_BAD_PLAN") = static_cast<int>(PUT_BAD_PLAN);
  m.attr("TICK_NONE") = static_cast<int>(TICK_NONE);
  m.attr("TICK_DONE") = static_cast<int>(TICK_DONE);
  m.attr("EXPLAIN_STATE") = static_cast<int>(EXPLAIN_STATE);
  m.attr("EXPLAIN_REFERENCE") = static_cast<int>(EXPLAIN_REFERENCE);
  m.attr("EXPLAIN_TORQUE") = static_cast<int>(EXPLAIN_TORQUE);
  m.attr("EXPLAIN_FRAME") = static_cast<int>(EXPLAIN_FRAME);
  m.attr("FAST_NONE") = static_cast<int>(FAST_NONE);
  m.attr("FAST_DONE") = static_cast<int>(FAST_DONE);

  // Gains and EstimatorParams are _wbos's types (one registration: nanobind shares them)
  nb::module_::import_("biped_native._wbos");

  nb::class_<ControllerPathConfig>(m, "ControllerPathConfig")
      .def(nb::init<>())
      .def_rw("joint_names", &ControllerPathConfig::joint_names)
      .def_rw("actuated", &ControllerPathConfig::actuated)
      .def_rw("actuated_names", &ControllerPathConfig::actuated_names)
      .def_rw("commander", &ControllerPathConfig::commander)
      .def_rw("task_names", &ControllerPathConfig::task_names)
      .def_rw("status_names", &ControllerPathConfig::status_names)
      .def_rw("swing_names", &ControllerPathConfig::swing_names)
      .def_rw("lockstep", &ControllerPathConfig::lockstep)
      .def_rw("planner_timeout_ns", &ControllerPathConfig::planner_timeout_ns)
      .def_rw("recovery_ns", &ControllerPathConfig::recovery_ns)
      .def_rw("damping_nm_per_radps", &ControllerPathConfig::damping_nm_per_radps)
      .def_rw("introspection_every", &ControllerPathConfig::introspection_every);

  nb::class_<ControllerPath>(m, "ControllerPath")
      .def(nb::init<const std::string &, int, int, const Vec6 &, ControllerPathConfig>(),
           nb::arg("model_text"), nb::arg("left_ankle_frame"), nb::arg("right_ankle_frame"),
           nb::arg("effort_limit_nm"), nb::arg("config"))
      .def("configure", &ControllerPath::configure, nb::arg("gains"))
      .def_prop_ro("sink", [](nb::handle self) { return sink<ControllerPath>(self); },
                   "(put function, path) addresses for biped_native._rcl.Stream")
      .def_prop_ro("fast_tick", [](nb::handle self) {
             return fast<ControllerPath>(self, &controller_fast);
           }, "(fast tick function, path) addresses for biped_native._rcl.Ticker")
      .def("put", [](ControllerPath &p, int stream, nb::bytes data) {
             return p.put(stream, data.c_str(), data.size());
           }, nb::arg("stream"), nb::arg("data"),
           "One message (0 /joint_states, 1 /odom, 2 the plan): a PUT_* status.")
      .def("tick", &ControllerPath::tick, nb::arg("active"), nb::arg("refuse"),
           "The next frame: TICK_NONE, TICK_DONE or EXPLAIN_*.")
      .def("reject", &ControllerPath::reject, nb::arg("cause"))
      .def("skip", &ControllerPath::skip)
      .def("waiting_for", [](const ControllerPath &p) { return waiting(p); },
           "(stamp, missing stream bits; 0: the partner) of the oldest held stamp, or None")
      .def_prop_ro("last_state_stamp_ns", &ControllerPath::last_state_stamp_ns)
      .def("safe_command", [](ControllerPath &p) { return as_bytes(p.safe_command()); })
      .def_prop_ro("command", [](const ControllerPath &p) { return as_bytes(p.command()); })
      .def_prop_ro("introspection_due", &ControllerPath::introspection_due)
      .def("internals", [](const ControllerPath &p) {
             return nb::make_tuple(as_bytes(p.task_reference()), as_bytes(p.task_state()),
                                   as_bytes(p.com()), as_bytes(p.grf()), as_bytes(p.status()));
           }, "(task_reference, task_state, com, grf, status) of the last tick")
      .def_prop_ro("stamp_ns", &ControllerPath::stamp_ns)
      .def_prop_ro("safe", &ControllerPath::safe)
      .def_prop_ro("entered", &ControllerPath::entered)
      .def_prop_ro("left", &ControllerPath::left_safe)
      .def_prop_ro("cause", &ControllerPath::cause)
      .def_prop_ro("computed", &ControllerPath::computed)
      .def_prop_ro("stance_is_left", &ControllerPath::stance_is_left)
      .def_prop_ro("compute_time_s", &ControllerPath::compute_time_s)
      .def_prop_ro("kernel_time_s", &ControllerPath::kernel_time_s)
      .def_prop_ro("stale", &ControllerPath::stale)
      .def_prop_ro("last_stamp_ns", &ControllerPath::last_stamp_ns)
      .def_prop_ro("state_values", [](nb::handle self) {
             return view(nb::cast<const ControllerPath &>(self).state_values(), self);
           })
      .def_prop_ro("plan_values", [](nb::handle self) {
             return view(nb::cast<const ControllerPath &>(self).plan_values(), self);
           })
      .def_prop_ro("torque", [](nb::handle self) {
             return view(nb::cast<const ControllerPath &>(self).torque(), self);
           })
      .def_prop_ro("kernel_values", [](nb::handle self) {
             return view(nb::cast<const ControllerPath &>(self).kernel_values(), self);
           }, "the WBOS kernel's output of the last computed tick (_wbos.WBOS_OUT)");

  nb::class_<EstimatorPathConfig>(m, "EstimatorPathConfig")
      .def(nb::init<>())
      .def_rw("joint_names", &EstimatorPathConfig::joint_names)
      .def_rw("actuated", &EstimatorPathConfig::actuated)
      .def_rw("lower", &EstimatorPathConfig::lower)
      .def_rw("upper", &EstimatorPathConfig::upper)
      .def_rw("lockstep", &EstimatorPathConfig::lockstep)
      .def_rw("max_gap_s", &EstimatorPathConfig::max_gap_s)
      .def_rw("divergence_nis", &EstimatorPathConfig::divergence_nis)
      .def_rw("divergence_time_s", &EstimatorPathConfig::divergence_time_s)
      .def_rw("slip_limit", &EstimatorPathConfig::slip_limit);

  nb::class_<EstimatorPath>(m, "EstimatorPath")
      .def(nb::init<const std::string &, int, int, const EstimatorParams &,
                    EstimatorPathConfig>(),
           nb::arg("model_text"), nb::arg("left_ankle_frame"), nb::arg("right_ankle_frame"),
           nb::arg("params"), nb::arg("config"))
      .def_prop_ro("sink", [](nb::handle self) { return sink<EstimatorPath>(self); },
                   "(put function, path) addresses for biped_native._rcl.Stream")
      .def_prop_ro("fast_tick", [](nb::handle self) {
             return fast<EstimatorPath>(self, &estimator_fast);
           }, "(fast tick function, path) addresses for biped_native._rcl.Ticker")
      .def("put", [](EstimatorPath &p, int stream, nb::bytes data) {
             return p.put(stream, data.c_str(), data.size());
           }, nb::arg("stream"), nb::arg("data"),
           "One message (0 /imu, 1 /joint_states, 2 left, 3 right contact): a PUT_* status.")
      .def("tick", &EstimatorPath::tick, nb::arg("active"))
      .def("reject", &EstimatorPath::reject, nb::arg("cause"))
      .def("skip", &EstimatorPath::skip)
      .def("waiting_for", [](const EstimatorPath &p) { return waiting(p); })
      .def_prop_ro("odom", [](const EstimatorPath &p) { return as_bytes(p.odom()); })
      .def_prop_ro("stamp_ns", &EstimatorPath::stamp_ns)
      .def_prop_ro("valid", &EstimatorPath::valid)
      .def_prop_ro("cause", &EstimatorPath::cause)
      .def_prop_ro("nis", &EstimatorPath::nis)
      .def("slipped", &EstimatorPath::slipped, nb::arg("side"))
      .def_prop_ro("compute_time_s", &EstimatorPath::compute_time_s)
      .def_prop_ro("kernel_time_s", &EstimatorPath::kernel_time_s)
      .def_prop_ro("stale", &EstimatorPath::stale)
      .def_prop_ro("last_stamp_ns", &EstimatorPath::last_stamp_ns)
      .def_prop_ro("frame_values", [](nb::handle self) {
             return view(nb::cast<const EstimatorPath &>(self).frame_values(), self);
           });

  nb::class_<PlannerPathConfig>(m, "PlannerPathConfig")
      .def(nb::init<>())
      .def_rw("joint_names", &PlannerPathConfig::joint_names)
      .def_rw("actuated", &PlannerPathConfig::actuated)
      .def_rw("swing_names", &PlannerPathConfig::swing_names)
      .def_rw("lockstep", &PlannerPathConfig::lockstep)
      .def_rw("target_every", &PlannerPathConfig::target_every);
  m.attr("PLAN_TICK_UNDECODED") = static_cast<int>(PLAN_TICK_UNDECODED);
  m.attr("PLAN_TICK_UNPLANNED") = static_cast<int>(PLAN_TICK_UNPLANNED);
  m.attr("PLAN_TICK_TOUCHDOWN") = static_cast<int>(PLAN_TICK_TOUCHDOWN);

  nb::class_<PlannerPath>(m, "PlannerPath")
      .def(nb::init<const std::string &, int, int, PlannerPathConfig>(), nb::arg("model_text"),
           nb::arg("left_ankle_frame"), nb::arg("right_ankle_frame"), nb::arg("config"))
      .def_prop_ro("sink", [](nb::handle self) { return sink<PlannerPath>(self); },
                   "(put function, path) addresses for biped_native._rcl.Stream")
      .def("put", [](PlannerPath &p, int stream, nb::bytes data) {
             return p.put(stream, data.c_str(), data.size());
           }, nb::arg("stream"), nb::arg("data"),
           "One message (0 /joint_states, 1 /odom, 2 left, 3 right contact): a PUT_* status.")
      .def("next", &PlannerPath::next, "The next frame's stamp (consumed), or -1.")
      .def("decode", &PlannerPath::decode, "'' (the state and kinematics are set) or why not.")
      .def("reference", [](PlannerPath &p, bool stance_is_left, const Vec3 &position,
                           const Vec3 &velocity, std::int64_t swing_time_ns) {
             return as_bytes(p.reference(stance_is_left, position, velocity, swing_time_ns));
           }, nb::arg("stance_is_left"), nb::arg("position"), nb::arg("velocity"),
           nb::arg("swing_time_ns"))
      .def("use_planner", &PlannerPath::use_planner, nb::arg("params"),
           "The compiled planner for plan() (biped_native._wbos.PlannerParams' fields).")
      .def_prop_ro("planning", &PlannerPath::planning)
      .def("start_plan", &PlannerPath::start_plan,
           "The decoded frame as the planner's first state: the speed its reach allows.")
      .def("plan", [](PlannerPath &p, double vx, double vy) { return as_bytes(p.plan(vx, vy)); },
           nb::arg("command_vx"), nb::arg("command_vy"),
           "The decoded frame planned: the reference's bytes (plan_values: the plan).")
      .def_prop_ro("plan_values", [](nb::handle self) {
             return view(nb::cast<const PlannerPath &>(self).plan_values(), self);
           })
      .def("no_plan", [](PlannerPath &p) { return as_bytes(p.no_plan()); })
      .def("foot_target", [](PlannerPath &p, const Vec3 &point) {
             return as_bytes(p.foot_target(point));
           }, nb::arg("point"))
      .def("waiting_for", [](const PlannerPath &p) { return waiting(p); })
      .def_prop_ro("fast_tick", [](nb::handle self) {
             return fast<PlannerPath>(self, &planner_fast);
           }, "(fast tick function, path) addresses for biped_native._rcl.Ticker")
      .def("hold_command", &PlannerPath::hold_command, nb::arg("vx"), nb::arg("vy"),
           nb::arg("bounded"), nb::arg("received_ns"), nb::arg("timeout_ns"),
           "The velocity command steady at (vx, vy) until its request goes stale "
           "(bounded: a stamp more than timeout_ns after received_ns): the fast tick plans.")
      .def("release_command", &PlannerPath::release_command)
      .def("planned_reference", [](const PlannerPath &p) {
             return as_bytes(p.planned_reference());
           }, "The last plan's reference bytes (plan()'s).")
      .def_prop_ro("holds_command", &PlannerPath::holds_command)
      .def_prop_ro("target_due", &PlannerPath::target_due)
      .def_prop_ro("plans", &PlannerPath::plans)
      .def_prop_ro("planned_stamp_ns", &PlannerPath::planned_stamp_ns)
      .def_prop_ro("fast_time_s", &PlannerPath::fast_time_s)
      .def_prop_ro("plan_time_s", &PlannerPath::plan_time_s)
      .def_prop_ro("stamp_ns", &PlannerPath::stamp_ns)
      .def_prop_ro("kinematics_time_s", &PlannerPath::kinematics_time_s)
      .def_prop_ro("stale", &PlannerPath::stale)
      .def_prop_ro("last_stamp_ns", &PlannerPath::last_stamp_ns)
      .def_prop_ro("state_values", [](nb::handle self) {
             return view(nb::cast<const PlannerPath &>(self).state_values(), self);
           })
      .def_prop_ro("body_values", [](nb::handle self) {
             return view(nb::cast<const PlannerPath &>(self).body_values(), self);
           });

  using Ro = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
  nb::class_<SensorEncoder>(m, "SensorEncoder")
      .def(nb::init<const std::vector<std::string> &, const std::string &, const std::string &,
                    const std::string &>(),
           nb::arg("joint_names"), nb::arg("imu_frame"), nb::arg("left_sole_frame"),
           nb::arg("right_sole_frame"))
      .def("encode", [](SensorEncoder &e, std::int64_t stamp_ns, Ro quat, Ro gyro, Ro accel,
                        Ro position, Ro velocity, Ro effort, Ro left, Ro right) {
             const std::size_t n = e.joint_count();
             if (quat.size() != 4 || gyro.size() != 3 || accel.size() != 3 ||
                 position.size() != n || velocity.size() != n || effort.size() != n ||
                 left.size() != 3 || right.size() != 3) {
               throw nb::value_error("SensorEncoder.encode: wrong sizes (quat 4, gyro 3, "
                                     "accel 3, joints n each, forces 3 each)");
             }
             e.encode(stamp_ns, quat.data(), gyro.data(), accel.data(), position.data(),
                      velocity.data(), effort.data(), left.data(), right.data());
           })
      .def_prop_ro("imu", [](const SensorEncoder &e) { return as_bytes(e.imu()); })
      .def_prop_ro("joints", [](const SensorEncoder &e) { return as_bytes(e.joints()); })
      .def("contact", [](const SensorEncoder &e, int side) {
             return as_bytes(e.contact(side));
           }, nb::arg("side"))
      .def("clock", [](SensorEncoder &e, std::int64_t stamp_ns) {
             return as_bytes(e.clock(stamp_ns));
           }, nb::arg("stamp_ns"))
      .def_prop_ro("outbox", [](nb::handle self) {
             return nb::make_tuple(reinterpret_cast<std::uintptr_t>(&sensor_outbox),
                                   reinterpret_cast<std::uintptr_t>(
                                       &nb::cast<SensorEncoder &>(self)));
           }, "(function, encoder) addresses for biped_native._rcl.Outbox: /imu, "
              "/joint_states, the contacts and, with SENSOR_CLOCK, /clock")
      .def_prop_ro("encode_function", [](nb::handle self) {
             return nb::make_tuple(reinterpret_cast<std::uintptr_t>(&sensor_encode),
                                   reinterpret_cast<std::uintptr_t>(
                                       &nb::cast<SensorEncoder &>(self)));
           }, "(function, encoder) addresses of the encode for the compiled driver tick "
              "(driver_abi.hpp SensorEncode)");
  m.attr("SENSOR_CLOCK") = SENSOR_CLOCK;

  nb::class_<CommandSlot>(m, "CommandSlot")
      .def(nb::init<std::vector<std::string>, std::string>(), nb::arg("actuated_names"),
           nb::arg("source"))
      .def("put", [](CommandSlot &c, nb::bytes data) { return c.put(data.c_str(), data.size()); },
           nb::arg("data"), "0 accepted; -1 malformed; -2 not one finite effort per actuated "
           "joint; -3 not the commander's")
      .def("published", &CommandSlot::published, nb::arg("stamp_ns"), nb::arg("now_ns"),
           "the state of stamp_ns published at now_ns (time.monotonic_ns)")
      .def("take_latencies", &CommandSlot::take_latencies,
           "the latencies [s] booked since the last call")
      .def_prop_ro("stamp_ns", &CommandSlot::stamp_ns)
      .def_prop_ro("received_ns", &CommandSlot::received_ns)
      .def_prop_ro("count", &CommandSlot::count)
      .def_prop_ro("torque", [](const CommandSlot &c) {
             return std::vector<double>(c.torque());
           }, "the newest command's torques (a copy)")
      .def_prop_ro("sink", [](nb::handle self) {
             return nb::make_tuple(reinterpret_cast<std::uintptr_t>(&command_put),
                                   reinterpret_cast<std::uintptr_t>(
                                       &nb::cast<CommandSlot &>(self)));
           }, "(put, slot) addresses for biped_native._rcl.Stream")
      .def_prop_ro("functions", [](nb::handle self) {
             return nb::make_tuple(reinterpret_cast<std::uintptr_t>(&command_peek),
                                   reinterpret_cast<std::uintptr_t>(&state_published),
                                   reinterpret_cast<std::uintptr_t>(
                                       &nb::cast<CommandSlot &>(self)));
           }, "(peek, published, slot) addresses for the compiled driver tick");

  nb::class_<CommandReader>(m, "CommandReader")
      .def(nb::init<std::vector<std::string>>(), nb::arg("actuated_names"))
      .def("read", [](CommandReader &r, nb::bytes data) {
             return r.read(data.c_str(), data.size());
           }, nb::arg("data"), "0 read; -1 malformed; -2 not one finite effort per joint")
      .def_prop_ro("stamp_ns", &CommandReader::stamp_ns)
      .def_prop_ro("frame_id", &CommandReader::frame_id)
      .def_prop_ro("torque", [](nb::handle self) {
             return view(nb::cast<const CommandReader &>(self).torque(), self);
           });

  m.attr("CYCLE_DONE") = static_cast<int>(CYCLE_DONE);
  m.attr("CYCLE_START") = static_cast<int>(CYCLE_START);
  m.attr("CYCLE_EXPLAIN_FRAME") = static_cast<int>(CYCLE_EXPLAIN_FRAME);
  m.attr("CYCLE_INVALID") = static_cast<int>(CYCLE_INVALID);
  m.attr("CYCLE_NO_PLAN") = static_cast<int>(CYCLE_NO_PLAN);
  m.attr("CYCLE_EXPLAIN_CONTROL") = static_cast<int>(CYCLE_EXPLAIN_CONTROL);
  m.attr("CYCLE_SAFE") = static_cast<int>(CYCLE_SAFE);
  using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
  nb::class_<CoreCycle>(m, "CoreCycle")
      .def(nb::init<SensorEncoder *, EstimatorPath *, PlannerPath *, ControllerPath *,
                    CommandReader *, std::vector<int>>(),
           nb::arg("encoder"), nb::arg("estimator").none(), nb::arg("planner"),
           nb::arg("controller"), nb::arg("reader"), nb::arg("actuated"),
           nb::keep_alive<1, 2>(), nb::keep_alive<1, 3>(), nb::keep_alive<1, 4>(),
           nb::keep_alive<1, 5>(), nb::keep_alive<1, 6>())
      .def("run", [](CoreCycle &c, std::int64_t stamp_ns, In quat, In gyro, In accel,
                     In position, In velocity, In left, In right, nb::object odom,
                     double vx, double vy) {
             const std::size_t n = position.size();
             if (quat.size() != 4 || gyro.size() != 3 || accel.size() != 3 ||
                 velocity.size() != n || left.size() != 3 || right.size() != 3) {
               throw nb::value_error("CoreCycle.run: wrong sizes (quat 4, gyro 3, accel 3, "
                                     "joints n each, forces 3 each)");
             }
             std::string true_odom;
             if (!odom.is_none()) {
               const nb::bytes data = nb::cast<nb::bytes>(odom);
               true_odom.assign(data.c_str(), data.size());
             }
             return c.run(stamp_ns, quat.data(), gyro.data(), accel.data(), position.data(),
                          velocity.data(), left.data(), right.data(),
                          odom.is_none() ? nullptr : &true_odom, vx, vy);
           },
           nb::arg("stamp_ns"), nb::arg("quat"), nb::arg("gyro"), nb::arg("accel"),
           nb::arg("position"), nb::arg("velocity"), nb::arg("force_left"),
           nb::arg("force_right"), nb::arg("odom").none(), nb::arg("command_vx"),
           nb::arg("command_vy"), "One frame through the paths: a CYCLE_* stage.")
      .def("finish", &CoreCycle::finish, nb::arg("command_vx"), nb::arg("command_vy"),
           "The controller's stage after CYCLE_START: a CYCLE_* stage.")
      .def_prop_ro("problem", &CoreCycle::problem)
      .def_prop_ro("status", &CoreCycle::status);

  // The synchronizer on its own, items being their stamps: for test_native_paths.py to hold
  // it to biped_core.sync on any sequence of messages.
  struct SyncProbe {
    struct Frame {
      std::vector<std::int64_t> items;
    };
    StampSync<Frame, std::int64_t> sync;
    int streams;
    SyncProbe(bool lockstep, int n, bool partner) : sync(lockstep, n, partner), streams(n) {}
  };
  nb::class_<SyncProbe>(m, "SyncProbe")
      .def(nb::init<bool, int, bool>(), nb::arg("lockstep"), nb::arg("streams"),
           nb::arg("partner"))
      .def("put", [](SyncProbe &p, int stream, std::int64_t stamp, std::int64_t item) {
             auto *frame = p.sync.slot(stamp);
             if (frame == nullptr) return false;
             frame->items.resize(p.streams, -1);
             frame->items[stream] = item;
             p.sync.filled(stamp, stream);
             return true;
           })
      .def("put_partner", [](SyncProbe &p, std::int64_t stamp, std::int64_t item) {
             p.sync.put_partner(stamp, item);
           })
      .def("next", [](SyncProbe &p) -> nb::object {
             std::int64_t stamp;
             SyncProbe::Frame *frame;
             const std::int64_t *partner;
             if (!p.sync.next(&stamp, &frame, &partner)) return nb::none();
             return nb::make_tuple(stamp, frame->items,
                                   partner ? nb::cast(*partner) : nb::none());
           })
      .def("discard_before", [](SyncProbe &p, std::int64_t stamp) {
             p.sync.discard_before(stamp);
           })
      .def_prop_ro("stale", [](const SyncProbe &p) { return p.sync.stale(); });
}
