#include "driver_path.hpp"

#include <chrono>
#include <cmath>

namespace biped {

SensorEncoder::SensorEncoder(const std::vector<std::string> &joint_names,
                             const std::string &imu_frame, const std::string &left_sole_frame,
                             const std::string &right_sole_frame)
    : n_(joint_names.size()),
      imu_(msg::imu_template(imu_frame)),
      joints_(msg::joint_state_template("", joint_names, n_, n_, n_)),
      contact_{msg::wrench_template(left_sole_frame), msg::wrench_template(right_sole_frame)} {
  cdr::Writer w;
  clock_.stamp_at = w.stamp();
  clock_.bytes = w.take();
}

void SensorEncoder::encode(std::int64_t stamp_ns, const double *quat, const double *gyro,
                           const double *accel, const double *position, const double *velocity,
                           const double *effort, const double *force_left,
                           const double *force_right) {
  stamp_ns_ = stamp_ns;
  imu_.set_stamp(stamp_ns);
  imu_.put(imu_.orientation_at, quat, 4);
  imu_.put(imu_.angular_at, gyro, 3);
  imu_.put(imu_.linear_at, accel, 3);
  joints_.set_stamp(stamp_ns);
  joints_.put(joints_.position_at, position, n_);
  joints_.put(joints_.velocity_at, velocity, n_);
  joints_.put(joints_.effort_at, effort, n_);
  const double *forces[2] = {force_left, force_right};
  for (int s = 0; s < 2; ++s) {
    // a point foot: the force only; the torque about the sole origin is zero
    const double wrench[6] = {forces[s][0], forces[s][1], forces[s][2], 0.0, 0.0, 0.0};
    contact_[s].set_stamp(stamp_ns);
    contact_[s].put(contact_[s].wrench_at, wrench, 6);
  }
}

void sensor_outbox(void *encoder, int flags, FastOut *out) {
  auto &e = *static_cast<SensorEncoder *>(encoder);
  out->count = 0;
  out->put(e.imu());
  out->put(e.joints());
  out->put(e.contact(0));
  out->put(e.contact(1));
  if (flags & SENSOR_CLOCK) out->put(e.clock(e.stamp_ns()));
}

const std::string &SensorEncoder::clock(std::int64_t stamp_ns) {
  clock_.set_stamp(stamp_ns);
  return clock_.bytes;
}

int CommandReader::read(const char *data, std::size_t size) {
  try {
    msg::read(data, size, &js_);
  } catch (const cdr::DecodeError &) {
    return -1;
  }
  auto it = cache_.find(js_.names_raw);
  if (it == cache_.end()) {
    // convert.command_torques: every actuated joint once, no other name
    const std::vector<std::string> given = msg::names_of(js_.names_raw);
    std::vector<int> index;
    bool ok = given.size() == names_.size();
    for (std::size_t i = 0; ok && i < names_.size(); ++i) {
      std::size_t k = 0;
      while (k < given.size() && given[k] != names_[i]) ++k;
      if (k == given.size()) ok = false;
      index.push_back(static_cast<int>(k));
    }
    if (!ok) index.clear();
    if (cache_.size() > 64) cache_.clear();
    it = cache_.emplace(js_.names_raw, std::move(index)).first;
  }
  const std::vector<int> &index = it->second;
  if (index.empty() || js_.effort.size() != names_.size()) return -2;
  for (std::size_t i = 0; i < names_.size(); ++i) {
    const double value = js_.effort[index[i]];
    if (!std::isfinite(value)) return -2;
    torque_[i] = value;
  }
  return 0;
}

CommandSlot::CommandSlot(std::vector<std::string> actuated_names, std::string source)
    : reader_(actuated_names), source_(std::move(source)),
      torque_(actuated_names.size(), 0.0) {
  ring_stamp_.fill(-1);
}

int CommandSlot::put(const char *data, std::size_t size) {
  const std::int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::steady_clock::now().time_since_epoch()).count();
  const int read = reader_.read(data, size);
  if (read != 0) return read;
  if (reader_.frame_id() != source_) return -3;
  torque_ = reader_.torque();
  stamp_ns_ = reader_.stamp_ns();
  received_ns_ = now;
  ++count_;
  for (std::size_t k = 0; k < RING; ++k) {      // LatencyBook.answered
    if (ring_stamp_[k] == stamp_ns_) {
      latencies_s_.push_back((now - ring_time_[k]) * 1e-9);
      ring_stamp_[k] = -1;
      break;
    }
  }
  return 0;
}

bool CommandSlot::peek(CommandView *out) const {
  if (count_ == 0) return false;
  out->stamp_ns = stamp_ns_;
  out->received_ns = received_ns_;
  out->torque = torque_.data();
  out->joints = torque_.size();
  out->count = count_;
  return true;
}

void CommandSlot::published(std::int64_t stamp_ns, std::int64_t now_ns) {
  ring_stamp_[ring_next_] = stamp_ns;
  ring_time_[ring_next_] = now_ns;
  ring_next_ = (ring_next_ + 1) % RING;
}

std::vector<double> CommandSlot::take_latencies() {
  std::vector<double> out;
  out.swap(latencies_s_);
  return out;
}

int command_put(void *slot, int, const char *data, std::size_t size) {
  return static_cast<CommandSlot *>(slot)->put(data, size);
}

bool command_peek(void *slot, CommandView *out) {
  return static_cast<const CommandSlot *>(slot)->peek(out);
}

void state_published(void *slot, std::int64_t stamp_ns, std::int64_t now_ns) {
  static_cast<CommandSlot *>(slot)->published(stamp_ns, now_ns);
}

const char *sensor_encode(void *encoder, std::int64_t stamp_ns, const double *quat,
                          const double *gyro, const double *accel, const double *position,
                          const double *velocity, const double *effort,
                          const double *force_left, const double *force_right,
                          std::size_t *size) {
  auto &e = *static_cast<SensorEncoder *>(encoder);
  e.encode(stamp_ns, quat, gyro, accel, position, velocity, effort, force_left, force_right);
  *size = e.joints().size();
  return e.joints().data();
}

}  // namespace biped
