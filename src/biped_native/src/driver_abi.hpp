// The simulator bridge's compiled tick (sim_driver.cpp, in _sim) reaches the pieces of the
// other modules through these functions, each given with the address of its object (as the
// paths' sinks and ticks are: fast_tick.hpp): the command slot of /joint_commands (_paths:
// driver_path.hpp), the sensor topics' encoder (_paths) and their outbox (_rcl). Plain C
// types across the modules; no exception crosses them.
#pragma once

#include <cstddef>
#include <cstdint>

namespace biped {

// The newest valid command of the commander (CommandSlot)
struct CommandView {
  std::int64_t stamp_ns = 0;       // the state it answers
  std::int64_t received_ns = 0;    // when it came (CLOCK_MONOTONIC: time.monotonic_ns)
  const double *torque = nullptr;  // one effort per actuated joint, in their order
  std::size_t joints = 0;
  std::uint64_t count = 0;         // commands accepted so far
};

// false: no command yet
using CommandPeek = bool (*)(void *slot, CommandView *out);
// the state of ``stamp_ns`` published at ``now_ns`` (CLOCK_MONOTONIC): its command's
// latency is measured when it comes
using StatePublished = void (*)(void *slot, std::int64_t stamp_ns, std::int64_t now_ns);
// One tick's sensor topics encoded (SensorEncoder::encode's arguments); the /joint_states
// bytes of it (``size``) for the run's digest
using SensorEncode = const char *(*)(void *encoder, std::int64_t stamp_ns, const double *quat,
                                     const double *gyro, const double *accel,
                                     const double *position, const double *velocity,
                                     const double *effort, const double *force_left,
                                     const double *force_right, std::size_t *size);
// The encoder's last messages published (``flags``: its optional ones); 0, or -1 with the
// reason in ``error`` (a static buffer of the outbox, valid until its next publish)
using OutboxPublish = int (*)(void *outbox, int flags, const char **error);

}  // namespace biped
