// Python bindings of the compiled WBOS tick and the estimator's Kalman steps (nanobind).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <cstdint>
#include <pinocchio/config.hpp>

#include "estimator_kernel.hpp"
#include "planner_kernel.hpp"
#include "wbos_kernel.hpp"

namespace nb = nanobind;
using biped::Gains;
using biped::Vec3;
using biped::Vec6;
using biped::WbosKernel;

namespace {

// {name: (offset, size)} of a layout (layout.hpp)
template <std::size_t N>
nb::dict layout(const biped::Field (&fields)[N]) {
  nb::dict out;
  for (const biped::Field &f : fields) out[f.name] = nb::make_tuple(f.offset, f.size);
  return out;
}

// compute_terms, walking_task_space and wbos_torque of one state: the steps the guards start
// from; returns wbos_torque's reason ('' when it could act)
std::string solve(WbosKernel &k, const Eigen::Ref<const Eigen::VectorXd> &q,
                  const Eigen::Ref<const Eigen::VectorXd> &v, bool stance_is_left,
                  const Vec6 &u, biped::Solution &sol) {
  k.compute_terms(q, v);
  const int stance = stance_is_left ? 0 : 1;
  return k.wbos_torque(k.walking_task_space(v, 1 - stance), u, stance, sol);
}

}  // namespace

NB_MODULE(_wbos, m) {
  m.doc() = "The WBOS control tick compiled against Pinocchio (biped_core.compiled)";
  // kernels held by nodes may outlive the interpreter's last collection at exit
  nb::set_leak_warnings(false);
  m.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;
  m.attr("OUT_SIZE") = static_cast<int>(biped::OUT_SIZE);
  m.attr("WBOS_OUT") = layout(biped::OUT_FIELDS);
  nb::class_<Gains>(m, "Gains")
      .def(nb::init<>())
      .def_rw("kp", &Gains::kp)
      .def_rw("kd", &Gains::kd)
      .def_rw("com_height_m", &Gains::com_height_m)
      .def_rw("pitch_rad", &Gains::pitch_rad)
      .def_rw("roll_rad", &Gains::roll_rad)
      .def_rw("min_normal_force_n", &Gains::min_normal_force_n)
      .def_rw("max_friction_ratio", &Gains::max_friction_ratio)
      .def_rw("max_condition_number", &Gains::max_condition_number);
  nb::class_<WbosKernel>(m, "WbosKernel")
      .def(nb::init<const std::string &, int, int, const Vec6 &>(), nb::arg("model_text"),
           nb::arg("left_ankle_frame"), nb::arg("right_ankle_frame"), nb::arg("effort_limit_nm"))
      .def("configure", &WbosKernel::configure, nb::arg("gains"))
      .def("compute",
           [](WbosKernel &k, const Eigen::Ref<const Eigen::VectorXd> &q,
              const Eigen::Ref<const Eigen::VectorXd> &v, bool stance_is_left,
              const Vec3 &swing_position, const Vec3 &swing_velocity,
              nb::ndarray<double, nb::shape<biped::OUT_SIZE>, nb::c_contig, nb::device::cpu> out) {
             if (q.size() != 13 || v.size() != 12) {
               throw nb::value_error("q must have 13 and v 12 entries");
             }
             return k.compute(q, v, stance_is_left, swing_position, swing_velocity, out.data());
           },
           nb::arg("q"), nb::arg("v"), nb::arg("stance_is_left"), nb::arg("swing_position"),
           nb::arg("swing_velocity"), nb::arg("out"),
           "One tick into ``out``; returns '' or the reason it could not act.")
      // the tick's steps, for the tests that hold each to its Python twin
      .def("compute_terms",
           [](WbosKernel &k, const Eigen::Ref<const Eigen::VectorXd> &q,
              const Eigen::Ref<const Eigen::VectorXd> &v) {
             const biped::Ankles &a = k.compute_terms(q, v);
             const pinocchio::Data &d = k.data();
             nb::dict out;
             out["A"] = Eigen::MatrixXd(d.M);
             out["h"] = Eigen::VectorXd(d.nle);
             out["com"] = Eigen::Vector3d(d.com[0]);
             out["ankle_jacobian"] = nb::make_tuple(Eigen::MatrixXd(a.J[0]),
                                                    Eigen::MatrixXd(a.J[1]));
             out["ankle_position"] = nb::make_tuple(a.p[0], a.p[1]);
             out["ankle_velocity"] = nb::make_tuple(a.v[0], a.v[1]);
             out["ankle_acceleration"] = nb::make_tuple(a.a[0], a.a[1]);
             return out;
           },
           nb::arg("q"), nb::arg("v"), "dynamics.compute_terms: the terms it computes")
      .def("walking_task_space",
           [](WbosKernel &k, const Eigen::Ref<const Eigen::VectorXd> &q,
              const Eigen::Ref<const Eigen::VectorXd> &v, bool swing_is_left) {
             k.compute_terms(q, v);
             const biped::TaskSpace ts = k.walking_task_space(v, swing_is_left ? 0 : 1);
             return nb::make_tuple(ts.r, ts.r_dot, Eigen::MatrixXd(ts.J), ts.drift);
           },
           nb::arg("q"), nb::arg("v"), nb::arg("swing_is_left"),
           "tasks.walking_task_space: (r, r_dot, jacobian, drift)")
      .def("wbos_torque",
           [](WbosKernel &k, const Eigen::Ref<const Eigen::VectorXd> &q,
              const Eigen::Ref<const Eigen::VectorXd> &v, bool stance_is_left, const Vec6 &u) {
             biped::Solution sol;
             const std::string reason = solve(k, q, v, stance_is_left, u, sol);
             return nb::make_tuple(reason, sol.tau, sol.grf, Eigen::MatrixXd(sol.G_inv),
                                   Eigen::MatrixXd(sol.grf_per_u), sol.cond);
           },
           nb::arg("q"), nb::arg("v"), nb::arg("stance_is_left"), nb::arg("u"),
           "wbos.wbos_torque: (reason, tau, grf, G_inv, grf_per_task_acceleration, cond)")
      .def("guards",
           [](WbosKernel &k, const Eigen::Ref<const Eigen::VectorXd> &q,
              const Eigen::Ref<const Eigen::VectorXd> &v, bool stance_is_left, const Vec6 &u) {
             biped::Solution sol;
             nb::list stages;
             const std::string reason = solve(k, q, v, stance_is_left, u, sol);
             if (!reason.empty()) throw nb::value_error(reason.c_str());
             biped::Guarded g;
             g.tau_wbos = sol.tau;
             g.grf = sol.grf;
             g.u = u;
             auto stage = [&](const std::string &why) {
               stages.append(nb::make_tuple(why, g.tau_wbos, g.u, g.grf, g.tau, g.corrected,
                                            g.saturated));
               return why.empty();
             };
             if (stage(k.keep_contact_unilateral(sol, g)) &&
                 stage(k.keep_contact_in_friction_cone(sol, g))) {
               stage(k.keep_clipped_contact_unilateral(sol, g));
             }
             return stages;
           },
           nb::arg("q"), nb::arg("v"), nb::arg("stance_is_left"), nb::arg("u"),
           "the three guards in turn: after each (reason, tau_wbos, u, grf, tau, corrected, "
           "saturated), up to the first that refuses");
  m.attr("EST_SIZE") = static_cast<int>(biped::EST_SIZE);
  m.attr("EST_OUT") = layout(biped::EST_FIELDS);
  nb::dict status;
  status["valid"] = static_cast<int>(biped::EST_VALID);
  status["diverging"] = static_cast<int>(biped::EST_DIVERGING);
  status["restarted"] = static_cast<int>(biped::EST_RESTARTED);
  m.attr("EST_STATUS") = status;
  nb::class_<biped::EstimatorParams>(m, "EstimatorParams")
      .def(nb::init<>())
      .def_rw("attitude_time_constant_s", &biped::EstimatorParams::attitude_time_constant_s)
      .def_rw("acceleration_noise_mps2", &biped::EstimatorParams::acceleration_noise_mps2)
      .def_rw("position_noise_m", &biped::EstimatorParams::position_noise_m)
      .def_rw("stance_foot_noise_mps", &biped::EstimatorParams::stance_foot_noise_mps)
      .def_rw("swing_foot_noise_mps", &biped::EstimatorParams::swing_foot_noise_mps)
      .def_rw("kinematics_noise_m", &biped::EstimatorParams::kinematics_noise_m)
      .def_rw("ground_height_noise_m", &biped::EstimatorParams::ground_height_noise_m)
      .def_rw("ground_gate_m", &biped::EstimatorParams::ground_gate_m)
      .def_rw("ground_gate_timeout_s", &biped::EstimatorParams::ground_gate_timeout_s)
      .def_rw("contact_force_n", &biped::EstimatorParams::contact_force_n)
      .def_rw("contact_settle_s", &biped::EstimatorParams::contact_settle_s)
      .def_rw("divergence_nis", &biped::EstimatorParams::divergence_nis)
      .def_rw("divergence_time_s", &biped::EstimatorParams::divergence_time_s)
      .def_rw("max_gap_s", &biped::EstimatorParams::max_gap_s)
      .def_rw("slip_nis", &biped::EstimatorParams::slip_nis)
      .def_rw("slip_time_s", &biped::EstimatorParams::slip_time_s)
      .def_rw("slip_limit", &biped::EstimatorParams::slip_limit)
      .def_rw("ankle_height_m", &biped::EstimatorParams::ankle_height_m)
      .def_rw("gravity_mps2", &biped::EstimatorParams::gravity_mps2);
  nb::class_<biped::EstimatorKernel>(m, "EstimatorKernel")
      .def(nb::init<const std::string &, int, int, const biped::EstimatorParams &>(),
           nb::arg("model_text"), nb::arg("left_ankle_frame"), nb::arg("right_ankle_frame"),
           nb::arg("params"))
      .def("update",
           [](biped::EstimatorKernel &k, std::int64_t stamp_ns, const Eigen::Vector4d &quat,
              const Vec3 &gyro, const Vec3 &accel, const Vec6 &q_actuated, double force_left_z,
              double force_right_z,
              nb::ndarray<double, nb::shape<biped::EST_SIZE>, nb::c_contig, nb::device::cpu> out) {
             return k.update(stamp_ns, quat, gyro, accel, q_actuated, force_left_z,
                             force_right_z, out.data());
           },
           nb::arg("stamp_ns"), nb::arg("quat_xyzw"), nb::arg("gyro"), nb::arg("accel"),
           nb::arg("q_actuated"), nb::arg("force_left_z"), nb::arg("force_right_z"),
           nb::arg("out"),
           "One checked sensor frame into ``out``; returns its EST_STATUS.");
  m.attr("PLAN_SIZE") = static_cast<int>(biped::PLAN_SIZE);
  m.attr("PLAN_OUT") = layout(biped::PLAN_FIELDS);
  nb::class_<biped::PlannerParams>(m, "PlannerParams")
      .def(nb::init<>())
      .def_rw("lambda_scale", &biped::PlannerParams::lambda_scale)
      .def_rw("station_gain", &biped::PlannerParams::station_gain)
      .def_rw("station_near_m", &biped::PlannerParams::station_near_m)
      .def_rw("station_far_gain", &biped::PlannerParams::station_far_gain)
      .def_rw("station_damping_s", &biped::PlannerParams::station_damping_s)
      .def_rw("damping_filter_s", &biped::PlannerParams::damping_filter_s)
      .def_rw("lateral_offset_m", &biped::PlannerParams::lateral_offset_m)
      .def_rw("heading_gain", &biped::PlannerParams::heading_gain)
      .def_rw("min_step_width_m", &biped::PlannerParams::min_step_width_m)
      .def_rw("step_width_margin_m", &biped::PlannerParams::step_width_margin_m)
      .def_rw("max_leg_length_m", &biped::PlannerParams::max_leg_length_m)
      .def_rw("step_time_s", &biped::PlannerParams::step_time_s)
      .def_rw("alpha_m", &biped::PlannerParams::alpha_m)
      .def_rw("omega_f_radps", &biped::PlannerParams::omega_f_radps)
      .def_rw("velocity_feedforward", &biped::PlannerParams::velocity_feedforward)
      .def_rw("landing_depth_m", &biped::PlannerParams::landing_depth_m)
      .def_rw("horizontal_time_s", &biped::PlannerParams::horizontal_time_s)
      .def_rw("min_swing_time_s", &biped::PlannerParams::min_swing_time_s)
      .def_rw("contact_force_n", &biped::PlannerParams::contact_force_n)
      .def_rw("first_swing_left", &biped::PlannerParams::first_swing_left)
      .def_rw("gravity_mps2", &biped::PlannerParams::gravity_mps2);
  using Arr3 = nb::ndarray<const double, nb::shape<3>, nb::c_contig, nb::device::cpu>;
  using Arr4 = nb::ndarray<const double, nb::shape<4>, nb::c_contig, nb::device::cpu>;
  auto p3 = [](const Arr3 &a) { return biped::P3{a(0), a(1), a(2)}; };
  m.def("step_width", &biped::step_width, nb::arg("demanded_m"), nb::arg("least_m"),
        nb::arg("margin_m"), "planner.step_width");
  nb::class_<biped::PlannerKernel>(m, "PlannerKernel")
      .def(nb::init<const biped::PlannerParams &>(), nb::arg("params"))
      .def_prop_ro("started", &biped::PlannerKernel::started)
      .def("start",
           [p3](biped::PlannerKernel &k, std::int64_t stamp_ns, const Arr3 &com,
                const Arr4 &quat, const Arr3 &foot_left, const Arr3 &foot_right,
                const Arr3 &torso) {
             return k.start(stamp_ns, p3(com), quat.data(), p3(foot_left), p3(foot_right),
                            p3(torso));
           },
           nb::arg("stamp_ns"), nb::arg("com"), nb::arg("quat_xyzw"), nb::arg("foot_left"),
           nb::arg("foot_right"), nb::arg("torso"),
           "The first state; returns the speed the reachable space allows [m/s].")
      .def("update",
           [p3](biped::PlannerKernel &k, std::int64_t stamp_ns, const Arr4 &quat,
                double force_left_z, double force_right_z, const Arr3 &com,
                const Arr3 &com_vel, const Arr3 &foot_left, const Arr3 &foot_right,
                const Arr3 &torso, double command_vx, double command_vy,
                nb::ndarray<double, nb::shape<biped::PLAN_SIZE>, nb::c_contig, nb::device::cpu>
                    out) {
             if (!k.started()) throw nb::value_error("PlannerKernel.update before start");
             k.update(stamp_ns, quat.data(), force_left_z, force_right_z, p3(com),
                      p3(com_vel), p3(foot_left), p3(foot_right), p3(torso), command_vx,
                      command_vy, out.data());
           },
           nb::arg("stamp_ns"), nb::arg("quat_xyzw"), nb::arg("force_left_z"),
           nb::arg("force_right_z"), nb::arg("com"), nb::arg("com_vel"), nb::arg("foot_left"),
           nb::arg("foot_right"), nb::arg("torso"), nb::arg("command_vx"),
           nb::arg("command_vy"), nb::arg("out"), "One state's plan into ``out`` (PLAN_OUT).");
}
