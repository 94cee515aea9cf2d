// The physics period as Python holds it (sim_period.cpp binds it): sim_plant.hpp's
// PlantPeriod with the trace's arrays kept alive while it writes them. The bridge's
// compiled tick (sim_driver.cpp) runs the same object.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <vector>

#include "sim_plant.hpp"

namespace biped {
namespace sim {

using Column = nanobind::ndarray<double, nanobind::c_contig, nanobind::device::cpu>;

class PyPlantPeriod : public PlantPeriod {
 public:
  using PlantPeriod::PlantPeriod;
  void attach_columns(Column time_s, Column com, Column com_velocity, Column torque,
                      Column position, Column quat, Column velocity);

 private:
  std::vector<Column> held_;         // the trace's arrays, alive while written
};

}  // namespace sim
}  // namespace biped
