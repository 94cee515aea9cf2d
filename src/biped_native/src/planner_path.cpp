#include "planner_path.hpp"

#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/serialization/model.hpp>

#include <cmath>
#include <stdexcept>

namespace biped {

namespace {
enum Stream : int { JOINTS = 0, ODOM = 1, LEFT = 2, RIGHT = 3 };
}  // namespace

PlannerPath::PlannerPath(const std::string &model_text, int left_ankle_frame,
                         int right_ankle_frame, PlannerPathConfig config)
    : cfg_(std::move(config)), order_(cfg_.joint_names), sync_(cfg_.lockstep, 4, false) {
  model_.loadFromString(model_text);
  data_ = pinocchio::Data(model_);
  ankle_ = {static_cast<pinocchio::FrameIndex>(left_ankle_frame),
            static_cast<pinocchio::FrameIndex>(right_ankle_frame)};
  if (cfg_.swing_names.size() != 2) {
    throw std::invalid_argument("PlannerPathConfig.swing_names: the left and the right frame");
  }
  reference_ = {msg::swing_template(cfg_.swing_names[0]),
                msg::swing_template(cfg_.swing_names[1])};
  no_plan_ = msg::no_plan_template("odom");
  cdr::Writer w;
  target_.stamp_at = w.stamp();
  w.string("odom");
  target_at_ = w.doubles(3, false);
  target_.bytes = w.take();
  state_.assign(13 + 2 * cfg_.joint_names.size() + 6, 0.0);
  if (cfg_.target_every < 1) {
    throw std::invalid_argument("PlannerPathConfig.target_every = " +
                                std::to_string(cfg_.target_every) + ": at least 1");
  }
}

int PlannerPath::put(int stream, const char *data, std::size_t size) {
  std::int64_t stamp;
  try {
    if (stream == JOINTS) {
      msg::read(data, size, &scratch_joints_);
      stamp = scratch_joints_.stamp_ns;
    } else if (stream == ODOM) {
      msg::read(data, size, &scratch_odom_);
      stamp = scratch_odom_.stamp_ns;
    } else {
      msg::read(data, size, &scratch_wrench_);
      stamp = scratch_wrench_.stamp_ns;
    }
  } catch (const cdr::DecodeError &) {
    return PUT_MALFORMED;
  }
  Frame *frame = sync_.slot(stamp);
  if (frame == nullptr) return PUT_STALE;
  if (stream == JOINTS) {
    std::swap(frame->joints, scratch_joints_);
  } else if (stream == ODOM) {
    frame->odom = scratch_odom_;
  } else {
    frame->contact[stream - LEFT] = scratch_wrench_;
  }
  return sync_.filled(stamp, stream) ? PUT_READY : PUT_OK;
}

std::int64_t PlannerPath::next() {
  const int *none;
  if (!sync_.next(&stamp_, &frame_, &none)) {
    frame_ = nullptr;
    return -1;
  }
  return stamp_;
}

std::string PlannerPath::decode() {
  if (frame_ == nullptr) return "no frame to decode";
  const msg::Odometry &o = frame_->odom;
  if (!o.valid) {
    return "/odom: the state estimate is marked invalid (pose covariance[0] < 0; the "
           "state_estimator's diagnostics say why)";
  }
  const std::size_t n = cfg_.joint_names.size();
  double *s = state_.data();
  std::string bad = order_.resolve(frame_->joints, s + 13, s + 13 + n);
  if (!bad.empty()) return bad;
  std::copy(o.position.begin(), o.position.end(), s);
  std::copy(o.orientation_xyzw.begin(), o.orientation_xyzw.end(), s + 3);
  std::copy(o.linear.begin(), o.linear.end(), s + 7);
  std::copy(o.angular.begin(), o.angular.end(), s + 10);
  for (int side = 0; side < 2; ++side) {
    const auto &f = frame_->contact[side].force;
    std::copy(f.begin(), f.end(), s + 13 + 2 * n + 3 * side);
  }
  // dynamics.body_kinematics: one forward pass to velocity, the CoM, the ankle points
  const double k0 = now_s();
  Eigen::VectorXd q(13), v(12);
  for (int i = 0; i < 7; ++i) q(i) = s[i];
  for (int i = 0; i < 6; ++i) v(i) = s[7 + i];
  for (std::size_t i = 0; i < cfg_.actuated.size(); ++i) {
    q(7 + i) = s[13 + cfg_.actuated[i]];
    v(6 + i) = s[13 + n + cfg_.actuated[i]];
  }
  const Eigen::Vector3d com = pinocchio::centerOfMass(model_, data_, q, v, false);
  for (int i = 0; i < 3; ++i) {
    body_[i] = com(i);
    body_[3 + i] = data_.vcom[0](i);
  }
  for (int side = 0; side < 2; ++side) {
    const Eigen::Vector3d p = pinocchio::updateFramePlacement(model_, data_, ankle_[side])
                                  .translation();
    for (int i = 0; i < 3; ++i) body_[6 + 3 * side + i] = p(i);
  }
  kinematics_s_ = now_s() - k0;
  return "";
}

const std::string &PlannerPath::reference(bool stance_is_left, const Vec3 &position,
                                          const Vec3 &velocity, std::int64_t swing_time_ns) {
  msg::SwingTemplate &t = reference_[stance_is_left ? 1 : 0];     // named by the swing side
  const double transform[7] = {position(0), position(1), position(2), 0.0, 0.0, 0.0, 1.0};
  const double twist[6] = {velocity(0), velocity(1), velocity(2), 0.0, 0.0, 0.0};
  t.set_stamp(stamp_);
  t.put(t.transform_at, transform, 7);
  t.put(t.twist_at, twist, 6);
  t.put_time(t.time_from_start_at, swing_time_ns);
  return t.bytes;
}

void PlannerPath::use_planner(const PlannerParams &params) {
  planner_ = std::make_unique<PlannerKernel>(params);
}

namespace {
P3 three(const double *v) { return {v[0], v[1], v[2]}; }
}  // namespace

double PlannerPath::start_plan() {
  if (!planner_) throw std::logic_error("PlannerPath.start_plan: no planner (use_planner)");
  const double *s = state_.data(), *b = body_.data();
  return planner_->start(stamp_, three(b), s + 3, three(b + 6), three(b + 9), three(s));
}

const std::string &PlannerPath::plan(double command_vx, double command_vy) {
  if (!planning()) throw std::logic_error("PlannerPath.plan before start_plan");
  const std::size_t n = cfg_.joint_names.size();
  const double *s = state_.data(), *b = body_.data();
  const double k0 = now_s();
  planner_->update(stamp_, s + 3, s[13 + 2 * n + 2], s[13 + 2 * n + 5], three(b),
                   three(b + 3), three(b + 6), three(b + 9), three(s), command_vx, command_vy,
                   plan_.data());
  plan_s_ = now_s() - k0;
  ++plans_;
  planned_ns_ = stamp_;
  // the node's max(0, round(swing_time_s * 1e9)): Python rounds half to even, as nearbyint
  const double swing_ns = std::nearbyint(plan_[PLAN_SWING_TIME] * 1e9);
  const Vec3 position(plan_[PLAN_POSITION], plan_[PLAN_POSITION + 1], plan_[PLAN_POSITION + 2]);
  const Vec3 velocity(plan_[PLAN_VELOCITY], plan_[PLAN_VELOCITY + 1], plan_[PLAN_VELOCITY + 2]);
  return reference(plan_[PLAN_STANCE_LEFT] != 0.0, position, velocity,
                   swing_ns > 0.0 ? static_cast<std::int64_t>(swing_ns) : 0);
}

void PlannerPath::hold_command(double vx, double vy, bool bounded, std::int64_t received_ns,
                               double timeout_ns) {
  hold_ = true;
  hold_vx_ = vx;
  hold_vy_ = vy;
  hold_bounded_ = bounded;
  hold_received_ns_ = received_ns;
  hold_timeout_ns_ = timeout_ns;
}

int PlannerPath::fast_tick(FastOut *out) {
  if (next() < 0) return FAST_NONE;
  const double t0 = now_s();
  out->count = 0;
  if (!decode().empty()) return PLAN_TICK_UNDECODED;     // the string is rebuilt for Python
  // velocity.update's staleness, exactly: (stamp - received) > timeout_s * 1e9
  if (!planning() || !hold_ ||
      (hold_bounded_ && static_cast<double>(stamp_ - hold_received_ns_) > hold_timeout_ns_)) {
    fast_s_ = now_s() - t0;
    return PLAN_TICK_UNPLANNED;
  }
  const std::string &reference = plan(hold_vx_, hold_vy_);
  fast_s_ = now_s() - t0;
  if (plan_[PLAN_TOUCHDOWN] != 0.0) return PLAN_TICK_TOUCHDOWN;
  out->put(reference);
  if (target_due()) {
    out->put(foot_target(Vec3(plan_[PLAN_TARGET], plan_[PLAN_TARGET + 1],
                              plan_[PLAN_TARGET + 2])));
  }
  out->compute_s = fast_s_;
  out->kernel_s = plan_s_;
  return FAST_DONE;
}

const std::string &PlannerPath::no_plan() {
  no_plan_.set_stamp(stamp_);
  return no_plan_.bytes;
}

const std::string &PlannerPath::foot_target(const Vec3 &point) {
  target_.set_stamp(stamp_);
  target_.put(target_at_, point.data(), 3);
  return target_.bytes;
}

}  // namespace biped
