"""``biped walk --mode dds``: the nodes over DDS, as separate processes or composed.

Writes the resolved parameters to ``OUT/params.yaml`` (one section per node, the same file
``ros2 run ... --ros-args --params-file`` takes), starts sim_bridge, state_estimator,
wbos_controller and foot_placement_planner (four processes, or a ``container`` with
``compose``) on
``ROS_DOMAIN_ID`` (discovery kept on this host unless ``ROS_AUTOMATIC_DISCOVERY_RANGE``
says otherwise), and, unless told not to, the recorder first (bag ``OUT/bag``; the bridge
waits for it as a fourth /joint_states subscriber). Each node sets its own real-time
scheduling and CPUs from the params file (biped_ros.realtime). Follows the bridge's
progress, then stops the others, the recorder last (so it has everything): SIGINT, then
SIGTERM, then SIGKILL. Logs go to ``OUT/<process>.log``.
"""
from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable

import yaml

from biped_core.errors import BipedError
from biped_core.params import flatten
from biped_core.resources import fastdds_profile
from biped_ros.node_config import (FAILURE_PREFIX, HEADROOM_PREFIX, PROGRESS_PREFIX,
                                   RECORDING_FAILED, RESULT_PREFIX)
from biped_ros.node_specs import NODES as SPECS, start_entries
from biped_sim.scenario import ScenarioConfig

from biped_cli.robots import Robot, load_robot
from biped_cli.run.cost import cost_figures
from biped_cli.run.lifecycle import MANAGED, drive
from biped_cli.run.lifetime import die_with_parent
from biped_cli.run.run_logs import RunLogs
from biped_cli.run.space import recorder_reserve
from biped_cli.stack import StackConfig

NODES = ('recorder', 'robot_tf', 'state_estimator', 'wbos_controller',
         'foot_placement_planner', 'sim_bridge')
CONTROL_NODES = ('sim_bridge', 'state_estimator', 'wbos_controller', 'foot_placement_planner')
BAG_DIR = 'bag'
# which nodes share the container process (biped_ros.container), by --compose
COMPOSITIONS = {'none': (), 'control': ('state_estimator', 'wbos_controller', 'sim_bridge'),
                'all': ('state_estimator', 'wbos_controller', 'foot_placement_planner',
                        'sim_bridge')}


def processes(compose: str, record: bool, tf: bool = True) -> list[list[str]]:
    """The processes of a run as ``biped_ros`` module arguments, started in this order (the
    recorder first, then robot_tf unless ``tf`` is false; the bridge, alone or in the
    container, last: it waits for the others)."""
    together = COMPOSITIONS[compose]
    skip = {*(() if record else ('recorder',)), *(() if tf else ('robot_tf',))}
    alone = [[n] for n in NODES if n not in together and n not in skip]
    return alone + ([['container', '--nodes', *together]] if together else [])


def placement(compose: str, pin: bool) -> dict[str, str]:
    """``realtime.cpus`` of each node (docs/realtime.md): the control path (the bridge and
    the estimator and the controller: whatever process they are in) on a CPU of its own,
    the planner and the recorder on the others; composed ``all``, the planner with the
    control path. With one CPU, or ``pin`` false, anywhere."""
    cpus = sorted(os.sched_getaffinity(0))
    if not pin or len(cpus) < 2:
        return {}
    own, rest = str(cpus[-1]), ','.join(str(c) for c in cpus[:-1])
    if compose == 'none':
        return {'state_estimator': own, 'wbos_controller': own,
                'foot_placement_planner': rest, 'sim_bridge': rest, 'recorder': rest,
                'robot_tf': rest}
    return {**{n: own for n in COMPOSITIONS[compose]},
            **{n: rest for n in NODES if n not in COMPOSITIONS[compose]}}


def command_token() -> str:
    """A fresh token of the commander (safety.command_token): a letter first, since rcl's
    parameter file parser reads a hex string such as 1539394222620e97 as a number (a double),
    which the string parameter then refuses."""
    return 'k' + secrets.token_hex(8)


def params_tree(stack: StackConfig, scenario: ScenarioConfig, timing_mode: str,
                result_path: Path, bag: Path | None, cpus: dict[str, str] | None = None,
                realtime: bool = True, token: str | None = None,
                autostart: bool = True, lockstep_streams: str = 'reliable',
                robot: Robot | None = None) -> dict[str, Any]:
    """The params file of a run: one section per node (``ros2 run ... --params-file``).
    ``token``: the run's command token (the bridge obeys only the controller that carries
    it: another stack's or a spoofer's commands are rejected); None: a fresh one.
    ``autostart`` false: the managed nodes wait for their lifecycle transitions.
    ``lockstep_streams``: the streams' reliability in lock-step (topics.stream_qos).
    ``robot``: the robot (biped_cli.robots; default the paper's): its URDF for every node
    (``robot_description_path``), its names in the ``robot.`` section of each node that reads
    them (node_specs)."""
    token = command_token() if token is None else token
    stats = {name: {'stats_path': str(result_path.parent / f'{name}_stats.json'),
                    'realtime.enabled': realtime, 'realtime.cpus': (cpus or {}).get(name, '')}
             for name in CONTROL_NODES}
    for name in MANAGED:                  # biped walk drives their transitions
        stats[name]['autostart'] = autostart

    def model_error() -> dict[str, Any]:     # a fresh copy per node: YAML aliases are not
        return {f'model_error.{k}': v       # allowed in a ROS params file
                for k, v in flatten(scenario.model_error).items()}
    robot = robot or load_robot()
    tree = {
        '/**': {'ros__parameters': {'timing_mode': timing_mode,
                                    'lockstep_streams': lockstep_streams,
                                    'robot_description_path': str(robot.urdf)}},
        'sim_bridge': {'ros__parameters': {
            **flatten(stack.sim), **flatten(stack.bridge), **flatten(stack.driver_safety),
            'result_path': str(result_path), **stats['sim_bridge'],
            'command_token': token,
            # the bridge waits for the nodes of the control path by name, and the recorder
            'start_after': start_entries(MANAGED, stack.recorder.topics if bag is not None
                                         else None),
            **{f'scenario.{k}': v for k, v in flatten(scenario).items()}}},
        'state_estimator': {'ros__parameters': {**flatten(stack.estimator),
                                                **flatten(stack.estimator_node), **model_error(),
                                                **stats['state_estimator']}},
        'wbos_controller': {'ros__parameters': {**flatten(stack.controller),
                                                **flatten(stack.controller_node), **model_error(),
                                                'command_token': token,
                                                **stats['wbos_controller']}},
        'foot_placement_planner': {'ros__parameters': {**flatten(stack.planner),
                                                       **flatten(stack.planner_node),
                                                       **model_error(),
                                                       **stats['foot_placement_planner']}},
    }
    for name, path in stack.message_paths.items():     # each node its own (node_specs)
        tree[name]['ros__parameters'].update(flatten(path))
    # the viewers' transforms: normal scheduling, beside the recorder (docs/viewing.md)
    tree['robot_tf'] = {'ros__parameters': {
        **flatten(stack.robot_tf), 'realtime.enabled': False,
        'realtime.cpus': (cpus or {}).get('robot_tf', '')}}
    if bag is not None:
        tree['recorder'] = {'ros__parameters': {
            **flatten(stack.recorder), 'bag_path': str(bag), 'use_sim_time': True,
            # normal scheduling, below every SCHED_FIFO node: a busy recorder must neither
            # delay the control path nor push the real-time tasks past the kernel's RT
            # throttling budget (docs/realtime.md)
            'realtime.enabled': False, 'realtime.cpus': (cpus or {}).get('recorder', '')}}
    for name in robot_readers():                       # the robot's names, each reader
        if name in tree:
            tree[name]['ros__parameters'].update(robot_params(robot))
    return tree


def robot_readers() -> list[str]:
    """The nodes that read the ``robot.`` section (node_specs)."""
    from biped_core.robot import RobotConfig
    return [n for n, spec in SPECS.items()
            if any(s.config is RobotConfig for s in spec.sections)]


def robot_params(robot: Robot) -> dict[str, Any]:
    """A robot's ``robot.`` section (an empty list is written ``[]``: a node reads it as
    empty, biped_ros.params)."""
    return {f'robot.{k}': v for k, v in flatten(robot.config).items()}


PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def node_env() -> dict[str, str]:
    """The nodes' environment: this one, with the stack's Fast DDS profile
    (config/fastdds.xml) where the middleware is Fast DDS and no profile is set."""
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('PYTHONUNBUFFERED', '1')
    fast_dds = env.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') == 'rmw_fastrtps_cpp'
    if fast_dds and not any(env.get(name) for name in PROFILE_VARIABLES):
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(fastdds_profile())
    return env


def run_dds(stack: StackConfig, scenario: ScenarioConfig, out: Path, timing_mode: str,
            on_progress, pin_cpus: bool = True, record: bool = True, compose: str = 'none',
            realtime: bool = True, keep_going: bool = False,
            bridge_prefix: list[str] | None = None,
            on_note: Callable[[str], None] | None = None, tf: bool = True,
            robot: Robot | None = None) -> dict[str, Any]:
    """Run the scenario over DDS; returns the bridge's result (report fields + timing) and,
    when recording, ``bag``: the bag directory. ``bridge_prefix``: the command the bridge's
    process is started under (another host: e.g. ``ip netns exec robot``, docs/hosts.md);
    it must run the same Python with this workspace and see ``out``. ``on_note(text)``:
    what the driver says the user must hear during the run (the real-time headroom).
    ``tf`` false: no robot_tf (no /tf, /tf_static, /viz/markers). ``robot``: the robot of
    every node (biped_cli.robots; default the paper's)."""
    result_path = out / 'bridge_result.json'
    result_path.unlink(missing_ok=True)
    for old in out.glob('*_stats.json'):
        old.unlink()
    bag = out / BAG_DIR if record else None
    if bag is not None and bag.exists():
        shutil.rmtree(bag)
    params = out / 'params.yaml'
    # SCHED_FIFO in real time only. Lock-step runs flat out and never sleeps: a FIFO node
    # starves whatever shares its CPU at its priority or below (the recorder lost samples;
    # the container's own middleware threads stopped matching new subscribers) and meets
    # the kernel's RT throttling. Real time sleeps every tick (docs/realtime.md).
    scheduling = realtime and timing_mode == 'realtime'
    # the whole control path in one process: its in-process delivery cannot lose a sample,
    # so lock-step needs no reliability between the nodes (topics.stream_qos)
    streams = 'best_effort' if compose == 'all' else 'reliable'
    tree = params_tree(stack, scenario, timing_mode, result_path, bag,
                       placement(compose, pin_cpus), scheduling, autostart=False,
                       lockstep_streams=streams, robot=robot)
    if keep_going:
        tree['sim_bridge']['ros__parameters']['stop_on_fall'] = False
    if record:                  # a full disk stops the recording with room for the trace
        recorder = tree['recorder']['ros__parameters']
        recorder['min_free_bytes'] = recorder_reserve(
            scenario.duration_s, stack.sim.control_period_s, stack.recorder.min_free_bytes)
    params.write_text(yaml.safe_dump(tree, sort_keys=False))
    env = node_env()
    from biped_cli.run.domain import claim_domain
    claim = claim_domain(env, 'biped walk ' + ' '.join(sys.argv[2:]))
    if claim.note:
        print(f'biped walk: {claim.note}', file=sys.stderr, flush=True)
    domain = claim.domain
    env['ROS_DOMAIN_ID'] = str(domain)
    commands = processes(compose, record, tf)
    names = [c[0] for c in commands]
    driver = names[-1]
    procs: dict[str, subprocess.Popen] = {}
    logs = RunLogs(out)
    result: dict[str, Any] | None = None
    try:
        for name, *args in commands:
            log = logs.open(name)
            prefix = (bridge_prefix or []) if name == 'sim_bridge' else []
            procs[name] = subprocess.Popen(
                [*prefix, sys.executable, '-m', f'biped_ros.{name}', *args, '--ros-args',
                 *claim.ros_args(), '--params-file', str(params)],
                env=env, stdout=subprocess.PIPE if name == driver else log,
                stderr=subprocess.STDOUT, text=True, preexec_fn=die_with_parent)

        def exited() -> str:
            return next((f'{n} exited with code {p.returncode}; see {out / (n + ".log")}'
                         for n, p in procs.items() if p.poll() is not None), '')
        # the probe listened while they started: no other stack (an exit is drive's to say)
        claim.confirm(given_up=lambda: bool(exited()))
        bridge = procs[driver]
        try:
            drive(domain, MANAGED, out, exited=exited)
        except BipedError as exc:
            stack_dumps(procs)
            if bridge.poll() is not None and bridge.stdout is not None:
                tail = bridge.stdout.read()          # the driver's output is piped: keep it
                logs.write(driver, tail)
                raise BipedError(f'{exc}\n{tail[-2000:]}') from None
            raise
        assert bridge.stdout is not None
        for line in bridge.stdout:
            if line.startswith(RESULT_PREFIX):          # its result, whatever the disk
                result = json.loads(line[len(RESULT_PREFIX):])
                continue
            logs.write(driver, line)
            if line.startswith(PROGRESS_PREFIX):
                on_progress(float(line.split()[1]))
            elif line.startswith(HEADROOM_PREFIX) and on_note is not None:
                on_note(line[len(HEADROOM_PREFIX):].strip())
            for name in (n for n in procs if n != driver):
                if procs[name].poll() is not None:
                    raise BipedError(f'{name} exited with code {procs[name].returncode} '
                                     f'during the run; see {out / (name + ".log")}')
        code = bridge.wait()
        if code != 0 or result is None:
            raise BipedError(f'{driver} exited with code {code} and '
                             f'{"its result" if result is not None else "no result"}; see '
                             f'{out / (driver + ".log")}\n{log_tail(out / (driver + ".log"))}')
    finally:
        recorder = procs.pop('recorder', None)
        stop_all(procs)
        if recorder is not None:           # last, so it has everything the others sent
            stop_all({'recorder': recorder}, grace_s=30.0)
        logs.close()
        claim.release()
    if logs.unwritten:
        result['unwritten'] = logs.unwritten
    result['timing']['nodes'] = node_stats(out)
    result['timing']['processes'] = names
    result['timing']['cost'] = cost_figures(result['timing']['nodes'], result['timing']['ticks'])
    if bag is not None:
        if recorder.returncode == RECORDING_FAILED:         # a full disk: the run went on
            result['recording_failure'] = recording_failure(out, bag)
        elif recorder.returncode != 0 or not (bag / 'metadata.yaml').is_file():
            raise BipedError(f'recorder exited with code {recorder.returncode} without closing '
                             f'{bag}; see {out / "recorder.log"} (recover the bag with '
                             f'`biped bag reindex {bag}`)')
        else:
            result['bag'] = str(bag)
    return result


def log_tail(path: Path, chars: int = 2000) -> str:
    try:
        return path.read_text(errors='replace')[-chars:]
    except OSError:
        return ''


def recording_failure(out: Path, bag: Path) -> str:
    """What the recorder said when it stopped (its log's line), or what is known without it
    (the log sits on the same full disk)."""
    try:
        for line in (out / 'recorder.log').read_text().splitlines():
            if line.startswith(FAILURE_PREFIX):
                return line[len(FAILURE_PREFIX):]
    except OSError:
        pass
    return (f'the recorder stopped early ({shutil.disk_usage(bag.parent).free} bytes free '
            f'under {bag.parent}); recover what it wrote with `biped bag reindex {bag}`')


def node_stats(out: Path) -> dict[str, Any]:
    """What each node wrote about its loop at exit (compute time p50/p99, ticks)."""
    stats = {}
    for name in CONTROL_NODES:
        path = out / f'{name}_stats.json'
        try:
            stats[name] = json.loads(path.read_text())
        except (OSError, ValueError):      # not written, or cut short by a full disk
            continue
    return stats


def stack_dumps(procs: dict[str, subprocess.Popen], wait_s: float = 1.0) -> None:
    """Ask every node process still running for its Python stacks (SIGUSR1: faulthandler,
    biped_ros.node_tools), so the logs of a start that failed show where each one was."""
    alive = [p for p in procs.values() if p.poll() is None]
    for p in alive:
        p.send_signal(signal.SIGUSR1)
    if alive:
        time.sleep(wait_s)


def stop_all(procs: dict[str, subprocess.Popen], grace_s: float = 5.0) -> None:
    """SIGINT, wait, then SIGTERM, wait, then SIGKILL: nothing is left running."""
    for sig, wait_s in ((signal.SIGINT, grace_s), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
        alive = [p for p in procs.values() if p.poll() is None]
        if not alive:
            return
        for p in alive:
            p.send_signal(sig)
        deadline = time.monotonic() + wait_s
        for p in alive:
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
