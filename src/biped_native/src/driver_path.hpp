// A robot driver's message path compiled (the simulator bridge's, the driver template's):
// the sensor topics encoded from one tick's readings in one call (biped_ros.driver_io
// StatePublisher: /imu, /joint_states, /foot_contact/{left,right}, /clock), and
// /joint_commands decoded to the actuated joints' torques with the checks of
// biped_wire.convert.command_torques (a command the path refuses is explained by that
// reference, which names what is wrong).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "driver_abi.hpp"
#include "fast_tick.hpp"
#include "messages.hpp"

namespace biped {

class SensorEncoder {
 public:
  SensorEncoder(const std::vector<std::string> &joint_names, const std::string &imu_frame,
                const std::string &left_sole_frame, const std::string &right_sole_frame);
  // One tick: quat xyzw (4), gyro (3), accelerometer (3), joint positions, velocities and
  // efforts (n each), contact forces left and right (3 each, sole frames).
  void encode(std::int64_t stamp_ns, const double *quat, const double *gyro,
              const double *accel, const double *position, const double *velocity,
              const double *effort, const double *force_left, const double *force_right);
  const std::string &imu() const { return imu_.bytes; }
  const std::string &joints() const { return joints_.bytes; }
  const std::string &contact(int side) const { return contact_[side].bytes; }
  const std::string &clock(std::int64_t stamp_ns);
  std::size_t joint_count() const { return n_; }
  std::int64_t stamp_ns() const { return stamp_ns_; }   // of the last encode

 private:
  std::size_t n_;
  msg::ImuTemplate imu_;
  msg::JointStateTemplate joints_;
  std::array<msg::WrenchTemplate, 2> contact_;
  cdr::Template clock_;
  std::int64_t stamp_ns_ = 0;
};

// The outbox of a SensorEncoder (fast_tick.hpp OutboxFunction): /imu, /joint_states, the
// left and the right contact of its last encode, and /clock with SENSOR_CLOCK.
constexpr int SENSOR_CLOCK = 1;
void sensor_outbox(void *encoder, int flags, FastOut *out);

class CommandReader {
 public:
  explicit CommandReader(std::vector<std::string> actuated_names)
      : names_(std::move(actuated_names)), torque_(names_.size(), 0.0) {}
  // 0: read (stamp_ns(), frame_id(), torque() are set); -1 malformed; -2 the names or the
  // efforts are not one finite effort per actuated joint (the reference says which).
  int read(const char *data, std::size_t size);
  std::int64_t stamp_ns() const { return js_.stamp_ns; }
  const std::string &frame_id() const { return js_.frame_id; }
  const std::vector<double> &torque() const { return torque_; }

 private:
  std::vector<std::string> names_;
  msg::JointState js_;
  std::unordered_map<std::string, std::vector<int>> cache_;   // names_raw -> index, or empty
  std::vector<double> torque_;
};

// /joint_commands for the simulator bridge's compiled tick (driver_abi.hpp): the sink of the
// command stream (_rcl's Stream puts each message of the commander's publisher here). A
// valid command that names the commander (header.frame_id == ``source``) becomes the
// newest; anything else is refused, and Python explains it with the reference
// (biped_ros.driver_io.read_command: the counts, the report). It also books the latency of
// each command against the time its state was published (biped_ros.bridge_timing
// LatencyBook's, for the states published by the compiled tick and by Python alike).
class CommandSlot {
 public:
  CommandSlot(std::vector<std::string> actuated_names, std::string source);
  // 0 accepted; -1 malformed; -2 not one finite effort per actuated joint; -3 not the
  // commander's
  int put(const char *data, std::size_t size);
  bool peek(CommandView *out) const;
  void published(std::int64_t stamp_ns, std::int64_t now_ns);
  std::vector<double> take_latencies();
  std::int64_t stamp_ns() const { return stamp_ns_; }
  std::int64_t received_ns() const { return received_ns_; }
  std::uint64_t count() const { return count_; }
  const std::vector<double> &torque() const { return torque_; }

 private:
  static constexpr std::size_t RING = 64;   // the states published last (their times)
  CommandReader reader_;
  std::string source_;
  std::vector<double> torque_;
  std::int64_t stamp_ns_ = 0, received_ns_ = 0;
  std::uint64_t count_ = 0;
  std::array<std::int64_t, RING> ring_stamp_{}, ring_time_{};
  std::size_t ring_next_ = 0;
  std::vector<double> latencies_s_;
};

// The C functions of driver_abi.hpp over a CommandSlot and a SensorEncoder
int command_put(void *slot, int index, const char *data, std::size_t size);
bool command_peek(void *slot, CommandView *out);
void state_published(void *slot, std::int64_t stamp_ns, std::int64_t now_ns);
const char *sensor_encode(void *encoder, std::int64_t stamp_ns, const double *quat,
                          const double *gyro, const double *accel, const double *position,
                          const double *velocity, const double *effort,
                          const double *force_left, const double *force_right,
                          std::size_t *size);

}  // namespace biped
