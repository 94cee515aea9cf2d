"""The driver's real-time schedule (biped_ros.bridge_timing.Realtime) on a simulated clock:
the plant follows the wall clock, a late loop steps every elapsed period holding its
command, and a period without the answer to the state before it is a missed deadline."""
from __future__ import annotations

import os

import numpy as np
import pytest

pytest.importorskip('rclpy', reason='biped_ros needs ROS 2 Python (rclpy)')

from biped_core.params import build  # noqa: E402
from biped_core.sync import StampSync, TimingPolicy  # noqa: E402
from biped_ros import bridge_timing  # noqa: E402
from biped_ros.bridge_timing import LatencyBook, Realtime  # noqa: E402
from biped_ros.node_config import BridgeConfig  # noqa: E402

PERIOD_S = 0.001
PERIOD_NS = 1_000_000


class FakeClock:
    """perf_counter, monotonic_ns and process_time of a loop whose work takes ``work_s``
    of CPU a tick; spin(timeout) sleeps it (no CPU)."""

    def __init__(self) -> None:
        self.now = 100.0
        self.cpu = 0.0

    def perf_counter(self) -> float:
        return self.now

    def monotonic_ns(self) -> int:
        return round(self.now * 1e9)

    def process_time(self) -> float:
        return self.cpu

    def work(self, seconds: float) -> None:
        self.now += seconds
        self.cpu += seconds

    def spin(self, timeout_s: float) -> None:
        self.now += timeout_s


@pytest.fixture
def clock(monkeypatch) -> FakeClock:
    fake = FakeClock()
    monkeypatch.setattr(bridge_timing, 'time', fake)
    return fake


def schedule(warmup_s: float = 0.0) -> tuple[Realtime, StampSync, LatencyBook, list]:
    commands = StampSync(TimingPolicy.REALTIME, ('command',))
    book = LatencyBook()
    said: list = []
    config = build(BridgeConfig, {'realtime_warmup_s': warmup_s})
    return Realtime(config, commands, book, 'wbos_controller', PERIOD_S, said.append), \
        commands, book, said


def test_an_on_time_loop_with_fresh_commands_misses_nothing(clock):
    rt, commands, book, _ = schedule()
    for k in range(50):
        commands.put('command', k * PERIOD_NS, np.full(6, float(k)))   # the answer to state k
        clock.work(0.0002)
        answer = rt.answer(clock.spin, k * PERIOD_NS, safe=False)
        assert answer.periods == 1 and answer.command_nm[0] == k
    assert book.missed == 0 and book.clock_start_tick == 0


def test_a_late_loop_steps_every_elapsed_period_with_the_command_it_holds(clock):
    rt, commands, book, _ = schedule()
    commands.put('command', 0, np.zeros(6))
    rt.answer(clock.spin, 0, safe=False)                 # physics 0 -> 1 at its deadline
    commands.put('command', PERIOD_NS, np.ones(6))
    clock.work(0.0035)                      # the tick after took 3.5 periods
    answer = rt.answer(clock.spin, PERIOD_NS, safe=False)
    assert answer.periods == 3              # the deadlines of periods 1, 2 and 3 passed
    assert book.missed == 2                 # 2 of them held the command: missed
    commands.put('command', 4 * PERIOD_NS, np.ones(6))
    late = clock.now
    answer = rt.answer(clock.spin, 4 * PERIOD_NS, safe=False)
    assert answer.periods == 1 and clock.now == pytest.approx(late + 0.0005)
    # simulated time is the wall clock's: 5 periods stepped in 5 periods of wall time
    assert clock.now - book.clock_start_s == pytest.approx(5 * PERIOD_S)
    summary = book.summary('realtime', 1.0, 5, PERIOD_S, 0.01)
    assert summary['wall_clock_phase']['sim_s'] == pytest.approx(5 * PERIOD_S)
    assert summary['missed_deadline_rate'] == pytest.approx(2 / 5)
    assert summary['kept_clock'] is False


def test_a_period_whose_command_did_not_come_is_a_missed_deadline(clock):
    rt, commands, book, _ = schedule()
    commands.put('command', 0, np.zeros(6))
    rt.answer(clock.spin, 0, safe=False)
    answer = rt.answer(clock.spin, PERIOD_NS, safe=False)      # no answer to state 1 yet
    assert answer.periods == 1 and answer.command_nm is not None   # the last one, held
    assert book.missed == 1


def test_the_warm_up_measures_the_headroom_before_the_wall_clock_phase(clock):
    rt, commands, book, said = schedule(warmup_s=0.01)
    for k in range(12):
        commands.put('command', k * PERIOD_NS, np.zeros(6))
        clock.work(0.0004)
        rt.answer(clock.spin, k * PERIOD_NS, safe=False)
        assert (book.clock_start_s is None) == (k < 10)
    headroom, = said
    assert headroom.cpu_per_tick_s == pytest.approx(0.0004) and headroom.ticks == 5
    assert headroom.margin == pytest.approx(0.6) and 'headroom 60 %' in headroom.text()
    assert book.headroom is headroom and book.missed == 0


def test_a_tick_that_costs_more_than_its_period_says_there_is_no_headroom(clock):
    rt, commands, book, said = schedule(warmup_s=0.004)
    for k in range(5):
        commands.put('command', k * PERIOD_NS, np.zeros(6))
        clock.work(0.0015)
        rt.answer(clock.spin, k * PERIOD_NS, safe=False)
    assert said[0].margin == pytest.approx(-0.5) and 'NO headroom' in said[0].text()
    summary = book.summary('realtime', 1.0, 5, PERIOD_S, 0.01)
    assert summary['headroom']['margin'] == pytest.approx(-0.5)
    assert summary['kept_clock'] is (summary['missed_deadline_rate'] <= 0.01)


def test_a_stall_of_the_computer_is_told_apart_from_a_late_tick(clock):
    """A loop 3 or more periods late is a stall (the VM's, in practice): counted with its
    length, beside the hypervisor's steal time on this process's CPUs."""
    rt, commands, book, _ = schedule()
    commands.put('command', 0, np.zeros(6))
    rt.answer(clock.spin, 0, safe=False)
    clock.work(0.0025)                                  # a period late: not a stall
    commands.put('command', PERIOD_NS, np.ones(6))
    rt.answer(clock.spin, PERIOD_NS, safe=False)
    clock.work(0.0062)                                  # a stall: 5 deadlines missed
    commands.put('command', 3 * PERIOD_NS, np.ones(6))
    rt.answer(clock.spin, 3 * PERIOD_NS, safe=False)
    late = book.summary('realtime', 1.0, 10, PERIOD_S, 0.01)['late']
    assert (late['late_loops'], late['stalls'], late['stall_ticks_missed']) == (2, 1, 5)
    assert late['longest_ms'] == pytest.approx(5.0) and book.missed == 1 + 5
    if late['steal_s'] is not None:                     # Linux: one entry per CPU it may use
        assert set(late['steal_s']) == {str(c) for c in os.sched_getaffinity(0)}
        assert all(v >= 0.0 for v in late['steal_s'].values())
    assert book.summary('lockstep', 1.0, 10, PERIOD_S, 0.01)['late'] is None
