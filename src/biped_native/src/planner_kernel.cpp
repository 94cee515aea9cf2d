// biped_core/planner.py and gait.py in C++: each expression as the Python writes it, in
// its order of evaluation (a + b + c is (a + b) + c), with the libm calls CPython's math
// module makes (sin, cos, tanh, exp, atan2, sqrt; remainder is exact in both).
#include "planner_kernel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace biped {

namespace {

constexpr double kPi = 3.141592653589793;     // math.pi
constexpr double kTau = 6.283185307179586;    // math.tau

// quaternion.yaw_of_xyzw
double yaw_of(const double *q) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

// Python's min(a, b) and max(a, b): the first argument unless the second is beyond it
double py_min(double a, double b) { return b < a ? b : a; }
double py_max(double a, double b) { return b > a ? b : a; }

}  // namespace

double step_width(double demanded_m, double least_m, double margin_m) {
  const double knee = least_m + margin_m;
  if (demanded_m >= knee) return demanded_m;
  if (margin_m <= 0.0) return least_m;
  return least_m + margin_m * std::exp((demanded_m - knee) / margin_m);
}

void PlannerKernel::start_swing(const P3 &swing_foot, const P3 &foot_left,
                                const P3 &foot_right) {
  liftoff_ = swing_foot;
  ground_z_m_ = py_min(foot_left[2], foot_right[2]);   // the lower ankle at lift-off
}

double PlannerKernel::start(std::int64_t stamp_ns, const P3 &com, const double *quat_xyzw,
                            const P3 &foot_left, const P3 &foot_right, const P3 &torso) {
  const double t = static_cast<double>(stamp_ns) / 1e9;
  stance_left_ = !p_.first_swing_left;
  swing_start_s_ = t;
  step_index_ = 0;
  touchdown_ = false;
  home_[0] = com[0];
  home_[1] = com[1];
  heading_rad_ = yaw_of(quat_xyzw);
  start_swing(stance_left_ ? foot_right : foot_left, foot_left, foot_right);
  started_ = true;
  const double length = p_.max_leg_length_m;
  const double dz = torso[2] - ground_z_m_;
  const double reach = std::sqrt(py_max(length * length - dz * dz, 0.0));
  return reach / p_.step_time_s;
}

bool PlannerKernel::target(const P3 &com, const P3 &com_vel, const P3 &stance_foot,
                           const P3 &torso, double sign, double yaw, double ux, double uy,
                           double *rho) const {
  const double cx = com[0], cy = com[1], cz = com[2];
  const double vx = com_vel[0], vy = com_vel[1];
  const double omega = std::sqrt(p_.gravity_mps2 / py_max(cz - ground_z_m_, 0.1));
  const double lam = p_.lambda_scale / omega;
  const double hx = home_[0], hy = home_[1];
  const double half = 0.5 * p_.step_time_s;
  const double touchdown = omega * half / std::tanh(omega * half);
  // planner._station: k_s within station_near_m, station_far_gain beyond it
  const double ax = cx - hx, ay = cy - hy;
  double kx = p_.station_gain * ax, ky = p_.station_gain * ay;
  if (p_.station_near_m > 0.0) {
    const double away = std::sqrt(ax * ax + ay * ay);
    if (away > p_.station_near_m) {
      const double scaled = (p_.station_gain * p_.station_near_m +
                             p_.station_far_gain * (away - p_.station_near_m)) / away;
      kx = scaled * ax;
      ky = scaled * ay;
    }
  }
  double rx = cx + lam * (vx - touchdown * ux) + half * ux + kx;
  double ry = cy + lam * (vy - touchdown * uy) + half * uy + ky;
  if (p_.station_damping_s != 0.0) {
    const double fx = slow_velocity_[0], fy = slow_velocity_[1];
    rx += p_.station_damping_s * (fx - ux);
    ry += p_.station_damping_s * (fy - uy);
  }
  const double lx = -std::sin(yaw), ly = std::cos(yaw);
  rx += sign * p_.lateral_offset_m * lx;
  ry += sign * p_.lateral_offset_m * ly;
  const double turn = p_.heading_gain * sign * std::remainder(yaw - heading_rad_, kTau);
  rx -= turn * ly;
  ry += turn * lx;
  const double sx = stance_foot[0], sy = stance_foot[1];
  const double width = (lx * (rx - sx) + ly * (ry - sy)) * sign;
  const double landed = step_width(width, p_.min_step_width_m, p_.step_width_margin_m);
  const bool clipped = landed != width;
  if (clipped) {
    rx += (landed - width) * sign * lx;
    ry += (landed - width) * sign * ly;
  }
  // eq. (10): ||r_foot - r_torso|| <= l at ground height
  const double length = p_.max_leg_length_m;
  const double tx = torso[0], ty = torso[1], tz = torso[2];
  const double dz = tz - ground_z_m_;
  const double max_horizontal = std::sqrt(py_max(length * length - dz * dz, 0.0));
  const double ox = rx - tx, oy = ry - ty;
  const double dist = std::sqrt(ox * ox + oy * oy);
  bool reach_clipped = false;
  if (!(dist <= max_horizontal)) {
    const double scale = max_horizontal / dist;
    rx = tx + ox * scale;
    ry = ty + oy * scale;
    reach_clipped = true;
  }
  rho[0] = rx;
  rho[1] = ry;
  rho[2] = ground_z_m_;
  return clipped || reach_clipped;
}

void PlannerKernel::update(std::int64_t stamp_ns, const double *quat_xyzw, double force_left_z,
                           double force_right_z, const P3 &com, const P3 &com_vel,
                           const P3 &foot_left, const P3 &foot_right, const P3 &torso,
                           double command_vx, double command_vy, double *out) {
  const double t = static_cast<double>(stamp_ns) / 1e9;
  // the gait (gait.GaitStateMachine.update) on the current swing foot's normal force
  const double swing_force = stance_left_ ? force_right_z : force_left_z;
  const double swing_time = t - swing_start_s_;
  double last_swing = std::numeric_limits<double>::quiet_NaN();
  if (swing_time >= p_.min_swing_time_s && swing_force >= p_.contact_force_n) {
    stance_left_ = !stance_left_;
    swing_start_s_ = t;
    step_index_ += 1;
    touchdown_ = true;
    last_swing = swing_time;
    start_swing(stance_left_ ? foot_right : foot_left, foot_left, foot_right);
  } else {
    touchdown_ = false;
  }
  const P3 &stance_foot = stance_left_ ? foot_left : foot_right;
  const double sign = stance_left_ ? -1.0 : 1.0;     // the swing side's Side.sign
  const double yaw = yaw_of(quat_xyzw);
  // planner._follow: the command in the world frame, the station point, the slow velocity
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double ux = c * command_vx - s * command_vy;
  const double uy = s * command_vx + c * command_vy;
  if (has_last_) {
    const double dt = static_cast<double>(stamp_ns - last_ns_) / 1e9;
    home_[0] += ux * dt;
    home_[1] += uy * dt;
    const double a = py_min(dt / p_.damping_filter_s, 1.0);
    slow_velocity_[0] += a * (com_vel[0] - slow_velocity_[0]);
    slow_velocity_[1] += a * (com_vel[1] - slow_velocity_[1]);
  }
  has_last_ = true;
  last_ns_ = stamp_ns;
  double rho[3];
  const bool clipped = target(com, com_vel, stance_foot, torso, sign, yaw, ux, uy, rho);
  // planner._swing_reference
  const double st = t - swing_start_s_;
  const double phase = p_.omega_f_radps * st;
  const double depth = p_.landing_depth_m;
  double z, z_dot;
  if (phase <= 1.5 * kPi && p_.alpha_m * std::sin(phase) > -depth) {
    z = ground_z_m_ + p_.alpha_m * std::sin(phase);
    z_dot = p_.velocity_feedforward * p_.alpha_m * p_.omega_f_radps * std::cos(phase);
  } else {
    z = ground_z_m_ - py_min(depth, p_.alpha_m);
    z_dot = 0.0;
  }
  const double blend = py_min(st / p_.horizontal_time_s, 1.0);
  const double sb = 0.5 * (1.0 - std::cos(kPi * blend));
  const double sb_dot =
      blend < 1.0 ? 0.5 * kPi / p_.horizontal_time_s * std::sin(kPi * blend) : 0.0;
  const double dx = rho[0] - liftoff_[0], dy = rho[1] - liftoff_[1];
  out[PLAN_STANCE_LEFT] = stance_left_ ? 1.0 : 0.0;
  out[PLAN_STEP_INDEX] = static_cast<double>(step_index_);
  out[PLAN_TOUCHDOWN] = touchdown_ ? 1.0 : 0.0;
  out[PLAN_LAST_SWING] = last_swing;
  out[PLAN_SWING_TIME] = st;
  for (int i = 0; i < 3; ++i) out[PLAN_TARGET + i] = rho[i];
  out[PLAN_POSITION + 0] = liftoff_[0] + sb * dx;
  out[PLAN_POSITION + 1] = liftoff_[1] + sb * dy;
  out[PLAN_POSITION + 2] = z;
  out[PLAN_VELOCITY + 0] = sb_dot * dx;
  out[PLAN_VELOCITY + 1] = sb_dot * dy;
  out[PLAN_VELOCITY + 2] = z_dot;
  out[PLAN_CLIPPED] = clipped ? 1.0 : 0.0;
}

}  // namespace biped
