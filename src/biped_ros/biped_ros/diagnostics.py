"""Loop statistics published on /diagnostics (diagnostic_msgs/DiagnosticArray)."""
from __future__ import annotations

import dataclasses
from array import array

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from . import topics


class LoopStats:
    """Counts ticks and compute times; publishes a DiagnosticStatus every ``every`` ticks."""

    def __init__(self, node: Node, name: str, every: int = 1000,
                 deadline_s: float = 0.001) -> None:
        self._node = node
        self._name = name
        self._every = every
        self._deadline_s = deadline_s
        self._pub = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        self._times: list[float] = []
        self._all = array('d')          # every compute time, for summary() (no float objects)
        self.ticks = 0
        self.deadline_misses = 0
        self.faults = 0
        self.realtime = None            # biped_ros.realtime.Applied, set at start-up
        self._last_fault = ''

    @property
    def due(self) -> bool:
        """The next tick publishes (build its values only then)."""
        return len(self._times) + 1 >= self._every

    def tick(self, compute_s: float, values: dict[str, str] | None = None) -> None:
        self.ticks += 1
        self._times.append(compute_s)
        self._all.append(compute_s)
        if compute_s > self._deadline_s:
            self.deadline_misses += 1
        if len(self._times) >= self._every:
            self.publish(values or {})

    def warn(self, message: str) -> None:
        """A WARN diagnostic (e.g. waiting for a peer)."""
        self._last_fault = message
        self.publish({}, level=DiagnosticStatus.WARN)
        self._last_fault = ''

    def fault(self, message: str) -> None:
        self.faults += 1
        self._last_fault = message
        self.publish({}, level=DiagnosticStatus.ERROR)

    def publish(self, values: dict[str, str], level: bytes = DiagnosticStatus.OK) -> None:
        times = np.array(self._times) if self._times else np.zeros(1)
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
        self._times.clear()

    def summary(self) -> dict:
        """The whole run: ticks, compute time percentiles [us], deadline misses, faults."""
        t = np.frombuffer(self._all, dtype=float) * 1e6 if self._all else np.zeros(1)
        return {'node': self._name, 'ticks': self.ticks,
                'compute_time_us': {'p50': float(np.percentile(t, 50)),
                                    'p99': float(np.percentile(t, 99)),
                                    'mean': float(t.mean()), 'max': float(t.max())},
                'deadline_misses': self.deadline_misses, 'faults': self.faults,
                'realtime': dataclasses.asdict(self.realtime) if self.realtime else None}
