"""How the simulator bridge paces its ticks: the two timing policies of a driver.

- :class:`Lockstep`: physics waits for the command answering each state (the synchronizer's
  LOCKSTEP policy: that stamp exactly); the driver clock is simulated time, so a run is
  reproducible, safe-mode recovery included.
- :class:`Realtime`: physics follows the wall clock at 1 / control_period_s and applies the
  newest command, as a robot does; the driver clock is the monotonic clock. A loop that
  comes late steps every period that has elapsed, holding the command it has (a motor does
  not wait for its controller): simulated time stays the wall clock's, and an overloaded
  controller shows its real consequence instead of a slow-motion run. The first
  ``realtime_warmup_s`` are lock-step ticks (the start-up, while the freshly started Python
  processes warm up); the second half of them measures the process's CPU per tick, the
  headroom said before the robot walks on the wall clock (:class:`Headroom`).
Both book the state-to-command latency and the waits (:class:`LatencyBook`). A missed
deadline is a physics period that did not get the answer to the state published before it:
a period stepped late (held), or one whose command had not come.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from biped_core.sync import StampSync

from .node_config import BridgeConfig

Spin = Callable[[float], None]            # executor.spin_once(timeout_s)
SpinUntil = Callable[[float], None]       # executor.spin_until(deadline_s): one wake-up


class SyncCommands:
    """The commands a driver's Python intake puts into a StampSync ('command'): the newest
    of them (frames come in stamp order: in lock-step the one answering the state waited
    for is the newest)."""

    def __init__(self, sync: StampSync) -> None:
        self.sync = sync
        self._stamp_ns: int | None = None
        self._torque: np.ndarray | None = None

    def _consume(self) -> None:
        while (frame := self.sync.next_frame()) is not None:
            self._stamp_ns, self._torque = frame.stamp_ns, frame.items['command']

    def newest_stamp_ns(self) -> int | None:
        self._consume()
        return self._stamp_ns

    def newest(self) -> np.ndarray | None:
        """The newest command's torques (None: none yet)."""
        self._consume()
        return self._torque

    def discard_before(self, stamp_ns: int) -> None:
        self.sync.discard_before(stamp_ns)


class SlotCommands:
    """The commands of the compiled intake (biped_native._paths.CommandSlot, which the
    command stream fills without Python): its newest."""

    def __init__(self, slot) -> None:
        self.slot = slot

    def newest_stamp_ns(self) -> int | None:
        slot = self.slot
        return slot.stamp_ns if slot.count else None

    def newest(self) -> np.ndarray | None:
        return np.array(self.slot.torque) if self.slot.count else None

    def discard_before(self, stamp_ns: int) -> None:
        """(the slot holds the newest alone)"""


def commands_of(commands) -> SyncCommands | SlotCommands:
    """A timing's commands: a StampSync (the Python intake's) or the compiled slot's."""
    return SyncCommands(commands) if isinstance(commands, StampSync) else commands


@dataclass(slots=True)
class Due:
    """Where a tick stands once the driver has waited: the periods due, the driver clock,
    whether the newest command answers the state ``stamp_ns`` (``fresh``), and lock-step's
    wait; ``warm``: a lock-step tick of the real-time warm-up."""

    periods: int
    now_ns: int
    fresh: bool
    stamp_ns: int
    waited_s: float = 0.0
    warm: bool = False


@dataclass(slots=True)
class Answer:
    """What a tick got: the command (None: missing), the driver clock, why it is missing,
    and how many physics periods are due now (real time: every one elapsed since the last
    step; lock-step: one)."""

    command_nm: np.ndarray | None
    now_ns: int
    missing: str
    periods: int = 1


@dataclass(slots=True)
class Headroom:
    """The process's CPU per tick over the second half of the lock-step warm-up, against the
    control period: what this computer has to spare before the robot moves on the wall
    clock (the bridge's process: composed, the whole control path)."""

    cpu_per_tick_s: float
    period_s: float
    ticks: int

    @property
    def margin(self) -> float:
        """1 - CPU per tick / period (negative: the tick costs more than its period)."""
        return 1.0 - self.cpu_per_tick_s / self.period_s

    def text(self) -> str:
        used = (f'{self.cpu_per_tick_s * 1e6:.0f} us of CPU per {self.period_s * 1e6:.0f} us '
                f'tick in the lock-step warm-up ({self.ticks} ticks)')
        if self.margin > 0.0:
            return f'headroom {self.margin * 100:.0f} %: this process used {used}'
        return (f'NO headroom: this process used {used}: this computer cannot hold '
                f'{1.0 / self.period_s:.0f} Hz with this composition; expect missed deadlines')


STALL_PERIODS = 3      # a loop this many periods late: the computer stalled, not the tick


def cpu_steal_s() -> dict[int, float] | None:
    """Per CPU of this process, the time its hypervisor ran something else (/proc/stat's
    steal column) [s]; None where the kernel does not say."""
    try:
        lines = open('/proc/stat').read().splitlines()
        cpus = os.sched_getaffinity(0)
        hz = os.sysconf('SC_CLK_TCK')
    except (OSError, AttributeError, ValueError):
        return None
    out = {}
    for line in lines:
        name, *fields = line.split()
        if name.startswith('cpu') and name[3:].isdigit() and int(name[3:]) in cpus and \
                len(fields) > 7:
            out[int(name[3:])] = int(fields[7]) / hz
    return out


class LatencyBook:
    """State published -> command for it received, per stamp, on the wall clock."""

    def __init__(self) -> None:
        self._published: dict[int, float] = {}
        self.latencies_s: list[float] = []
        self.waits_s: list[float] = []
        self.missed = 0
        self.late_loops = 0             # loops that missed a deadline ...
        self.stalls = 0                 # ... of them STALL_PERIODS or more late
        self.stall_periods = 0
        self.longest_late = 0           # periods
        self._steal_start: dict[int, float] | None = None
        self.headroom: Headroom | None = None
        self.clock_start_s: float | None = None    # when physics began following the wall
        self.clock_start_tick = 0                  # clock, and from which tick
        self.last_command_wall_s = time.perf_counter()
        self.last_command_sim_s = 0.0

    def start_clock(self, tick: int) -> None:
        """Physics follows the wall clock from now (tick ``tick``)."""
        self.clock_start_s, self.clock_start_tick = time.perf_counter(), tick
        self._steal_start = cpu_steal_s()

    def missed_at(self, periods: int) -> None:
        """A loop that missed ``periods`` deadlines."""
        self.missed += periods
        self.late_loops += 1
        self.longest_late = max(self.longest_late, periods)
        if periods >= STALL_PERIODS:
            self.stalls += 1
            self.stall_periods += periods

    def _stalls(self, period_s: float) -> dict[str, Any]:
        """The late loops: how many, how many were stalls (STALL_PERIODS or more late), the
        longest; and the hypervisor's steal time on this process's CPUs meanwhile."""
        end = cpu_steal_s() if self._steal_start is not None else None
        return {'late_loops': self.late_loops, 'stalls': self.stalls,
                'stall_ticks_missed': self.stall_periods,
                'longest_ms': self.longest_late * period_s * 1e3,
                'steal_s': None if end is None else {
                    str(c): end[c] - self._steal_start.get(c, end[c]) for c in end}}

    def published(self, stamp_ns: int) -> None:
        self._published[stamp_ns] = time.perf_counter()

    def answered(self, stamp_ns: int, sim_time_s: float) -> None:
        now = time.perf_counter()
        self.last_command_wall_s, self.last_command_sim_s = now, sim_time_s
        sent = self._published.pop(stamp_ns, None)
        if sent is not None:
            self.latencies_s.append(now - sent)

    def forget_before(self, stamp_ns: int) -> None:
        """States unanswered for 1 s are not measured (counted as missed commands)."""
        book, floor = self._published, stamp_ns - 1_000_000_000
        while book and (oldest := next(iter(book))) < floor:
            del book[oldest]

    def summary(self, mode: str, wall_s: float, ticks: int, period_s: float,
                missed_limit: float) -> dict[str, Any]:
        """The run's timing; ``kept_clock`` (real time): missed deadlines at most
        ``missed_limit`` of the ticks."""
        lat, waits = np.array(self.latencies_s), np.array(self.waits_s)
        periods = ticks - self.clock_start_tick
        rate = self.missed / periods if periods else None
        return {
            'mode': mode, 'wall_time_s': wall_s, 'ticks': ticks,
            'real_time_factor': ticks * period_s / wall_s if wall_s > 0 else None,
            'missed_deadlines': self.missed,
            'missed_deadline_rate': rate,
            'missed_limit': missed_limit,
            'kept_clock': None if mode != 'realtime' else rate is not None and
            rate <= missed_limit,
            'wall_clock_phase': None if self.clock_start_s is None else {
                'sim_s': periods * period_s,
                'wall_s': time.perf_counter() - self.clock_start_s},
            'headroom': None if self.headroom is None else {
                'cpu_per_tick_s': self.headroom.cpu_per_tick_s, 'margin': self.headroom.margin,
                'ticks': self.headroom.ticks, 'text': self.headroom.text()},
            'command_latency_s': ({'p50': float(np.percentile(lat, 50)),
                                   'p99': float(np.percentile(lat, 99)),
                                   'max': float(lat.max()), 'count': int(lat.size)}
                                  if lat.size else None),
            'lockstep_wait_s': ({'p50': float(np.percentile(waits, 50)),
                                 'p99': float(np.percentile(waits, 99))}
                                if waits.size else None),
            'late': None if mode != 'realtime' else self._stalls(period_s),
        }


def wait_for_command(spin: Spin, commands: SyncCommands | SlotCommands, stamp_ns: int,
                     timeout_s: float) -> tuple[bool, float]:
    """Spin until the command stamped ``stamp_ns`` is the newest; (it came, waited [s])."""
    start = time.perf_counter()
    deadline = start + timeout_s
    commands.discard_before(stamp_ns)
    while True:
        if commands.newest_stamp_ns() == stamp_ns:
            return True, time.perf_counter() - start
        now = time.perf_counter()
        if now > deadline:
            return False, now - start
        spin(deadline - now)


def simulated_clock_ns(stamp_ns: int) -> int:
    return stamp_ns


def monotonic_clock_ns(_stamp_ns: int) -> int:
    return time.monotonic_ns()


class Lockstep:
    """``clock_ns(stamp)``: the driver clock at a tick (or a command) of that stamp."""

    def __init__(self, config: BridgeConfig, commands, book: LatencyBook,
                 commander: str, clock_ns: Callable[[int], int] = simulated_clock_ns) -> None:
        """``commands``: a StampSync (the driver's Python intake) or SlotCommands."""
        self._cfg = config
        self._commands = commands_of(commands)
        self._book = book
        self._commander = commander
        self.clock_ns = clock_ns
        self._first = True

    def answer(self, spin: Spin, stamp_ns: int, safe: bool) -> Answer:
        return self.answer_for(self.due(spin, stamp_ns, safe))

    def due(self, spin: Spin, stamp_ns: int, safe: bool) -> Due:
        """Wait ``command_timeout_s`` (in safe mode ``safe_wait_s``; the first command
        ``peer_timeout_s``: controller and planner discover each other meanwhile, which the
        bridge cannot see and which can take seconds on a loaded machine)."""
        cfg = self._cfg
        timeout = cfg.safe_wait_s if safe else cfg.command_timeout_s
        if self._first:
            timeout, self._first = max(timeout, cfg.peer_timeout_s), False
        fresh, waited = wait_for_command(spin, self._commands, stamp_ns, timeout)
        self._book.waits_s.append(waited)
        return Due(1, self.clock_ns(stamp_ns), fresh, stamp_ns, waited)

    def answer_for(self, due: Due) -> Answer:
        """The command of a tick that waited (:meth:`due`): the one for its state, or
        None."""
        stamp_ns = due.stamp_ns
        return Answer(self._commands.newest() if due.fresh else None, due.now_ns,
                      f'lock-step: no command for stamp {stamp_ns} ns (t = {stamp_ns / 1e9:.3f} '
                      f's) within {due.waited_s:.3f} s; is {self._commander} running on this '
                      'ROS_DOMAIN_ID?')


class Realtime:
    clock_ns = staticmethod(monotonic_clock_ns)

    def __init__(self, config: BridgeConfig, commands, book: LatencyBook,
                 commander: str, period_s: float,
                 on_headroom: Callable[[Headroom], None] | None = None,
                 spin_until: SpinUntil | None = None) -> None:
        """``commands``: a StampSync (the driver's Python intake) or SlotCommands."""
        commands = self._commands = commands_of(commands)
        self.spin_until = spin_until
        self._book = book
        self.period_s = period_s
        self._warmup = Lockstep(config, commands, book, commander, monotonic_clock_ns)
        self._warmup_ticks = round(config.realtime_warmup_s / period_s)
        self._measure_from = self._warmup_ticks // 2 + 1     # the second half of the warm-up
        self._cpu_start = 0.0
        self._on_headroom = on_headroom
        self._ticks = 0
        self._deadline = 0.0

    def answer(self, spin: Spin, stamp_ns: int, safe: bool) -> Answer:
        """The command for the physics period after the state ``stamp_ns``: the newest there
        is at its deadline; ``periods`` > 1 when the loop came that many periods late."""
        return self.answer_for(self.due(spin, stamp_ns, safe))

    def due(self, spin: Spin, stamp_ns: int, safe: bool) -> Due:
        """Wait for the deadline of the period after the state ``stamp_ns``; the periods
        due then (each one whose deadline has passed), the missed ones booked."""
        self._ticks += 1
        if self._ticks <= self._warmup_ticks:
            return self._warm_up(spin, stamp_ns, safe)
        if self._ticks == self._warmup_ticks + 1:
            self._measured()
            self._book.start_clock(self._warmup_ticks)
            self._deadline = self._book.clock_start_s
        self._deadline += self.period_s
        now = self._wait_until(spin, self._deadline)
        # every period whose deadline has passed is due (one, unless the loop came late)
        periods = int((now - self._deadline) / self.period_s) + 1
        self._deadline += (periods - 1) * self.period_s
        fresh = self._commands.newest_stamp_ns() == stamp_ns
        if periods > 1 or not fresh:
            self._book.missed_at(periods - 1 + (0 if fresh else 1))
        return Due(periods, time.monotonic_ns(), fresh, stamp_ns)

    def answer_for(self, due: Due) -> Answer:
        """The command of a tick that waited (:meth:`due`): the newest (in the warm-up, the
        one for its state, or None)."""
        if due.warm:
            return self._warmup.answer_for(due)
        return Answer(self._commands.newest(), due.now_ns, 'no command yet', due.periods)

    def _warm_up(self, spin: Spin, stamp_ns: int, safe: bool) -> Due:
        """Lock-step, but never ahead of the wall clock: a composed controller answers at
        once, and the planner in its own process must not be left behind."""
        if self._ticks == 1:
            self._deadline = time.perf_counter()
        if self._ticks == self._measure_from:
            self._cpu_start = time.process_time()
        self._deadline += self.period_s
        due = self._warmup.due(spin, stamp_ns, safe)
        due.warm = True
        self._wait_until(spin, self._deadline)
        self._deadline = max(self._deadline, time.perf_counter() - self.period_s)
        return due

    def _measured(self) -> None:
        ticks = self._warmup_ticks - self._measure_from + 1
        if ticks < 1:
            return
        headroom = Headroom((time.process_time() - self._cpu_start) / ticks, self.period_s,
                            ticks)
        self._book.headroom = headroom
        if self._on_headroom is not None:
            self._on_headroom(headroom)

    def _wait_until(self, spin: Spin, deadline: float) -> float:
        """Process messages until the wall-clock deadline; returns the time then (later
        than the deadline when the loop came late). Even a late tick processes what has
        arrived (in a container the controller's callbacks run only here). With
        ``spin_until`` (biped_ros.executor.TakeExecutor) one sleep to the deadline; else a
        spin per message."""
        now = time.perf_counter()
        if now >= deadline:
            spin(0.0)
            return time.perf_counter()
        if self.spin_until is not None:
            self.spin_until(deadline)
            return time.perf_counter()
        while now < deadline:
            spin(max(0.0, deadline - now))
            now = time.perf_counter()
        return now
