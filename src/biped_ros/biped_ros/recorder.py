"""recorder node: the stack's topics into a rosbag2-compatible MCAP bag (docs/bags.md).

Subscribes each topic of ``topics`` as soon as a publisher appears (a latched one reliable and
transient local, a volatile one best effort, or as its publishers offer: ``volatile_qos``,
:func:`subscription_qos`), keeps the serialized CDR bytes, and writes them with biped_bag.
Log time is the receive time on the node's clock: simulation time from ``/clock`` with
``use_sim_time`` (taken from the recorded /clock messages themselves), system time
otherwise; publish time is the DDS source timestamp.

Messages are taken straight from the subscriptions' queues with one wait set, draining each
ready queue completely: rclpy's executors call one Python callback per message and only the
(slow) SingleThreadedExecutor passes the message info that carries the publisher's sequence
number, which is how the recorder proves it lost nothing (biped_bag.counter).
SIGINT/SIGTERM close the bag cleanly; after SIGKILL, ``biped bag reindex`` recovers it.

A full disk (free space down to ``min_free_bytes``, or a write the disk refuses) ends the
recording, not the node: the bag is closed with what was written (or left reindexable when
even that does not fit), the subscriptions are dropped (no publisher waits on the recorder),
one ERROR is logged and published on /diagnostics, and the node idles until it is stopped;
it then exits with RECORDING_FAILED (3), which ``biped walk`` reports (docs/bags.md).
"""
from __future__ import annotations

import json
import resource
import signal
import struct
import time
from datetime import datetime
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from biped_bag.counter import TopicCount, totals
from biped_bag.metadata import TopicInfo
from biped_bag.qos import Qos
from biped_bag.writer import BagWriter, free_bytes
from biped_core.errors import BagError, DiskFullError

from biped_wire import names
from . import topics
from .msgtypes import clock_message, message_class
from .node_config import FAILURE_PREFIX, RECORDING_FAILED, RealtimeConfig, RecorderConfig
from .node_tools import run_node
from .params import declare_config
from .recorder_pace import DONE_NS
from .waitset import SubscriptionWait

_CLOCK = struct.Struct('<iI')     # rosgraph_msgs/Clock after the 4-byte CDR header


def bag_qos(profile) -> Qos:
    """A publisher's rclpy QoS as the bag stores it."""
    def name(policy) -> str:
        return policy.name.lower()
    return Qos(history=name(profile.history), depth=profile.depth,
               reliability=name(profile.reliability), durability=name(profile.durability),
               deadline_ns=profile.deadline.nanoseconds,
               lifespan_ns=profile.lifespan.nanoseconds,
               liveliness=name(profile.liveliness),
               liveliness_lease_duration_ns=profile.liveliness_lease_duration.nanoseconds,
               avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)


def subscription_qos(offered: list, depth: int, volatile_qos: str = 'offered') -> QoSProfile:
    """Reliable only if every publisher is (a reliable reader cannot match a best-effort
    writer); transient local only if every publisher is (to get latched samples). Reliable
    topics keep all samples: when the recorder falls behind, DDS flow control holds the
    samples back instead of overwriting them (keep_last would drop the oldest).
    ``volatile_qos`` 'best_effort': a volatile topic best effort whatever its publishers
    offer (RecorderConfig.volatile_qos); a latched one stays reliable (a best-effort reader
    gets no sample published before it matched)."""
    latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered) and (
        latched or volatile_qos == 'offered')
    return QoSProfile(depth=depth,
                      history=HistoryPolicy.KEEP_ALL if reliable else HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


class _Recorded:
    __slots__ = ('subscription', 'index', 'count', 'is_clock')

    def __init__(self, subscription, index: int, count: TopicCount, is_clock: bool) -> None:
        self.subscription = subscription
        self.index = index
        self.count = count
        self.is_clock = is_clock


class RecorderNode(Node):
    def __init__(self) -> None:
        super().__init__('recorder')
        self._cfg = declare_config(self, RecorderConfig)
        self.realtime = declare_config(self, RealtimeConfig, prefix='realtime.')
        path = Path(self._cfg.bag_path) if self._cfg.bag_path else \
            Path('bags') / datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self.failed = ''                      # why the recording stopped early, if it did
        self._diagnostics = self.create_publisher(DiagnosticArray, names.DIAGNOSTICS, 10)
        # how far it has taken: a lock-step simulator keeps within reach (biped_ros.recorder_pace)
        self._progress = self.create_publisher(Clock, names.RECORDER_PROGRESS, topics.PROGRESS)
        self._progress_ns = 0
        self._pending = list(dict.fromkeys(self._cfg.topics))
        self._recorded: dict[str, _Recorded] = {}
        self._clock_ns = 0
        self._stop = False
        self.path = path
        try:
            self.bag = BagWriter(path, compression=self._cfg.compression,
                                 chunk_size_bytes=self._cfg.chunk_size_bytes,
                                 flush_interval_ns=round(self._cfg.flush_interval_s * 1e9),
                                 max_file_size_bytes=self._cfg.max_file_size_bytes,
                                 max_file_duration_ns=round(self._cfg.max_file_duration_s
                                                            * 1e9),
                                 min_free_bytes=self._cfg.min_free_bytes)
        except DiskFullError as exc:        # no room even to start: nothing is recorded, but
            self.bag = None                 # the topics are still subscribed (and dropped):
            self._report_stop(exc, f'nothing was recorded into {path}')   # the bridge
            return                          # waits for the recorder before its first tick
        self.get_logger().info(f'recording {len(self._pending)} topics into {path}')

    def discover(self) -> None:
        """Subscribe every wanted topic that now has a publisher."""
        if not self._pending:
            return
        types = dict(self.get_topic_names_and_types())
        for name in list(self._pending):
            if name not in types:
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos:
                continue
            if len(types[name]) != 1:
                raise BagError(f'topic {name} has several types {types[name]}; cannot record')
            type_name = types[name][0]
            msg_type = message_class(type_name)
            offered = [i.qos_profile for i in infos]
            sub = self.create_subscription(msg_type, name, lambda _: None,
                                           subscription_qos(offered, self._cfg.queue_depth,
                                                            self._cfg.volatile_qos),
                                           raw=True)
            index = -1 if self.bag is None else self.bag.add_topic(
                TopicInfo(name, type_name, tuple(bag_qos(q) for q in offered[:1])))
            self._recorded[name] = _Recorded(sub, index, TopicCount(publishers=len(infos)),
                                             name == names.CLOCK)
            self._pending.remove(name)

    def _refresh_publisher_counts(self) -> None:
        for name, rec in self._recorded.items():
            rec.count.publishers = max(rec.count.publishers, self.count_publishers(name))

    def _log_time(self, info: dict) -> int:
        if self._sim_time:
            return self._clock_ns
        return info['received_timestamp']

    def drain(self, rec: _Recorded) -> int:
        """Take every queued message of one subscription into the bag."""
        taken = 0
        handle = rec.subscription.handle
        msg_type = rec.subscription.msg_type
        if self.bag is None:                  # the disk was full from the start: dropped
            while handle.take_message(msg_type, True) is not None:
                taken += 1
            return taken
        write = self.bag.write
        while True:
            got = handle.take_message(msg_type, True)
            if got is None:
                return taken
            data, info = got
            if rec.is_clock:
                sec, nsec = _CLOCK.unpack_from(data, 4)
                self._clock_ns = max(self._clock_ns, sec * 1_000_000_000 + nsec)
            seq = info.get('publication_sequence_number')
            rec.count.add(seq)
            write(rec.index, self._log_time(info), data, info['source_timestamp'], seq or 0)
            taken += 1

    def request_stop(self, *_) -> None:
        self._stop = True

    def spin(self) -> None:
        """Until SIGINT/SIGTERM: discover, wait, drain. The signals only set a flag (no
        exception can land in the middle of a bag write); the loop wakes within
        ``discovery_period_s``."""
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self.request_stop)
        next_discovery = next_count = 0.0
        context = self.context
        waiting = SubscriptionWait(context)
        while context.ok() and not self._stop:
            now = time.monotonic()
            if now >= next_discovery:
                self.discover()
                next_discovery = now + self._cfg.discovery_period_s
            if now >= next_count:          # graph queries: once a second is plenty
                self._refresh_publisher_counts()
                next_count = now + 1.0
            recs = list(self._recorded.values())
            if not recs:
                time.sleep(self._cfg.discovery_period_s)
                continue
            waiting.wait([rec.subscription for rec in recs], self._cfg.discovery_period_s)
            if self._cfg.batch_period_s > 0.0:
                time.sleep(self._cfg.batch_period_s)      # let the queues fill: fewer wakes
            try:
                for rec in recs:
                    self.drain(rec)
            except DiskFullError as exc:
                self._stop_recording(exc)
            if self._clock_ns > self._progress_ns:
                self._say_progress(self._clock_ns)

    def _say_progress(self, stamp_ns: int) -> None:
        self._progress_ns = stamp_ns
        self._progress.publish(clock_message(stamp_ns))

    def _stop_recording(self, exc: DiskFullError) -> None:
        """The disk is full: close the bag with what it has, drop every subscription, say so
        once (log and /diagnostics), and idle until stopped."""
        for rec in self._recorded.values():
            self.destroy_subscription(rec.subscription)
        self._store_account(stopped=str(exc))
        self._recorded, self._pending = {}, []
        path = self.path
        try:
            self.bag.close()
            kept = f'the bag {path} is closed with {sum(self.bag.counts.values())} messages'
        except (DiskFullError, OSError):
            kept = (f'the bag {path} could not be closed (no room even for its index): '
                    f'recover it with `biped bag reindex {path}`')
        self._report_stop(exc, kept)

    def _report_stop(self, exc: DiskFullError, kept: str) -> None:
        """One ERROR (log, /diagnostics, and the line ``biped walk`` reads)."""
        path = self.path
        self.failed = (f'{exc}; {kept}; {free_bytes(path.parent)} bytes free under '
                       f'{path.parent} (the control nodes keep running)')
        self.get_logger().error(f'recording stopped: {self.failed}')
        self._say_progress(DONE_NS)             # nobody waits for this recorder any more
        status = DiagnosticStatus(level=DiagnosticStatus.ERROR, name='recorder',
                                  message=f'recording stopped: {exc}',
                                  values=[KeyValue(key='bag', value=str(path))])
        self._diagnostics.publish(DiagnosticArray(status=[status]))
        try:
            print(FAILURE_PREFIX + self.failed, flush=True)
        except OSError:
            pass                                 # its log is on the same full disk

    def _store_account(self, **extra: str) -> dict[str, TopicCount]:
        """What was received, per topic, into the bag's custom data (docs/bags.md)."""
        counts = {name: rec.count for name, rec in self._recorded.items()}
        self.bag.set_custom_data('biped.recorder', json.dumps({
            'topics': {n: c.summary() for n, c in counts.items()},
            'not_found': list(self._pending), **totals(counts), **extra}))
        return counts

    def finish(self) -> Path:
        """Drain what is left, put the counts into the bag's custom data, close it."""
        if self.failed:
            return self.path
        try:
            if self.context.ok():
                for rec in self._recorded.values():
                    self.drain(rec)
        except DiskFullError as exc:
            self._stop_recording(exc)
            return self.path
        counts = self._store_account()
        try:
            path = self.bag.close()
        except DiskFullError as exc:
            self._stop_recording(exc)
            return self.path
        verdict = totals(counts)
        usage = resource.getrusage(resource.RUSAGE_SELF)
        try:                                      # the log may sit on a full disk
            print(f'recorder: CPU {usage.ru_utime + usage.ru_stime:.2f} s', flush=True)
            print(f'recorder: bag {path} closed: {verdict["received"]} messages, lost '
                  f'{verdict["lost"]}, missed before start {verdict["missed_before_start"]}, '
                  f'unchecked topics {verdict["unchecked_topics"]}', flush=True)
        except OSError:
            pass
        return path


def main(args: list[str] | None = None) -> int:
    failures: list[str] = []

    def spin_recorder(nodes: list[RecorderNode]) -> None:
        node, = nodes
        try:
            node.spin()
        finally:
            node.finish()
            if node.failed:
                failures.append(node.failed)
    code = run_node('recorder', RecorderNode, spin_recorder, args)
    return RECORDING_FAILED if code == 0 and failures else code


if __name__ == '__main__':
    raise SystemExit(main())
