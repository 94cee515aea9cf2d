"""Benchmark: each shipped robot with the same stack (docs/robots.md): the paper's robot and
ODRI's Bolt, side by side.

Per robot, on the estimate with the paper's sensor noise (scenario ``noise``, its values
scaled to the robot, biped_cli.robots): a core-runner walk of ``--duration`` s (steps,
cadence, mean swing, CoM band), the paper's push with the paper's velocity change (4.2 N s
on 29.1 kg: 0.144 m/s; the same change on the robot's mass) from ``--directions``
directions while walking, and a lock-step DDS walk of ``--dds-duration`` s with the
recorder (its real-time factor and the control process's CPU per tick, report.json's
``timing.cost``). Writes ``bench/results/robots.json``. Asserts nothing.

    .venv/bin/python bench/robots.py [--duration 60] [--dds-duration 20]
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchlib import machine, save
from biped_cli.robots import load_robot, robot_scenario, robot_stack_config
from biped_core.model import RobotModel
from biped_core.resources import default_config
from biped_sim.report import summarize
from biped_sim.runner import CoreLoop
from biped_sim.scenario import scenario_path

ROBOTS = ('passive_foot_biped', 'bolt')
PAPER_PUSH_NS, PAPER_MASS_KG = 4.2, 29.1


def core_walk(name: str, scenario: str, overrides: dict) -> dict:
    robot = load_robot(name)
    scen = robot_scenario(robot, scenario_path(scenario), overrides)
    stack = robot_stack_config(robot, default_config(), scen.parameter_overrides, {})
    loop = CoreLoop(robot.urdf, stack.sim, stack.walking, scen.scenario,
                    estimator=stack.estimator_in_loop, robot=robot.config)
    start = time.perf_counter()
    result = loop.run()
    return {**summarize(result), 'wall_s': time.perf_counter() - start}


def dds_walk(name: str, duration_s: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run([sys.executable, '-m', 'biped_cli.main', 'walk', '--robot', name,
                               '--scenario', 'noise', '--duration', f'{duration_s:g}',
                               '--out', tmp, '--no-figures', '--no-progress'],
                              capture_output=True, text=True, timeout=1800)
        summary = proc.stdout.strip().splitlines()[:1]
        report = json.loads((Path(tmp) / 'report.json').read_text()) \
            if (Path(tmp) / 'report.json').is_file() else {}
    cost = (report.get('timing') or {}).get('cost') or {}
    return {'exit_code': proc.returncode, 'summary': summary[0] if summary else proc.stderr[-300:],
            'fell': report.get('fell'), 'steps': report.get('steps'),
            'real_time_factor': report.get('real_time_factor'),
            'control_cpu_per_tick_us': cost.get('control_cpu_per_tick_us_sum'),
            'kernel_median_us': cost.get('kernel_median_us_sum'), 'cost_ratio': cost.get('ratio')}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=60.0)
    parser.add_argument('--dds-duration', type=float, default=20.0)
    parser.add_argument('--directions', type=float, nargs='+', default=[0.0, 90.0, 180.0, 270.0])
    parser.add_argument('--out', type=Path, default=Path('bench/results/robots.json'))
    args = parser.parse_args()
    robots = {}
    for name in ROBOTS:
        robot = load_robot(name)
        mass = RobotModel(robot.urdf, robot=robot.config).total_mass_kg
        impulse = PAPER_PUSH_NS * mass / PAPER_MASS_KG
        walk = core_walk(name, 'noise', {'duration_s': args.duration})
        print(f'{name}: {walk["steps"]} steps in {walk["sim_time_s"]:.0f} s, fell '
              f'{walk["fell"]}, fault {walk["fault"]}', flush=True)
        pushes = []
        for direction in args.directions:
            run = core_walk(name, 'push', {'duration_s': 30.0, 'noise.enabled': True,
                                           'push.impulse_Ns': impulse,
                                           'push.direction_deg': direction})
            pushes.append({'direction_deg': direction, 'recovered': not run['fell']
                           and run['fault'] is None, 'fault': run['fault']})
            print(f'  push {impulse:.3f} N s at {direction:g} deg: '
                  f'{"recovered" if pushes[-1]["recovered"] else "NOT recovered"}', flush=True)
        dds = dds_walk(name, args.dds_duration)
        print(f'  dds: {dds["summary"]}', flush=True)
        robots[name] = {'mass_kg': mass, 'com_height_m': robot.similarity.length * 0.9
                        if robot.similarity else 0.9, 'walk': walk,
                        'push_Ns': impulse, 'pushes': pushes, 'dds_lockstep': dds}
    save(args.out, {'machine': machine(), 'duration_s': args.duration,
                    'dds_duration_s': args.dds_duration, 'robots': robots})
    print(f'-> {args.out}')


if __name__ == '__main__':
    main()
