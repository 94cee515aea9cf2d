"""Benchmark: real-time factor of the core closed loop (simulator + planner + controller).

Runs the flat scenario ``--repeats`` times for ``--duration`` simulated seconds and prints the
median and best real-time factor and per-component tick times, with machine information
and, per run, the share of CPU time the hypervisor stole (this VM's speed varies about 2x
from minute to minute; the bare MuJoCo step time, ``physics_step``, shows the phase too).
Writes ``bench/results/core_rtf.json``. Not a test: it asserts nothing.

    .venv/bin/python bench/core_rtf.py [--duration 30] [--repeats 3]
"""
from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from benchlib import machine, save
from biped_cli.stack import StackConfig, load_stack_config
from biped_cli.run.walk import freeze_heap
from biped_core.params import build
from biped_core.resources import default_config, default_urdf
from biped_sim.runner import CoreLoop
from biped_sim.scenario import ScenarioConfig


def cpu_ticks() -> tuple[int, int]:
    """(steal, total) jiffies of all CPUs from /proc/stat: steal is the time the hypervisor
    ran something else while this VM wanted the CPU. (0, 0) where unavailable."""
    try:
        fields = [int(x) for x in Path('/proc/stat').read_text().split('\n', 1)[0].split()[1:]]
    except (OSError, ValueError):
        return 0, 0
    return (fields[7] if len(fields) > 7 else 0), sum(fields[:8])


def steal_fraction(before: tuple[int, int], after: tuple[int, int]) -> float | None:
    total = after[1] - before[1]
    return (after[0] - before[0]) / total if total > 0 else None


COMPONENTS = ('observe', 'cycle', 'physics_step')


def timed(record: list[float], call):
    """``call`` with its wall time appended to ``record`` [s]."""
    clock = time.perf_counter

    def wrapper(*args, **kwargs):
        start = clock()
        out = call(*args, **kwargs)
        record.append(clock() - start)
        return out
    return wrapper


def component_times(stack: StackConfig, duration_s: float) -> dict[str, float]:
    """Median and p99 time of each component inside the core runner's loop [us]: the
    sensing (``observe``), the compiled cycle (estimator, planner and controller paths:
    biped_sim.paths_cycle) and the physics step with its trace (``physics_step``), each
    method wrapped by a timer."""
    loop = CoreLoop(default_urdf(), stack.sim, stack.walking,
                    build(ScenarioConfig, {'duration_s': duration_s}))
    samples: dict[str, list[float]] = {name: [] for name in COMPONENTS}
    sim, cycle = loop.sim, loop.paths
    sim.sense = timed(samples['observe'], sim.sense)
    cycle.cycle = timed(samples['cycle'], cycle.cycle)
    sim.act = timed(samples['physics_step'], sim.act)
    loop.run()
    out: dict[str, float] = {}
    for name, values in samples.items():
        us = np.array(values) * 1e6
        out[f'{name}_median_us'] = float(np.median(us))
        out[f'{name}_p99_us'] = float(np.percentile(us, 99))
    return out


def tick_against_kernels(stack: StackConfig, duration_s: float) -> dict[str, float]:
    """The core runner's tick (sensing + estimator + stack + physics, trace on: from one
    physics step to the next) against its kernels alone, medians [us]: the MuJoCo step
    (its Python call), the WBOS tick and the estimator update (each path's own timer of its
    kernel, as the nodes report them); the planner's update is reported beside them, not in
    their sum (the bar's kernels)."""
    loop = CoreLoop(default_urdf(), stack.sim, stack.walking,
                    build(ScenarioConfig, {'duration_s': duration_s}))
    kernels: dict[str, list[float]] = {'mujoco_step': [], 'wbos_tick': [],
                                       'estimator_update': []}
    starts: list[float] = []
    plant, cycle = loop.sim.plant, loop.paths
    step = plant.step

    def timed_step(*args, **kwargs) -> None:      # MuJoCo's steps, as the period times them
        starts.append(time.perf_counter())
        step(*args, **kwargs)
        kernels['mujoco_step'].append(plant.step_seconds)
    plant.step = timed_step
    run_cycle = cycle.cycle

    def timed_cycle(*args):
        cause = run_cycle(*args)
        kernels['wbos_tick'].append(cycle.controller_kernel_s)
        kernels['estimator_update'].append(cycle.estimator_kernel_s)
        return cause
    cycle.cycle = timed_cycle
    freeze_heap()
    loop.run()
    out = {f'{k}_median_us': float(np.median(v) * 1e6) for k, v in kernels.items()}
    out['kernels_median_us'] = sum(out.values())
    out['tick_median_us'] = float(np.median(np.diff(starts)) * 1e6)
    out['tick_over_kernels'] = out['tick_median_us'] / out['kernels_median_us']
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=30.0)
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--out', type=Path, default=Path('bench/results/core_rtf.json'))
    args = parser.parse_args()
    stack = load_stack_config(default_config())
    rtfs: list[float] = []
    steals: list[float | None] = []
    for _ in range(args.repeats):
        scenario = build(ScenarioConfig, {'duration_s': args.duration})
        loop = CoreLoop(default_urdf(), stack.sim, stack.walking, scenario)
        freeze_heap()                      # as `biped walk --mode core` does
        ticks = cpu_ticks()
        start, cpu_start = time.perf_counter(), time.process_time()
        result = loop.run()
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
        rtfs.append(result.sim_time_s / wall)
        steal = steal_fraction(ticks, cpu_ticks())
        steals.append(steal)
        print(f'  run {len(rtfs)}: {rtfs[-1]:.2f}x real time ({wall:.1f} s wall, process CPU '
              f'{cpu / wall * 100:.0f} % of it, VM steal '
              f'{"n/a" if steal is None else f"{steal * 100:.1f} %"})', flush=True)
    result = {'machine': machine(), 'duration_s': args.duration, 'repeats': args.repeats,
              'real_time_factor': {'median': statistics.median(rtfs), 'best': max(rtfs),
                                   'worst': min(rtfs), 'all': rtfs},
              'vm_steal_fraction': steals,
              'components': component_times(stack, min(args.duration, 10.0)),
              'tick_against_kernels': tick_against_kernels(stack, min(args.duration, 10.0))}
    save(args.out, result)
    m = result['machine']
    print(f"machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}")
    rtf = result['real_time_factor']
    print(f"core closed loop real-time factor over {args.repeats} x {args.duration:.0f} s: "
          f"median {rtf['median']:.2f}x, best {rtf['best']:.2f}x, worst {rtf['worst']:.2f}x")
    for name in COMPONENTS:
        c = result['components']
        print(f"  {name:13s} median {c[name + '_median_us']:7.1f} us   "
              f"p99 {c[name + '_p99_us']:7.1f} us")
    k = result['tick_against_kernels']
    print(f"tick (median) {k['tick_median_us']:.0f} us against its kernels "
          f"{k['kernels_median_us']:.0f} us (MuJoCo {k['mujoco_step_median_us']:.0f}, WBOS "
          f"{k['wbos_tick_median_us']:.0f}, estimator {k['estimator_update_median_us']:.0f}): "
          f"{k['tick_over_kernels']:.2f}x")
    print(f'-> {args.out}')


if __name__ == '__main__':
    main()
