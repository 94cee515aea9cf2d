"""``biped walk``: run a scenario and write report.json, a trace and figures."""
from __future__ import annotations

import argparse
import gc
import shlex
import shutil
import sys
import time
import zipfile
from pathlib import Path
from typing import Any


from biped_core.params import flatten
from biped_core.resources import default_config
from biped_sim.report import summarize
from biped_sim.runner import CoreLoop
from biped_sim.scenario import scenario_path, split_overrides
from biped_sim.trace import RunResult, load_run

from biped_cli.run.outcome import driver_outcome, exit_code, summary_line
from biped_cli.report.outputs import Outputs
from biped_cli.overrides import parse_overrides
from biped_cli.run.space import check_space
from biped_cli.robots import robot_scenario, robot_stack_config


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--mode', choices=('dds', 'core'), default='dds',
                        help='dds: three ROS 2 nodes over DDS (default); core: simulator, '
                        'planner and controller in one process, no ROS')
    parser.add_argument('--timing', choices=('lockstep', 'realtime'), default='lockstep',
                        help='dds mode: lockstep (deterministic) or realtime (wall clock)')
    parser.add_argument('--scenario', default='flat',
                        help='scenario name (config/scenarios/NAME.yaml) or a YAML path')
    parser.add_argument('--duration', type=float, default=None,
                        help='simulated seconds (overrides the scenario duration_s)')
    parser.add_argument('--robot', default=None, metavar='NAME|PATH',
                        help='the robot (config/robots/NAME.yaml or a robot file; '
                        'docs/robots.md); default the paper\'s, passive_foot_biped')
    parser.add_argument('--out', type=Path, default=None,
                        help='output directory (default bags/<scenario>_<mode>)')
    parser.add_argument('--set', dest='overrides', action='append', default=[],
                        metavar='KEY=VALUE', help='override a scenario or parameter value')
    parser.add_argument('--config', type=Path, default=None,
                        help='parameter file (default config/biped.yaml)')
    parser.add_argument('--compose', choices=('auto', 'none', 'control', 'all'),
                        default='auto',
                        help='dds mode: nodes in one process (biped_ros.container), still '
                        'over DDS topics: none = a process each, control = the bridge, the '
                        'estimator and the controller, all = and the planner; auto (default) '
                        '= all, measured best (docs/realtime.md)')
    parser.add_argument('--no-pinning', action='store_true',
                        help='dds mode: do not pin the nodes to CPUs (docs/realtime.md)')
    parser.add_argument('--no-realtime', action='store_true',
                        help='dds mode: normal scheduling instead of SCHED_FIFO')
    parser.add_argument('--keep-going', action='store_true',
                        help='dds mode: keep simulating after a fall, to the end of the '
                        'scenario (the bridge\'s stop_on_fall: false)')
    parser.add_argument('--no-space-check', action='store_true',
                        help='start even when the estimated outputs do not fit on the disk '
                        '(the recorder then stops when it is full)')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')
    parser.add_argument('--no-figures', action='store_true', help='skip the PNG figures')
    parser.add_argument('--no-bag', action='store_true',
                        help='dds mode: do not start the recorder (no bag)')
    parser.add_argument('--no-tf', action='store_true',
                        help='dds mode: do not start robot_tf (no /tf, /tf_static, '
                        '/viz/markers; docs/viewing.md)')
    parser.add_argument('--bridge-prefix', default=None, metavar='COMMAND',
                        help='dds mode, --compose none: start the simulator bridge under this '
                        'command, e.g. "ip netns exec robot" for a bridge on another host '
                        '(docs/hosts.md)')


def run(args: argparse.Namespace) -> int:
    overrides = parse_overrides(args.overrides)
    if args.duration is not None:
        overrides['duration_s'] = args.duration
    scenario_over, stack_over = split_overrides(overrides)
    robot = walk_robot(args)                 # checked before anything is written
    # the scenario and the parameters are the paper robot's: scaled to the robot's size
    scen_file = robot_scenario(robot, scenario_path(args.scenario), scenario_over)
    stack = robot_stack_config(robot, args.config or default_config(),
                               scen_file.parameter_overrides, stack_over)
    scenario = scen_file.scenario
    prefix = bridge_prefix(args)             # checked before anything is written too
    out = args.out or Path('bags') / f'{scenario.name}_{args.mode}'
    out.mkdir(parents=True, exist_ok=True)
    if args.mode == 'dds' and not args.no_space_check:
        check_space(out, scenario.duration_s, stack.sim.control_period_s, not args.no_bag,
                    0 if args.no_bag else stack.recorder.min_free_bytes)
    progress = Progress(scenario.duration_s, enabled=not args.no_progress)
    wall_start = time.perf_counter()
    if args.mode == 'dds':
        from biped_cli.report.warmup import Warmup
        from biped_cli.run.dds import run_dds
        warmup = Warmup(enabled=not args.no_figures)

        def on_progress(time_s: float) -> None:     # the walk is under way: warm the report
            warmup.start()
            progress.update(time_s)
        try:
            bridge = run_dds(stack, scenario, out, args.timing, on_progress,
                             pin_cpus=not args.no_pinning, record=not args.no_bag,
                             compose=composition(args.compose, args.timing),
                             realtime=not args.no_realtime, keep_going=args.keep_going,
                             bridge_prefix=prefix, tf=not args.no_tf, robot=robot,
                             on_note=lambda text: progress.note(f'biped walk: {text}'))
        finally:
            progress.close()
            warmup.join()
        return finish_dds(args, bridge, time.perf_counter() - wall_start, overrides, stack,
                          scenario, out, robot)
    loop = CoreLoop(robot.urdf, stack.sim, stack.walking, scenario,
                    estimator=stack.estimator_in_loop, robot=robot.config,
                    message_path=stack.core_message_path)
    freeze_heap()
    result = loop.run(on_progress=progress.update)
    wall = time.perf_counter() - wall_start
    progress.close()
    report: dict[str, Any] = {'mode': args.mode, **summarize(result), 'wall_time_s': wall,
                              'real_time_factor': result.sim_time_s / wall if wall > 0 else None}
    Outputs(report).attempt(str(out / 'trace.npz'), result.save, out / 'trace.npz', default=None)
    if result.fault is not None:
        print(f'biped walk: controller fault: {result.fault}', file=sys.stderr)
    return write_report(args, report, result, overrides, stack, out)


def walk_robot(args: argparse.Namespace):
    """The run's robot, read and checked (biped_cli.robots): the core runner's, or what
    biped walk writes into each node's parameters."""
    from biped_cli.robots import DEFAULT_ROBOT, load_robot
    return load_robot(args.robot or DEFAULT_ROBOT)


def bridge_prefix(args: argparse.Namespace) -> list[str] | None:
    """``--bridge-prefix`` as a command line, checked: the bridge must be a process of its
    own (``--compose none``) to be started elsewhere."""
    if args.bridge_prefix is None:
        return None
    from biped_core.errors import ConfigError
    prefix = shlex.split(args.bridge_prefix)
    if not prefix:
        raise ConfigError('--bridge-prefix is empty: give the command to start the bridge '
                          'under (e.g. "ip netns exec robot")')
    if args.mode != 'dds' or args.compose != 'none':
        raise ConfigError(f'--bridge-prefix needs --mode dds --compose none (the bridge a '
                          f'process of its own), got --mode {args.mode} --compose '
                          f'{args.compose}')
    if shutil.which(prefix[0]) is None:
        raise ConfigError(f'--bridge-prefix: {prefix[0]!r} is not a command on PATH')
    return prefix


def finish_dds(args: argparse.Namespace, bridge: dict[str, Any], wall: float,
               overrides: dict[str, Any], stack, scenario, out: Path, robot) -> int:
    """The report of a DDS run: the outcome from the driver's own result (outcome.py), the
    rest from the bag, or from the driver's trace when there is no bag."""
    timing = bridge.pop('timing')
    bag = bridge.pop('bag', None)
    failure = bridge.pop('recording_failure', None)
    report: dict[str, Any] = {'mode': args.mode, **bridge, 'timing_mode': args.timing,
                              'composed': composition(args.compose, args.timing),
                              'wall_time_s': timing['wall_time_s'],
                              'real_time_factor': timing['real_time_factor'],
                              'orchestration_wall_time_s': wall, 'timing': timing}
    if failure is not None:       # a full disk: the report from the bridge's own trace
        print(f'biped walk: recording failed: {failure}', file=sys.stderr)
        report['recording'] = {'failed': True, 'cause': failure}
    if bag is None:
        report.update(planner_steps(timing['nodes'], report['sim_time_s']))
        try:
            result = load_run(out / 'bridge_result.npz', scenario, report['sim_time_s'],
                              report['fell'], report['fall_time_s'])
        except (OSError, EOFError, ValueError, zipfile.BadZipFile) as exc:
            # not written, or cut short: a full disk (the bridge's log says which)
            report.setdefault('unwritten', {})[str(out / 'bridge_result.npz')] = \
                getattr(exc, 'strerror', None) or 'written incompletely (a full disk?)'
            result = None
        return write_report(args, report, result, overrides, stack, out)
    from biped_cli.report.report_cmd import write_bag_report
    report = write_bag_report(Path(bag), out, {**report, **context(overrides, stack)},
                              render_media=not args.no_figures, figures=not args.no_figures,
                              driver=driver_outcome(bridge), robot=robot)
    print(summary_line(report, out / 'report.json'))
    print(f'bag: {bag}\nhtml: {report["html"]}')
    return exit_code(report)


def planner_steps(nodes: dict[str, Any], sim_time_s: float) -> dict[str, Any]:
    """A run without a bag: its steps as the planner counted them (its statistics; the swing
    times are the bag's /planner/touchdown), or none if it wrote none."""
    count = (nodes.get('foot_placement_planner') or {}).get('touchdowns')
    if count is None:
        return {}
    return {'steps': count, 'strides': count // 2,
            'cadence_steps_per_s': count / sim_time_s if sim_time_s > 0 else None}


def composition(compose: str, timing: str) -> str:
    """``--compose auto``: every node of the control path in one process, in lock-step and
    in real time (the least CPU per tick, the fewest missed deadlines and the lowest
    latency of the compositions: docs/realtime.md)."""
    return 'all' if compose == 'auto' else compose


def freeze_heap() -> None:
    """Collect, then move every object alive now (modules, models, the preallocated trace)
    out of the garbage collector's generations, as the nodes do at start-up: the loop's
    collections then look at the per-tick objects only (``bench/ab_core.py`` measures such a
    change: the core runner of two revisions, alternating)."""
    gc.collect()
    gc.freeze()


def context(overrides: dict[str, Any], stack) -> dict[str, Any]:
    """What a report says about how the run was configured."""
    return {'overrides': overrides,
            'parameters': {'sim_bridge': flatten(stack.sim),
                           'wbos_controller': flatten(stack.controller),
                           'foot_placement_planner': flatten(stack.planner)}}


def write_report(args: argparse.Namespace, report: dict[str, Any], result: RunResult,
                 overrides: dict[str, Any], stack, out: Path) -> int:
    """A report without a bag (core mode, or --no-bag): figures, report.json, report.html;
    ``result`` None: the trace could not be written (a full disk): no figures."""
    from biped_cli.report.report_cmd import write_report_files
    report['bag'] = None
    report.update(context(overrides, stack))
    outputs = Outputs(report)
    images = []
    if not args.no_figures and result is not None:
        from biped_cli.report.figures import write_figures
        images = outputs.attempt('figures', write_figures, result, out, default=[])
    report['figures'] = [str(p) for p in images]
    report['html'] = str(out / 'report.html')
    write_report_files(outputs, out, images, None)
    print(summary_line(report, out / 'report.json'))
    print(f'html: {report["html"]}')
    return exit_code(report)


class Progress:
    """A tqdm bar in simulated seconds on stderr."""

    def __init__(self, total_s: float, enabled: bool) -> None:
        self._bar = None
        self._shown = 0
        if enabled:
            from tqdm import tqdm
            self._bar = tqdm(total=round(total_s), unit='sim s', file=sys.stderr,
                             dynamic_ncols=True)

    def update(self, time_s: float) -> None:
        whole = int(time_s)
        if self._bar is not None and whole > self._shown:
            self._bar.update(whole - self._shown)
            self._shown = whole

    def note(self, text: str) -> None:
        """A line for the user, above the bar."""
        if self._bar is not None:
            self._bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
