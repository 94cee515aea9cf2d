"""Republish a rosbag2 MCAP bag with its original timing (``biped play BAG``).

Any rosbag2 bag biped_bag reads: ours, or rosbag2's own (split into several files, metadata
version 4-9). Each topic is published with the reliability and durability it was recorded
with; reliable topics keep all samples, so a burst (rosbag2's test bags put thousands of
messages into a few hundred nanoseconds) reaches a reliable subscriber whole. Discovery is
asymmetric (docs/ros.md, Discovery): the player waits ``start_delay_s`` after creating its
publishers (and, with ``wait_for_subscribers``, until every topic has that many) before the
first message.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from biped_bag.qos import Qos
from biped_bag.reader import Bag
from biped_core.errors import BagError

from .msgtypes import clock_message, message_class

CLOCK_TOPIC = '/clock'


@dataclass(frozen=True)
class PlayOptions:
    rate: float = 1.0
    loop: bool = False
    topics: tuple[str, ...] | None = None
    clock_hz: float = 0.0               # > 0: publish /clock from the bag's log time
    start_delay_s: float = 1.0
    wait_for_subscribers: int = 0
    subscriber_timeout_s: float = 30.0

    def __post_init__(self) -> None:
        if not self.rate > 0.0:
            raise BagError(f'--rate must be > 0, got {self.rate}')
        if self.clock_hz < 0.0:
            raise BagError(f'--clock rate must be >= 0 Hz, got {self.clock_hz}')


def playback_qos(recorded: tuple[Qos, ...]) -> QoSProfile:
    first = recorded[0] if recorded else Qos()
    reliable = first.reliability != 'best_effort'
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if reliable else HistoryPolicy.KEEP_LAST,
        depth=max(first.depth, 10),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if first.durability == 'transient_local'
        else DurabilityPolicy.VOLATILE)


class PlayerNode(Node):
    def __init__(self, bag: Bag, options: PlayOptions) -> None:
        super().__init__('player', enable_rosout=False)
        self._bag = bag
        self._options = options
        topics = bag.topics
        wanted = list(options.topics) if options.topics else list(topics)
        unknown = sorted(set(wanted) - set(topics))
        if unknown:
            raise BagError(f'topics {unknown} are not in {bag.directory}; it has {sorted(topics)}')
        if options.clock_hz > 0.0 and CLOCK_TOPIC in wanted:
            wanted.remove(CLOCK_TOPIC)            # the player's clock replaces the recorded one
        self._topics = wanted
        self._pubs = {name: self.create_publisher(message_class(topics[name].type), name,
                                                  playback_qos(topics[name].qos))
                      for name in wanted}
        self._clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, 10) \
            if options.clock_hz > 0.0 else None
        self.published = {name: 0 for name in wanted}

    def wait_for_peers(self, sleep: Callable[[float], None] = time.sleep) -> None:
        """Wait for ``wait_for_subscribers`` on every topic that has messages, then the
        discovery delay."""
        need = self._options.wait_for_subscribers
        counts = self._bag.counts
        pubs = {n: p for n, p in self._pubs.items() if counts.get(n, 0) > 0}
        deadline = time.monotonic() + self._options.subscriber_timeout_s
        while need and any(p.get_subscription_count() < need for p in pubs.values()):
            if time.monotonic() > deadline:
                short = [n for n, p in pubs.items() if p.get_subscription_count() < need]
                raise BagError(f'no {need} subscriber(s) on {short} within '
                               f'{self._options.subscriber_timeout_s} s')
            sleep(0.05)
        sleep(self._options.start_delay_s)

    def play(self, on_message: Callable[[int], None] | None = None) -> dict[str, int]:
        """Publish every message at its recorded time (scaled by ``rate``); returns counts."""
        opts = self._options
        start_ns = self._bag.info.starting_time_ns
        clock_period_ns = round(1e9 / opts.clock_hz) if opts.clock_hz > 0 else 0
        while True:
            wall0 = time.monotonic()
            next_clock_ns = start_ns
            for msg in self._bag.messages(self._topics):
                due = wall0 + (msg.log_time_ns - start_ns) / 1e9 / opts.rate
                delay = due - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                if self._clock_pub is not None and msg.log_time_ns >= next_clock_ns:
                    self._clock_pub.publish(clock_message(msg.log_time_ns))
                    next_clock_ns = msg.log_time_ns + clock_period_ns
                self._pubs[msg.topic].publish(msg.data)
                self.published[msg.topic] += 1
                if on_message is not None:
                    on_message(msg.log_time_ns - start_ns)
            if not opts.loop:
                self.flush()
                return dict(self.published)

    def flush(self, timeout_s: float = 30.0) -> None:
        """Wait until every reliable subscriber has acknowledged every sample: a burst is
        still in flight when the last publish returns, and leaving then would lose it."""
        for pub in self._pubs.values():
            if pub.qos_profile.reliability == ReliabilityPolicy.RELIABLE:
                pub.wait_for_all_acked(Duration(seconds=timeout_s))
