"""Benchmark: levers on the CoM height band and on the walking push, each measured on both.

The flat walk's CoM band (the max minus the min of the true CoM height once settled) grows
from the simulator's true state to the estimate; its peaks are the dip at every touchdown
and the overshoot after it, which the z_CoM damping shrinks. A walking push that is not
recovered ends in the contact guard's fault when the tasks ask the stance foot for more
sideways force than friction holds, which the friction guard prevents. Each lever is a parameter
set (``biped walk --set`` keys); for each it measures, on the estimate, the band of the
flat walk and of the walk with the paper's sensor noise (``biped walk --mode core
--scenario flat|noise --set KEY=VALUE``), and the pushes of 8.4 N s while walking at
0.3 m/s forward (8 directions x both swings x 6 phases, seed 0: the cases of
``biped sweep push --vx 0.3 --seeds 1``) recovered as report.push_recovered defines it.
Writes ``bench/results/band_levers.json``. Asserts nothing.

    .venv/bin/python bench/band_levers.py [--duration S] [--jobs N] [--levers NAME ...]
        [--directions N] [--phases N]
"""
from __future__ import annotations

import argparse
import functools
import multiprocessing
import os
import sys
import time
from pathlib import Path

from benchlib import save

IMPULSE_NS = 8.4
WALK_VX_MPS = 0.3
KD = [80.0, 40.0, 40.0, 60.0, 60.0, 60.0]              # the default k_d
LEVERS = {                              # name (a --levers value): parameters
    'defaults': {},
    'kd_z_40': {'gains.kd': [40.0, *KD[1:]]},
    'kd_z_60': {'gains.kd': [60.0, *KD[1:]]},
    'kd_z_100': {'gains.kd': [100.0, *KD[1:]]},
    'friction_0.6': {'safety.max_friction_ratio': 0.6},
    'friction_0.8': {'safety.max_friction_ratio': 0.8},
    'no_friction_guard': {'safety.max_friction_ratio': 10.0},
    'kd_z_40_no_friction_guard': {'gains.kd': [40.0, *KD[1:]],
                                  'safety.max_friction_ratio': 10.0},
}
SWINGS = ('right', 'left')


@functools.lru_cache(maxsize=None)
def _plant(lever: str):
    from biped_cli.stack import load_stack_config
    from biped_core.resources import default_config, default_urdf
    from biped_sim.sweeps.trials import Plant
    stack = load_stack_config(default_config(), LEVERS[lever])
    return Plant(default_urdf(), stack.sim, stack.walking, stack.estimator_in_loop)


def _push_config():
    from biped_sim.sweeps.push import PushSweepConfig
    return PushSweepConfig(seeds=1, command_vx_mps=WALK_VX_MPS)


def reference(job: tuple[str, str]) -> dict:
    """The unpushed walk of one lever and swing: where its pushes land (run once, sent to
    every push of that lever and swing)."""
    from biped_sim.sweeps.push import push_reference
    lever, swing = job
    return {'kind': 'reference', 'lever': lever, 'swing': swing,
            'reference': push_reference(_plant(lever), _push_config(), 0, swing)}


def band(job: tuple[str, str, float]) -> dict:
    import numpy as np

    from biped_sim.runner import CoreLoop
    from biped_sim.scenario import load_scenario, scenario_path
    lever, scenario, duration = job
    plant = _plant(lever)
    scen = load_scenario(scenario_path(scenario), {'duration_s': duration}).scenario
    result = CoreLoop(plant.urdf_path, plant.sim, plant.walking, scen,
                      estimator=plant.estimator).run()
    arrays = result.trace.arrays()
    z = arrays['com_world'][arrays['time_s'] >= scen.settle_time_s, 2]
    return {'kind': 'band', 'lever': lever, 'scenario': scenario, 'duration_s': duration,
            'fell': result.fell, 'fault': result.fault, 'band_m': float(np.ptp(z)),
            'std_m': float(z.std())}


def push(job: tuple) -> dict:
    from biped_sim.sweeps.push import PushCase, run_push_trial
    lever, swing, direction, phase, ref = job
    trial = run_push_trial(_plant(lever), _push_config(), PushCase(direction, phase, 0, swing),
                           ref, IMPULSE_NS)
    outcome = ('recovered' if trial.recovered else 'fell' if trial.fell
               else 'fault' if trial.fault else 'not back to its gait')
    return {'kind': 'push', 'lever': lever, 'swing': swing, 'direction_deg': direction,
            'phase': phase, 'outcome': outcome}


def run(job: tuple) -> dict:
    return {'band': band, 'reference': reference, 'push': push}[job[0]](job[1:])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=300.0,
                        help='simulated seconds of each band walk')
    parser.add_argument('--jobs', type=int, default=os.cpu_count() or 1)
    parser.add_argument('--levers', nargs='+', choices=list(LEVERS), default=list(LEVERS),
                        metavar='NAME', help=f'of: {", ".join(LEVERS)}')
    parser.add_argument('--directions', type=int, default=8, help='push directions')
    parser.add_argument('--phases', type=int, default=6, help='push phases per swing')
    parser.add_argument('--out', type=Path, default=Path('bench/results/band_levers.json'))
    args = parser.parse_args()
    first = [('band', lever, scenario, args.duration)
             for lever in args.levers for scenario in ('flat', 'noise')]
    first += [('reference', lever, swing) for lever in args.levers for swing in SWINGS]
    pushes = args.directions * args.phases * len(SWINGS) * len(args.levers)
    total = len(first) + pushes
    start = time.perf_counter()
    results = []

    def progress(k: int) -> None:
        print(f'\r{k}/{total} runs ({time.perf_counter() - start:.0f} s)', end='',
              file=sys.stderr, flush=True)
    with multiprocessing.get_context('spawn').Pool(args.jobs) as pool:
        for r in pool.imap_unordered(run, first):
            results.append(r)
            progress(len(results))
        refs = {(r['lever'], r['swing']): r['reference'] for r in results
                if r['kind'] == 'reference'}
        jobs = [('push', lever, swing, 360.0 * d / args.directions, p / args.phases,
                 refs[lever, swing])
                for lever in args.levers for swing in SWINGS for d in range(args.directions)
                for p in range(args.phases)]
        for r in pool.imap_unordered(run, jobs):
            results.append(r)
            progress(len(results))
    print(file=sys.stderr)
    levers = []
    for lever in args.levers:
        overrides = LEVERS[lever]
        bands = {r['scenario']: r for r in results if r['kind'] == 'band' and r['lever'] == lever}
        pushes = [r for r in results if r['kind'] == 'push' and r['lever'] == lever]
        outcomes: dict[str, int] = {}
        for r in pushes:
            outcomes[r['outcome']] = outcomes.get(r['outcome'], 0) + 1
        levers.append({'lever': lever, 'overrides': overrides, 'bands': bands,
                       'pushes': len(pushes), 'outcomes': outcomes,
                       'failed': sorted((r['swing'], r['direction_deg'], r['phase'],
                                         r['outcome']) for r in pushes
                                        if r['outcome'] != 'recovered')})
        print(f"{lever}: band flat {bands['flat']['band_m'] * 1e3:.2f} mm, noise "
              f"{bands['noise']['band_m'] * 1e3:.2f} mm; pushes recovered "
              f"{outcomes.get('recovered', 0)}/{len(pushes)}", flush=True)
    save(args.out, {'impulse_Ns': IMPULSE_NS, 'walk_vx_mps': WALK_VX_MPS,
                    'duration_s': args.duration, 'directions': args.directions,
                    'phases': args.phases, 'wall_time_s': time.perf_counter() - start,
                    'levers': levers})
    print(f'-> {args.out}')


if __name__ == '__main__':
    main()
