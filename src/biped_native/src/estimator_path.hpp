// The state_estimator node's message path in one compiled object: /imu, /joint_states and
// /foot_contact/{left,right} in as CDR bytes, one sensor frame per stamp (stamp_sync.hpp),
// the input checks (biped_core/sensors.py SensorFrame.check), the estimator's update
// (estimator_kernel.hpp) or its rejection (StateEstimator.reject), and /odom out as CDR
// bytes (state_estimator.EstimateEncoder). biped_core stays the tested reference
// (test_native_paths.py). A frame outside its bounds is detected here and explained by the
// reference (its message names the field as numpy prints it): tick() returns EXPLAIN_FRAME,
// the node builds the message and calls reject().
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "controller_path.hpp"
#include "estimator_kernel.hpp"
#include "messages.hpp"
#include "stamp_sync.hpp"

namespace biped {

struct EstimatorPathConfig {
  std::vector<std::string> joint_names;     // the model's joints, in its order
  std::vector<int> actuated;
  std::vector<double> lower, upper;         // SensorLimits.bounds(), concatenated order
  bool lockstep = true;
  double max_gap_s = 0.0, divergence_nis = 0.0, divergence_time_s = 0.0;
  int slip_limit = 0;
};

enum EstimatorTick : int { EXPLAIN_FRAME = 4 };

class EstimatorPath {
 public:
  EstimatorPath(const std::string &model_text, int left_ankle_frame, int right_ankle_frame,
                const EstimatorParams &params, EstimatorPathConfig config);
  // One message of stream 0 (/imu), 1 (/joint_states), 2 and 3 (left, right contact).
  int put(int stream, const char *data, std::size_t size);
  // One frame; ``active`` false: answered as rejected (inactive).
  int tick(bool active);
  void reject(const std::string &cause);     // after EXPLAIN_FRAME
  bool skip();                               // consume a frame, acting on nothing
  bool waiting_for(std::int64_t *stamp, unsigned *missing) const {
    return sync_.waiting_for(stamp, missing);
  }

  const std::string &odom() const { return odom_.bytes; }
  std::int64_t stamp_ns() const { return stamp_; }
  bool valid() const { return valid_; }
  const std::string &cause() const { return cause_; }
  double nis() const { return nis_; }
  bool slipped(int side) const { return slipped_[side]; }
  double compute_time_s() const { return compute_s_; }
  double kernel_time_s() const { return kernel_s_; }
  // The frame for the reference's explanation: quat (4), gyro (3), accel (3), joint
  // positions (n), velocities (n), forces left (3), right (3).
  const std::vector<double> &frame_values() const { return values_; }
  long stale() const { return sync_.stale(); }
  std::int64_t last_stamp_ns() const { return sync_.last_stamp(); }

 private:
  struct Frame {
    msg::Imu imu;
    msg::JointState joints;
    std::array<msg::Wrench, 2> contact;
  };
  void encode(bool valid);
  void finish();

  EstimatorPathConfig cfg_;
  EstimatorKernel kernel_;
  JointOrder order_;
  StampSync<Frame> sync_;
  msg::Imu scratch_imu_;
  msg::JointState scratch_joints_;
  msg::Wrench scratch_wrench_;
  msg::OdometryTemplate odom_;
  std::array<double, EST_SIZE> out_{};
  std::vector<double> values_;
  // the last good state (StateEstimator._last): pose (7), twist (6)
  bool has_last_ = false;
  std::array<double, 13> last_{};
  std::int64_t stamp_ = 0;
  bool valid_ = false;
  std::array<bool, 2> slipped_{{false, false}};
  double nis_ = 0.0, start_ = 0.0, compute_s_ = 0.0, kernel_s_ = 0.0;
  std::string cause_;
};

}  // namespace biped
