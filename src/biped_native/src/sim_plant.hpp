// The simulator's compiled pieces over MuJoCo's mjModel and mjData (no Python here): the
// true state's read (biped_sim.plant.MujocoSim.observe), the sensors' arithmetic
// (biped_sim.sensing: the IMU's error model, the encoders), and the physics period
// (MujocoSim.step, the trace's row, the fall check). Their Python is the reference: the
// same operations in the same order on doubles, so the results are the same to the bit
// (test/test_sensing.py, test/test_sim.py). sim_sensing.cpp and sim_period.cpp bind them;
// the bridge's compiled tick (sim_driver.cpp) runs them together.
#pragma once

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "mj_library.hpp"

namespace biped {
namespace sim {

// R^T v for a row-major 3x3 R, each component summed left to right (plant.transpose_times)
inline void transpose_times(const double *r, const double *v, double *out) {
  for (int k = 0; k < 3; ++k) out[k] = r[k] * v[0] + r[3 + k] * v[1] + r[6 + k] * v[2];
}

// The rotation matrix of a unit quaternion (x, y, z, w), row-major: Eigen's
// Quaternion::toRotationMatrix, which biped_core.quaternion.rotation_matrix_xyzw calls
inline void rotation_xyzw(double x, double y, double z, double w, double *r) {
  const double tx = 2 * x, ty = 2 * y, tz = 2 * z;
  const double twx = tx * w, twy = ty * w, twz = tz * w;
  const double txx = tx * x, txy = ty * x, txz = tz * x;
  const double tyy = ty * y, tyz = tz * y, tzz = tz * z;
  r[0] = 1 - (tyy + tzz); r[1] = txy - twz;       r[2] = txz + twy;
  r[3] = txy + twz;       r[4] = 1 - (txx + tzz); r[5] = tyz - twx;
  r[6] = txz - twy;       r[7] = tyz + twx;       r[8] = 1 - (txx + tyy);
}

// MujocoSim.observe: [base position (world) 3, quaternion xyzw 4, linear velocity (body) 3,
// angular velocity (body) 3, joint positions n, joint velocities n, foot forces (sole) 3
// per foot], then with an accelerometer (``accelerometer_adr`` >= 0, its sensordata
// address) its reading 3 (torso frame, gravity included). The foot forces need
// mj_rnePostConstraint first: called here when ``library_path`` names the loaded libmujoco,
// else the caller's.
class PlantReader {
 public:
  PlantReader(std::uintptr_t model, std::uintptr_t data, std::vector<int> qpos_adr,
              std::vector<int> dof_adr, std::vector<int> foot_bodies,
              const std::string &library_path, int accelerometer_adr)
      : m_(reinterpret_cast<const mjModel *>(model)), d_(reinterpret_cast<mjData *>(data)),
        qpos_adr_(std::move(qpos_adr)), dof_adr_(std::move(dof_adr)),
        foot_bodies_(std::move(foot_bodies)), accelerometer_(accelerometer_adr) {
    if (qpos_adr_.size() != dof_adr_.size()) {
      throw std::invalid_argument("qpos_adr and dof_adr differ in length");
    }
    for (int a : qpos_adr_) check(a, m_->nq, "a joint's qpos address");
    for (int a : dof_adr_) check(a, m_->nv, "a joint's dof address");
    for (int b : foot_bodies_) check(b, m_->nbody, "a foot body");
    if (accelerometer_ >= 0) check(accelerometer_ + 2, m_->nsensordata, "the accelerometer's end");
    if (!library_path.empty()) {
      post_constraint_ = mj_function(loaded_mujoco(library_path), "mj_rnePostConstraint",
                                     library_path);
    }
  }

  std::size_t size() const {
    return 13 + 2 * qpos_adr_.size() + 3 * foot_bodies_.size() + (accelerometer_ >= 0 ? 3 : 0);
  }
  std::size_t joints() const { return qpos_adr_.size(); }
  std::size_t feet() const { return foot_bodies_.size(); }
  bool has_accelerometer() const { return accelerometer_ >= 0; }

  // the values into ``out`` (size() of them)
  void observe(double *out) const {
    if (post_constraint_ != nullptr) post_constraint_(m_, d_);
    const double *qpos = d_->qpos, *qvel = d_->qvel;
    out[0] = qpos[0]; out[1] = qpos[1]; out[2] = qpos[2];
    const double x = qpos[4], y = qpos[5], z = qpos[6], w = qpos[3];
    out[3] = x; out[4] = y; out[5] = z; out[6] = w;
    double r[9];
    rotation_xyzw(x, y, z, w, r);             // from qpos: after mj_step, xmat is pre-step
    transpose_times(r, qvel, out + 7);
    out[10] = qvel[3]; out[11] = qvel[4]; out[12] = qvel[5];
    const std::size_t n = qpos_adr_.size();
    for (std::size_t i = 0; i < n; ++i) {
      out[13 + i] = qpos[qpos_adr_[i]];
      out[13 + n + i] = qvel[dof_adr_[i]];
    }
    double *force = out + 13 + 2 * n;
    for (std::size_t f = 0; f < foot_bodies_.size(); ++f) {
      const int b = foot_bodies_[f];
      transpose_times(d_->xmat + 9 * b, d_->cfrc_ext + 6 * b + 3, force + 3 * f);
    }
    if (accelerometer_ >= 0) {
      std::copy(d_->sensordata + accelerometer_, d_->sensordata + accelerometer_ + 3,
                force + 3 * foot_bodies_.size());
    }
  }

 private:
  static void check(int value, int size, const char *what) {
    if (value < 0 || value >= size) {
      throw std::invalid_argument(std::string(what) + " " + std::to_string(value) +
                                  " is outside the model's 0.." + std::to_string(size - 1));
    }
  }
  const mjModel *m_;
  mjData *d_;
  std::vector<int> qpos_adr_, dof_adr_, foot_bodies_;
  int accelerometer_;
  MjCall post_constraint_ = nullptr;
};

// biped_sim.sensing.ImuModel.read's arithmetic: one sample from its 18 draws ``d``.
// ``e``: attitude error 3, gyro bias 3, accel bias 3 (updated in place); ``c``: decay,
// drive x 3, gyro walk, accel walk, gyro std, accel std, gyro range, accel range.
// ``out``: [orientation xyzw 4, gyro 3, accel 3].
inline void sample_imu(double *e, const double *c, const double *d, const double *q,
                       const double *w, const double *a, double *out) {
  double *gb = e + 3, *ab = e + 6;
  const double decay = c[0], gw = c[4], aw = c[5], gs = c[6], acs = c[7], g = c[8], r = c[9];
  const double *drive = c + 1;
  for (int k = 0; k < 3; ++k) {
    e[k] = decay * e[k] + drive[k] * d[k];
    gb[k] = gb[k] + gw * d[3 + k];
    ab[k] = ab[k] + aw * d[6 + k];
    out[4 + k] = std::min(std::max(w[k] + gb[k] + gs * d[12 + k], -g), g);
    out[7 + k] = std::min(std::max(a[k] + ab[k] + acs * d[15 + k], -r), r);
  }
  // biped_core.quaternion.times_exp(quat, e)
  const double ex = e[0], ey = e[1], ez = e[2];
  const double theta = std::sqrt(ex * ex + ey * ey + ez * ez);
  const double k = theta < 1e-9 ? 0.5 : std::sin(0.5 * theta) / theta;
  const double bx = k * ex, by = k * ey, bz = k * ez, bw = std::cos(0.5 * theta);
  const double x = q[0], y = q[1], z = q[2], qw = q[3];
  const double rx = qw * bx + x * bw + y * bz - z * by;
  const double ry = qw * by - x * bz + y * bw + z * bx;
  const double rz = qw * bz + x * by - y * bx + z * bw;
  const double rw = qw * bw - x * bx - y * by - z * bz;
  const double norm = std::sqrt(rx * rx + ry * ry + rz * rz + rw * rw);
  out[0] = rx / norm; out[1] = ry / norm; out[2] = rz / norm; out[3] = rw / norm;
}

// biped_sim.sensing.Sensors.read's arithmetic on a measured state's values ``v``
// (PlantReader's layout with the accelerometer: n joints, ``feet`` feet): the IMU (``imu``
// false: the true readings; else a new sample from the 18 draws ``draws`` into ``held``,
// or, ``draws`` null, the ``held`` one), the encoders' positions quantized to
// ``resolution`` (none when 0), the velocities and contact forces as measured. ``out``:
// [orientation xyzw 4, gyro 3, accel 3, positions n, velocities n, forces 3 per foot].
inline void sense_frame(const double *v, std::size_t n, std::size_t feet, double resolution,
                        bool imu, double *state, const double *constants,
                        const double *draws, double *held, double *out) {
  const double *accel = v + 13 + 2 * n + 3 * feet;
  if (!imu) {
    std::copy(v + 3, v + 7, out);
    std::copy(v + 10, v + 13, out + 4);
    std::copy(accel, accel + 3, out + 7);
  } else {
    if (draws != nullptr) sample_imu(state, constants, draws, v + 3, v + 10, accel, held);
    std::copy(held, held + 10, out);
  }
  const double *position = v + 13;
  for (std::size_t i = 0; i < n; ++i) {
    // np.rint(position / resolution) * resolution: round half to even, as rint
    out[10 + i] = resolution > 0.0 ? std::nearbyint(position[i] / resolution) * resolution
                                   : position[i];
  }
  std::copy(v + 13 + n, v + 13 + 2 * n + 3 * feet, out + 10 + n);
}

// The trace's truth columns (biped_sim.trace.Trace.TRUTH), rows of a fixed capacity
struct TruthColumns {
  double *time_s = nullptr, *com = nullptr, *com_velocity = nullptr, *torque = nullptr,
         *position = nullptr, *quat = nullptr, *velocity = nullptr;
  std::size_t capacity = 0;
};

class PlantPeriod {
 public:
  PlantPeriod(std::uintptr_t model, std::uintptr_t data, const std::string &library_path,
              std::vector<int> actuator_ids, int base_body, int substeps)
      : m_(reinterpret_cast<const mjModel *>(model)), d_(reinterpret_cast<mjData *>(data)),
        actuators_(std::move(actuator_ids)), base_(base_body), substeps_(substeps),
        torque_(actuators_.size(), 0.0) {
    void *library = loaded_mujoco(library_path);
    step_ = mj_function(library, "mj_step", library_path);
    subtree_velocity_ = mj_function(library, "mj_subtreeVel", library_path);
    for (int a : actuators_) {
      if (a < 0 || a >= m_->nu) throw std::invalid_argument("an actuator id outside the model");
    }
    if (base_ < 0 || base_ >= m_->nbody) throw std::invalid_argument("a base body outside the model");
    if (substeps_ < 1) throw std::invalid_argument("substeps must be at least 1");
  }

  std::size_t actuators() const { return actuators_.size(); }

  // MujocoSim.step: false (nothing done) when the torque is not one finite value per
  // actuator (``n`` of them); ``push`` (3 values, or null) acts on the base during the
  // period
  bool step(const double *t, std::size_t n, const double *push) {
    if (n != actuators_.size()) return false;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(t[i])) return false;
    }
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < n; ++i) {
      d_->ctrl[actuators_[i]] = t[i];
      torque_[i] = t[i];
    }
    double *wrench = d_->xfrc_applied + 6 * base_;
    if (push != nullptr) std::copy(push, push + 3, wrench);
    for (int s = 0; s < substeps_; ++s) step_(m_, d_);
    if (push != nullptr) std::fill(wrench, wrench + 6, 0.0);
    step_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return true;
  }

  void attach(const TruthColumns &columns) { columns_ = columns; }

  // Trace.record_truth at ``row`` (the true state ``v``, as observed before the step:
  // position 3, quaternion xyzw 4, body velocity 3 first; the CoM after it), then
  // has_fallen(truth). ``row`` < 0: nothing recorded.
  bool finish(long row, double time_s, const double *v) {
    if (row >= 0) {
      if (columns_.time_s == nullptr || static_cast<std::size_t>(row) >= columns_.capacity) {
        throw std::out_of_range("trace row " + std::to_string(row) + " outside its " +
                                std::to_string(columns_.capacity) + " rows");
      }
      const std::size_t k = static_cast<std::size_t>(row), n = actuators_.size();
      columns_.time_s[k] = time_s;
      std::copy(d_->subtree_com + 3 * base_, d_->subtree_com + 3 * base_ + 3,
                columns_.com + 3 * k);
      subtree_velocity_(m_, d_);
      std::copy(d_->subtree_linvel + 3 * base_, d_->subtree_linvel + 3 * base_ + 3,
                columns_.com_velocity + 3 * k);
      std::copy(torque_.begin(), torque_.end(), columns_.torque + n * k);
      std::copy(v, v + 3, columns_.position + 3 * k);
      std::copy(v + 3, v + 7, columns_.quat + 4 * k);
      std::copy(v + 7, v + 10, columns_.velocity + 3 * k);
    }
    // disturbance.has_fallen: below the height, or tilted beyond the angle
    const double x = v[3], y = v[4];
    const double tilt = std::acos(std::max(-1.0, std::min(1.0, 1.0 - 2.0 * (x * x + y * y))));
    return v[2] < fall_height_ || tilt > fall_tilt_;
  }

  // the scenario's fall (ScenarioConfig.fall_base_height_m, fall_tilt_rad)
  void set_fall(double base_height_m, double tilt_rad) {
    fall_height_ = base_height_m;
    fall_tilt_ = tilt_rad;
  }

  double step_s() const { return step_s_; }

 private:
  const mjModel *m_;
  mjData *d_;
  std::vector<int> actuators_;
  int base_, substeps_;
  double fall_height_ = -INFINITY, fall_tilt_ = INFINITY;   // no fall until set
  std::vector<double> torque_;
  MjCall step_ = nullptr, subtree_velocity_ = nullptr;
  TruthColumns columns_;
  double step_s_ = 0.0;
};

}  // namespace sim
}  // namespace biped
