"""wbos_controller node: state + swing reference in, joint torques out (eqs. 1-8).

Subscribes /joint_states, /odom, /planner/swing_reference; publishes /joint_commands (named
efforts, stamped with the state they answer) and the controller's internals. In lock-step
the command for state k uses the plan for state k-1, exactly as the core runner does.
Every input goes through biped_core.safety.GuardedController: bad, stale or missing input
(or a planner silent for ``safety.planner_timeout_s``) commands joint damping, publishes an
ERROR diagnostic naming the cause, and is left after ``safety.recovery_time_s`` of valid
input. No non-finite or over-limit torque is ever published.
"""
from __future__ import annotations

import time

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from biped_core.config import ControllerConfig, NodeConfig
from biped_core.controller import ControlOutput
from biped_core.errors import BipedError
from biped_core.model import RobotModel
from biped_core.planner import SwingReference
from biped_core.safety import GuardedController, GuardedOutput
from biped_core.tasks import TASK_NAMES

from . import topics
from .cdr import (JointStateData, OdometryData, joint_state_template, odometry_template,
                  read_joint_state, read_multi_dof_trajectory, read_odometry,
                  wrench_stamped_template)
from .convert import CommandEncoder, StateDecoder, swing_reference
from .diagnostics import LoopStats
from .node_tools import StackNode, run_node, spin_events, urdf_path
from .params import allow_runtime_changes, declare_config

RUNTIME_PARAMETERS = frozenset({'gains.kp', 'gains.kd', 'task.com_height_m', 'task.pitch_rad',
                                'task.roll_rad'})   # settable while walking; the rest read-only
STATUS_NAMES = ('compute_time_s', 'condition_number', 'stance_is_left', 'saturated',
                'normal_force_n', 'safe_mode')


class WbosControllerNode(StackNode):
    def __init__(self) -> None:
        super().__init__('wbos_controller')
        node_cfg = declare_config(self, NodeConfig)
        self.stats_path = node_cfg.stats_path
        model = RobotModel(urdf_path(node_cfg))
        config = declare_config(self, ControllerConfig, runtime=RUNTIME_PARAMETERS)
        self._guard = GuardedController(model, config)
        ctrl = self._guard.controller
        allow_runtime_changes(self, ControllerConfig, lambda: ctrl.config, ctrl.reconfigure)
        self._introspection_every = config.introspection.publish_every
        self._names = model.actuated_names
        self._decoder = StateDecoder(model.joint_names)
        self._lockstep = node_cfg.timing_mode == 'lockstep'
        self._joints: dict[int, JointStateData] = {}
        self._odom: dict[int, OdometryData] = {}
        self._refs: dict[int, SwingReference] = {}
        self._last_stamp: int | None = None
        self._ticks = 0
        self.loop_stats = LoopStats(self, 'wbos_controller')
        qos = topics.stream_qos(node_cfg.timing_mode)
        mode = node_cfg.timing_mode
        state_qos = topics.stream_subscription_qos(mode)
        for msg_type, topic, decode, buffer, sub_qos in (
                (JointState, topics.JOINT_STATES, read_joint_state, self._joints, state_qos),
                (Odometry, topics.ODOM, read_odometry, self._odom, state_qos),
                (MultiDOFJointTrajectory, topics.SWING_REFERENCE,
                 lambda d: swing_reference(read_multi_dof_trajectory(d)), self._refs,
                 topics.plan_subscription_qos(mode))):
            self.create_subscription(
                msg_type, topic,
                lambda data, t=topic, f=decode, b=buffer: self._receive(t, f, b, data),
                sub_qos, raw=True)
        self._command = CommandEncoder(self._names, self.get_name())
        self._internals = InternalsEncoder()
        self._command_pub = self.create_publisher(JointState, topics.JOINT_COMMANDS,
                                                  topics.command_qos(node_cfg.timing_mode))
        self._task_ref_pub = self.create_publisher(JointState, topics.TASK_REFERENCE, qos)
        self._task_pub = self.create_publisher(JointState, topics.TASK_STATE, qos)
        self._com_pub = self.create_publisher(Odometry, topics.COM, qos)
        self._grf_pub = self.create_publisher(WrenchStamped, topics.GRF, qos)
        self._status_pub = self.create_publisher(JointState, topics.STATUS, qos)

    def _receive(self, topic: str, decode, buffer: dict, data: bytes) -> None:
        """Decode a message into its stamp-keyed buffer and try to run a tick."""
        try:
            item = decode(data)
        except BipedError as exc:
            self.get_logger().error(f'rejected {topic}: {exc}')
            return
        buffer[item.stamp_ns] = item
        self._try_tick()

    def _reference_for(self, stamp: int) -> SwingReference | None:
        if self._lockstep:
            return self._refs.get(self._wanted_plan_stamp(stamp))
        usable = [s for s in self._refs if s <= stamp]
        return self._refs[max(usable)] if usable else None

    def _try_tick(self) -> None:
        """Lock-step: every state in order. Real time: only the newest complete state (an
        older one would give a stale command; the backlog is dropped)."""
        while True:
            ready = sorted(set(self._joints) & set(self._odom))
            if not ready:
                return
            stamp = ready[0] if self._lockstep else ready[-1]
            ref = self._reference_for(stamp)
            if ref is None and self._lockstep and not self._plan_lost(stamp):
                return          # lock-step waits for the plan; real time commands safe mode
            self._tick(stamp, ref)

    def _plan_lost(self, stamp: int) -> bool:
        """Lock-step: the plan this state needs will not come (the planner has answered a
        later state, e.g. the plan was published before we matched). The tick then goes
        through the guard without a plan (safe mode, an ERROR naming it) instead of
        stalling the lock-step forever."""
        wanted = self._wanted_plan_stamp(stamp)
        return any(s > wanted for s in self._refs)

    def _wanted_plan_stamp(self, stamp: int) -> int:
        """Lock-step: the plan of the previous state (of this state, on the first tick)."""
        return self._last_stamp if self._last_stamp is not None else stamp

    def _tick(self, stamp: int, ref: SwingReference | None) -> None:
        joints, odom = self._joints.pop(stamp), self._odom.pop(stamp)
        start = time.perf_counter()
        try:
            guarded = self._guard.compute(self._decoder.state(joints, odom), ref)
        except BipedError as exc:           # the message itself is unusable
            guarded = self._guard.reject(stamp, str(exc))
        elapsed = time.perf_counter() - start
        self._command_pub.publish(self._command.encode(stamp, guarded.torque_nm))
        self._forget_before(stamp)
        self._report_safety(guarded)
        self._ticks += 1
        out = guarded.control
        if out is not None and self._ticks % self._introspection_every == 0:
            self._publish_internals(out, elapsed, guarded.safe)
        self.loop_stats.tick(elapsed, {'stance': out.stance_side.value if out else '',
                                       'safe_mode': str(guarded.safe), 'cause': guarded.cause})

    def _report_safety(self, guarded: GuardedOutput) -> None:
        if guarded.entered:
            self.get_logger().error(f'safe mode (joint damping) at stamp {guarded.stamp_ns}: '
                                    f'{guarded.cause}')
            self.loop_stats.fault(f'safe mode: {guarded.cause}')
        elif guarded.left:
            self.get_logger().info(f'safe mode left at stamp {guarded.stamp_ns}')
            self.loop_stats.publish({'safe_mode': 'False'})

    def _forget_before(self, stamp: int) -> None:
        self._last_stamp = stamp
        for buf in (self._joints, self._odom):
            for s in [s for s in buf if s <= stamp]:
                del buf[s]
        newest = max(self._refs, default=None)     # kept: its age tells a silent planner
        for s in [s for s in self._refs if s < stamp and s != newest]:
            del self._refs[s]

    def _publish_internals(self, out: ControlOutput, compute_s: float, safe: bool) -> None:
        enc = self._internals
        self._task_ref_pub.publish(enc.task_reference(out))
        self._task_pub.publish(enc.task_state(out))
        self._com_pub.publish(enc.com(out))
        self._grf_pub.publish(enc.grf(out))
        self._status_pub.publish(enc.status(out, compute_s, safe))


class InternalsEncoder:
    """The controller's internals as stamped standard messages (serialized templates).

    /wbos/task_reference, /wbos/task_state: JointState over the task names of eq. (4)
    (position = r_des or r, velocity = r_dot_des or r_dot, effort = u of eq. (6));
    /wbos/com: Odometry of the CoM in odom; /wbos/grf: WrenchStamped of the predicted stance
    force (eq. 11, on the robot, odom frame); /wbos/status: JointState of named scalars
    (STATUS_NAMES) in its position field.
    """

    def __init__(self) -> None:
        n = len(TASK_NAMES)
        self._ref = joint_state_template('', list(TASK_NAMES), n, n, 0)
        self._task = joint_state_template('', list(TASK_NAMES), n, n, n)
        self._com = odometry_template(topics.ODOM_FRAME, topics.COM_FRAME)
        self._grf = wrench_stamped_template(topics.ODOM_FRAME)
        self._status = joint_state_template('', list(STATUS_NAMES), len(STATUS_NAMES), 0, 0)

    def task_reference(self, out: ControlOutput) -> bytes:
        self._ref.set('position', out.task_reference.tolist())
        self._ref.set('velocity', out.task_velocity_reference.tolist())
        return self._ref.serialize(out.stamp_ns)

    def task_state(self, out: ControlOutput) -> bytes:
        self._task.set('position', (out.task_reference - out.task_error).tolist())
        self._task.set('velocity', out.task_velocity.tolist())
        self._task.set('effort', out.task_acceleration.tolist())
        return self._task.serialize(out.stamp_ns)

    def com(self, out: ControlOutput) -> bytes:
        self._com.set('pose', out.com_position_world.tolist() + [0.0, 0.0, 0.0, 1.0])
        self._com.set('twist', out.com_velocity_world.tolist() + [0.0, 0.0, 0.0])
        return self._com.serialize(out.stamp_ns)

    def grf(self, out: ControlOutput) -> bytes:
        self._grf.set('wrench', out.predicted_grf_world.tolist() + [0.0, 0.0, 0.0])
        return self._grf.serialize(out.stamp_ns)

    def status(self, out: ControlOutput, compute_s: float, safe: bool) -> bytes:
        self._status.set('position', [compute_s, out.condition_number,
                                      float(out.stance_side.value == 'left'),
                                      float(out.saturated), float(out.predicted_grf_world[2]),
                                      float(safe)])
        return self._status.serialize(out.stamp_ns)


def main(args: list[str] | None = None) -> int:
    return run_node('wbos_controller', WbosControllerNode, spin_events, args)


if __name__ == '__main__':
    raise SystemExit(main())
