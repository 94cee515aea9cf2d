// The times of the ticks a compiled loop made without Python (the nodes' Ticker, the
// bridge's SimDriverTick), which the node's statistics take (biped_ros.diagnostics
// LoopStats.attach: ``count`` and ``take_times``).
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/stl/vector.h>

#include <cstddef>
#include <vector>

namespace biped {

struct TickTimes {
  std::vector<double> compute_s, kernel_s;

  std::size_t count() const { return compute_s.size(); }
  // (compute times, kernel times) [s] since the last call
  nanobind::object take() {
    nanobind::object times = nanobind::make_tuple(compute_s, kernel_s);
    compute_s.clear();
    kernel_s.clear();
    return times;
  }
};

}  // namespace biped
