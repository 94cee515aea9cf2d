"""Benchmark: velocity commands (/cmd_vel) tracked on the estimate with the paper's sensor noise.

Runs the walk_velocity scenario (config/scenarios/walk_velocity.yaml: forward 0.3 and
0.5 m/s, sideways +0.3 and -0.3 m/s, backward 0.2 m/s, stop) in the core runner, as
``biped walk --mode core --scenario walk_velocity --set seed=S`` does, for each seed, and
reports report.json's ``velocity_tracking``: the steady error of each command step (the
norm of the mean velocity error once settled, heading frame) and the heading at the end.
Writes ``bench/results/velocity.json``. Asserts nothing.

    .venv/bin/python bench/velocity.py [--seeds 0 1 2] [--duration S]
"""
from __future__ import annotations

import argparse
import math
import multiprocessing
import os
import time
from pathlib import Path

from benchlib import machine, save

SCENARIO = 'walk_velocity'


def run(job: tuple[int, float | None]) -> dict:
    from biped_cli.stack import load_stack_config
    from biped_core.quaternion import yaw_of_xyzw
    from biped_core.resources import default_config, default_urdf
    from biped_sim.report import summarize
    from biped_sim.runner import CoreLoop
    from biped_sim.scenario import load_scenario, scenario_path
    seed, duration = job
    over = {'seed': seed, **({} if duration is None else {'duration_s': duration})}
    scen = load_scenario(scenario_path(SCENARIO), over)
    stack = load_stack_config(default_config(), scen.parameter_overrides)
    start = time.perf_counter()
    result = CoreLoop(default_urdf(), stack.sim, stack.walking, scen.scenario,
                      estimator=stack.estimator_in_loop).run()
    report = summarize(result)
    yaw = math.degrees(yaw_of_xyzw(result.trace.arrays()['base_quat_xyzw'][-1]))
    return {'seed': seed, 'command': f'biped walk --mode core --scenario {SCENARIO} --set '
            f'seed={seed}', 'wall_time_s': time.perf_counter() - start,
            'sim_time_s': report['sim_time_s'], 'fell': report['fell'], 'fault': report['fault'],
            'final_yaw_deg': yaw, 'velocity_tracking': report['velocity_tracking']}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, nargs='+', default=[0, 1, 2])
    parser.add_argument('--duration', type=float, default=None,
                        help='simulated seconds (default: the scenario\'s)')
    parser.add_argument('--jobs', type=int, default=os.cpu_count() or 1)
    parser.add_argument('--out', type=Path, default=Path('bench/results/velocity.json'))
    args = parser.parse_args()
    start = time.perf_counter()
    runs = []
    with multiprocessing.get_context('spawn').Pool(args.jobs) as pool:
        for r in pool.imap(run, [(s, args.duration) for s in args.seeds]):
            runs.append(r)
            steps = r['velocity_tracking']['steps']
            errors = ', '.join('-' if s['error_mps'] is None else f"{s['error_mps']:.3f}"
                               for s in steps)
            print(f"seed {r['seed']}: walked {r['sim_time_s']:.0f} s, fault {r['fault']}, "
                  f"step errors [m/s] {errors} ({r['wall_time_s']:.0f} s)", flush=True)
    save(args.out, {'machine': machine(), 'scenario': SCENARIO,
                    'wall_time_s': time.perf_counter() - start, 'runs': runs})
    print(f'-> {args.out}')


if __name__ == '__main__':
    main()
