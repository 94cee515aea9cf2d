// A node's ordinary tick in compiled code: the contract between a message path (_paths) and
// the take loop that feeds it (_rcl's Stream and Ticker). When a put completes a frame, the
// Ticker calls the path's fast tick; a tick whose outcome needs nothing of Python (the
// estimator: a valid estimate, no slip; the controller: a command, no change of safe mode)
// hands its messages here and the Ticker publishes them with rcl, in order; any other
// outcome is the path's tick status, and the node's Python finishes that tick exactly as it
// finishes one it ticked itself (biped_ros.synced.NativeInputs).
#pragma once

#include <cstddef>
#include <string>

namespace biped {

constexpr int FAST_MAX_OUT = 6;

struct FastOut {
  int count = 0;                          // messages to publish, the Ticker's publishers'
  const char *data[FAST_MAX_OUT] = {};    // order (valid until the path's next tick)
  std::size_t size[FAST_MAX_OUT] = {};
  double compute_s = 0.0, kernel_s = 0.0;  // the tick's times, for the node's statistics

  void put(const std::string &bytes) {     // the next message (FAST_MAX_OUT at most)
    data[count] = bytes.data();
    size[count] = bytes.size();
    ++count;
  }
};

// FAST_NONE: no frame; FAST_DONE: ticked, ``out`` to publish; else the path's tick status
enum FastResult : int { FAST_NONE = -100, FAST_DONE = -101 };

using FastTickFunction = int (*)(void *path, FastOut *out);

// A compiled encoder's messages of its last encode, to publish with rcl in one call
// (_rcl.Outbox): ``flags`` say which optional ones are wanted (the encoder's own bits).
using OutboxFunction = void (*)(void *encoder, int flags, FastOut *out);

}  // namespace biped
