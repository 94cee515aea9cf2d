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
#include "messages.hpp"
#include "planner_kernel.hpp"
#include "stamp_sync.hpp"

namespace biped {

struct PlannerPathConfig {
  std::vector<std::string> joint_names;     // the model's joints, in its order
  std::vector<int> actuated;
  std::vector<std::string> swing_names;     // left, right: the frame a plan names its swing by
  bool lockstep = true;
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
};

}  // namespace biped
