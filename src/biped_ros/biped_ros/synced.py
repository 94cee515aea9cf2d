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

from .sources import StreamSources, attach


@dataclass(frozen=True)
class Input:
    msg_type: type
    topic: str
    stream: str                          # the StampSync stream (or partner) it feeds
    decode: Callable[[bytes], Any]       # CDR bytes -> an item with ``stamp_ns``
    qos: QoSProfile


WAIT_REPORT_S = 1.0     # inputs held this long without a frame: say what is missing


def subscribe(node: Node, inputs: Sequence[Input], receive: Callable[[int, bytes], None],
              on_foreign: Callable[[str], None] | None) -> tuple[StreamSources, list]:
    """The raw subscriptions of ``inputs``, each a stream of one source (biped_ros.sources):
    ``receive(index, data)`` gets only its source's messages. Returns the sources and the
    subscriptions."""
    def foreign(text: str) -> None:
        node.get_logger().error(text)
        if on_foreign is not None:
            on_foreign(text)
    sources = StreamSources(node, foreign)
    subs = []
    for index, item in enumerate(inputs):
        sub = node.create_subscription(item.msg_type, item.topic,
                                       lambda data, k=index: receive(k, data), item.qos,
                                       raw=True)
        attach(sub, sources, item.topic)
        subs.append(sub)
    return sources, subs


class _WaitReport:
    """Says, at most every WAIT_REPORT_S, what a node holding messages waits for."""

    def __init__(self, node: Node, topics: dict[str, str],
                 on_wait: Callable[[str], None] | None) -> None:
        self._node = node
        self._topics = topics                        # stream -> topic
        self._on_wait = on_wait
        self._last_frame_s: float | None = None     # counted from the first message
        self._last_report_s = 0.0

    def note(self, handed: bool, waiting: Callable[[], tuple[int, list[str]] | None]) -> None:
        now = time.monotonic()
        if handed or self._last_frame_s is None:
            self._last_frame_s = now
        elif now - self._last_frame_s > WAIT_REPORT_S and \
                now - self._last_report_s > WAIT_REPORT_S:
            held = waiting()
            if held is None:
                return
            self._last_report_s = now
            stamp, streams = held
            names = ', '.join(self._topics.get(s, s) for s in streams)
            text = (f'waiting for {names} (stamp {stamp} ns): nothing acted on for '
                    f'{now - self._last_frame_s:.1f} s; is its publisher running on this '
                    'ROS_DOMAIN_ID?')
            self._node.get_logger().warning(text)
            if self._on_wait is not None:
                self._on_wait(text)


class SyncedInputs:
    def __init__(self, node: Node, sync: StampSync, inputs: Sequence[Input],
                 on_frame: Callable[[Frame], None],
                 on_wait: Callable[[str], None] | None = None,
                 on_foreign: Callable[[str], None] | None = None) -> None:
        """``on_wait(text)``: called (at most every WAIT_REPORT_S) while messages are held
        for a topic that does not come: a node waiting for a peer says which.
        ``on_foreign(text)``: a second publisher of an input topic (biped_ros.sources)."""
        self._node = node
        self.sync = sync
        self._on_frame = on_frame
        self._inputs = tuple(inputs)
        self._wait = _WaitReport(node, {i.stream: i.topic for i in inputs}, on_wait)
        self.sources, _ = subscribe(node, inputs, self.receive, on_foreign)

    def receive(self, index: int, data: bytes) -> None:
        """Input ``index``'s message: decode, add to the synchronizer, act on every frame
        now complete. A message that cannot be decoded, or is older than the last frame, is
        rejected with an ERROR."""
        item = self._inputs[index]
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
        self._wait.note(handed, self.sync.waiting_for)


class NativeInputs:
    """The same inputs into a compiled message path (biped_wire.paths): each
    message's bytes go to ``path.put(index, data)``; ``on_ready()`` acts on every frame the
    path completes (and says whether it acted). A message the path refuses is decoded by
    the reference (``Input.decode``) to say why, with the same ERROR as SyncedInputs."""

    def __init__(self, node: Node, path, inputs: Sequence[Input],
                 on_ready: Callable[[], bool],
                 on_wait: Callable[[str], None] | None = None,
                 on_foreign: Callable[[str], None] | None = None) -> None:
        from biped_wire.paths import module
        self._m = module()
        self._node = node
        self.path = path
        self._inputs = tuple(inputs)
        self._on_ready = on_ready
        self._streams = [i.stream for i in inputs]
        self._wait = _WaitReport(node, {i.stream: i.topic for i in inputs}, on_wait)
        self.sources, subs = subscribe(node, inputs, self.receive, on_foreign)
        from .sources import rcl_module
        rcl = self._rcl = rcl_module()
        put, address = path.sink
        self._streams_c = [rcl.Stream(put, address, k, self._m.PUT_READY)
                           for k in range(len(subs))]
        for k, sub in enumerate(subs):
            sub.biped_stream = (self, k)
        self.ticker = None
        self._on_ticked: Callable[[int], bool] | None = None

    def tick_compiled(self, publishers: Sequence, on_ticked: Callable[[int], bool]):
        """The path's ordinary ticks made in compiled code (biped_native._rcl.Ticker): each
        frame a stream completes is ticked by the path's ``fast_tick``, and its messages go
        to ``publishers`` (rclpy publishers, in the path's order) without Python; a tick whose
        outcome needs Python comes to ``on_ticked(status)``, which finishes it as the node's
        own tick would. The node sets the ticker's ``enabled``; its LoopStats the budget
        (LoopStats.attach). Returns the ticker."""
        function, path = self.path.fast_tick
        self.ticker = self._rcl.Ticker(function, path, [p.handle.pointer for p in publishers])
        self._on_ticked = on_ticked
        for stream in self._streams_c:
            stream.set_ticker(self.ticker)
        return self.ticker

    def stream(self, index: int):
        """Input ``index``'s compiled stream (biped_native._rcl.Stream), which the executor
        drains (biped_ros.executor.TakeExecutor.drain) and whose events come to
        :meth:`on_event`."""
        return self._streams_c[index]

    def on_event(self, index: int, event: int) -> None:
        """An event of input ``index``'s stream: a frame ready (Python ticks it), a frame
        the compiled tick left to Python, a refusal, a message of a publisher not yet
        accepted (the first one, or another)."""
        stream, rcl = self._streams_c[index], self._rcl
        if event == rcl.STREAM_READY:
            self._wait.note(self._on_ready(), self._waiting_for)
        elif event == rcl.STREAM_TICKED:
            self._wait.note(self._on_ticked(stream.status), self._waiting_for)
        elif event == rcl.STREAM_REFUSED:
            self._refused(self._inputs[index], stream.status, stream.data)
        else:                     # the first message, or one of another publisher
            gid = stream.gid
            if self.sources.accept(self._inputs[index].topic, gid):
                stream.set_source(gid)
                self.receive(index, stream.data)

    def after_take(self) -> None:
        """After a drain that took messages of these inputs: whether the compiled tick
        acted on one (what waits too long is said)."""
        ticker = self.ticker
        self._wait.note(ticker is not None and ticker.count > 0, self._waiting_for)

    def receive(self, index: int, data: bytes) -> None:
        status = self.path.put(index, data)
        if status < 0:
            self._refused(self._inputs[index], status, data)
        handed = self._on_ready() if status == self._m.PUT_READY else False
        self._wait.note(handed, self._waiting_for)

    def _refused(self, item: Input, status: int, data: bytes) -> None:
        log = self._node.get_logger()
        try:
            msg = item.decode(data)
        except BipedError as exc:
            log.error(f'rejected {item.topic}: {exc}')
            return
        if status == self._m.PUT_STALE:
            log.error(f'rejected {item.topic}: stamp {msg.stamp_ns} ns is not newer than the '
                      f'last tick ({self.path.last_stamp_ns} ns)', throttle_duration_sec=1.0)
        else:
            log.error(f'rejected {item.topic}: the compiled reader refused it (status '
                      f'{status}) but the reference reads it: a bug, please report it')

    def _waiting_for(self) -> tuple[int, list[str]] | None:
        held = self.path.waiting_for()
        if held is None:
            return None
        stamp, missing = held            # missing 0: the partner (the last input)
        if missing == 0:
            return stamp, [self._streams[-1]]
        return stamp, [s for k, s in enumerate(self._streams) if missing & (1 << k)]
