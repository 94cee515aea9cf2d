#include "estimator_path.hpp"

#include <cmath>
#include <cstdio>

namespace biped {

namespace {

enum Stream : int { IMU = 0, JOINTS = 1, LEFT = 2, RIGHT = 3 };
constexpr double kInvalidCovariance = -1.0;    // state_estimator.INVALID_COVARIANCE

}  // namespace

EstimatorPath::EstimatorPath(const std::string &model_text, int left_ankle_frame,
                             int right_ankle_frame, const EstimatorParams &params,
                             EstimatorPathConfig config)
    : cfg_(std::move(config)), kernel_(model_text, left_ankle_frame, right_ankle_frame, params),
      order_(cfg_.joint_names), sync_(cfg_.lockstep, 4, false),
      odom_(msg::odometry_template("odom", "base_link")) {
  values_.assign(10 + 2 * cfg_.joint_names.size() + 6, 0.0);
}

int EstimatorPath::put(int stream, const char *data, std::size_t size) {
  std::int64_t stamp;
  try {
    if (stream == IMU) {
      msg::read(data, size, &scratch_imu_);
      stamp = scratch_imu_.stamp_ns;
    } else if (stream == JOINTS) {
      msg::read(data, size, &scratch_joints_);
      stamp = scratch_joints_.stamp_ns;
    } else {
      msg::read(data, size, &scratch_wrench_);
      stamp = scratch_wrench_.stamp_ns;
    }
  } catch (const cdr::DecodeError &) {
    return PUT_MALFORMED;
  }
  Frame *frame = sync_.slot(stamp);
  if (frame == nullptr) return PUT_STALE;
  if (stream == IMU) {
    frame->imu = scratch_imu_;
  } else if (stream == JOINTS) {
    std::swap(frame->joints, scratch_joints_);
  } else {
    frame->contact[stream - LEFT] = scratch_wrench_;
  }
  return sync_.filled(stamp, stream) ? PUT_READY : PUT_OK;
}

bool EstimatorPath::skip() {
  std::int64_t stamp;
  Frame *frame;
  const int *none;
  return sync_.next(&stamp, &frame, &none);
}

int EstimatorPath::tick(bool active) {
  std::int64_t stamp;
  Frame *frame;
  const int *none;
  if (!sync_.next(&stamp, &frame, &none)) return TICK_NONE;
  start_ = now_s();
  stamp_ = stamp;
  kernel_s_ = 0.0;
  slipped_ = {false, false};
  if (!active) {
    reject("estimator inactive (lifecycle)");
    return TICK_DONE;
  }
  const std::size_t n = cfg_.joint_names.size();
  double *v = values_.data();
  const std::string bad = order_.resolve(frame->joints, v + 10, v + 10 + n);
  if (!bad.empty()) {
    reject("/joint_states: " + bad);
    return TICK_DONE;
  }
  const msg::Imu &imu = frame->imu;
  std::copy(imu.orientation_xyzw.begin(), imu.orientation_xyzw.end(), v);
  std::copy(imu.angular_velocity.begin(), imu.angular_velocity.end(), v + 4);
  std::copy(imu.linear_acceleration.begin(), imu.linear_acceleration.end(), v + 7);
  for (int s = 0; s < 2; ++s) {
    const auto &f = frame->contact[s].force;
    std::copy(f.begin(), f.end(), v + 10 + 2 * n + 3 * s);
  }
  // --- StateEstimator._check ---------------------------------------------------------------
  if (kernel_.started() && stamp <= kernel_.last_stamp_ns()) {
    reject("sensor frame stamp " + std::to_string(stamp) + " ns does not move forward (last " +
           std::to_string(kernel_.last_stamp_ns()) + " ns): stale or reordered input");
    return TICK_DONE;
  }
  bool within = true;                    // SensorFrame.check's fast path (NaN fails it)
  for (std::size_t i = 0; i < values_.size(); ++i) {
    if (!(v[i] >= cfg_.lower[i] && v[i] <= cfg_.upper[i])) within = false;
  }
  const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
  if (!within || !(std::abs(norm - 1.0) <= 1e-3)) return EXPLAIN_FRAME;
  // --- the update (StateEstimator._update_native) -------------------------------------------
  Eigen::Matrix<double, 6, 1> q_actuated;
  for (std::size_t i = 0; i < cfg_.actuated.size(); ++i) q_actuated(i) = v[10 + cfg_.actuated[i]];
  const double k0 = now_s();
  const int status = kernel_.update(
      stamp, Eigen::Vector4d(v), Eigen::Vector3d(v + 4), Eigen::Vector3d(v + 7), q_actuated,
      v[10 + 2 * n + 2], v[10 + 2 * n + 5], out_.data());
  kernel_s_ = now_s() - k0;
  const double *o = out_.data();
  std::copy(o + EST_P, o + EST_P + 3, last_.begin());
  std::copy(o + EST_Q, o + EST_Q + 4, last_.begin() + 3);
  std::copy(o + EST_V, o + EST_V + 3, last_.begin() + 7);
  std::copy(v + 4, v + 7, last_.begin() + 10);            // the gyro: the base's rate
  has_last_ = true;
  slipped_ = {o[EST_SLIPPED] != 0.0, o[EST_SLIPPED + 1] != 0.0};
  nis_ = o[EST_NIS];
  cause_.clear();
  char buf[320];
  if (status == EST_RESTARTED) {
    std::snprintf(buf, sizeof buf, "sensor frames %.1f ms apart (limit %.0f ms): inputs went "
                  "silent; the filter restarts from this frame", o[EST_GAP] * 1e3,
                  cfg_.max_gap_s * 1e3);
    cause_ = buf;
  } else if (status == EST_DIVERGING) {
    const int slips[2] = {static_cast<int>(o[EST_SLIPS]), static_cast<int>(o[EST_SLIPS + 1])};
    const int sliding = slips[0] >= cfg_.slip_limit ? 0 : (slips[1] >= cfg_.slip_limit ? 1 : -1);
    if (sliding >= 0) {
      std::snprintf(buf, sizeof buf, "estimate diverging: the %s foot slipped %d times in one "
                    "contact (slip_limit %d): a foot sliding", sliding == 0 ? "left" : "right",
                    slips[sliding], cfg_.slip_limit);
    } else {
      std::snprintf(buf, sizeof buf, "estimate diverging: the stance feet disagree with the "
                    "leg kinematics (normalized innovation %.2f averaged over %.0f ms > %.2f): "
                    "a foot slipping, or a wrong model", o[EST_NIS_MEAN],
                    cfg_.divergence_time_s * 1e3, cfg_.divergence_nis);
    }
    cause_ = buf;
  }
  valid_ = cause_.empty();
  encode(valid_);
  finish();
  return TICK_DONE;
}

void EstimatorPath::reject(const std::string &cause) {
  valid_ = false;
  cause_ = cause;
  nis_ = NAN;
  slipped_ = {false, false};
  encode(false);
  finish();
}

void EstimatorPath::encode(bool valid) {
  // EstimateEncoder.encode: the state (the last good one when rejected), its covariances
  static const double identity[13] = {0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0};
  const double *state = has_last_ ? last_.data() : identity;
  odom_.set_stamp(stamp_);
  odom_.put(odom_.pose_at, state, 7);
  odom_.put(odom_.twist_at, state + 7, 6);
  double pose[36] = {0.0}, twist[36] = {0.0};
  if (valid) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        pose[6 * r + c] = out_[EST_PCOV + 3 * r + c];
        twist[6 * r + c] = out_[EST_VCOV + 3 * r + c];
      }
    }
  } else {
    pose[0] = twist[0] = kInvalidCovariance;
  }
  odom_.put(odom_.pose_covariance_at, pose, 36);
  odom_.put(odom_.twist_covariance_at, twist, 36);
}

void EstimatorPath::finish() { compute_s_ = now_s() - start_; }

}  // namespace biped
