// The simulator's sensing compiled (biped_sim.plant, biped_sim.sensing): the true state read
// from MuJoCo's mjData and the IMU's error model, one call each a tick. The Python of those
// modules is the reference: the same operations in the same order on doubles, so the
// results are the same to the bit (test/test_sensing.py holds them together). Reads the
// mjModel and mjData of the `mujoco` Python module (their ``_address``) through the headers
// that module's wheel ships; the one MuJoCo function called here (mj_rnePostConstraint, for
// the contact forces) is the loaded libmujoco's (mj_library.hpp), as the physics period's.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <mujoco/mujoco.h>   // the structs and mjVERSION_HEADER

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "mj_library.hpp"

namespace nb = nanobind;

namespace {

using Array = nb::ndarray<nb::numpy, double, nb::ndim<1>>;
using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

Array fresh(std::size_t n, double **values) {
  auto *data = new double[n];
  nb::capsule owner(data, [](void *p) noexcept { delete[] static_cast<double *>(p); });
  *values = data;
  return Array(data, {n}, owner);
}

// R^T v for a row-major 3x3 R, each component summed left to right (plant.transpose_times)
void transpose_times(const double *r, const double *v, double *out) {
  for (int k = 0; k < 3; ++k) out[k] = r[k] * v[0] + r[3 + k] * v[1] + r[6 + k] * v[2];
}

// The rotation matrix of a unit quaternion (x, y, z, w), row-major: Eigen's
// Quaternion::toRotationMatrix, which biped_core.quaternion.rotation_matrix_xyzw calls
void rotation_xyzw(double x, double y, double z, double w, double *r) {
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
      post_constraint_ = biped::mj_function(biped::loaded_mujoco(library_path),
                                            "mj_rnePostConstraint", library_path);
    }
  }

  std::size_t size() const {
    return 13 + 2 * qpos_adr_.size() + 3 * foot_bodies_.size() + (accelerometer_ >= 0 ? 3 : 0);
  }

  Array observe() const {
    if (post_constraint_ != nullptr) post_constraint_(m_, d_);
    double *out;
    Array values = fresh(size(), &out);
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
    return values;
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
  biped::MjCall post_constraint_ = nullptr;
};

// biped_sim.sensing.ImuModel.read's arithmetic: one sample from its 18 draws ``d``.
// ``e``: attitude error 3, gyro bias 3, accel bias 3 (updated in place); ``c``: decay,
// drive x 3, gyro walk, accel walk, gyro std, accel std, gyro range, accel range.
// ``out``: [orientation xyzw 4, gyro 3, accel 3].
void sample_imu(double *e, const double *c, const double *d, const double *q,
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

void check_imu(std::size_t state, std::size_t constants, std::size_t at, std::size_t draws) {
  if (state != 9 || constants != 11 || at + 18 > draws) {
    throw std::invalid_argument("the IMU: state 9, constants 11 and 18 draws from 'at'");
  }
}

// One IMU sample (ImuModel.read's arithmetic); updates ``state`` in place.
// Returns [orientation xyzw 4, gyro 3, accel 3].
Array imu_sample(nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu> state,
                 In constants, In draws, std::size_t at, In quat_xyzw, In gyro_true,
                 In accel_true) {
  check_imu(state.shape(0), constants.shape(0), at, draws.shape(0));
  if (quat_xyzw.shape(0) != 4 || gyro_true.shape(0) != 3 || accel_true.shape(0) != 3) {
    throw std::invalid_argument("imu_sample: quaternion 4, gyro 3, accel 3");
  }
  double *out;
  Array values = fresh(10, &out);
  sample_imu(state.data(), constants.data(), draws.data() + at, quat_xyzw.data(),
             gyro_true.data(), accel_true.data(), out);
  return values;
}

using Inout = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

// biped_sim.sensing.Sensors.read's arithmetic on a measured state's values (PlantReader's
// layout with the accelerometer: n joints, ``feet`` feet): the IMU (``imu`` false: the
// true readings; else a new sample from the 18 draws at ``at`` into ``held``, or, ``at``
// < 0, the ``held`` one), the encoders' positions quantized to ``resolution`` (none when
// 0), the velocities and contact forces as measured. Returns [orientation xyzw 4, gyro 3,
// accel 3, positions n, velocities n, forces 3 per foot].
Array sensor_frame(In measured, std::size_t joints, std::size_t feet, double resolution,
                   bool imu, Inout state, In constants, In draws, long at, Inout held) {
  const std::size_t n = joints, size = 13 + 2 * n + 3 * feet;
  if (measured.shape(0) != size + 3) {
    throw std::invalid_argument("sensor_frame: the measured state has " +
                                std::to_string(size + 3) + " values (with the accelerometer)");
  }
  if (held.shape(0) != 10) throw std::invalid_argument("sensor_frame: 10 held IMU values");
  const double *v = measured.data(), *accel = v + size;
  double *out;
  Array frame = fresh(10 + 2 * n + 3 * feet, &out);
  if (!imu) {
    std::copy(v + 3, v + 7, out);
    std::copy(v + 10, v + 13, out + 4);
    std::copy(accel, accel + 3, out + 7);
  } else {
    if (at >= 0) {
      check_imu(state.shape(0), constants.shape(0), static_cast<std::size_t>(at),
                draws.shape(0));
      sample_imu(state.data(), constants.data(), draws.data() + at, v + 3, v + 10, accel,
                 held.data());
    }
    std::copy(held.data(), held.data() + 10, out);
  }
  const double *position = v + 13;
  for (std::size_t i = 0; i < n; ++i) {
    // np.rint(position / resolution) * resolution: round half to even, as rint
    out[10 + i] = resolution > 0.0 ? std::nearbyint(position[i] / resolution) * resolution
                                   : position[i];
  }
  std::copy(v + 13 + n, v + 13 + 2 * n + 3 * feet, out + 10 + n);
  return frame;
}

}  // namespace

void bind_period(nb::module_ &m);   // sim_period.cpp

NB_MODULE(_sim, m) {
  m.doc() = "The simulator's sensing compiled (biped_sim.plant, biped_sim.sensing)";
  m.attr("MJ_VERSION_HEADER") = mjVERSION_HEADER;
  nb::class_<PlantReader>(m, "PlantReader")
      .def(nb::init<std::uintptr_t, std::uintptr_t, std::vector<int>, std::vector<int>,
                    std::vector<int>, const std::string &, int>(),
           nb::arg("model_address"), nb::arg("data_address"), nb::arg("qpos_adr"),
           nb::arg("dof_adr"), nb::arg("foot_bodies"), nb::arg("library_path") = "",
           nb::arg("accelerometer_adr") = -1)
      .def("observe", &PlantReader::observe, "the true state's values (MujocoSim.observe)")
      .def_prop_ro("size", &PlantReader::size);
  m.def("imu_sample", &imu_sample, nb::arg("state"), nb::arg("constants"), nb::arg("draws"),
        nb::arg("at"), nb::arg("quat_xyzw"), nb::arg("gyro_true"), nb::arg("accel_true"),
        "one IMU sample (ImuModel.read's arithmetic); updates ``state`` in place");
  m.def("sensor_frame", &sensor_frame, nb::arg("measured"), nb::arg("joints"), nb::arg("feet"),
        nb::arg("resolution"), nb::arg("imu"), nb::arg("state"), nb::arg("constants"),
        nb::arg("draws"), nb::arg("at"), nb::arg("held"),
        "one tick's sensor frame (Sensors.read's arithmetic) from the measured state");
  bind_period(m);
}
