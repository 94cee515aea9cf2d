#include "core_cycle.hpp"

namespace biped {

CoreCycle::CoreCycle(SensorEncoder *encoder, EstimatorPath *estimator, PlannerPath *planner,
                     ControllerPath *controller, CommandReader *reader,
                     std::vector<int> actuated)
    : encoder_(encoder), estimator_(estimator), planner_(planner), controller_(controller),
      reader_(reader), actuated_(std::move(actuated)), effort_(encoder->joint_count(), 0.0) {}

namespace {
template <class Path>
int put(Path *path, int stream, const std::string &bytes) {
  return path->put(stream, bytes.data(), bytes.size());
}
}  // namespace

int CoreCycle::run(std::int64_t stamp_ns, const double *quat, const double *gyro,
                   const double *accel, const double *position, const double *velocity,
                   const double *force_left, const double *force_right,
                   const std::string *odom, double command_vx, double command_vy) {
  SensorEncoder &e = *encoder_;
  e.encode(stamp_ns, quat, gyro, accel, position, velocity, effort_.data(), force_left,
           force_right);
  if (estimator_ != nullptr) {
    put(estimator_, 0, e.imu());
    put(estimator_, 1, e.joints());
    put(estimator_, 2, e.contact(0));
    put(estimator_, 3, e.contact(1));
    if (estimator_->tick(true) != TICK_DONE) return CYCLE_EXPLAIN_FRAME;
    if (!estimator_->valid()) return CYCLE_INVALID;
    odom_ = &estimator_->odom();
  } else {
    true_odom_ = *odom;
    odom_ = &true_odom_;
  }
  put(planner_, 0, e.joints());
  put(planner_, 1, *odom_);
  put(planner_, 2, e.contact(0));
  put(planner_, 3, e.contact(1));
  planner_->next();
  problem_ = planner_->decode();
  if (!problem_.empty()) return CYCLE_NO_PLAN;
  if (!planner_->planning()) return CYCLE_START;
  return finish(command_vx, command_vy);
}

int CoreCycle::finish(double command_vx, double command_vy) {
  ControllerPath &c = *controller_;
  put(controller_, 2, planner_->plan(command_vx, command_vy));
  put(controller_, 0, encoder_->joints());
  put(controller_, 1, *odom_);
  status_ = c.tick(true, "");
  if (status_ != TICK_DONE) return CYCLE_EXPLAIN_CONTROL;
  if (c.safe()) return CYCLE_SAFE;
  reader_->read(c.command().data(), c.command().size());
  const std::vector<double> &torque = reader_->torque();
  for (std::size_t i = 0; i < actuated_.size(); ++i) effort_[actuated_[i]] = torque[i];
  return CYCLE_DONE;
}

}  // namespace biped
