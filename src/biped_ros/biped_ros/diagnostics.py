"""Loop statistics published on /diagnostics (diagnostic_msgs/DiagnosticArray)."""
from __future__ import annotations

import dataclasses
import os
import time
import zlib
from array import array
from typing import Callable

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from biped_wire import names


def timed(record: Callable[[float], None], call: Callable) -> Callable:
    """``call`` with its duration given to ``record`` [s] (a kernel's time: LoopStats.kernel)."""
    clock = time.perf_counter

    def wrapper(*args, **kwargs):
        start = clock()
        out = call(*args, **kwargs)
        record(clock() - start)
        return out
    return wrapper


def in_slack(node: Node, call: Callable[[], None]) -> None:
    """``call`` in the tick's slack where ``node``'s executor has one
    (biped_ros.executor.TakeExecutor.later), else now."""
    later = getattr(node, 'biped_later', None)
    if later is None:
        call()
    else:
        later(call)


def phase_of(name: str, every: int) -> int:
    """A node's phase in a period of ``every`` ticks: where its periodic work goes, apart
    from the other nodes' (a hash of its name: the same in every run)."""
    return zlib.crc32(name.encode()) % every


class LoopStats:
    """Counts ticks and compute times; publishes a DiagnosticStatus every ``every`` ticks.
    Also what the run's cost figures need (docs/realtime.md): the kernel's own time per
    tick (``kernel``) and the process's CPU time from the first tick on.

    Each node publishes at its own phase of the ``every`` ticks (from its name): the nodes
    of a container tick together, and four statuses built in one tick took it past its
    deadline once a second (docs/realtime.md)."""

    def __init__(self, node: Node, name: str, every: int = 1000,
                 deadline_s: float = 0.001) -> None:
        self._node = node
        self._name = name
        self._every = every
        self._due_count = every - phase_of(name, every)     # the first publish: at the phase
        self._deadline_s = deadline_s
        self._pub = node.create_publisher(DiagnosticArray, names.DIAGNOSTICS, 10)
        self._times: list[float] = []
        self._all = array('d')          # every compute time, for summary() (no float objects)
        self._kernel = array('d')       # every kernel time
        self._cpu_start: float | None = None     # process CPU time at the first tick
        self.ticks = 0
        self.deadline_misses = 0
        self.faults = 0
        self.realtime = None            # biped_ros.realtime.Applied, set at start-up
        self._last_fault = ''
        self._ticker = None             # ticks made in compiled code (attach)

    @property
    def last_fault(self) -> str:
        """The message of the last fault (or warning) published, '' after an OK one."""
        return self._last_fault

    @property
    def due(self) -> bool:
        """The next tick publishes (build its values only then)."""
        self._pull()
        return len(self._times) + 1 >= self._due_count

    def attach(self, ticker) -> None:
        """Ticks made in compiled code (biped_native._rcl.Ticker): their times are taken
        before each of the node's own ticks and statuses, and the ticker may make the ticks
        until the next status is due, whose values the node builds; none before the node's
        first tick (the process's CPU time is counted from it)."""
        self._ticker = ticker
        ticker.budget = 0

    def _pull(self) -> None:
        ticker = self._ticker
        if ticker is None or not ticker.count:
            return
        compute, kernel = ticker.take_times()
        self.ticks += len(compute)
        self._times.extend(compute)
        self._all.extend(compute)
        self._kernel.extend(kernel)
        self.deadline_misses += sum(c > self._deadline_s for c in compute)

    def _allow(self) -> None:
        """The ticker's budget: the ticks before the next status is due."""
        if self._ticker is not None:
            self._ticker.budget = max(0, self._due_count - len(self._times) - 1)

    def kernel(self, seconds: float) -> None:
        """The kernel's time of this tick (the MuJoCo step, the compiled update or tick, the
        planner's update) [s]: what the tick would cost with no glue around it."""
        self._pull()
        self._kernel.append(seconds)

    def tick(self, compute_s: float, values: dict[str, str] | None = None) -> None:
        self._pull()
        if self._cpu_start is None:
            self._cpu_start = time.process_time()
        self.ticks += 1
        self._times.append(compute_s)
        self._all.append(compute_s)
        if compute_s > self._deadline_s:
            self.deadline_misses += 1
        if len(self._times) >= self._due_count:
            self._publish_later(values or {})
        self._allow()

    def warn(self, message: str) -> None:
        """A WARN diagnostic (e.g. waiting for a peer)."""
        self._last_fault = message
        self.publish({}, level=DiagnosticStatus.WARN)
        self._last_fault = ''

    def fault(self, message: str) -> None:
        self.faults += 1
        self._last_fault = message
        self.publish({}, level=DiagnosticStatus.ERROR)

    def _publish_later(self, values: dict[str, str]) -> None:
        """The periodic status, in the tick's slack (:func:`in_slack`)."""
        times, self._times = self._times, []
        self._due_count = self._every
        in_slack(self._node, lambda: self.publish(values, times=times))

    def publish(self, values: dict[str, str], level: bytes = DiagnosticStatus.OK,
                times: list[float] | None = None) -> None:
        """A status now (``times``: the compute times it summarizes; default the ones since
        the last)."""
        self._pull()
        own = times is None
        times = self._times if own else times
        times = np.array(times) if times else np.zeros(1)
        status = DiagnosticStatus(level=level, name=self._name, hardware_id='biped')
        status.message = self._last_fault if level != DiagnosticStatus.OK else 'running'
        pairs = {'ticks': str(self.ticks), 'deadline_misses': str(self.deadline_misses),
                 'faults': str(self.faults),
                 'compute_time_median_us': f'{np.median(times) * 1e6:.1f}',
                 'compute_time_max_us': f'{times.max() * 1e6:.1f}', **values}
        status.values = [KeyValue(key=k, value=v) for k, v in pairs.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(msg)
        if own:
            self._times.clear()
            self._due_count = self._every
            self._allow()

    def summary(self) -> dict:
        """The whole run: ticks, compute time percentiles [us], deadline misses, faults."""
        self._pull()
        t = np.frombuffer(self._all, dtype=float) * 1e6 if self._all else np.zeros(1)
        k = np.frombuffer(self._kernel, dtype=float) * 1e6
        return {'node': self._name, 'ticks': self.ticks, 'pid': os.getpid(),
                'compute_time_us': {'p50': float(np.percentile(t, 50)),
                                    'p99': float(np.percentile(t, 99)),
                                    'mean': float(t.mean()), 'max': float(t.max())},
                'kernel_time_us': None if not k.size else {
                    'p50': float(np.percentile(k, 50)), 'p99': float(np.percentile(k, 99)),
                    'count': int(k.size)},
                'process_cpu_s': None if self._cpu_start is None
                else time.process_time() - self._cpu_start,
                'deadline_misses': self.deadline_misses, 'faults': self.faults,
                'realtime': dataclasses.asdict(self.realtime) if self.realtime else None}
