"""Benchmark: the paper's experiments (its section V) in the core runner, the figures the
paper reports next to ours.

Runs, each as ``biped walk --mode core`` would (scenario files of config/scenarios, default
parameters): the 300 s flat walk, the 300 s walk with sensing noise, the swing-height pair
(alpha = 0.2 and 0.3 m), the 4.2 N s push, and the unknown obstacle at 1.5, 2 and 3 cm
(sensor-noise seeds 0, 1 and 2).
Reports per run what the paper reports (fall, steps, CoM height band, mean swing time,
push recovered) plus the largest task-space condition number. Runs on ``--jobs`` processes.
Writes ``bench/results/paper.json``. Asserts nothing.

    .venv/bin/python bench/paper.py [--jobs 2]
"""
from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from pathlib import Path

from benchlib import machine, save

RUNS = [                             # (name, scenario, --set overrides)
    ('flat', 'flat', {}),
    ('noise', 'noise', {}),
    ('swing_0.2', 'swing_height', {}),
    ('swing_0.3', 'swing_height', {'swing.alpha_m': 0.3}),
    ('push', 'push', {}),
    ('terrain_1.5cm', 'terrain', {}),
    ('terrain_2cm', 'terrain', {'terrain.obstacle_height_m': 0.02}),
    ('terrain_3cm', 'terrain', {'terrain.obstacle_height_m': 0.03}),
]
# the obstacle runs are chaotic (a round-off change moves a single run): each height also on
# two more sensor-noise seeds, so the table reports a rate (docs/sweeps.md has 20 seeds)
SEEDS = [(f'{name}_seed{seed}', scenario, {**over, 'seed': seed})
         for name, scenario, over in RUNS if name.startswith('terrain') for seed in (1, 2)]
RUNS += SEEDS


def run(job: tuple[str, str, dict]) -> dict:
    from biped_cli.stack import load_stack_config
    from biped_core.resources import default_config, default_urdf
    from biped_sim.report import summarize
    from biped_sim.runner import CoreLoop
    from biped_sim.scenario import load_scenario, scenario_path, split_overrides
    name, scenario_name, overrides = job
    scenario_over, stack_over = split_overrides(overrides)
    scen = load_scenario(scenario_path(scenario_name), scenario_over)
    stack = load_stack_config(default_config(), {**scen.parameter_overrides, **stack_over})
    start = time.perf_counter()
    result = CoreLoop(default_urdf(), stack.sim, stack.walking, scen.scenario,
                      estimator=stack.estimator_in_loop).run()
    report = summarize(result)
    keep = ('scenario', 'sim_time_s', 'fell', 'fall_time_s', 'fault', 'steps', 'strides',
            'cadence_steps_per_s', 'swing_time_s', 'com_height_m', 'max_condition_number',
            'saturated_tick_fraction', 'pushes', 'estimator')
    command = ' '.join(['biped walk --mode core --scenario', scenario_name,
                        *(f'--set {k}={v}' for k, v in overrides.items())])
    return {'name': name, 'command': command, 'wall_time_s': time.perf_counter() - start,
            **{k: report[k] for k in keep}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--jobs', type=int, default=os.cpu_count() or 1)
    parser.add_argument('--out', type=Path, default=Path('bench/results/paper.json'))
    args = parser.parse_args()
    start = time.perf_counter()
    with multiprocessing.get_context('spawn').Pool(args.jobs) as pool:
        runs = []
        for result in pool.imap(run, RUNS):
            runs.append(result)
            band = result['com_height_m']['band']
            print(f"{result['name']:14s} fell={result['fell']} steps={result['steps']} "
                  f"band={band * 1e3 if band else float('nan'):.2f} mm swing mean="
                  f"{result['swing_time_s']['mean']} ({result['wall_time_s']:.0f} s)",
                  flush=True)
    out = {'machine': machine(), 'jobs': args.jobs,
           'wall_time_s': time.perf_counter() - start, 'runs': runs}
    save(args.out, out)
    print(f'-> {args.out}')


if __name__ == '__main__':
    main()
