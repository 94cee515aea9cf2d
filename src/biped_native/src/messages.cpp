#include "messages.hpp"

namespace biped::msg {

namespace {

std::int64_t header(cdr::Reader &r) {
  const std::int64_t stamp = r.stamp_ns();
  r.string();                                   // frame_id
  return stamp;
}

template <std::size_t N>
void fixed(cdr::Reader &r, std::array<double, N> *out) { r.doubles(out->data(), N); }

}  // namespace

void read(const char *data, std::size_t size, Imu *out) {
  cdr::Reader r(data, size);
  out->stamp_ns = header(r);
  fixed(r, &out->orientation_xyzw);
  r.skip_doubles(9);
  fixed(r, &out->angular_velocity);
  r.skip_doubles(9);
  fixed(r, &out->linear_acceleration);
}

void read(const char *data, std::size_t size, Wrench *out) {
  cdr::Reader r(data, size);
  out->stamp_ns = header(r);
  fixed(r, &out->force);
  fixed(r, &out->torque);
}

void read(const char *data, std::size_t size, JointState *out) {
  cdr::Reader r(data, size);
  out->stamp_ns = r.stamp_ns();
  out->frame_id.assign(r.string());
  out->names_raw.assign(r.strings_raw(nullptr));
  r.double_sequence(&out->position);
  r.double_sequence(&out->velocity);
  r.double_sequence(&out->effort);
}

void read(const char *data, std::size_t size, Odometry *out) {
  cdr::Reader r(data, size);
  out->stamp_ns = header(r);
  r.string();                                   // child_frame_id
  fixed(r, &out->position);
  fixed(r, &out->orientation_xyzw);
  double covariance_00;
  r.doubles(&covariance_00, 1);
  r.skip_doubles(35);
  fixed(r, &out->linear);
  fixed(r, &out->angular);
  out->valid = !(covariance_00 < 0.0);
}

void read(const char *data, std::size_t size, SwingPoint *out) {
  cdr::Reader r(data, size);
  out->stamp_ns = header(r);
  out->joint_names.clear();
  std::vector<std::string_view> names;
  r.strings_raw(&names);
  for (auto n : names) out->joint_names.emplace_back(n);
  out->translations.clear();
  out->linear_velocities.clear();
  const std::uint32_t n_points = r.u32();
  for (std::uint32_t i = 0; i < n_points; ++i) {
    const std::uint32_t n_transforms = r.u32();
    for (std::uint32_t k = 0; k < n_transforms; ++k) {
      std::array<double, 7> t;
      r.doubles(t.data(), 7);
      if (i == 0) out->translations.push_back({t[0], t[1], t[2]});
    }
    const std::uint32_t n_twists = r.u32();
    for (std::uint32_t k = 0; k < n_twists; ++k) {
      std::array<double, 6> t;
      r.doubles(t.data(), 6);
      if (i == 0) out->linear_velocities.push_back({t[0], t[1], t[2]});
    }
    const std::uint32_t n_accelerations = r.u32();
    for (std::uint32_t k = 0; k < n_accelerations; ++k) r.skip_doubles(6);
    r.stamp_ns();                               // time_from_start
  }
}

std::vector<std::string> names_of(const std::string &names_raw) {
  // the raw sequence starts 4-aligned in its message: read it as a message of its own
  std::string message("\0\1\0\0", 4);
  message += names_raw;
  cdr::Reader r(message.data(), message.size());
  std::vector<std::string_view> views;
  r.strings_raw(&views);
  return std::vector<std::string>(views.begin(), views.end());
}

JointStateTemplate joint_state_template(const std::string &frame_id,
                                        const std::vector<std::string> &names,
                                        std::size_t n_position, std::size_t n_velocity,
                                        std::size_t n_effort) {
  cdr::Writer w;
  JointStateTemplate t;
  t.stamp_at = w.stamp();
  w.string(frame_id);
  w.strings(names);
  t.position_at = w.doubles(n_position);
  t.velocity_at = w.doubles(n_velocity);
  t.effort_at = w.doubles(n_effort);
  t.bytes = w.take();
  return t;
}

OdometryTemplate odometry_template(const std::string &frame_id, const std::string &child) {
  cdr::Writer w;
  OdometryTemplate t;
  t.stamp_at = w.stamp();
  w.string(frame_id);
  w.string(child);
  t.pose_at = w.doubles(7, false);
  t.pose_covariance_at = w.doubles(36, false);
  t.twist_at = w.doubles(6, false);
  t.twist_covariance_at = w.doubles(36, false);
  t.bytes = w.take();
  return t;
}

ImuTemplate imu_template(const std::string &frame_id) {
  cdr::Writer w;
  ImuTemplate t;
  t.stamp_at = w.stamp();
  w.string(frame_id);
  t.orientation_at = w.doubles(4, false);
  w.doubles(9, false);
  t.angular_at = w.doubles(3, false);
  w.doubles(9, false);
  t.linear_at = w.doubles(3, false);
  w.doubles(9, false);
  t.bytes = w.take();
  return t;
}

WrenchTemplate wrench_template(const std::string &frame_id) {
  cdr::Writer w;
  WrenchTemplate t;
  t.stamp_at = w.stamp();
  w.string(frame_id);
  t.wrench_at = w.doubles(6, false);
  t.bytes = w.take();
  return t;
}

SwingTemplate swing_template(const std::string &joint_name) {
  cdr::Writer w;
  SwingTemplate t;
  t.stamp_at = w.stamp();
  w.string("odom");
  w.strings({joint_name});
  w.u32(1);                                     // points
  w.u32(1);                                     // transforms
  t.transform_at = w.doubles(7, false);
  w.u32(1);                                     // velocities
  t.twist_at = w.doubles(6, false);
  w.u32(0);                                     // accelerations
  t.time_from_start_at = w.stamp();
  t.bytes = w.take();
  return t;
}

cdr::Template no_plan_template(const std::string &frame_id) {
  cdr::Writer w;
  cdr::Template t;
  t.stamp_at = w.stamp();
  w.string(frame_id);
  w.strings({});
  w.u32(0);
  t.bytes = w.take();
  return t;
}

}  // namespace biped::msg
