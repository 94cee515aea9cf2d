// The simulator's sensing compiled (biped_sim.plant, biped_sim.sensing; the arithmetic is
// sim_plant.hpp's): the true state read from MuJoCo's mjData and the sensors' models, one
// call each a tick. Reads the mjModel and mjData of the `mujoco` Python module (their
// ``_address``) through the headers that module's wheel ships; the one MuJoCo function
// called (mj_rnePostConstraint, for the contact forces) is the loaded libmujoco's
// (mj_library.hpp), as the physics period's.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim_plant.hpp"

namespace nb = nanobind;
using biped::sim::PlantReader;

namespace {

using Array = nb::ndarray<nb::numpy, double, nb::ndim<1>>;
using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Inout = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

Array fresh(std::size_t n, double **values) {
  auto *data = new double[n];
  nb::capsule owner(data, [](void *p) noexcept { delete[] static_cast<double *>(p); });
  *values = data;
  return Array(data, {n}, owner);
}

void check_imu(std::size_t state, std::size_t constants, std::size_t at, std::size_t draws) {
  if (state != 9 || constants != 11 || at + 18 > draws) {
    throw std::invalid_argument("the IMU: state 9, constants 11 and 18 draws from 'at'");
  }
}

// One IMU sample (ImuModel.read's arithmetic); updates ``state`` in place.
// Returns [orientation xyzw 4, gyro 3, accel 3].
Array imu_sample(Inout state, In constants, In draws, std::size_t at, In quat_xyzw,
                 In gyro_true, In accel_true) {
  check_imu(state.shape(0), constants.shape(0), at, draws.shape(0));
  if (quat_xyzw.shape(0) != 4 || gyro_true.shape(0) != 3 || accel_true.shape(0) != 3) {
    throw std::invalid_argument("imu_sample: quaternion 4, gyro 3, accel 3");
  }
  double *out;
  Array values = fresh(10, &out);
  biped::sim::sample_imu(state.data(), constants.data(), draws.data() + at, quat_xyzw.data(),
                         gyro_true.data(), accel_true.data(), out);
  return values;
}

// Sensors.read's arithmetic (sim_plant.hpp sense_frame) on a measured state's values; the
// IMU's new sample from the draws at ``at`` (< 0: the held one).
Array sensor_frame(In measured, std::size_t joints, std::size_t feet, double resolution,
                   bool imu, Inout state, In constants, In draws, long at, Inout held) {
  const std::size_t n = joints, size = 13 + 2 * n + 3 * feet;
  if (measured.shape(0) != size + 3) {
    throw std::invalid_argument("sensor_frame: the measured state has " +
                                std::to_string(size + 3) + " values (with the accelerometer)");
  }
  if (held.shape(0) != 10) throw std::invalid_argument("sensor_frame: 10 held IMU values");
  const double *sample = nullptr;
  if (imu && at >= 0) {
    check_imu(state.shape(0), constants.shape(0), static_cast<std::size_t>(at),
              draws.shape(0));
    sample = draws.data() + at;
  }
  double *out;
  Array frame = fresh(10 + 2 * n + 3 * feet, &out);
  biped::sim::sense_frame(measured.data(), n, feet, resolution, imu, state.data(),
                          constants.data(), sample, held.data(), out);
  return frame;
}

}  // namespace

void bind_period(nb::module_ &m);   // sim_period.cpp
void bind_driver(nb::module_ &m);   // sim_driver.cpp

NB_MODULE(_sim, m) {
  m.doc() = "The simulator's sensing compiled (biped_sim.plant, biped_sim.sensing)";
  m.attr("MJ_VERSION_HEADER") = mjVERSION_HEADER;
  nb::class_<PlantReader>(m, "PlantReader")
      .def(nb::init<std::uintptr_t, std::uintptr_t, std::vector<int>, std::vector<int>,
                    std::vector<int>, const std::string &, int>(),
           nb::arg("model_address"), nb::arg("data_address"), nb::arg("qpos_adr"),
           nb::arg("dof_adr"), nb::arg("foot_bodies"), nb::arg("library_path") = "",
           nb::arg("accelerometer_adr") = -1)
      .def("observe", [](const PlantReader &r) {
             double *out;
             Array values = fresh(r.size(), &out);
             r.observe(out);
             return values;
           }, "the true state's values (MujocoSim.observe_values)")
      .def_prop_ro("size", &PlantReader::size);
  m.def("imu_sample", &imu_sample, nb::arg("state"), nb::arg("constants"), nb::arg("draws"),
        nb::arg("at"), nb::arg("quat_xyzw"), nb::arg("gyro_true"), nb::arg("accel_true"),
        "one IMU sample (ImuModel.read's arithmetic); updates ``state`` in place");
  m.def("sensor_frame", &sensor_frame, nb::arg("measured"), nb::arg("joints"), nb::arg("feet"),
        nb::arg("resolution"), nb::arg("imu"), nb::arg("state"), nb::arg("constants"),
        nb::arg("draws"), nb::arg("at"), nb::arg("held"),
        "one tick's sensor frame (Sensors.read's arithmetic) from the measured state");
  bind_period(m);
  bind_driver(m);
}
