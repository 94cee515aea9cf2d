"""The nodes' compiled message paths (biped_native._paths, biped_wire.paths) against
the reference they replace: the same frames as biped_core.sync on any message sequence,
the golden bag's recorded outputs byte for byte from its recorded inputs, and the same
causes as the reference for bad input."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from biped_bag.reader import Bag
from biped_core.errors import BipedError
from biped_core.estimator import StateEstimator
from biped_core.planner import FootPlacementPlanner
from biped_core.planner_compiled import kernel_params, plan_layout
from biped_core.robot import RobotConfig, legs
from biped_core.guarded import GuardedController
from biped_core.sensors import SensorFrame
from biped_core.side import Side
from biped_core.sync import StampSync, TimingPolicy
from biped_core.velocity import VelocityCommand

pytest.importorskip('rclpy', reason='the CDR readers and templates live in biped_ros')

from biped_wire import paths  # noqa: E402
from biped_wire.cdr import (read_imu, read_joint_state, read_multi_dof_trajectory,  # noqa: E402
                            read_odometry, read_wrench_stamped)
from biped_wire.convert import CommandEncoder, StateDecoder, plan_message  # noqa: E402
from biped_ros.wbos_controller import STATUS_NAMES  # noqa: E402
from sample_messages import joints_bytes, odom_bytes, plan_bytes  # noqa: E402

SWING = {s: leg.contact_frame for s, leg in legs(RobotConfig()).items()}   # the paper's
GOLDEN = Path(__file__).resolve().parent / 'golden' / 'flat_2s'
m = paths.module()


# --- the synchronizer ----------------------------------------------------------------------
def frames_of(events, policy: TimingPolicy, streams: int, partner: bool):
    """Every frame the Python synchronizer and the compiled one hand out for ``events``
    ((stream or -1 for the partner, stamp) in arrival order), taken after each event."""
    py = StampSync(policy, [str(i) for i in range(streams)], 'p' if partner else None)
    native = m.SyncProbe(policy is TimingPolicy.LOCKSTEP, streams, partner)
    got_py, got_native = [], []
    for stream, stamp in events:
        if stream < 0:
            py.put('p', stamp, stamp)
            native.put_partner(stamp, stamp)
        else:
            assert py.put(str(stream), stamp, stamp) == native.put(stream, stamp, stamp)
        while (frame := py.next_frame()) is not None:
            got_py.append((frame.stamp_ns, frame.partner))
        while (frame := native.next()) is not None:
            got_native.append((frame[0], frame[2]))
    assert py.stale == native.stale
    return got_py, got_native


event = st.tuples(st.integers(-1, 2), st.integers(0, 12).map(lambda k: k * 1_000_000))


@settings(max_examples=400, deadline=None)
@given(st.lists(event, max_size=40), st.sampled_from(list(TimingPolicy)), st.booleans())
def test_the_compiled_synchronizer_hands_out_the_frames_of_the_reference(
        events, policy, partner):
    events = [(s, t) for s, t in events if partner or s >= 0]
    got_py, got_native = frames_of(events, policy, 3, partner)
    assert got_native == got_py


def test_a_stalled_stream_keeps_at_most_the_references_pending_stamps():
    events = [(0, k * 1000) for k in range(1200)] + [(1, 1199 * 1000)]
    got_py, got_native = frames_of(events, TimingPolicy.LOCKSTEP, 2, False)
    assert got_native == got_py == [(1199 * 1000, None)]


# --- the golden bag: recorded inputs give the recorded outputs, byte for byte ---------------
@pytest.fixture(scope='module')
def golden():
    bag = Bag(GOLDEN)
    return {t: [msg.data for msg in bag.messages([t])] for t in bag.topics}


def in_stamp_order(golden, topics: list[str], read):
    """The messages of ``topics`` interleaved by stamp (each stamp: the topics in order)."""
    merged = []
    for index, topic in enumerate(topics):
        for data in golden[topic]:
            merged.append((read[topic](data).stamp_ns, index, data))
    return sorted(merged)


def test_the_estimator_path_gives_the_recorded_odom(robot, stack_config, golden):
    estimator = StateEstimator(robot, stack_config.estimator)
    path = paths.estimator_path(robot, estimator, 'lockstep')
    topics = ['/imu', '/joint_states', '/foot_contact/left', '/foot_contact/right']
    readers = {'/imu': read_imu, '/joint_states': read_joint_state,
               '/foot_contact/left': read_wrench_stamped,
               '/foot_contact/right': read_wrench_stamped}
    out = []
    for _, index, data in in_stamp_order(golden, topics, readers):
        if path.put(index, data) == m.PUT_READY:
            while path.tick(True) != m.TICK_NONE:
                assert path.valid, path.cause
                out.append(path.odom)
    assert len(out) == 2000 and out == golden['/odom']


def test_the_controller_path_gives_the_references_commands(robot, stack_config, golden):
    """Byte for byte the reference's commands (the sync, the guard, the compiled tick and
    the encoder of biped_ros) on this machine, and the recorded ones to round-off (they
    were recorded on another computer: its libm rounds a few ticks differently)."""
    commander = read_joint_state(golden['/joint_commands'][0]).frame_id
    path = paths.controller_path(robot, stack_config.controller, commander, 'lockstep',
                                 10, STATUS_NAMES)
    guard = GuardedController(robot, stack_config.controller)
    decoder = StateDecoder(robot.joint_names)
    encoder = CommandEncoder(robot.actuated_names, commander)
    sync = StampSync(TimingPolicy.LOCKSTEP, ('joints', 'odom'), partner='plan')
    topics = ['/joint_states', '/odom', '/planner/swing_reference']
    readers = {'/joint_states': read_joint_state, '/odom': read_odometry,
               '/planner/swing_reference':
                   lambda d: plan_message(read_multi_dof_trajectory(d), SWING)}
    out, reference = [], []
    for stamp, index, data in in_stamp_order(golden, topics, readers):
        sync.put(('joints', 'odom', 'plan')[index], stamp, readers[topics[index]](data))
        while (frame := sync.next_frame()) is not None:
            state = decoder.state(frame.items['joints'], frame.items['odom'])
            reference.append(encoder.encode(frame.stamp_ns,
                                            guard.compute(state, frame.partner).torque_nm))
        if path.put(index, data) == m.PUT_READY:
            while path.tick(True, '') != m.TICK_NONE:
                assert not path.safe, path.cause
                out.append(path.command)
    assert len(out) == 2000 and out == reference
    recorded = [read_joint_state(d).effort for d in golden['/joint_commands']]
    assert np.abs(np.array([read_joint_state(d).effort for d in out])
                  - np.array(recorded)).max() < 1e-9


def test_the_planner_path_and_the_planner_give_the_recorded_plans(robot, stack_config, golden):
    planner = FootPlacementPlanner(robot, stack_config.planner)
    path = paths.planner_path(robot, 'lockstep')
    topics = ['/joint_states', '/odom', '/foot_contact/left', '/foot_contact/right']
    readers = {'/joint_states': read_joint_state, '/odom': read_odometry,
               '/foot_contact/left': read_wrench_stamped,
               '/foot_contact/right': read_wrench_stamped}
    out = []
    for _, index, data in in_stamp_order(golden, topics, readers):
        if path.put(index, data) != m.PUT_READY:
            continue
        while path.next() >= 0:
            assert path.decode() == ''
            plan = planner.update(*paths.planner_inputs(path, len(robot.joint_names)))
            out.append(path.reference(plan.stance_side is Side.LEFT, plan.swing_position_world,
                                      plan.swing_velocity_world,
                                      max(0, round(plan.swing_time_s * 1e9))))
    assert len(out) == 2000 and out == golden['/planner/swing_reference']


def test_the_planner_paths_own_compiled_planner_gives_the_recorded_plans(
        robot, stack_config, golden):
    """planner_backend compiled: the path plans (planner_kernel.cpp) and encodes in one
    call; the velocity command (none here) followed in Python, as the node does."""
    path = paths.planner_path(robot, 'lockstep')
    path.use_planner(kernel_params(stack_config.planner))
    velocity = VelocityCommand(stack_config.planner.velocity)
    topics = ['/joint_states', '/odom', '/foot_contact/left', '/foot_contact/right']
    readers = {'/joint_states': read_joint_state, '/odom': read_odometry,
               '/foot_contact/left': read_wrench_stamped,
               '/foot_contact/right': read_wrench_stamped}
    out, steps = [], set()
    for _, index, data in in_stamp_order(golden, topics, readers):
        if path.put(index, data) != m.PUT_READY:
            continue
        while (stamp := path.next()) >= 0:
            assert path.decode() == ''
            if not path.planning:
                velocity.limit_to_reach(path.start_plan())
            command = velocity.update(stamp)
            out.append(path.plan(command.vx_mps, command.vy_mps))
            steps.add(path.plan_values[plan_layout().step_index])
    assert len(out) == 2000 and out == golden['/planner/swing_reference'] and len(steps) > 5


# --- bad input: the same causes as the reference -------------------------------------------
def reference_cause(robot, config, joints: bytes, odom: bytes, plan: bytes | None) -> str:
    guard = GuardedController(robot, config)
    decoder = StateDecoder(robot.joint_names)
    try:
        state = decoder.state(read_joint_state(joints), read_odometry(odom))
    except BipedError as exc:
        return str(exc)
    reference = None if plan is None else plan_message(read_multi_dof_trajectory(plan), SWING)
    return guard.compute(state, reference).cause


CASES = {
    'the state is valid': {},
    'the estimate is invalid': {'odom': {'valid': False}},
    'a joint is missing': {'joints': {'names': ['l_hip_roll', 'l_hip_pitch']}},
    'a joint position is not finite': {'joints': {'position': [float('nan')] + [0.1] * 7}},
    'the quaternion is not unit': {'odom': {'pose': [0, 0, 0.9, 0.1, 0, 0, 1.0]}},
    # lock-step: the plan of this stamp lost (a later one came): the frame goes without one
    'no plan yet': {'plan_stamp': 501_000_000, 'mode': 'lockstep', 'partner': False},
    'the plan is old': {'plan_stamp': 0},
    'the plan is not finite': {'plan_position': (float('inf'), 0.0, 0.0)},
}


@pytest.mark.parametrize('case', list(CASES))
def test_the_controller_path_refuses_what_the_reference_refuses_with_its_words(
        robot, stack_config, case):
    spec = CASES[case]
    stamp = 500_000_000
    joints = joints_bytes(robot.joint_names, stamp, **spec.get('joints', {}))
    odom = odom_bytes(stamp, **spec.get('odom', {}))
    plan = plan_bytes(spec.get('plan_stamp', stamp), spec.get('plan_position', (0.0, 0.1, 0.0)))
    expected = reference_cause(robot, stack_config.controller, joints, odom,
                               plan if spec.get('partner', True) else None)
    path = paths.controller_path(robot, stack_config.controller, 'wbos_controller',
                                 spec.get('mode', 'realtime'), 10, STATUS_NAMES)
    path.put(2, plan)
    path.put(0, joints)
    assert path.put(1, odom) == m.PUT_READY
    status = path.tick(True, '')
    if status != m.TICK_DONE:
        path.reject(paths.explain_controller(path, status, len(robot.joint_names),
                                             robot.limits.effort_nm))
    assert path.cause == expected and path.safe == bool(expected)


def test_the_estimator_path_explains_a_frame_out_of_bounds_as_the_reference(
        robot, stack_config):
    from biped_wire.cdr import imu_template, wrench_stamped_template
    estimator = StateEstimator(robot, stack_config.estimator)
    path = paths.estimator_path(robot, estimator, 'lockstep')
    stamp = 1_000_000
    imu = imu_template('base_link')
    imu.set('orientation', [0.0, 0.0, 0.0, 1.0])
    imu.set('angular_velocity', [0.0, 0.0, 0.0])
    imu.set('linear_acceleration', [0.0, 0.0, 500.0])           # beyond the range
    wrench = wrench_stamped_template('l_sole')
    wrench.set('wrench', [0.0, 0.0, 100.0, 0.0, 0.0, 0.0])
    for index, data in enumerate([imu.serialize(stamp), joints_bytes(robot.joint_names, stamp),
                                  wrench.serialize(stamp), wrench.serialize(stamp)]):
        status = path.put(index, data)
    assert status == m.PUT_READY
    assert path.tick(True) == m.EXPLAIN_FRAME
    path.reject(paths.explain_frame(path, stamp, len(robot.joint_names), estimator))
    frame = SensorFrame(stamp, np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3),
                        np.array([0.0, 0.0, 500.0]), np.full(8, 0.1), np.zeros(8),
                        {s: np.array([0.0, 0.0, 100.0]) for s in Side})
    assert path.cause == estimator.update(frame).cause and not path.valid
    assert 'imu.linear_acceleration reads 500' in path.cause
    odom = read_odometry(path.odom)
    assert not odom.valid


def test_a_malformed_or_stale_message_is_refused_not_a_crash(robot, stack_config):
    path = paths.controller_path(robot, stack_config.controller, 'wbos_controller',
                                 'lockstep', 10, STATUS_NAMES)
    assert path.put(0, b'\x00\x01\x00\x00\x01') == m.PUT_MALFORMED
    assert path.put(1, b'garbage') == m.PUT_MALFORMED
    assert path.put(2, plan_bytes(1000, joint='l_knee')) == m.PUT_BAD_PLAN
    with pytest.raises(BipedError, match='a swing reference names one swing foot'):
        plan_message(read_multi_dof_trajectory(plan_bytes(1000, joint='l_knee')), SWING)
    path.put(2, plan_bytes(2000))
    path.put(0, joints_bytes(robot.joint_names, 2000))
    assert path.put(1, odom_bytes(2000)) == m.PUT_READY
    assert path.tick(True, '') == m.TICK_DONE
    assert path.put(0, joints_bytes(robot.joint_names, 1000)) == m.PUT_STALE and path.stale == 1
