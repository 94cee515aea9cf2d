// The foot_placement_planner node's message path compiled up to the planner itself:
// /joint_states, /odom and /foot_contact/{left,right} in as CDR bytes, one state per stamp
// (stamp_sync.hpp), the state decoded as convert.StateDecoder does, the body kinematics of
// biped_core/dynamics.py body_kinematics (CoM, its velocity, the ankle points), and the
// swing reference, "no plan" and foot target out as CDR bytes (convert.SwingReferenceEncoder,
// the node's PointStamped). The planner itself: the compiled one (planner_kernel.hpp) in
// plan(), with the velocity command Python follows (biped_core.velocity), or the Python
// planner between decode() and reference() (planner_backend: python).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include "controller_path.hpp"
#include "fast_tick.hpp"
#include "messages.hpp"
#include "planner_kernel.hpp"
#include "stamp_sync.hpp"

namespace biped {

struct PlannerPathConfig {
  std::vector<std::string> joint_names;     // the model's joints, in its order
  std::vector<int> actuated;
  std::vector<std::string> swing_names;     // left, right: the frame a plan names its swing by
  bool lockstep = true;
  int target_every = 1;                     // the foot target with every n-th plan
};

// What the planner's ordinary tick (fast_tick.hpp) leaves to the node's Python: the frame
// could not be decoded (decode() says why); it is decoded but not planned (the first plan,
// or the velocity command is not steady at its stamp); it is planned and is a touchdown.
enum PlanTick : int {
  PLAN_TICK_UNDECODED = 1, PLAN_TICK_UNPLANNED = 2, PLAN_TICK_TOUCHDOWN = 3
};

class PlannerPath {
 public:
  PlannerPath(const std::string &model_text, int left_ankle_frame, int right_ankle_frame,
              PlannerPathConfig config);
  // One message of stream 0 (/joint_states), 1 (/odom), 2 and 3 (left, right contact).
  int put(int stream, const char *data, std::size_t size);
  // The next frame consumed: its stamp, or -1 when there is none.
  std::int64_t next();
  // Decode the frame: "" (state_values() and body_values() are set) or why not.
  std::string decode();
  // The reference: stance side, swing position and velocity (odom), time since lift-off.
  const std::string &reference(bool stance_is_left, const Vec3 &position, const Vec3 &velocity,
                               std::int64_t swing_time_ns);
  // The compiled planner for plan(): set once, before the first frame.
  void use_planner(const PlannerParams &params);
  bool planning() const { return planner_ && planner_->started(); }
  // The decoded frame as the planner's first state; returns the speed the reachable space
  // allows (the velocity command's limit).
  double start_plan();
  // The decoded frame planned with the command (heading frame [m/s]): the reference's
  // bytes; plan_values() has the plan (PLAN_OUT).
  const std::string &plan(double command_vx, double command_vy);
  const std::array<double, PLAN_SIZE> &plan_values() const { return plan_; }
  const std::string &no_plan();
  const std::string &foot_target(const Vec3 &point);
  // the reference of the last plan (plan()'s bytes)
  const std::string &planned_reference() const {
    return reference_[plan_[PLAN_STANCE_LEFT] != 0.0 ? 1 : 0].bytes;
  }
  // The velocity command (biped_core.velocity) is steady at (vx, vy) [m/s] until a stamp
  // more than ``timeout_ns`` after ``received_ns`` (``bounded``; else at every stamp): the
  // ordinary tick plans with it; release_command() until Python says so again.
  void hold_command(double vx, double vy, bool bounded, std::int64_t received_ns,
                    double timeout_ns);
  void release_command() { hold_ = false; }
  bool holds_command() const { return hold_; }
  // The ordinary tick: the next frame decoded and planned with the held command when it
  // needs nothing of Python (FAST_NONE: no frame; FAST_DONE: ``out`` has the reference and,
  // when due, the foot target; else a PlanTick).
  int fast_tick(FastOut *out);
  bool target_due() const { return plans_ % cfg_.target_every == 0; }
  long plans() const { return plans_; }
  // the stamp of the last plan made (-1: none yet), the time the last fast tick took and
  // its plan's share [s]
  std::int64_t planned_stamp_ns() const { return planned_ns_; }
  double fast_time_s() const { return fast_s_; }
  double plan_time_s() const { return plan_s_; }
  std::int64_t stamp_ns() const { return stamp_; }
  // base position (3), quat (4), linear and angular velocity (3 + 3), joint positions and
  // velocities (n + n), forces left (3) and right (3)
  const std::vector<double> &state_values() const { return state_; }
  // CoM (3), CoM velocity (3), left ankle (3), right ankle (3), world frame
  const std::array<double, 12> &body_values() const { return body_; }
  double kinematics_time_s() const { return kinematics_s_; }
  long stale() const { return sync_.stale(); }
  std::int64_t last_stamp_ns() const { return sync_.last_stamp(); }
  bool waiting_for(std::int64_t *stamp, unsigned *missing) const {
    return sync_.waiting_for(stamp, missing);
  }

 private:
  struct Frame {
    msg::JointState joints;
    msg::Odometry odom;
    std::array<msg::Wrench, 2> contact;
  };
  PlannerPathConfig cfg_;
  pinocchio::Model model_;
  pinocchio::Data data_;
  std::array<pinocchio::FrameIndex, 2> ankle_;
  JointOrder order_;
  StampSync<Frame> sync_;
  Frame *frame_ = nullptr;
  msg::JointState scratch_joints_;
  msg::Odometry scratch_odom_;
  msg::Wrench scratch_wrench_;
  std::array<msg::SwingTemplate, 2> reference_;   // by swing side: left, right
  cdr::Template no_plan_;
  cdr::Template target_;                          // geometry_msgs/PointStamped in odom
  std::size_t target_at_ = 0;
  std::unique_ptr<PlannerKernel> planner_;
  std::array<double, PLAN_SIZE> plan_{};
  std::vector<double> state_;
  std::array<double, 12> body_{};
  std::int64_t stamp_ = 0;
  double kinematics_s_ = 0.0;
  bool hold_ = false, hold_bounded_ = false;
  double hold_vx_ = 0.0, hold_vy_ = 0.0, hold_timeout_ns_ = 0.0;
  std::int64_t hold_received_ns_ = 0;
  long plans_ = 0;
  std::int64_t planned_ns_ = -1;
  double fast_s_ = 0.0, plan_s_ = 0.0;
};

}  // namespace biped
