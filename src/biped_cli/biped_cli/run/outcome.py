"""What a run showed, said once: its exit code and its one-line summary.

The outcome of a DDS run (fall, time walked, the CoM band, pushes) is the driver's own
result (the simulator bridge's trace of every tick), never what a recording happened to
keep: a recorder in real time may lose samples, and a report rebuilt from such a bag would
say "no fall" of a robot that fell. The bag adds what only it has (the planner's touchdowns,
that is the steps and swing times; the estimate's errors, the controller's internals) and
says whether it is complete; a run without a bag has the planner's own count of its steps,
and no swing times.

Exit codes of ``biped walk`` (the README's):
    0  walked (and, in real time, kept the clock; the recording, if any, is complete)
    1  fell, or the controller gave up (safe mode: for a passive-foot robot, a fall)
    2  an error: bad input (naming the key or value and what is allowed), a node that failed
    3  walked, but the recording is incomplete (the disk filled, or messages were lost) or
       an output could not be written (a full disk: ``report['unwritten']`` names them)
    4  walked, but did not keep real time: more than ``missed_limit`` of the deadlines missed
A run that fell exits 1 whatever else happened; a missed clock outranks an incomplete bag.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

WALKED, FELL, ERROR, RECORDING_INCOMPLETE, CLOCK_MISSED = 0, 1, 2, 3, 4

# report fields the driver's own trace gives for every tick (biped_sim.report.summarize of
# the bridge's result): they override what the bag rebuilds
DRIVER_KEYS = ('scenario', 'seed', 'sim_time_s', 'fell', 'fall_time_s', 'settle_time_s',
               'com_height_m', 'pushes', 'velocity_tracking')


def driver_outcome(driver: dict[str, Any]) -> dict[str, Any]:
    """The fields of the driver's result a report must take as they are."""
    return {k: driver[k] for k in DRIVER_KEYS if k in driver}


def clock_kept(report: dict[str, Any]) -> bool | None:
    """Real time: whether the run kept its clock (None: not a real-time run)."""
    return (report.get('timing') or {}).get('kept_clock')


def written(report: dict[str, Any]) -> bool:
    """Every output file of the run was written (no log, trace or report lost to the disk)."""
    return not report.get('unwritten')


def recording_complete(report: dict[str, Any]) -> bool | None:
    """Whether the bag holds everything that was published while it recorded (None: no
    bag, or no account of it)."""
    if (report.get('recording') or {}).get('failed'):
        return False
    recorder = report.get('recorder')
    return None if not recorder else bool(recorder.get('complete'))


def exit_code(report: dict[str, Any]) -> int:
    if report['fell'] or report.get('fault'):
        return FELL
    if clock_kept(report) is False:
        return CLOCK_MISSED
    if recording_complete(report) is False or not written(report):
        return RECORDING_INCOMPLETE
    return WALKED


def _statistics(swing: float | None, band: float | None, report: dict[str, Any]) -> str:
    said = ([] if swing is None else [f'mean swing {round(swing, 4)} s']) + \
        ([] if band is None else [f'CoM band {round(band * 1000, 2)} mm'])
    return ', '.join(said) or (f'no swing or CoM statistics (they start at '
                               f'{report.get("settle_time_s", 0.0):g} s)')


def _stalls(timing: dict) -> str:
    """What of the misses were the computer's stalls (a loop 3 or more periods late) and
    the hypervisor's steal time meanwhile (biped_ros.bridge_timing)."""
    late = timing.get('late')
    if not late or not late['stalls']:
        return ''
    missed = timing['missed_deadlines'] or 1
    steal = late.get('steal_s')
    steal = f', the VM\'s steal time {sum(steal.values()):.2f} s' if steal else ''
    return (f'; {late["stalls"]} stalls (longest {late["longest_ms"]:.0f} ms) missed '
            f'{late["stall_ticks_missed"] / missed * 100:.0f} % of them{steal}')


def summary_line(report: dict[str, Any], path: Path) -> str:
    """One line that says no more than the run showed."""
    band = report['com_height_m']['band']
    swing = (report['swing_time_s'] or {}).get('mean')
    if report['fell']:
        outcome = f'FELL at {report["fall_time_s"]:.3f} s'
    elif report.get('fault'):
        outcome = f'controller FAULT ({report["fault"]})'
    else:
        outcome = 'no fall'
    parts = [f'{report["scenario"]}: {outcome}, {report["sim_time_s"]:.1f} s sim in '
             f'{report["wall_time_s"]:.1f} s wall (x{report["real_time_factor"]:.1f}), '
             + (f'{report["steps"]} steps, ' if report['steps'] is not None else
                'steps not counted (no bag, no planner statistics), ')
             + _statistics(swing, band, report)]
    timing = report.get('timing') or {}
    kept = clock_kept(report)
    if kept is not None:
        rate = timing['missed_deadline_rate'] * 100
        latency = timing.get('command_latency_s') or {}
        p99 = f', latency p99 {latency["p99"] * 1e3:.2f} ms' if latency else ''
        parts.append(f'real time kept ({rate:.2f} % missed{p99})' if kept else
                     f'real time NOT kept: {rate:.1f} % of deadlines missed (limit '
                     f'{timing["missed_limit"] * 100:g} %){p99}{_stalls(timing)}')
    complete = recording_complete(report)
    recorder = report.get('recorder') or {}
    if complete is False:
        if (report.get('recording') or {}).get('failed'):
            parts.append('bag INCOMPLETE: the recording stopped (disk full)')
        else:
            where = ', '.join(f'{topic} {n}' for topic, n in
                              (recorder.get('lost_by_topic') or {}).items())
            parts.append(f'bag INCOMPLETE: {recorder.get("lost")} messages lost'
                         + (f' ({where})' if where else '')
                         + f', {recorder.get("missed_before_start")} before it started')
    elif complete:
        parts.append(f'bag complete ({recorder["received"]} messages)')
    if not written(report):
        lost = report['unwritten']
        why = sorted(set(lost.values()))
        parts.append(f'NOT written ({"; ".join(why)}): {", ".join(sorted(lost))}')
    return '; '.join(parts) + f' -> {path}'
