"""Benchmark: the stack over DDS in wall-clock time and in lock-step, with the recorder.

Runs ``biped walk --mode dds`` as a user would, every topic recorded:
  - ``--runs`` realtime walks of ``--duration`` s at 1 kHz in the first composition of
    ``--compositions`` (``auto``: every node of the control path in one process), one in
    each other (``none``: a process each): fall, missed deadlines, state-to-command latency
    p50/p99, the plant's simulated time against the wall clock, messages lost, and the
    control processes' CPU per tick against the kernels' medians of the same run;
  - the control-rate search: a realtime walk of ``--rate-duration`` s at each of ``--rates``
    Hz (``auto`` composition); the highest rate with no fall and at most 1 % missed;
  - lock-step walks of ``--lockstep-duration`` s in each composition: real-time factor and
    round trip, messages lost.
Writes ``bench/results/realtime.json``. Asserts nothing.

    .venv/bin/python bench/realtime.py [--runs 5] [--duration 60] [--rates 1000 1250 1500 2000]
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

from benchlib import machine, save
from dds import walk

MISSED_BAR = 0.01


def figures(report: dict[str, Any]) -> dict[str, Any]:
    timing, rec = report['timing'], report.get('recorder') or {}
    latency = timing.get('command_latency_s') or {}
    cost = timing.get('cost') or {}
    phase = timing.get('wall_clock_phase') or {}
    late = timing.get('late') or {}
    steal = late.get('steal_s')
    return {'composed': report.get('composed'), 'sim_time_s': report['sim_time_s'],
            'fell': report['fell'], 'real_time_factor': timing['real_time_factor'],
            'missed_deadline_rate': timing['missed_deadline_rate'],
            'kept_clock': timing.get('kept_clock'),
            'latency_p50_ms': latency.get('p50', float('nan')) * 1e3,
            'latency_p99_ms': latency.get('p99', float('nan')) * 1e3,
            'latency_max_ms': latency.get('max', float('nan')) * 1e3,
            'wall_clock_phase_sim_s': phase.get('sim_s'),
            'wall_clock_phase_wall_s': phase.get('wall_s'),
            'headroom': (timing.get('headroom') or {}).get('margin'),
            'missed_deadlines': timing.get('missed_deadlines'),
            'stalls': late.get('stalls'), 'stall_ticks_missed': late.get('stall_ticks_missed'),
            'longest_late_ms': late.get('longest_ms'),
            'steal_s': None if steal is None else sum(steal.values()),
            'control_cpu_per_tick_us': cost.get('control_cpu_per_tick_us_sum'),
            'control_cpu_by_process_us': cost.get('control_cpu_per_tick_us'),
            'kernel_median_us': cost.get('kernel_median_us'),
            'kernel_median_us_sum': cost.get('kernel_median_us_sum'),
            'cost_ratio': cost.get('ratio'),
            'received': rec.get('received'), 'lost': rec.get('lost'),
            'complete': rec.get('complete'),
            'start_failures': report.get('start_failures', [])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=5)
    parser.add_argument('--duration', type=float, default=60.0)
    parser.add_argument('--compositions', nargs='+', default=['auto', 'none'])
    parser.add_argument('--rates', type=float, nargs='+', default=[1000, 1250, 1500, 2000])
    parser.add_argument('--rate-duration', type=float, default=20.0)
    parser.add_argument('--lockstep-duration', type=float, default=60.0)
    parser.add_argument('--out', type=Path, default=Path('bench/results/realtime.json'))
    args = parser.parse_args()
    result: dict[str, Any] = {'machine': machine(), 'realtime': {}, 'lockstep': {}, 'rates': []}
    with tempfile.TemporaryDirectory() as tmp:
        for compose in args.compositions:
            runs = []
            for i in range(args.runs if compose == args.compositions[0] else 1):
                out = Path(tmp) / f'rt_{compose}_{i}'
                runs.append(figures(walk(args.duration, 'realtime', out, 71, '--bag',
                                         '--compose', compose)))
                r = runs[-1]
                print(f"realtime {compose} run {i + 1}: fell={r['fell']} missed "
                      f"{r['missed_deadline_rate'] * 100:.2f} % latency p50/p99 "
                      f"{r['latency_p50_ms']:.2f}/{r['latency_p99_ms']:.2f} ms lost {r['lost']}"
                      f" cost {r['control_cpu_per_tick_us']:.0f} us/tick = "
                      f"{r['cost_ratio']:.2f} x kernels", flush=True)
            result['realtime'][compose] = runs
        for rate in args.rates:
            out = Path(tmp) / f'rate_{rate:.0f}'
            r = figures(walk(args.rate_duration, 'realtime', out, 72, '--bag',
                             '--set', f'control_period_s={1.0 / rate}',
                             '--set', f'imu.rate_hz={float(rate)}'))   # a sample a tick
            r['rate_hz'] = rate
            result['rates'].append(r)
            print(f"{rate:.0f} Hz: fell={r['fell']} missed {r['missed_deadline_rate'] * 100:.2f} %",
                  flush=True)
        for compose in args.compositions:
            out = Path(tmp) / f'lock_{compose}'
            r = figures(walk(args.lockstep_duration, 'lockstep', out, 73, '--bag',
                             '--compose', compose))
            result['lockstep'][compose] = r
            print(f"lock-step {compose}: {r['real_time_factor']:.2f}x, round trip p50 "
                  f"{r['latency_p50_ms']:.2f} ms, lost {r['lost']}", flush=True)
    result['highest_rate_hz'] = None        # the highest of an unbroken run from the lowest
    for r in sorted(result['rates'], key=lambda r: r['rate_hz']):
        if r['fell'] or r['missed_deadline_rate'] > MISSED_BAR:
            break
        result['highest_rate_hz'] = r['rate_hz']
    save(args.out, result)
    print(f"highest control rate with <= {MISSED_BAR:.0%} missed and no fall: "
          f"{result['highest_rate_hz']} Hz -> {args.out}")


if __name__ == '__main__':
    main()
