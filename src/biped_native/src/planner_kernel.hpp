// The foot placement planner compiled: eqs. (9)-(10), the gait's contact-driven switching
// and the swing reference of biped_core/planner.py and biped_core/gait.py, the same
// arithmetic in the same order (built with -ffp-contract=off), so a compiled plan equals the
// Python one to the bit (test_planner_compiled.py compares every tick of walks). The
// velocity command's limits, ramp and timeout stay Python (biped_core.velocity): the kernel
// takes the command to follow this tick.
#pragma once

#include <array>
#include <cstdint>

#include "layout.hpp"

namespace biped {

using P3 = std::array<double, 3>;

struct PlannerParams {
  // placement (eqs. 9-10 and the terms of docs/planner.md)
  double lambda_scale = 1.0, station_gain = 0.0, station_near_m = 0.0,
         station_far_gain = 0.0, station_damping_s = 0.0,
         damping_filter_s = 1.0, lateral_offset_m = 0.0, heading_gain = 0.0,
         min_step_width_m = 0.0, step_width_margin_m = 0.0, max_leg_length_m = 1.0;
  double step_time_s = 0.4;          // velocity.step_time_s: the H-LIP step
  // swing reference
  double alpha_m = 0.2, omega_f_radps = 30.0, velocity_feedforward = 1.0,
         landing_depth_m = 0.0, horizontal_time_s = 0.1;
  // gait
  double min_swing_time_s = 0.05, contact_force_n = 1.0;
  bool first_swing_left = true;
  double gravity_mps2 = 9.81;
};

// update()'s output buffer
enum PlanOut : int {
  PLAN_STANCE_LEFT = 0, PLAN_STEP_INDEX = 1, PLAN_TOUCHDOWN = 2,
  PLAN_LAST_SWING = 3,    // the swing that just ended [s]; NaN when none did
  PLAN_SWING_TIME = 4, PLAN_TARGET = 5, PLAN_POSITION = 8, PLAN_VELOCITY = 11,
  PLAN_CLIPPED = 14, PLAN_SIZE = 15
};
inline constexpr Field PLAN_FIELDS[] = {
    {"stance_left", PLAN_STANCE_LEFT, 1}, {"step_index", PLAN_STEP_INDEX, 1},
    {"touchdown", PLAN_TOUCHDOWN, 1},     {"last_swing", PLAN_LAST_SWING, 1},
    {"swing_time", PLAN_SWING_TIME, 1},   {"target", PLAN_TARGET, 3},
    {"position", PLAN_POSITION, 3},       {"velocity", PLAN_VELOCITY, 3},
    {"clipped", PLAN_CLIPPED, 1}};
static_assert(tiles(PLAN_FIELDS, PLAN_SIZE), "PLAN_FIELDS must tile the buffer");

// The lateral landing distance of planner.step_width.
double step_width(double demanded_m, double least_m, double margin_m);

class PlannerKernel {
 public:
  explicit PlannerKernel(const PlannerParams &params) : p_(params) {}
  bool started() const { return started_; }
  // The first state: the gait, the station point, the heading and the first swing; returns
  // the speed the reachable space allows (planner._reach_speed_mps).
  double start(std::int64_t stamp_ns, const P3 &com, const double *quat_xyzw,
               const P3 &foot_left, const P3 &foot_right, const P3 &torso);
  // One state (after start()) with the command (heading frame [m/s]) to follow.
  void update(std::int64_t stamp_ns, const double *quat_xyzw, double force_left_z,
              double force_right_z, const P3 &com, const P3 &com_vel, const P3 &foot_left,
              const P3 &foot_right, const P3 &torso, double command_vx, double command_vy,
              double *out);

 private:
  void start_swing(const P3 &swing_foot, const P3 &foot_left, const P3 &foot_right);
  bool target(const P3 &com, const P3 &com_vel, const P3 &stance_foot, const P3 &torso,
              double sign, double yaw, double ux, double uy, double *rho) const;

  PlannerParams p_;
  bool started_ = false;
  // gait (gait.GaitPhase)
  bool stance_left_ = false, touchdown_ = false;
  double swing_start_s_ = 0.0;
  std::int64_t step_index_ = 0;
  // planner state
  P3 liftoff_{};
  double ground_z_m_ = 0.0, heading_rad_ = 0.0;
  double home_[2] = {0.0, 0.0}, slow_velocity_[2] = {0.0, 0.0};
  bool has_last_ = false;
  std::int64_t last_ns_ = 0;
};

}  // namespace biped
