"""Faults over DDS: a killed controller, planner or estimator, a second commander, an
estimate marked invalid. Each test
starts the nodes as separate processes on its own ROS_DOMAIN_ID and kills them for real."""
from __future__ import annotations

import itertools
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip('rclpy', reason='ROS 2 Python (rclpy) is not installed')

import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from biped_bag.reader import Bag  # noqa: E402
from biped_cli.run.dds import params_tree  # noqa: E402
from biped_cli.stack import load_stack_config  # noqa: E402
from biped_core.params import build  # noqa: E402
from biped_core.resources import default_config  # noqa: E402
from biped_sim.scenario import ScenarioConfig  # noqa: E402
from conftest import wait_for_progress  # noqa: E402

_domains = itertools.count(40 + os.getpid() % 15)   # 0-101: see docs/ros.md, Discovery


class Stack:
    """The nodes of one run, started one by one so a test can kill and restart them."""

    def __init__(self, tmp: Path, timing: str, duration_s: float, record: bool = False,
                 nodes: dict[str, dict] | None = None, autostart: bool = True,
                 **bridge) -> None:
        self.tmp, self.domain = tmp, next(_domains)
        self.result = tmp / 'bridge_result.json'
        self.bag = tmp / 'bag' if record else None
        tree = params_tree(load_stack_config(default_config()),
                           build(ScenarioConfig, {'duration_s': duration_s}), timing,
                           self.result, self.bag, realtime=timing == 'realtime',
                           autostart=autostart)
        tree['sim_bridge']['ros__parameters'].update(bridge)
        for name, params in (nodes or {}).items():
            tree[name]['ros__parameters'].update(params)
        self.params = tmp / 'params.yaml'
        self.params.write_text(yaml.safe_dump(tree))
        self.env = {**os.environ, 'ROS_DOMAIN_ID': str(self.domain),
                    'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'PYTHONUNBUFFERED': '1'}
        self.procs: dict[str, subprocess.Popen] = {}

    def start(self, name: str) -> subprocess.Popen:
        log = open(self.tmp / f'{name}.log', 'a')
        self.procs[name] = subprocess.Popen(
            [sys.executable, '-m', f'biped_ros.{name}', '--ros-args', '--params-file',
             str(self.params)], env=self.env, stdout=log, stderr=subprocess.STDOUT)
        return self.procs[name]

    def log(self, name: str) -> str:
        return (self.tmp / f'{name}.log').read_text()

    def wait_for_log(self, name: str, text: str, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while text not in self.log(name):
            assert time.monotonic() < deadline, f'{name} never logged {text!r}:\n{self.log(name)}'
            time.sleep(0.05)

    def bridge_result(self, timeout_s: float = 120) -> dict:
        code = self.procs['sim_bridge'].wait(timeout=timeout_s)
        assert code == 0, self.log('sim_bridge')
        return json.loads(self.result.read_text())

    def stop(self) -> None:
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in self.procs.values():
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def start_all(stack: Stack) -> None:
    names = ['state_estimator', 'wbos_controller', 'foot_placement_planner', 'sim_bridge']
    for name in (['recorder'] if stack.bag is not None else []) + names:
        stack.start(name)


def test_killed_controller_in_realtime_bridge_goes_safe_within_50_ms_and_resumes(tmp_path):
    stack = Stack(tmp_path, 'realtime', 25.0, stop_on_fall=False)
    start_all(stack)
    try:
        stack.wait_for_log('sim_bridge', 'biped-progress 3.000', timeout_s=90)
        stack.procs['wbos_controller'].send_signal(signal.SIGKILL)
        stack.wait_for_log('sim_bridge', 'safe mode (joint damping)', timeout_s=10)
        stack.start('wbos_controller')                    # a restart resumes commanding
        result = stack.bridge_result()
    finally:
        stack.stop()
    events = result['safety']['events']
    entered = [e for e in events if e['entered']]
    assert entered and 'no valid command' in entered[0]['cause']
    # what the robot lived through: at most 50 ms of its (simulated) time unattended. On the
    # wall clock this is 30-35 ms, except when the bridge's own loop stalls as the dead
    # process's DDS endpoints go (seen once: 2.3 s, physics paused with it; README, Safety)
    assert entered[0]['sim_ms_since_last_command'] <= 50.0, entered[0]
    # after the restart, valid commands took the bridge out of safe mode (a loaded machine may
    # trip the 20 ms watchdog again later: each entry is reported, each is left again)
    assert any(not e['entered'] and e['time_s'] > entered[0]['time_s'] for e in events), events
    assert 'ERROR' in stack.log('sim_bridge') or 'safe mode' in stack.log('sim_bridge')


def test_killed_controller_in_lockstep_times_out_clearly_and_continues_safe(tmp_path):
    stack = Stack(tmp_path, 'lockstep', 6.0, record=True, command_timeout_s=0.5)
    start_all(stack)
    try:
        stack.wait_for_log('sim_bridge', 'biped-progress 2.000', timeout_s=90)
        stack.procs['wbos_controller'].send_signal(signal.SIGKILL)
        result = stack.bridge_result()
    finally:
        stack.stop()
    entered = [e for e in result['safety']['events'] if e['entered']]
    assert entered and 'lock-step: no command for stamp' in entered[0]['cause']
    assert 'wbos_controller running' in entered[0]['cause']
    assert result['sim_time_s'] > 2.0            # it kept simulating, in safe mode, to a fall
    bag = Bag(stack.bag)                          # the recorder closed a readable bag
    assert bag.counts['/joint_states'] > 2000


def test_killed_planner_makes_the_controller_report_and_go_safe(tmp_path):
    stack = Stack(tmp_path, 'realtime', 12.0, stop_on_fall=False)
    start_all(stack)
    try:
        stack.wait_for_log('sim_bridge', 'biped-progress 3.000', timeout_s=90)
        stack.procs['foot_placement_planner'].send_signal(signal.SIGKILL)
        stack.wait_for_log('wbos_controller', 'planner silent', timeout_s=10)
        result = stack.bridge_result()
    finally:
        stack.stop()
    assert 'safe mode (joint damping)' in stack.log('wbos_controller')
    # the controller kept commanding (damping) after the planner died at t = 3 s
    stats = json.loads((tmp_path / 'wbos_controller_stats.json').read_text())
    assert stats['ticks'] > 4000 and stats['faults'] >= 1, stats
    assert result['sim_time_s'] == 12.0


def test_an_invalid_estimate_makes_the_controller_go_safe_with_error_diagnostics(tmp_path):
    """An IMU reading out of its range (the estimator told the gyro reads 0.1 rad/s at
    most): the estimator publishes /odom marked invalid and an ERROR naming the field, and
    the controller commands its safe state instead of acting on it."""
    stack = Stack(tmp_path, 'lockstep', 4.0, record=True,
                  nodes={'state_estimator': {'imu.gyro_range_radps': 0.1}})
    start_all(stack)
    try:
        result = stack.bridge_result()
    finally:
        stack.stop()
    assert 'estimate invalid' in stack.log('state_estimator')
    assert 'imu.angular_velocity' in stack.log('state_estimator')
    assert 'state estimate is marked invalid' in stack.log('wbos_controller')
    assert 'safe mode (joint damping)' in stack.log('wbos_controller')
    bag = Bag(stack.bag)
    from biped_wire.cdr import read_odometry
    assert not all(read_odometry(m.data).valid for m in bag.messages(['/odom']))
    errors = [m for m in bag.messages(['/diagnostics']) if b'state_estimator' in m.data
              and b'estimate invalid' in m.data]
    assert errors
    # commands kept coming (the safe damping) for every tick the bridge simulated
    assert bag.counts['/joint_commands'] == bag.counts['/joint_states']
    assert result['sim_time_s'] > 0.2


def test_killed_estimator_in_realtime_bridge_goes_safe(tmp_path):
    """No /odom, no state for the controller: its commands stop and the driver's watchdog
    commands the safe state."""
    stack = Stack(tmp_path, 'realtime', 8.0, stop_on_fall=False)
    start_all(stack)
    try:
        stack.wait_for_log('sim_bridge', 'biped-progress 3.000', timeout_s=90)
        stack.procs['state_estimator'].send_signal(signal.SIGKILL)
        stack.wait_for_log('sim_bridge', 'safe mode (joint damping)', timeout_s=10)
        result = stack.bridge_result()
    finally:
        stack.stop()
    entered = [e for e in result['safety']['events'] if e['entered']]
    assert entered and 'no valid command' in entered[0]['cause']
    assert entered[0]['sim_ms_since_last_command'] <= 50.0, entered[0]


def test_second_publisher_on_joint_commands_is_rejected_and_reported(tmp_path):
    stack = Stack(tmp_path, 'lockstep', 5.0)
    start_all(stack)
    context = Context()
    rclpy.init(context=context, domain_id=stack.domain)
    node = rclpy.create_node('intruder', context=context, enable_rosout=False)
    pub = node.create_publisher(JointState, '/joint_commands', 10)
    try:
        stack.wait_for_log('sim_bridge', 'biped-progress 1.000', timeout_s=90)
        names = ['l_hip_roll', 'l_hip_pitch', 'l_knee', 'r_hip_roll', 'r_hip_pitch', 'r_knee']
        while stack.procs['sim_bridge'].poll() is None:
            msg = JointState(name=names, effort=[50.0] * 6)
            msg.header.frame_id = 'intruder'
            pub.publish(msg)
            time.sleep(0.01)
        result = stack.bridge_result()
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
        stack.stop()
    safety = result['safety']
    assert safety['rejected_commands'].get('intruder', 0) > 10
    assert 'intruder' in safety['foreign_publishers']
    assert not result['fell']                         # its commands never reached the robot
    assert "rejected /joint_commands from 'intruder'" in stack.log('sim_bridge')


def test_a_spoofer_with_the_controllers_name_is_never_obeyed(tmp_path):
    """A node that answers every state first, naming itself wbos_controller in frame_id,
    with 50 N m on every joint: none of its commands is applied (they lack the run's command
    token), the robot keeps walking, an ERROR names the node."""
    stack = Stack(tmp_path, 'lockstep', 5.0)
    start_all(stack)
    context = Context()
    rclpy.init(context=context, domain_id=stack.domain)
    node = rclpy.create_node('spoofer', context=context, enable_rosout=False)
    pub = node.create_publisher(JointState, '/joint_commands', 10)
    names = ['l_hip_roll', 'l_hip_pitch', 'l_knee', 'r_hip_roll', 'r_hip_pitch', 'r_knee']

    def answer(state: JointState) -> None:
        msg = JointState(name=names, effort=[50.0] * 6)
        msg.header.stamp = state.header.stamp
        msg.header.frame_id = 'wbos_controller'
        pub.publish(msg)
    node.create_subscription(JointState, '/joint_states', answer, 100)
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        while stack.procs['sim_bridge'].poll() is None:
            executor.spin_once(timeout_sec=0.01)
        result = stack.bridge_result()
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
        stack.stop()
    safety = result['safety']
    assert safety['rejected_commands'].get('wbos_controller', 0) > 100, safety
    assert not result['fell'] and result['sim_time_s'] == 5.0
    assert "second publisher on /joint_commands: node 'spoofer'" in stack.log('sim_bridge')


def test_runtime_parameter_changes_are_validated_and_applied_between_ticks(tmp_path):
    from rclpy.executors import SingleThreadedExecutor
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    from biped_cli.run.lifecycle import ServiceCaller
    from biped_wire.cdr import read_joint_state
    stack = Stack(tmp_path, 'lockstep', 8.0)
    start_all(stack)
    context = Context()
    rclpy.init(context=context, domain_id=stack.domain)
    node = rclpy.create_node('operator', context=context, enable_rosout=False)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    heights: list[float] = []
    node.create_subscription(JointState, '/wbos/task_reference',
                             lambda d: heights.append(float(read_joint_state(d).position[0])),
                             10, raw=True)
    caller = ServiceCaller(node, executor, time.monotonic() + 180)

    def set_params(*params: Parameter):        # resent if its answer is lost (idempotent)
        return caller.call(SetParameters, '/wbos_controller/set_parameters',
                           SetParameters.Request(parameters=[
                               p.to_parameter_msg() for p in params])).results

    try:
        stack.wait_for_log('sim_bridge', 'biped-progress 2.000', timeout_s=90)
        bad = set_params(Parameter('gains.kp', Parameter.Type.DOUBLE_ARRAY, [1.0, 2.0]))
        assert not bad[0].successful and 'gains.kp' in bad[0].reason, bad[0].reason
        out_of_range = set_params(Parameter('task.com_height_m', Parameter.Type.DOUBLE, 5.0))
        assert not out_of_range[0].successful
        read_only = set_params(Parameter('safety.max_condition_number',
                                         Parameter.Type.DOUBLE, 10.0))
        assert not read_only[0].successful
        good = set_params(Parameter('task.com_height_m', Parameter.Type.DOUBLE, 0.88))
        assert good[0].successful, good[0].reason
        deadline = time.monotonic() + 30
        while 0.88 not in heights and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        result = stack.bridge_result()
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
        stack.stop()
    assert 0.88 in heights and set(heights) <= {0.9, 0.88}      # one value or the other
    assert not result['fell']


@pytest.mark.parametrize('path', ['compiled', 'python'])
def test_a_plan_that_never_comes_does_not_stall_the_lockstep_controller(path):
    """Lock-step: the controller node waits for the plan of the previous state, but once the
    planner has answered a later state that plan will never come (e.g. it was published
    before the subscription matched); the tick then goes through the guard without a plan
    (safe mode, reported) instead of waiting forever. The rule itself is StampSync's
    (test_sync.py, and test_native_paths.py for the compiled one); this checks the node
    acts on it, on either message path."""
    from biped_wire.cdr import read_joint_state
    from biped_ros.wbos_controller import WbosControllerNode
    from sample_messages import joints_bytes, odom_bytes, plan_bytes
    rclpy.init(domain_id=next(_domains), args=['--ros-args', '-p', f'message_path:={path}'])
    try:
        node = WbosControllerNode()
        published: list[bytes] = []
        node._command_pub.publish = published.append
        names = node._model.joint_names
        node.inputs.receive(0, joints_bytes(names, 1_000_000))
        node.inputs.receive(1, odom_bytes(1_000_000))
        assert published == []                       # the plan may still come
        node.inputs.receive(2, plan_bytes(2_000_000))
        assert len(published) == 1                   # it will not: a safe tick, no stall
        command = read_joint_state(published[0])
        assert command.stamp_ns == 1_000_000 and not command.effort.any()   # at rest: 0
        assert node.loop_stats.faults == 1
        assert 'no swing reference from the planner yet' in node.loop_stats.last_fault
        node.destroy_node()
    finally:
        rclpy.shutdown()


def test_lifecycle_transitions_and_the_emergency_stop_over_dds(tmp_path):
    """The managed nodes wait unconfigured; configure, activate: the walk starts; the
    emergency stop puts damping on the joints from the next control period on and keeps it;
    deactivate, activate: the controller commands again. In lock-step, so that "the next
    period" is a fact of the stamps, not of this machine's scheduling (how many milliseconds
    that is on the wall clock is bench/realtime.py's latency figure)."""
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import Trigger

    from biped_cli.run.lifecycle import ServiceCaller
    stack = Stack(tmp_path, 'lockstep', 14.0, autostart=False, stop_on_fall=False)
    start_all(stack)
    context = Context()
    rclpy.init(context=context, domain_id=stack.domain)
    node = rclpy.create_node('lifecycle_test', context=context, enable_rosout=False)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    caller = ServiceCaller(node, executor, time.monotonic() + 180)
    managed = ('state_estimator', 'wbos_controller', 'foot_placement_planner')
    stamps: list[int] = []
    node.create_subscription(JointState, '/joint_states', lambda m: stamps.append(
        m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec), qos_profile_sensor_data)

    def states() -> set[str]:
        return {caller.state(n) for n in managed}

    def transition(label: str, names=managed) -> None:
        for n in names:
            assert caller.change_state(n, label), n
    try:
        assert states() == {'unconfigured'}
        transition('configure')
        assert states() == {'inactive'}
        transition('activate')
        assert states() == {'active'}
        deadline = time.monotonic() + 90
        while 'biped-progress 4.000' not in stack.log('sim_bridge'):
            assert time.monotonic() < deadline, stack.log('sim_bridge')
            executor.spin_once(timeout_sec=0.05)
        assert stamps                              # the walk is running
        reply = caller.call(Trigger, '/wbos_controller/emergency_stop', Trigger.Request())
        assert reply.success and 'emergency stop' in reply.message
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        transition('deactivate', ('wbos_controller',))
        assert caller.state('wbos_controller') == 'inactive'
        transition('activate', ('wbos_controller',))
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
        stack.stop()
    # the service answers with the safe command at once, and the first tick after it answers
    # the next state: one control period after the newest one the controller had at the call
    import re
    log = stack.log('wbos_controller')
    stamp_at_call = int(re.search(r'called after the state of stamp (\d+) ns', log).group(1))
    safe_stamp = int(re.search(r'emergency stop: the safe command answers stamp (\d+)',
                               log).group(1))
    delay_ms = (safe_stamp - stamp_at_call) / 1e6
    print(f'emergency stop: the safe command answers the state {delay_ms:.1f} ms after the '
          'newest one at the call')
    assert delay_ms == pytest.approx(1.0)
    log = stack.log('wbos_controller')
    assert 'emergency stop' in log and 'inactive: answering with the safe output' in log
    assert log.count('active') >= 2


@pytest.mark.parametrize('path', ['compiled', 'python'])
def test_a_node_waiting_for_a_peer_names_the_topic(monkeypatch, path):
    """Lock-step, states without a plan: after a second the controller's inputs say they wait
    for /planner/swing_reference (a WARN log and diagnostic), at most once a second; the
    same from the compiled message path as from the reference."""
    from biped_core.sync import StampSync, TimingPolicy
    from biped_cli.stack import load_stack_config
    from biped_core.model import RobotModel
    from biped_core.resources import default_urdf
    from biped_ros import synced
    from biped_wire import paths
    from biped_wire.cdr import read_joint_state, read_odometry
    from biped_ros.synced import Input, NativeInputs, SyncedInputs
    from biped_ros.wbos_controller import STATUS_NAMES
    from rclpy.qos import QoSProfile
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    from nav_msgs.msg import Odometry
    from sample_messages import joints_bytes, odom_bytes
    rclpy.init(domain_id=next(_domains))
    try:
        node = rclpy.create_node('waiting_test')
        said: list[str] = []
        clock = [100.0]
        monkeypatch.setattr(synced.time, 'monotonic', lambda: clock[0])
        qos = QoSProfile(depth=1)
        inputs_spec = [Input(JointState, '/joint_states', 'joints', read_joint_state, qos),
                       Input(Odometry, '/odom', 'odom', read_odometry, qos),
                       Input(MultiDOFJointTrajectory, '/planner/swing_reference', 'plan',
                             lambda d: None, qos)]
        robot = RobotModel(default_urdf())
        names = robot.joint_names
        if path == 'compiled':
            config = load_stack_config(default_config()).controller
            inputs = NativeInputs(node, paths.controller_path(
                robot, config, 'wbos_controller', 'lockstep', 10, STATUS_NAMES),
                inputs_spec, lambda: False, said.append)
        else:
            inputs = SyncedInputs(node, StampSync(TimingPolicy.LOCKSTEP, ('joints', 'odom'),
                                                  partner='plan'),
                                  inputs_spec, lambda frame: None, said.append)
        inputs.receive(0, joints_bytes(names, 0))
        inputs.receive(1, odom_bytes(0))
        clock[0] += 0.5
        inputs.receive(0, joints_bytes(names, 1_000_000))
        assert said == []                              # not yet a second
        clock[0] += 0.7
        inputs.receive(1, odom_bytes(1_000_000))
        assert len(said) == 1 and 'waiting for /planner/swing_reference (stamp 0 ns)' in said[0]
        clock[0] += 0.2
        inputs.receive(0, joints_bytes(names, 2_000_000))
        assert len(said) == 1                          # throttled
        node.destroy_node()
    finally:
        rclpy.shutdown()


@pytest.mark.parametrize('topic', ['/joint_states', '/odom'])
def test_a_second_source_of_a_state_stream_is_named_and_never_used(tmp_path, topic):
    """Another robot's stream on a live state topic (every message republished with its
    numbers changed, stamped like the live ones): the estimator, the controller and the
    planner take each input from the endpoint that sent first, name the impostor once (an
    ERROR), and never use its messages: the walk is the core runner's, bit for bit."""
    import numpy as np
    from conftest import core_walk
    domain = next(_domains)
    environment = {**os.environ, 'ROS_DOMAIN_ID': str(domain),
                   'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    out = tmp_path / 'w'
    # the impostor first: it only republishes what the live stream sends, so the live
    # driver's message is always the first on the topic, and a loaded machine's slow start
    # of a second process cannot make it miss the walk
    fixture = Path(__file__).resolve().parent / 'fixtures' / 'second_source.py'
    impostor = subprocess.Popen([sys.executable, str(fixture), topic, '120.0'], env=environment,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert impostor.stdout.readline().strip() == 'ready', impostor.communicate()
        walk = subprocess.run([sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds',
                               '--duration', '20.0', '--out', str(out), '--no-figures',
                               '--no-progress', '--no-bag'], env=environment,
                              capture_output=True, text=True, timeout=300)
        impostor_out, impostor_err = impostor.communicate(timeout=60)
    finally:
        impostor.kill()
    assert walk.returncode == 0, walk.stdout + walk.stderr
    log = out / 'container.log'
    sent = int(impostor_out.split('sent ')[1].split()[0])
    assert sent > 100, impostor_out + impostor_err             # it did publish, a lot
    text = log.read_text()
    assert f'a second publisher of {topic}: node /impostor' in text, text[-3000:]
    assert text.count(f'a second publisher of {topic}: node /impostor') <= 3  # once per node
    report = json.loads((out / 'report.json').read_text())
    assert not report['fell']
    dds = np.load(out / 'bridge_result.npz')
    np.testing.assert_allclose(dds['torque_nm'], core_walk(20.0)['torque_nm'], atol=1e-9,
                               rtol=0)


def test_a_bag_played_into_a_live_domain_is_refused_or_moved_and_the_walk_walks_on(tmp_path):
    """`biped play` of a walk's bag while a walk runs: into the walk's domain it is refused
    (a replayed bag would be a second robot in the stack); with no domain asked it takes a
    free one and says so; the walk does not fall."""
    golden = Path(__file__).resolve().parent / 'golden' / 'flat_2s'
    domain = next(_domains)
    environment = {**os.environ, 'ROS_DOMAIN_ID': str(domain),
                   'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    out = tmp_path / 'w'
    # long enough to outlast both plays' start-ups (lock-step runs several times real time)
    walk = subprocess.Popen([sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds',
                             '--duration', '40.0', '--out', str(out), '--no-figures',
                             '--no-progress', '--no-bag'], env=environment,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_progress(walk, out, 1.0)
    into = subprocess.run([sys.executable, '-m', 'biped_cli.main', 'play', str(golden),
                           '--no-progress'], env=environment, capture_output=True, text=True,
                          timeout=120)
    free = {k: v for k, v in environment.items() if k != 'ROS_DOMAIN_ID'}
    moved = subprocess.run([sys.executable, '-m', 'biped_cli.main', 'play', str(golden),
                            '--no-progress', '--topics', '/joint_states'], env=free,
                           capture_output=True, text=True, timeout=120)
    stdout, stderr = walk.communicate(timeout=300)
    assert into.returncode == 2, into.stdout + into.stderr
    assert f'ROS_DOMAIN_ID={domain} is claimed by another biped run' in into.stderr
    assert moved.returncode == 0, moved.stdout + moved.stderr
    if domain == 0:                       # (the walk's domain is never 0 here)
        assert 'this run uses ROS_DOMAIN_ID=' in moved.stderr
    assert walk.returncode == 0 and not json.loads((out / 'report.json').read_text())['fell']
