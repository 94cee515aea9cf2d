#include "estimator_kernel.hpp"

#include <algorithm>
#include <cmath>

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/serialization/model.hpp>
#include <pinocchio/spatial/explog.hpp>

namespace biped {

EstimatorKernel::EstimatorKernel(const std::string &model_text, int left_ankle_frame,
                                 int right_ankle_frame, const EstimatorParams &params)
    : p_(params) {
  model_.loadFromString(model_text);
  data_ = pinocchio::Data(model_);
  ankle_ = {static_cast<pinocchio::FrameIndex>(left_ankle_frame),
            static_cast<pinocchio::FrameIndex>(right_ankle_frame)};
}

void EstimatorKernel::initialise(const Eigen::Matrix3d &R,
                                 const std::array<Eigen::Vector3d, 2> &rel, double x0,
                                 double y0) {
  const double lowest = std::min((R * rel[0])(2), (R * rel[1])(2));
  x_.setZero();
  x_(0) = x0;
  x_(1) = y0;
  x_(2) = p_.ankle_height_m - lowest;
  for (int k = 0; k < 2; ++k) x_.segment<3>(6 + 3 * k) = x_.head<3>() + R * rel[k];
  P_.setZero();
  for (int i = 0; i < KF_N; ++i) P_(i, i) = (i >= 3 && i < 6) ? 1e-4 : 1e-6;
}

int EstimatorKernel::update(std::int64_t stamp_ns, const Eigen::Vector4d &quat_xyzw,
                            const Eigen::Vector3d &gyro, const Eigen::Vector3d &accel,
                            const Eigen::Matrix<double, 6, 1> &q_actuated, double force_left_z,
                            double force_right_z, double *out) {
  const double gap_s = has_last_ ? static_cast<double>(stamp_ns - last_ns_) / 1e9 : 0.0;
  const bool restart = gap_s > p_.max_gap_s;
  if (restart) {
    has_R_ = false;
    contact_since_ = {{-1, -1}};
    on_ground_ = {{-1, -1}};
    slips_ = {{0, 0}};
    slip_nis_ = {{0.0, 0.0}};
    has_foothold_ = {{false, false}};
    nis_mean_ = 0.0;
  }
  const bool first = !has_last_ || restart;
  const double dt = first ? 0.0 : gap_s;
  // attitude (biped_core/attitude.py)
  const Eigen::Quaterniond q_imu(quat_xyzw(3), quat_xyzw(0), quat_xyzw(1), quat_xyzw(2));
  const Eigen::Matrix3d R_imu = q_imu.toRotationMatrix();
  Eigen::Vector4d quat_out = quat_xyzw;
  if (!has_R_ || p_.attitude_time_constant_s <= 0.0) {
    R_ = R_imu;
    has_R_ = true;
  } else {
    Eigen::Matrix3d R = R_ * pinocchio::exp3(Eigen::Vector3d(gyro * dt));
    R = R * pinocchio::exp3(Eigen::Vector3d(pinocchio::log3(Eigen::Matrix3d(R.transpose() *
                                                                            R_imu)) *
                                            std::min(1.0, dt / p_.attitude_time_constant_s)));
    Eigen::Quaterniond quat(R);
    quat.normalize();
    R_ = quat.toRotationMatrix();
    quat_out << quat.x(), quat.y(), quat.z(), quat.w();
  }
  const Eigen::Matrix3d &R = R_;
  // leg kinematics: ankle points relative to the base, base frame
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model_.nq);
  q(6) = 1.0;
  q.tail<6>() = q_actuated;
  pinocchio::forwardKinematics(model_, data_, q);
  std::array<Eigen::Vector3d, 2> rel;
  for (int k = 0; k < 2; ++k)
    rel[k] = pinocchio::updateFramePlacement(model_, data_, ankle_[k]).translation();
  // anchoring: in contact for contact_settle_s
  const double force[2] = {force_left_z, force_right_z};
  bool stance[2];
  for (int k = 0; k < 2; ++k) {
    if (force[k] < p_.contact_force_n) {
      contact_since_[k] = -1;
      slips_[k] = 0;
    } else if (contact_since_[k] < 0) {
      contact_since_[k] = stamp_ns;
    }
    stance[k] = contact_since_[k] >= 0 &&
                static_cast<double>(stamp_ns - contact_since_[k]) >= p_.contact_settle_s * 1e9;
  }
  if (first) {
    initialise(R, rel, restart ? x_(0) : 0.0, restart ? x_(1) : 0.0);
  } else {
    const Eigen::Vector3d a = R * accel + Eigen::Vector3d(0.0, 0.0, -p_.gravity_mps2);
    double qn[KF_N];
    for (int i = 0; i < 3; ++i) {
      qn[i] = p_.position_noise_m * p_.position_noise_m;
      qn[3 + i] = p_.acceleration_noise_mps2 * p_.acceleration_noise_mps2;
      for (int k = 0; k < 2; ++k) {
        const double n = stance[k] ? p_.stance_foot_noise_mps : p_.swing_foot_noise_mps;
        qn[6 + 3 * k + i] = n * n;
      }
    }
    kf_predict(x_.data(), P_.data(), dt, a, qn);
  }
  bool slipped[2] = {false, false};
  // the anchored feet's NIS, a foot released this tick included (divergence)
  const double nis = release_slipping(stamp_ns, dt, R, rel, stance, slipped);
  // the ground gate: decided once as each foot anchors (the ground is the lowest surface)
  bool grounded[2];
  for (int k = 0; k < 2; ++k) {
    if (!stance[k]) {
      on_ground_[k] = -1;
      grounded[k] = false;
      continue;
    }
    if (on_ground_[k] < 0) {
      const double z = x_(2) + R.row(2).dot(rel[k]);
      const bool stale = !has_grounded_ || static_cast<double>(stamp_ns - grounded_ns_) >
                                               p_.ground_gate_timeout_s * 1e9;
      const int o = 1 - k;
      const bool ok = stale ? (!has_foothold_[o] || z <= foothold_z_[o] + p_.ground_gate_m)
                            : z - p_.ankle_height_m <= p_.ground_gate_m;
      on_ground_[k] = ok ? 1 : 0;
    }
    foothold_z_[k] = x_(6 + 3 * k + 2);
    has_foothold_[k] = true;
    grounded[k] = on_ground_[k] == 1;
  }
  if (grounded[0] || grounded[1]) {
    grounded_ns_ = stamp_ns;
    has_grounded_ = true;
  }
  // the measurement: both legs' kinematics, then the grounded ankles' heights
  const int rows = 6 + grounded[0] + grounded[1];
  double H[KF_MAX_ROWS * KF_N] = {0.0};
  double noise[KF_MAX_ROWS], z[KF_MAX_ROWS];
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector3d zk = R * rel[k];
    for (int i = 0; i < 3; ++i) {
      const int r = 3 * k + i;
      H[r * KF_N + i] = -1.0;
      H[r * KF_N + 6 + 3 * k + i] = 1.0;
      noise[r] = p_.kinematics_noise_m * p_.kinematics_noise_m;
      z[r] = zk(i);
    }
  }
  int r = 6;
  for (int k = 0; k < 2; ++k) {
    if (!grounded[k]) continue;
    H[r * KF_N + 6 + 3 * k + 2] = 1.0;
    noise[r] = p_.ground_height_noise_m * p_.ground_height_noise_m;
    z[r] = p_.ankle_height_m;
    ++r;
  }
  kf_correct(x_.data(), P_.data(), H, noise, z, rows, stance[0], stance[1]);
  last_ns_ = stamp_ns;
  has_last_ = true;
  // divergence: the NIS averaged over divergence_time_s
  const double keep =
      p_.divergence_time_s > 0.0 ? std::exp(-dt / p_.divergence_time_s) : 0.0;
  nis_mean_ = keep * nis_mean_ + (1.0 - keep) * nis;
  // out
  Eigen::Map<Eigen::Vector3d>(out + EST_P) = x_.head<3>();
  Eigen::Map<Eigen::Vector4d>(out + EST_Q) = quat_out;
  Eigen::Map<Eigen::Vector3d>(out + EST_V) = R.transpose() * x_.segment<3>(3);
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(out + EST_PCOV) =
      P_.block<3, 3>(0, 0);
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(out + EST_VCOV) =
      R.transpose() * P_.block<3, 3>(3, 3) * R;
  out[EST_NIS] = nis;
  out[EST_NIS_MEAN] = nis_mean_;
  out[EST_STANCE_L] = stance[0];
  out[EST_STANCE_R] = stance[1];
  out[EST_GAP] = gap_s;
  for (int k = 0; k < 2; ++k) {
    out[EST_SLIPPED + k] = slipped[k];
    out[EST_SLIPS + k] = slips_[k];
  }
  if (restart) return EST_RESTARTED;
  const bool sliding = std::max(slips_[0], slips_[1]) >= p_.slip_limit;
  return (nis_mean_ > p_.divergence_nis || sliding) ? EST_DIVERGING : EST_VALID;
}

double EstimatorKernel::release_slipping(std::int64_t stamp_ns, double dt, const Eigen::Matrix3d &R,
                                       const std::array<Eigen::Vector3d, 2> &rel,
                                       bool stance[2], bool slipped[2]) {
  const double kin = p_.kinematics_noise_m * p_.kinematics_noise_m;
  const double keep = p_.slip_time_s > 0.0 ? std::exp(-dt / p_.slip_time_s) : 0.0;
  double total = 0.0;
  for (int k = 0; k < 2; ++k) {
    if (!stance[k]) {
      slip_nis_[k] = 0.0;
      continue;
    }
    const int f = 6 + 3 * k;
    const Eigen::Vector3d y = R * rel[k] - (x_.segment<3>(f) - x_.head<3>());
    Eigen::Matrix3d S = P_.block<3, 3>(f, f) + P_.block<3, 3>(0, 0) - P_.block<3, 3>(f, 0) -
                        P_.block<3, 3>(0, f);
    S.diagonal().array() += kin;
    const double nis = y.dot(S.ldlt().solve(y));
    total += nis;
    slip_nis_[k] = keep * slip_nis_[k] + (1.0 - keep) * nis;
    if (slip_nis_[k] <= p_.slip_nis) continue;
    slip_nis_[k] = 0.0;
    x_.segment<3>(f) = x_.head<3>() + R * rel[k];
    P_.block<3, KF_N>(f, 0) = P_.block<3, KF_N>(0, 0);
    P_.block<KF_N, 3>(0, f) = P_.block<KF_N, 3>(0, 0);
    P_.block<3, 3>(f, f).diagonal().array() += kin;
    stance[k] = false;
    contact_since_[k] = stamp_ns;
    on_ground_[k] = -1;
    ++slips_[k];
    slipped[k] = true;
  }
  return total;
}

}  // namespace biped
