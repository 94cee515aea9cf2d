// The wbos_controller node's message path in one compiled object: /joint_states, /odom and
// /planner/swing_reference in as CDR bytes, synchronized by stamp (the state of tick k with
// the plan of tick k - 1: stamp_sync.hpp), the guarded WBOS tick (the checks and the safe
// mode of biped_core/safety.py GuardedController, the kernel of wbos_kernel.hpp), and
// /joint_commands and the /wbos/* internals out as CDR bytes. The node (biped_ros) keeps the
// wiring, the parameters, the logs and diagnostics; biped_core stays the tested reference
// (test_native_paths.py holds the two to the same bytes on a walk's messages).
//
// A check whose message prints arrays the way numpy does (a state or a reference that is
// not finite, a torque beyond the limits) is detected here and explained by the reference:
// tick() returns EXPLAIN_*, the node builds the message with biped_core and calls reject().
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "messages.hpp"
#include "stamp_sync.hpp"
#include "wbos_kernel.hpp"

namespace biped {

struct ControllerPathConfig {
  std::vector<std::string> joint_names;     // the model's joints, in its order
  std::vector<int> actuated;                // their indices of the actuated joints
  std::vector<std::string> actuated_names;
  std::string commander;                    // /joint_commands header.frame_id
  std::vector<std::string> task_names, status_names;
  std::vector<std::string> swing_names;     // left, right: the frame a plan names its swing by
  bool lockstep = true;
  std::int64_t planner_timeout_ns = 0, recovery_ns = 0;
  double damping_nm_per_radps = 0.0;
  int introspection_every = 10;
};

// put() results
enum PutStatus : int { PUT_OK = 0, PUT_READY = 1, PUT_MALFORMED = -1, PUT_STALE = -2,
                       PUT_BAD_PLAN = -3 };
// tick() results: DONE (command() and the flags are set), or what the reference explains
enum TickStatus : int { TICK_NONE = -1, TICK_DONE = 0, EXPLAIN_STATE = 1,
                        EXPLAIN_REFERENCE = 2, EXPLAIN_TORQUE = 3 };

struct Plan {                    // a swing reference, or the planner's "no plan"
  bool no_plan = false;
  bool stance_is_left = true;
  std::int64_t stamp_ns = 0;
  Vec3 position = Vec3::Zero(), velocity = Vec3::Zero();
};

// The names of a JointState resolved to the model's joint order, cached by the bytes of
// the name sequence (they repeat message after message).
class JointOrder {
 public:
  explicit JointOrder(std::vector<std::string> names) : names_(std::move(names)) {}
  // Model-order positions and velocities of ``js``; "" or why they cannot be read.
  std::string resolve(const msg::JointState &js, double *position, double *velocity);
  std::size_t size() const { return names_.size(); }

 private:
  std::vector<std::string> names_;
  std::unordered_map<std::string, std::vector<int>> cache_;   // names_raw -> index
};

class ControllerPath {
 public:
  ControllerPath(const std::string &model_text, int left_ankle_frame, int right_ankle_frame,
                 const Vec6 &effort_limit_nm, ControllerPathConfig config);
  void configure(const Gains &gains) { kernel_.configure(gains); }

  // One message of stream 0 (/joint_states), 1 (/odom) or 2 (the plan).
  int put(int stream, const char *data, std::size_t size);
  // One frame. ``refuse``: a cause to answer it with the safe command (inactive, stopped).
  int tick(bool active, const std::string &refuse);
  // The next frame consumed without acting on it (a node configured, not yet activated).
  bool skip();
  bool waiting_for(std::int64_t *stamp, unsigned *missing) const {
    return sync_.waiting_for(stamp, missing);
  }
  // The safe command for the frame being ticked, with ``cause`` (after EXPLAIN_*).
  void reject(const std::string &cause);
  // The safe command now (an emergency stop, a deactivation), for the last state's stamp.
  const std::string &safe_command();

  // --- the tick's results ----------------------------------------------------------------
  const std::string &command() const { return command_.bytes; }
  bool introspection_due() const { return internals_due_; }
  const std::string &task_reference() const { return task_ref_.bytes; }
  const std::string &task_state() const { return task_.bytes; }
  const std::string &com() const { return com_.bytes; }
  const std::string &grf() const { return grf_.bytes; }
  const std::string &status() const { return status_.bytes; }
  std::int64_t stamp_ns() const { return stamp_; }
  bool safe() const { return safe_; }
  bool entered() const { return entered_; }
  bool left_safe() const { return left_; }
  const std::string &cause() const { return cause_; }
  bool computed() const { return computed_; }
  bool stance_is_left() const { return plan_stance_left_; }
  double compute_time_s() const { return compute_s_; }
  double kernel_time_s() const { return kernel_s_; }
  // The frame's state for the reference's explanation: base position (3), quat (4), linear
  // and angular velocity (3 + 3), joint positions and velocities (n + n); the plan's
  // position and velocity (3 + 3); the torque (6).
  const std::vector<double> &state_values() const { return state_; }
  const std::array<double, 6> &plan_values() const { return plan_values_; }
  const std::array<double, 6> &torque() const { return torque_; }
  // the kernel's output buffer of the last computed tick (wbos_kernel.hpp OUT_FIELDS)
  const std::array<double, OUT_SIZE> &kernel_values() const { return out_; }
  long stale() const { return sync_.stale(); }
  std::int64_t last_stamp_ns() const { return sync_.last_stamp(); }
  std::int64_t last_state_stamp_ns() const { return last_state_stamp_; }

 private:
  struct Frame {
    msg::JointState joints;
    msg::Odometry odom;
  };
  void finish();                                     // the command, the internals
  void safe_torque(const double *joint_velocity);    // into torque_ (damping, or zeros)
  void encode_internals();
  bool enter_safe(const std::string &cause);          // supervisor.fault: entered?
  bool valid_input();                                 // supervisor.valid: left?

  ControllerPathConfig cfg_;
  WbosKernel kernel_;
  Vec6 effort_;
  JointOrder order_;
  StampSync<Frame, Plan> sync_;
  msg::JointState scratch_joints_;
  msg::Odometry scratch_odom_;
  msg::SwingPoint scratch_plan_;
  msg::JointStateTemplate command_, task_ref_, task_, status_;
  msg::OdometryTemplate com_;
  msg::WrenchTemplate grf_;
  std::array<double, OUT_SIZE> out_{};
  // the frame being ticked
  std::int64_t stamp_ = 0, last_state_stamp_ = 0;
  std::vector<double> state_;              // see state_values()
  std::vector<double> joint_velocity_;     // model order, of the last decoded state
  bool have_velocity_ = false;
  std::array<double, 6> plan_values_{}, torque_{};
  bool plan_stance_left_ = true;
  double start_ = 0.0, compute_s_ = 0.0, kernel_s_ = 0.0;
  bool computed_ = false, safe_ = false, entered_ = false, left_ = false,
       internals_due_ = false;
  std::string cause_;
  long ticks_ = 0;
  // GuardedController's own state
  bool has_guard_stamp_ = false;
  std::int64_t guard_stamp_ = 0;
  bool supervisor_safe_ = false, has_valid_since_ = false;
  std::int64_t valid_since_ = 0;
  std::string supervisor_cause_;
};

double now_s();                 // a monotonic clock [s] (compute times only)
std::string repr_list(const std::vector<std::string> &names);   // Python's repr of a list

}  // namespace biped
