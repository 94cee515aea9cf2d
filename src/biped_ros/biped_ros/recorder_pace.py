"""A lock-step simulator paced to its recorder, so a recorded lock-step run loses nothing.

Lock-step has no wall clock to keep: the simulation runs as fast as the nodes answer, and
the recorder, in a process of its own, takes what they publish from its queues. A best-effort
stream (the composed control path's, docs/realtime.md) or a keep-last history loses samples
to a recorder that falls further behind than its queues hold, and a two-core computer stalls
a process for 100 ms at times (docs/realtime.md). So the recorder publishes how far it has
taken (``/recorder/progress``: the newest /clock stamp it holds, after each pass over its
queues), and the simulator, before it publishes the state of tick k, waits while the
recorder is more than ``lag_s`` of simulated time behind k, until it is within half of that.
With ``lag_s`` of 0.2 s the queued samples stay below 200 ticks' worth (about 1600 messages,
200 a topic): within the recorder's queues (1000 a topic) and its shared-memory port (4096
descriptors, config/fastdds.xml; biped walk removes the stale ports a killed process left,
which would hold Fast DDS's default 512: biped_cli.run.shm_ports. A recorder started by hand
in a domain with such ports wants ``recorder_lag_s`` 0.05: 400 messages).

No recorder, no pace: the simulator waits only once a recorder has spoken. A recorder that
stops speaking (killed, stuck) is waited for ``timeout_s`` once, with a warning, and then no
longer; what it then misses its sequence numbers count (the bag says it is incomplete). A
recorder whose recording stopped (a full disk) says so with the stamp :data:`DONE_NS`.
Real time never waits: the plant keeps the wall clock.
"""
from __future__ import annotations

import time
from typing import Callable

from rosgraph_msgs.msg import Clock

from biped_wire import names

from . import topics

DONE_NS = (1 << 31) * 1_000_000_000     # "do not wait for me": the recording has stopped

Spin = Callable[[float], None]


class RecorderPace:
    """The simulator's side: ``wait(spin, stamp_ns)`` before it publishes tick ``stamp_ns``."""

    def __init__(self, node, lag_s: float, timeout_s: float) -> None:
        self._node = node
        self._lag_ns = round(lag_s * 1e9)
        self._timeout_s = timeout_s
        self.progress_ns: int | None = None     # none yet: no recorder has spoken
        self.waits = 0
        self.waited_s = 0.0
        self.gave_up = ''
        node.create_subscription(Clock, names.RECORDER_PROGRESS, self._on_progress,
                                 topics.PROGRESS)

    def _on_progress(self, message: Clock) -> None:
        stamp_ns = message.clock.sec * 1_000_000_000 + message.clock.nanosec
        self.progress_ns = max(self.progress_ns or 0, stamp_ns)

    def behind_ns(self, stamp_ns: int) -> int:
        """How far the recorder is behind ``stamp_ns`` (0: no recorder, or not behind)."""
        if self.progress_ns is None or self.gave_up:
            return 0
        return max(0, stamp_ns - self.progress_ns)

    def wait(self, spin: Spin, stamp_ns: int) -> None:
        if self.behind_ns(stamp_ns) <= self._lag_ns:
            return
        start = time.perf_counter()
        deadline = start + self._timeout_s
        while self.behind_ns(stamp_ns) > self._lag_ns // 2:
            now = time.perf_counter()
            if now > deadline:
                self.gave_up = (f'the recorder stayed {self.behind_ns(stamp_ns) / 1e9:.3f} s '
                                f'of simulated time behind t = {stamp_ns / 1e9:.3f} s for '
                                f'{self._timeout_s:g} s (recorder_timeout_s): no longer '
                                'waited for; what it misses its bag counts')
                self._node.get_logger().warning(self.gave_up)
                break
            spin(deadline - now)
        self.waits += 1
        self.waited_s += time.perf_counter() - start

    def summary(self) -> dict:
        return {'lag_s': self._lag_ns / 1e9, 'waits': self.waits,
                'waited_s': round(self.waited_s, 6), 'gave_up': self.gave_up,
                'recorder_heard': self.progress_ns is not None}
