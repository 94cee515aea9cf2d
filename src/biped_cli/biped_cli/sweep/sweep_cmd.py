"""``biped sweep push|terrain|margins``: sweeps past the paper, on all cores or on a Ray
cluster (docs/sweeps.md, docs/margins.md).

Trials are independent simulations, so they run on an executor (biped_cli.sweep.executors: worker
processes, each building its own CoreLoop per trial, or Ray tasks) and are journaled as they
finish (OUT/<sweep>_trials.jsonl, ``--resume``). The push sweep advances every case's
bisection in rounds: each round runs the next trial of every unfinished case, so the workers
stay busy.
"""
from __future__ import annotations

import argparse
import os
import platform
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from biped_core.config import PlannerConfig
from biped_core.errors import ConfigError
from biped_core.resources import default_config
from biped_sim.sweeps.bisection import BisectionConfig
from biped_sim.sweeps.push import (PAPER_PUSH_NS, PUSH_TARGET_NS, DirectionEnvelope,
                                   PushCaseResult, SWINGS, PushSweepConfig, envelope)
from biped_sim.sweeps.terrain import (TERRAIN_TARGETS, TerrainRate, TerrainSweepConfig,
                                      TerrainTrial, terrain_rates)
from biped_sim.scenario import split_overrides
from biped_sim.sweeps.trials import Plant

from biped_cli.sweep.executors import EXECUTORS, make_executor
from biped_cli.overrides import parse_overrides
from biped_cli.robots import DEFAULT_ROBOT, load_robot, robot_stack_config
from biped_cli.sweep.journal import sweep_journal as journal
from biped_cli.sweep.sweep_margins import add_parser as add_margins_parser
from biped_cli.results import code_revision, write_result
from biped_cli.sweep.sweep_run import sweep_push, sweep_terrain

MAX_HEIGHT_BOUND_M = 0.2        # TerrainConfig.obstacle_height_m's upper bound
MAX_IMPULSE_NS = 100.0          # PushConfig.impulse_Ns's upper bound


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest='sweep', required=True)
    push = sub.add_parser('push', help='push-recovery envelope: robust impulse threshold per '
                          'direction (bisection over phases and seeds)')
    push.add_argument('--directions', type=int, default=8, help='evenly spaced, 0 = +x')
    push.add_argument('--phases', type=int, default=6, help='push phases of each swing')
    push.add_argument('--swings', choices=('both', 'right', 'left'), default='both',
                      help='which swings are pushed')
    push.add_argument('--vx', type=float, default=0.0,
                      help='walk forward at this velocity command while pushed [m/s]')
    push.add_argument('--seeds', type=int, default=2, help='sensor-noise realisations')
    push.add_argument('--max-impulse', type=float, default=40.0,
                      help='bisection upper bound [N s]')
    push.add_argument('--tolerance', type=float, default=0.1, help='bisection tolerance [N s]')
    push.add_argument('--checks', type=int, default=2,
                      help='monotonicity spot checks below each case threshold')
    push.add_argument('--noise-scale', type=float, default=1.0,
                      help='sensor noise, times the paper level (0 = none)')
    terrain = sub.add_parser('terrain', help='success rate on random unknown obstacles')
    terrain.add_argument('--heights', type=float, nargs='+',
                         default=[0.01, 0.02, 0.03, 0.04, 0.05],
                         help='obstacle height bounds [m]; heights are drawn in (0, bound]')
    terrain.add_argument('--seeds', type=int, default=20, help='obstacles per height bound')
    terrain.add_argument('--duration', type=float, default=20.0,
                         help='walking required after the obstacle rises [s]')
    margins = add_margins_parser(sub)
    for name, sweep in (('push', push), ('terrain', terrain), ('margins', margins)):
        sweep.add_argument('--jobs', type=int, default=os.cpu_count() or 1,
                           help='trials at once: worker processes, or the CPUs of the local '
                           'Ray instance (default: all cores)')
        sweep.add_argument('--executor', choices=EXECUTORS, default='local',
                           help='local: worker processes on this machine (default); ray: '
                           'Ray tasks (docs/sweeps.md)')
        sweep.add_argument('--address', default=None,
                           help='--executor ray: the cluster to join (e.g. ray://HOST:10001 '
                           'or auto); default: a local Ray instance for the run')
        sweep.add_argument('--retries', type=int, default=2,
                           help='runs of a trial whose worker died, after the first, before '
                           'it is reported failed')
        sweep.add_argument('--resume', action='store_true',
                           help='keep the trials in OUT/<sweep>_trials.jsonl (an interrupted '
                           'run of the same command) and run only the rest')
        sweep.add_argument('--out', type=Path, default=Path('bags') / f'sweep_{name}',
                           help=f'output directory (default bags/sweep_{name})')
        sweep.add_argument('--robot', default=None, metavar='NAME|PATH',
                           help='the robot (config/robots/NAME.yaml or a robot file; '
                           'docs/robots.md); default the paper\'s, passive_foot_biped')
        sweep.add_argument('--no-progress', action='store_true', help='no progress bar')
        sweep.add_argument('--set', dest='overrides', action='append', default=[],
                           metavar='KEY=VALUE', help='override a stack parameter for every '
                           'trial (the keys of biped params, as biped walk --set)')


def run(args: argparse.Namespace) -> int:
    executor(args)                       # the executor options checked before any work
    robot = load_robot(args.robot or DEFAULT_ROBOT)
    # the stack scaled to the robot (biped_cli.robots); the sweep's scenarios as given
    stack = robot_stack_config(robot, default_config(), {}, stack_overrides(args.overrides))
    plant = Plant(robot.urdf, stack.sim, stack.walking, stack.estimator_in_loop, robot.config,
                  robot.similarity, tuple(robot.scenario_overrides({}).items()),
                  stack.core_message_path)
    if args.sweep == 'push':
        return run_push(args, push_config(args, stack.planner), plant)
    if args.sweep == 'margins':
        from biped_cli.sweep.sweep_margins import run_margins
        _require(args.duration > 0.0, f'--duration must be > 0 s, got {args.duration}')
        return run_margins(args, plant, executor(args), machine(args), command(args))
    return run_terrain(args, terrain_config(args), plant)


def stack_overrides(pairs: list[str]) -> dict:
    """``--set`` pairs of stack parameters; a scenario key is an error (a sweep makes its
    own scenarios)."""
    scenario, stack = split_overrides(parse_overrides(pairs))
    _require(not scenario, f'biped sweep --set takes stack parameters (biped params), not '
             f'scenario keys: {", ".join(sorted(scenario))}')
    return stack


def command(args: argparse.Namespace) -> str:
    """The command line that reproduces this sweep (every option spelled out)."""
    skip = {'command', 'sweep', 'no_progress', 'out', 'jobs', 'executor', 'address', 'retries',
            'resume', 'overrides'}
    options = [f'--set {pair}' for pair in args.overrides]
    for name, value in vars(args).items():
        if name not in skip:
            if value is None:
                continue
            shown = ' '.join(str(v) for v in value) if isinstance(value, list) else value
            options.append(f'--{name.replace("_", "-")} {shown}')
    return f'biped sweep {args.sweep} ' + ' '.join(options)


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ConfigError(message)


def push_config(args: argparse.Namespace, planner: PlannerConfig) -> PushSweepConfig:
    for name in ('directions', 'phases', 'seeds'):
        value = getattr(args, name)
        _require(value >= 1, f'--{name} must be >= 1, got {value}')
    _require(0.0 < args.max_impulse <= MAX_IMPULSE_NS,
             f'--max-impulse must be in (0, {MAX_IMPULSE_NS}] N s, got {args.max_impulse}')
    _require(0.0 < args.tolerance < args.max_impulse,
             f'--tolerance must be in (0, --max-impulse), got {args.tolerance}')
    _require(args.checks >= 0, f'--checks must be >= 0, got {args.checks}')
    _require(0.0 <= args.noise_scale <= 10.0,
             f'--noise-scale must be in [0, 10], got {args.noise_scale}')
    limit = planner.velocity.max_forward_mps              # the stack's, as it will run
    _require(0.0 <= args.vx <= limit, f'--vx must be in [0, {limit}] m/s (velocity.'
             f'max_forward_mps), got {args.vx}')
    swings = SWINGS if args.swings == 'both' else (args.swings,)
    return PushSweepConfig(args.directions, args.phases, args.seeds, args.noise_scale,
                           BisectionConfig(args.max_impulse, args.tolerance, args.checks,
                                           target_Ns=PUSH_TARGET_NS),
                           swings=swings, command_vx_mps=args.vx)


def terrain_config(args: argparse.Namespace) -> TerrainSweepConfig:
    bad = [h for h in args.heights if not 0.0 < h <= MAX_HEIGHT_BOUND_M]
    _require(not bad, f'--heights must each be in (0, {MAX_HEIGHT_BOUND_M}] m, got {bad}')
    _require(args.seeds >= 1, f'--seeds must be >= 1, got {args.seeds}')
    _require(args.duration > 0.0, f'--duration must be > 0 s, got {args.duration}')
    return TerrainSweepConfig(tuple(sorted(set(args.heights))), args.seeds, args.duration)


# --- running -----------------------------------------------------------------------------

def executor(args: argparse.Namespace):
    return make_executor(args.executor, args.jobs, args.retries, args.address)


def machine(args: argparse.Namespace) -> dict[str, Any]:
    """Where the sweep ran (its wall time means little without it)."""
    import mujoco
    import numpy
    cpu = platform.processor()
    try:
        cpu = next((line.split(':', 1)[1].strip() for line in
                    Path('/proc/cpuinfo').read_text().splitlines()
                    if line.startswith('model name')), cpu)
    except OSError:
        pass
    return {'platform': platform.platform(), 'cpu': cpu, 'cpu_count': os.cpu_count(),
            'jobs': args.jobs, 'executor': args.executor, 'address': args.address,
            'load_average_at_start': list(os.getloadavg()),
            'python': platform.python_version(), 'numpy': numpy.__version__,
            'mujoco': mujoco.__version__}


# --- push --------------------------------------------------------------------------------

def run_push(args: argparse.Namespace, config: PushSweepConfig, plant: Plant) -> int:
    args.out.mkdir(parents=True, exist_ok=True)
    info = machine(args)
    start = time.perf_counter()
    with executor(args) as workers, journal(args, asdict(config)) as kept:
        references, results = sweep_push(plant, config, workers, kept, not args.no_progress)
    wall = time.perf_counter() - start
    directions = envelope(results)
    report = {
        'command': command(args),
        'config': asdict(config), 'paper_push_Ns': PAPER_PUSH_NS, 'target_Ns': PUSH_TARGET_NS,
        'all_targets_met': all(d.target_met for d in directions),
        'directions': [asdict(d) for d in directions],
        'references': [asdict(r) for r in references],
        'cases': [asdict(r) for r in results],
        'trials': sum(len(r.trials) for r in results),
        'failed_trials': sum(1 for r in results for t in r.trials
                             if t.fault and t.fault.startswith('not run')),
        'wall_time_s': wall, 'machine': info, 'revision': code_revision()}
    write_result(args.out / 'sweep_push.json', report)
    push_figure(directions, results, args.out / 'push_envelope.png')
    print(push_table(directions))
    print(f'{report["trials"]} trials in {wall:.0f} s wall on {args.jobs} jobs -> '
          f'{args.out / "sweep_push.json"}, {args.out / "push_envelope.png"}')
    return 0


def push_table(directions: list[DirectionEnvelope]) -> str:
    rows = ['direction [deg] | robust threshold [N s] | worst swing, phase | worst seed | '
            f'>= {PUSH_TARGET_NS:.1f} N s']
    for d in directions:
        bound = ' (upper bound)' if d.censored else ''
        flag = '' if d.monotone else ' (non-monotone)'
        rows.append(f'{d.direction_deg:15.1f} | {d.robust_threshold_Ns:22.2f} | '
                    f'{d.worst_swing:>11s}, {d.worst_phase:4.2f} | {d.worst_seed:10d} | '
                    f'{"yes" if d.target_met else "no"}{bound}{flag}')
    return '\n'.join(rows)


def push_figure(directions: list[DirectionEnvelope], results: list[PushCaseResult],
                path: Path) -> None:
    """Polar plot: 0 deg (+x, forward) up, 90 deg (+y, left) to the left, as seen from
    above; the robust threshold per direction, every case's threshold as dots."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np
    fig = plt.figure(figsize=(6.5, 6.5))
    ax = fig.add_subplot(projection='polar')
    ax.set_theta_zero_location('N')
    theta = np.radians([d.direction_deg for d in directions] + [directions[0].direction_deg])
    robust = [d.robust_threshold_Ns for d in directions] + [directions[0].robust_threshold_Ns]
    circle = np.linspace(0.0, 2.0 * np.pi, 200)
    ax.plot(circle, np.full_like(circle, PUSH_TARGET_NS), 'g--', lw=1.2,
            label=f'target {PUSH_TARGET_NS:.1f} N s')
    ax.plot(circle, np.full_like(circle, PAPER_PUSH_NS), ':', color='0.3', lw=1.2,
            label=f'paper {PAPER_PUSH_NS:.1f} N s')
    ax.scatter(np.radians([r.case.direction_deg for r in results]),
               [r.threshold_Ns for r in results], s=10, color='C0', alpha=0.4,
               label='cases (swing x phase x seed)')
    ax.plot(theta, robust, 'o-', color='C3', lw=2, label='robust threshold')
    ax.set_ylim(0.0, 1.1 * max([PUSH_TARGET_NS] + [r.threshold_Ns for r in results]))
    ax.set_title('Push-recovery envelope [N s]\n(0 deg = +x forward, 90 deg = +y left)')
    ax.legend(loc='lower left', bbox_to_anchor=(-0.1, -0.15), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# --- terrain -----------------------------------------------------------------------------

def run_terrain(args: argparse.Namespace, config: TerrainSweepConfig, plant: Plant) -> int:
    args.out.mkdir(parents=True, exist_ok=True)
    info = machine(args)
    start = time.perf_counter()
    with executor(args) as workers, journal(args, asdict(config)) as kept:
        trials = sweep_terrain(plant, config, workers, kept, not args.no_progress)
    wall = time.perf_counter() - start
    rates = terrain_rates(trials)
    report = {
        'command': command(args),
        'config': asdict(config), 'targets': [list(t) for t in TERRAIN_TARGETS],
        'all_targets_met': all(r.target_met for r in rates if r.target_met is not None),
        'rates': [asdict(r) for r in rates], 'trials': [asdict(t) for t in trials],
        'wall_time_s': wall, 'machine': info, 'revision': code_revision()}
    write_result(args.out / 'sweep_terrain.json', report)
    terrain_figure(rates, trials, config, args.out / 'terrain_success.png')
    print(terrain_table(rates))
    print(f'{len(trials)} trials in {wall:.0f} s wall on {args.jobs} jobs -> '
          f'{args.out / "sweep_terrain.json"}, {args.out / "terrain_success.png"}')
    return 0


def terrain_table(rates: list[TerrainRate]) -> str:
    rows = ['height bound [m] | successes | rate | target met   | '
            'right steps on the box | failures by cause']
    rows += [f'{r.height_bound_m:16.3f} | {r.successes:4d} / {r.trials:<3d} | {r.rate:4.0%} | '
             f'{_target(r):12s} | '
             f'{r.box_step_fraction:22.0%} | '
             + ('; '.join(f'{n} x {c}' for c, n in r.causes.items()) or '-') for r in rates]
    return '\n'.join(rows)


def _target(rate: TerrainRate) -> str:
    if rate.target_rate is None:
        return '-'
    return f'{"yes" if rate.target_met else "no"} (>= {rate.target_rate:.0%})'


def terrain_figure(rates: list[TerrainRate], trials: list[TerrainTrial],
                   config: TerrainSweepConfig, path: Path) -> None:
    """Left: success rate per height bound and its target (TERRAIN_TARGETS); right: every
    trial's drawn height against the time it walked after the box rose."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, (ax, ax_trials) = plt.subplots(1, 2, figsize=(11, 4))
    labels = [f'{r.height_bound_m * 100:.1f}' for r in rates]
    ax.bar(labels, [100 * r.rate for r in rates], color='C0')
    for i, r in enumerate(rates):
        ax.text(i, 100 * r.rate + 1, f'{r.successes}/{r.trials}', ha='center', fontsize=9)
    for i, r in enumerate(rates):
        if r.target_rate is not None:
            ax.plot([i - 0.4, i + 0.4], [100 * r.target_rate] * 2, 'g--',
                    label='target' if i == 0 else None)
    ax.set_ylim(0, 110)
    ax.set_xlabel('obstacle height bound [cm] (heights uniform in (0, bound])')
    ax.set_ylabel('success [%]')
    ax.set_title('Unknown obstacle: no fall after it rises')
    ax.legend(loc='lower left')
    for success, color, label in ((True, 'C2', 'success'), (False, 'C3', 'fall / fault')):
        picked = [t for t in trials if t.success is success]
        ax_trials.scatter([100 * t.obstacle.height_m for t in picked],
                          [t.walked_s for t in picked], s=14, color=color, label=label)
    ax_trials.axhline(config.duration_s, color='0.5', lw=0.8)
    ax_trials.set_ylim(0, 1.05 * config.duration_s)
    ax_trials.set_xlabel('drawn obstacle height [cm]')
    ax_trials.set_ylabel('walked after the box rose [s]')
    ax_trials.set_title('Every trial')
    ax_trials.legend(loc='lower left')
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
