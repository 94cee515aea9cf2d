"""A node's synchronized inputs: raw subscriptions whose decoded messages go into one
StampSync (biped_core.sync), and a callback on every frame it completes."""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from rclpy.node import Node
from rclpy.qos import QoSProfile

from biped_core.errors import BipedError
from biped_core.sync import Frame, StampSync


@dataclass(frozen=True)
class Input:
    msg_type: type
    topic: str
    stream: str                          # the StampSync stream (or partner) it feeds
    decode: Callable[[bytes], Any]       # CDR bytes -> an item with ``stamp_ns``
    qos: QoSProfile


WAIT_REPORT_S = 1.0     # inputs held this long without a frame: say what is missing


class SyncedInputs:
    def __init__(self, node: Node, sync: StampSync, inputs: Sequence[Input],
                 on_frame: Callable[[Frame], None],
                 on_wait: Callable[[str], None] | None = None) -> None:
        """``on_wait(text)``: called (at most every WAIT_REPORT_S) while messages are held
        for a topic that does not come: a node waiting for a peer says which."""
        self._node = node
        self.sync = sync
        self._on_frame = on_frame
        self._on_wait = on_wait
        self._topics = {i.stream: i.topic for i in inputs}
        self._last_frame_s: float | None = None     # counted from the first message
        self._last_report_s = 0.0
        for item in inputs:
            node.create_subscription(item.msg_type, item.topic,
                                     lambda data, i=item: self.receive(i, data), item.qos,
                                     raw=True)

    def receive(self, item: Input, data: bytes) -> None:
        """Decode, add to the synchronizer, act on every frame now complete. A message that
        cannot be decoded, or is older than the last frame, is rejected with an ERROR."""
        log = self._node.get_logger()
        try:
            msg = item.decode(data)
        except BipedError as exc:
            log.error(f'rejected {item.topic}: {exc}')
            return
        if not self.sync.put(item.stream, msg.stamp_ns, msg):
            log.error(f'rejected {item.topic}: stamp {msg.stamp_ns} ns is not newer than the '
                      f'last tick ({self.sync.last_stamp_ns} ns)', throttle_duration_sec=1.0)
        handed = False
        while (frame := self.sync.next_frame()) is not None:
            self._on_frame(frame)
            handed = True
        now = time.monotonic()
        if handed or self._last_frame_s is None:
            self._last_frame_s = now
        elif now - self._last_frame_s > WAIT_REPORT_S and \
                now - self._last_report_s > WAIT_REPORT_S:
            self._report_wait(now)

    def _report_wait(self, now: float) -> None:
        waiting = self.sync.waiting_for()
        if waiting is None:
            return
        self._last_report_s = now
        stamp, streams = waiting
        names = ', '.join(self._topics.get(s, s) for s in streams)
        text = (f'waiting for {names} (stamp {stamp} ns): nothing acted on for '
                f'{now - self._last_frame_s:.1f} s; is its publisher running on this '
                'ROS_DOMAIN_ID?')
        self._node.get_logger().warning(text)
        if self._on_wait is not None:
            self._on_wait(text)
