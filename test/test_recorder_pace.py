"""The simulator's pace to its recorder (biped_ros.recorder_pace), without DDS: when it waits,
how long, and when it stops waiting. The walk with a stalled recorder is test_recording.py's."""
from __future__ import annotations

import pytest

pytest.importorskip('rosgraph_msgs.msg', reason='the ROS 2 wheels are not installed (make setup)')

from biped_ros.msgtypes import clock_message  # noqa: E402
from biped_ros.recorder_pace import DONE_NS, RecorderPace  # noqa: E402

MS = 1_000_000


class FakeNode:
    """What RecorderPace uses of a node: a subscription (its callback kept) and a logger."""

    def __init__(self) -> None:
        self.callback = None
        self.warnings: list[str] = []

    def create_subscription(self, _type, _topic, callback, _qos) -> None:
        self.callback = callback

    def get_logger(self):
        return self

    def warning(self, text: str) -> None:
        self.warnings.append(text)


def recorder_at(node: FakeNode, progress_ms: list[int]):
    """A spin that delivers the next of ``progress_ms`` at each call."""
    calls = []

    def spin(_timeout_s: float) -> None:
        calls.append(_timeout_s)
        if progress_ms:
            node.callback(clock_message(progress_ms.pop(0) * MS))
    return spin, calls


def test_no_recorder_no_wait_and_a_recorder_within_its_lag_no_wait():
    node = FakeNode()
    pace = RecorderPace(node, lag_s=0.2, timeout_s=5.0)
    spin, calls = recorder_at(node, [])
    pace.wait(spin, 10_000 * MS)                  # no recorder has spoken
    node.callback(clock_message(9_800 * MS))
    pace.wait(spin, 10_000 * MS)                  # 200 ms behind: at its lag, not beyond
    assert calls == [] and pace.waits == 0


def test_a_recorder_beyond_its_lag_is_waited_for_until_within_half_of_it():
    node = FakeNode()
    pace = RecorderPace(node, lag_s=0.2, timeout_s=5.0)
    node.callback(clock_message(1_000 * MS))
    spin, calls = recorder_at(node, [1_050, 1_850, 1_890, 1_950])
    pace.wait(spin, 2_000 * MS)                   # 1 s behind
    assert len(calls) == 4                        # 1000, 950, 150, 110 ms behind: then 50
    assert pace.waits == 1 and pace.progress_ns == 1_950 * MS and not pace.gave_up
    assert node.callback is not None and pace.summary()['recorder_heard']


def test_a_recorder_that_stays_behind_is_waited_for_once_then_no_longer():
    node = FakeNode()
    pace = RecorderPace(node, lag_s=0.2, timeout_s=0.05)
    node.callback(clock_message(0))
    spin, _ = recorder_at(node, [])
    pace.wait(spin, 1_000 * MS)
    assert 'no longer waited for' in pace.gave_up and node.warnings == [pace.gave_up]
    assert pace.waited_s >= 0.05
    calls_before = pace.waits
    pace.wait(spin, 5_000 * MS)                   # given up: no second wait
    assert pace.waits == calls_before and pace.behind_ns(5_000 * MS) == 0


def test_a_recorder_whose_recording_stopped_is_not_waited_for():
    node = FakeNode()
    pace = RecorderPace(node, lag_s=0.2, timeout_s=5.0)
    node.callback(clock_message(DONE_NS))
    spin, calls = recorder_at(node, [])
    pace.wait(spin, 1_000_000 * MS)
    assert calls == [] and pace.behind_ns(1_000_000 * MS) == 0
