// The core runner's cycle over the nodes' compiled message paths in one call a tick
// (biped_sim/paths_cycle.py drives it): the sensor frame encoded as the bridge encodes it,
// the estimator's path (or the true base's /odom), the planner's path and the
// controller's path in the order of biped_core.stack's cycle, and the command decoded.
// What needs Python comes back as a stage: a refusal the reference explains, the
// planner's first state (its reach limits the velocity command), a fault.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "controller_path.hpp"
#include "driver_path.hpp"
#include "estimator_path.hpp"
#include "planner_path.hpp"

namespace biped {

enum CycleStage : int {
  CYCLE_DONE = 0,            // the command is read: torque() and effort are set
  CYCLE_START = 1,           // the planner's first state: start_plan(), then finish()
  CYCLE_EXPLAIN_FRAME = 2,   // the estimator refused the frame: explain, reject
  CYCLE_INVALID = 3,         // the estimate is invalid (the estimator's cause)
  CYCLE_NO_PLAN = 4,         // the planner could not decode the state (problem())
  CYCLE_EXPLAIN_CONTROL = 5, // the controller refused (status()): explain, reject
  CYCLE_SAFE = 6             // the controller's safe mode (its cause)
};

class CoreCycle {
 public:
  // The paths are owned by the caller and outlive the cycle; ``estimator`` may be null
  // (the true base: run() takes its /odom).
  CoreCycle(SensorEncoder *encoder, EstimatorPath *estimator, PlannerPath *planner,
            ControllerPath *controller, CommandReader *reader, std::vector<int> actuated);
  // One frame up to the controller's command with the command (vx, vy) to follow; a
  // stage. ``odom``: the true base's /odom when there is no estimator.
  int run(std::int64_t stamp_ns, const double *quat, const double *gyro, const double *accel,
          const double *position, const double *velocity, const double *force_left,
          const double *force_right, const std::string *odom, double command_vx,
          double command_vy);
  // After CYCLE_START (or a rejection): the controller's stage with the command.
  int finish(double command_vx, double command_vy);
  const std::string &problem() const { return problem_; }
  int status() const { return status_; }

 private:
  SensorEncoder *encoder_;
  EstimatorPath *estimator_;
  PlannerPath *planner_;
  ControllerPath *controller_;
  CommandReader *reader_;
  std::vector<int> actuated_;
  std::vector<double> effort_;
  const std::string *odom_ = nullptr;      // this tick's /odom: the estimator's or ...
  std::string true_odom_;                  // ... the true base's
  std::string problem_;
  int status_ = 0;
};

}  // namespace biped
