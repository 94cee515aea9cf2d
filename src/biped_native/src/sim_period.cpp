// The simulator's physics period compiled (biped_sim.plant.MujocoSim.step, the trace row and
// the fall check of biped_sim.scenario_sim.ScenarioSim.act): one call for the period, one
// for what the simulator records of it. The Python of those methods is the reference
// (MujocoSim.step_reference, Trace.record_truth, disturbance.has_fallen): the same values
// in the same order, so the runs are the same to the bit (test/test_sim.py). MuJoCo's
// functions are those of the libmujoco the `mujoco` module has loaded (dlopen of that
// file, which returns the loaded library, and dlsym): one MuJoCo in the process.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "mj_library.hpp"

namespace nb = nanobind;

namespace {

using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Column = nb::ndarray<double, nb::c_contig, nb::device::cpu>;
using biped::MjCall;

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
    void *library = biped::loaded_mujoco(library_path);
    step_ = biped::mj_function(library, "mj_step", library_path);
    subtree_velocity_ = biped::mj_function(library, "mj_subtreeVel", library_path);
    for (int a : actuators_) {
      if (a < 0 || a >= m_->nu) throw std::invalid_argument("an actuator id outside the model");
    }
    if (base_ < 0 || base_ >= m_->nbody) throw std::invalid_argument("a base body outside the model");
    if (substeps_ < 1) throw std::invalid_argument("substeps must be at least 1");
  }

  // MujocoSim.step: false (nothing done) when the torque is not one finite value per
  // actuator; the push (3 values, or none) acts on the base during the period
  bool step(In torque, In push) {
    const std::size_t n = actuators_.size();
    if (torque.shape(0) != n) return false;
    const double *t = torque.data();
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(t[i])) return false;
    }
    if (push.shape(0) != 0 && push.shape(0) != 3) {
      throw std::invalid_argument("a push is 3 values (world force) or none");
    }
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < n; ++i) {
      d_->ctrl[actuators_[i]] = t[i];
      torque_[i] = t[i];
    }
    double *wrench = d_->xfrc_applied + 6 * base_;
    const bool pushed = push.shape(0) == 3;
    if (pushed) std::copy(push.data(), push.data() + 3, wrench);
    for (int s = 0; s < substeps_; ++s) step_(m_, d_);
    if (pushed) std::fill(wrench, wrench + 6, 0.0);
    step_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return true;
  }

  void attach(Column time_s, Column com, Column com_velocity, Column torque, Column position,
              Column quat, Column velocity) {
    const std::size_t rows = time_s.shape(0);
    auto check = [&](const Column &c, std::size_t width, const char *name) {
      if (c.shape(0) != rows || (width > 1 && (c.ndim() != 2 || c.shape(1) != width)) ||
          (width == 1 && c.ndim() != 1)) {
        throw std::invalid_argument(std::string("trace column ") + name + ": wrong shape");
      }
      return c.data();
    };
    columns_ = {check(time_s, 1, "time_s"), check(com, 3, "com_world"),
                check(com_velocity, 3, "com_velocity_world"),
                check(torque, actuators_.size(), "torque_nm"),
                check(position, 3, "base_position_world"), check(quat, 4, "base_quat_xyzw"),
                check(velocity, 3, "base_velocity_body"), rows};
    held_ = {time_s, com, com_velocity, torque, position, quat, velocity};
  }

  // Trace.record_truth at ``row`` (the true state ``truth``, as observed before the step:
  // position 3, quaternion xyzw 4, body velocity 3 first; the CoM after it), then
  // has_fallen(truth). ``row`` < 0: nothing recorded.
  bool finish(long row, double time_s, In truth) {
    if (truth.shape(0) < 10) throw std::invalid_argument("the true state has 10 values first");
    const double *v = truth.data();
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
  std::vector<Column> held_;         // the trace's arrays, alive while written
  double step_s_ = 0.0;
};

}  // namespace

void bind_period(nb::module_ &m) {
  nb::class_<PlantPeriod>(m, "PlantPeriod")
      .def(nb::init<std::uintptr_t, std::uintptr_t, const std::string &, std::vector<int>, int,
                    int>(),
           nb::arg("model_address"), nb::arg("data_address"), nb::arg("library_path"),
           nb::arg("actuator_ids"), nb::arg("base_body"), nb::arg("substeps"))
      .def("set_fall", &PlantPeriod::set_fall, nb::arg("base_height_m"), nb::arg("tilt_rad"),
           "the scenario's fall (has_fallen)")
      .def("step", &PlantPeriod::step, nb::arg("torque"), nb::arg("push"),
           "one control period (MujocoSim.step); False: the torque is not valid")
      .def("attach", &PlantPeriod::attach, nb::arg("time_s"), nb::arg("com_world"),
           nb::arg("com_velocity_world"), nb::arg("torque_nm"),
           nb::arg("base_position_world"), nb::arg("base_quat_xyzw"),
           nb::arg("base_velocity_body"), "the trace's truth columns to write")
      .def("finish", &PlantPeriod::finish, nb::arg("row"), nb::arg("time_s"), nb::arg("truth"),
           "the trace row of the period (row < 0: none) and whether the truth has fallen")
      .def_prop_ro("step_s", &PlantPeriod::step_s, "the last period's MuJoCo time [s]");
}
