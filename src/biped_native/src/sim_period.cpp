// The simulator's physics period compiled (biped_sim.plant.MujocoSim.step, the trace row and
// the fall check of biped_sim.scenario_sim.ScenarioSim.act; sim_plant.hpp PlantPeriod): one
// call for the period, one for what the simulator records of it. The Python of those
// methods is the reference (MujocoSim.step_reference, Trace.record_truth,
// disturbance.has_fallen): the same values in the same order, so the runs are the same to
// the bit (test/test_sim.py). MuJoCo's functions are those of the libmujoco the `mujoco`
// module has loaded (mj_library.hpp): one MuJoCo in the process.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "sim_period.hpp"

namespace nb = nanobind;

namespace {

using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

}  // namespace

namespace biped {
namespace sim {

void PyPlantPeriod::attach_columns(Column time_s, Column com, Column com_velocity,
                                   Column torque, Column position, Column quat,
                                   Column velocity) {
  const std::size_t rows = time_s.shape(0);
  auto check = [&](const Column &c, std::size_t width, const char *name) {
    if (c.shape(0) != rows || (width > 1 && (c.ndim() != 2 || c.shape(1) != width)) ||
        (width == 1 && c.ndim() != 1)) {
      throw std::invalid_argument(std::string("trace column ") + name + ": wrong shape");
    }
    return c.data();
  };
  attach({check(time_s, 1, "time_s"), check(com, 3, "com_world"),
          check(com_velocity, 3, "com_velocity_world"), check(torque, actuators(), "torque_nm"),
          check(position, 3, "base_position_world"), check(quat, 4, "base_quat_xyzw"),
          check(velocity, 3, "base_velocity_body"), rows});
  held_ = {time_s, com, com_velocity, torque, position, quat, velocity};
}

}  // namespace sim
}  // namespace biped

void bind_period(nb::module_ &m) {
  using biped::sim::PyPlantPeriod;
  nb::class_<PyPlantPeriod>(m, "PlantPeriod")
      .def(nb::init<std::uintptr_t, std::uintptr_t, const std::string &, std::vector<int>, int,
                    int>(),
           nb::arg("model_address"), nb::arg("data_address"), nb::arg("library_path"),
           nb::arg("actuator_ids"), nb::arg("base_body"), nb::arg("substeps"))
      .def("set_fall", &PyPlantPeriod::set_fall, nb::arg("base_height_m"), nb::arg("tilt_rad"),
           "the scenario's fall (has_fallen)")
      .def("step", [](PyPlantPeriod &p, In torque, In push) {
             if (push.shape(0) != 0 && push.shape(0) != 3) {
               throw std::invalid_argument("a push is 3 values (world force) or none");
             }
             return p.step(torque.data(), torque.shape(0),
                           push.shape(0) == 3 ? push.data() : nullptr);
           }, nb::arg("torque"), nb::arg("push"),
           "one control period (MujocoSim.step); False: the torque is not valid")
      .def("attach", &PyPlantPeriod::attach_columns, nb::arg("time_s"), nb::arg("com_world"),
           nb::arg("com_velocity_world"), nb::arg("torque_nm"),
           nb::arg("base_position_world"), nb::arg("base_quat_xyzw"),
           nb::arg("base_velocity_body"), "the trace's truth columns to write")
      .def("finish", [](PyPlantPeriod &p, long row, double time_s, In truth) {
             if (truth.shape(0) < 10) {
               throw std::invalid_argument("the true state has 10 values first");
             }
             return p.finish(row, time_s, truth.data());
           }, nb::arg("row"), nb::arg("time_s"), nb::arg("truth"),
           "the trace row of the period (row < 0: none) and whether the truth has fallen")
      .def_prop_ro("step_s", &PyPlantPeriod::step_s, "the last period's MuJoCo time [s]");
}
