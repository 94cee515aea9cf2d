"""wbos_controller node: state + swing reference in, joint torques out (eqs. 1-8).

Subscribes /joint_states, /odom, /planner/swing_reference; publishes /joint_commands (named
efforts, stamped with the state they answer) and the controller's internals. The stamp
synchronizer (biped_core.sync) pairs the state of tick k with the plan of tick k-1, the rule
of biped_core.stack's cycle, so a lock-step run equals the core runner's.
Every input goes through biped_core.guarded.GuardedController: bad, stale or missing input
(or a planner silent for ``safety.planner_timeout_s``) commands joint damping, publishes an
ERROR diagnostic naming the cause, and is left after ``safety.recovery_time_s`` of valid
input. No non-finite or over-limit torque is ever published.

A managed node (biped_ros.managed): inactive it answers every state with the safe command;
the ``~/emergency_stop`` service (std_srvs/Trigger) commands the safe state at once and keeps
it until the node is deactivated and activated again.
"""
from __future__ import annotations

import time

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from biped_core.compiled import gains
from biped_core.robot import RobotConfig
from biped_core.config import ControllerConfig, ModelErrorConfig
from biped_core.controller import ControlOutput
from biped_core.errors import BipedError
from biped_core.model import RobotModel
from biped_core.guarded import GuardedController, GuardedOutput
from biped_core.sync import Frame, StampSync, TimingPolicy
from biped_core.tasks import TASK_NAMES
from biped_wire import names
from biped_wire.cdr import (joint_state_template, odometry_template, read_joint_state,
                            read_multi_dof_trajectory, read_odometry, wrench_stamped_template)
from biped_wire import paths
from biped_wire.convert import CommandEncoder, NoPlan, StateDecoder, plan_message

from . import topics
from .diagnostics import LoopStats
from .node_config import MessagePathConfig, ControllerNodeConfig
from .managed import ManagedStackNode, TickCondition
from .node_tools import run_node, spin_events, urdf_path
from .params import allow_runtime_changes, declare_config
from .synced import Input, NativeInputs, SyncedInputs

RUNTIME_PARAMETERS = frozenset({'gains.kp', 'gains.kd', 'task.com_height_m', 'task.pitch_rad',
                                'task.roll_rad'})   # settable while walking; the rest read-only
STATUS_NAMES = ('compute_time_s', 'condition_number', 'stance_is_left', 'saturated',
                'normal_force_n', 'safe_mode', 'contact_corrected')


class WbosControllerNode(ManagedStackNode):
    """A managed node (biped_ros.managed): inactive, or after an emergency stop, it answers
    every state with the safe command."""

    estopped = TickCondition()        # why the emergency stop holds the safe command ('')

    def __init__(self) -> None:
        self.estopped = ''
        super().__init__('wbos_controller')

    def compiled_ticks_allowed(self) -> bool:
        """With no emergency stop and no added delay (a change of safe mode is said by
        Python)."""
        return not self.estopped and not self._added_delay_s

    def configure(self) -> None:
        node_cfg = self.node_cfg
        # the model may be made wrong on purpose (scenario model_error: docs/margins.md)
        model_error = declare_config(self, ModelErrorConfig, prefix='model_error.')
        model = RobotModel(urdf_path(node_cfg), model_error,
                           declare_config(self, RobotConfig, prefix='robot.'))
        config = declare_config(self, ControllerConfig, runtime=RUNTIME_PARAMETERS)
        self._guard = GuardedController(model, config)
        ctrl = self._guard.controller
        allow_runtime_changes(self, ControllerConfig, lambda: ctrl.config, self._reconfigure)
        own = declare_config(self, ControllerNodeConfig)
        self._introspection_every = own.introspection.publish_every
        self._added_delay_s = own.added_delay_s
        commander = f'{self.get_name()}/{own.command_token}' if own.command_token \
            else self.get_name()
        self._decoder = StateDecoder(model.joint_names)
        self._model = model
        mode = node_cfg.timing_mode
        self._ticks = 0
        self.loop_stats = LoopStats(self, 'wbos_controller')
        streams = node_cfg.lockstep_streams
        state_qos = topics.stream_subscription_qos(mode, streams)
        inputs = [Input(JointState, names.JOINT_STATES, 'joints', read_joint_state, state_qos),
                  Input(Odometry, names.ODOM, 'odom', read_odometry, state_qos),
                  Input(MultiDOFJointTrajectory, names.SWING_REFERENCE, 'plan',
                        lambda d: plan_message(read_multi_dof_trajectory(d),
                                               model.contact_frame_name),
                        topics.plan_subscription_qos(mode, streams))]
        # the state of tick k with the plan of tick k - 1: biped_core.stack's rule; with the
        # compiled backend, the whole message path compiled (biped_wire.paths), else the reference
        self._path = None
        path_cfg = declare_config(self, MessagePathConfig)
        message_path = path_cfg.message_path
        self._compiled_ticks = path_cfg.compiled_ticks
        if paths.wanted(message_path, 'backend', config.backend):
            self._native = paths.module()
            self._path = paths.controller_path(model, config, commander, mode,
                                               self._introspection_every, STATUS_NAMES)
            self.inputs = NativeInputs(self, self._path, inputs, self._tick_native,
                                       on_wait=self.loop_stats.warn,
                                       on_foreign=self.loop_stats.fault)
        else:
            self.inputs = SyncedInputs(
                self, StampSync(TimingPolicy(mode), ('joints', 'odom'), partner='plan'),
                inputs, self._tick, on_wait=self.loop_stats.warn, on_foreign=self.loop_stats.fault)
        self._command = CommandEncoder(model.actuated_names, commander)
        self._internals = InternalsEncoder()
        self._last_velocity = None                  # of the last state (the safe command)
        self._last_stamp_ns = 0
        # served in the tick's slack within 10 ms of its request, at most 0.1 s when the
        # ticks leave no room (biped_ros.executor)
        self.create_service(Trigger, '~/emergency_stop', self._emergency_stop)

    def _reconfigure(self, config: ControllerConfig) -> None:
        self._guard.controller.reconfigure(config)
        if self._path is not None:
            self._path.configure(gains(config))

    def create_publishers(self) -> None:
        mode, streams = self.node_cfg.timing_mode, self.node_cfg.lockstep_streams
        qos = topics.stream_qos(mode, streams)
        self._command_pub = self.create_publisher(JointState, names.JOINT_COMMANDS,
                                                  topics.command_qos(mode, streams))
        self._task_ref_pub = self.create_publisher(JointState, names.TASK_REFERENCE, qos)
        self._task_pub = self.create_publisher(JointState, names.TASK_STATE, qos)
        self._com_pub = self.create_publisher(Odometry, names.COM, qos)
        self._grf_pub = self.create_publisher(WrenchStamped, names.GRF, qos)
        self._status_pub = self.create_publisher(JointState, names.STATUS, qos)
        self._internals_pubs = (self._task_ref_pub, self._task_pub, self._com_pub,
                                self._grf_pub, self._status_pub)
        if self._path is not None and self._compiled_ticks:     # the path's message order
            self.loop_stats.attach(self.inputs.tick_compiled(
                [self._command_pub, *self._internals_pubs], self._tick_native))

    def _emergency_stop(self, request: Trigger.Request, response: Trigger.Response
                        ) -> Trigger.Response:
        """The safe command at once, and on every tick until deactivated and activated."""
        self.estopped = 'emergency stop (service call): deactivate and activate to resume'
        self._estop_answered = False
        last = self._path.last_state_stamp_ns if self._path is not None else self._last_stamp_ns
        self.get_logger().error(f'{self.estopped} (called after the state of stamp {last} ns)')
        if self._publishing:
            self._command_pub.publish(self._safe_command())
            self.loop_stats.fault(self.estopped)
        response.success, response.message = True, self.estopped
        return response

    def on_activate(self, state):
        self.estopped = ''
        return super().on_activate(state)

    def on_inactive(self) -> None:
        if self._publishing:                        # the safe command now, not at the next tick
            self._command_pub.publish(self._safe_command())

    def _safe_command(self) -> bytes:
        """The safe command for the last state's stamp (damping of its joint velocities)."""
        if self._path is not None:
            return self._path.safe_command()
        return self._command.encode(self._last_stamp_ns,
                                    self._guard.safe_torque(self._last_velocity))

    def _tick_native(self, status: int | None = None) -> bool:
        """Every frame the compiled path has: the same steps as _tick, compiled (the
        reference explains what it refuses); ``status``: of a frame the compiled tick ticked
        (NativeInputs.tick_compiled), finished here. Returns whether it acted on one."""
        path, acted = self._path, False
        while True:
            if status is None:
                if not self._publishing:            # configured, never activated yet
                    if not path.skip():
                        return acted
                    continue
                status = path.tick(self.active, self.estopped)
                if status == self._native.TICK_NONE:
                    return acted
            acted = True
            if status != self._native.TICK_DONE:
                path.reject(paths.explain_controller(
                    path, status, len(self._model.joint_names), self._model.limits.effort_nm))
            if self.estopped and not self._estop_answered:
                self._estop_answered = True
                self.get_logger().error(f'emergency stop: the safe command answers stamp '
                                        f'{path.last_state_stamp_ns} ns')
            self._delay(time.perf_counter())
            self._command_pub.publish(path.command)
            if path.entered:
                self.get_logger().error(f'safe mode (joint damping) at stamp {path.stamp_ns}: '
                                        f'{path.cause}')
                self.loop_stats.fault(f'safe mode: {path.cause}')
            elif path.left:
                self.get_logger().info(f'safe mode left at stamp {path.stamp_ns}')
                self.loop_stats.publish({'safe_mode': 'False'})
            if path.introspection_due:
                for pub, data in zip(self._internals_pubs, path.internals()):
                    pub.publish(data)
            stats = self.loop_stats
            stats.kernel(path.kernel_time_s)
            stats.tick(path.compute_time_s, None if not stats.due else {
                'stance': ('left' if path.stance_is_left else 'right') if path.computed
                else '', 'safe_mode': str(path.safe), 'cause': path.cause})
            status = None

    def _delay(self, start: float) -> None:
        """``added_delay_s``: busy until then (a controller made slow on purpose)."""
        if self._added_delay_s:
            until = start + self._added_delay_s
            while time.perf_counter() < until:
                pass

    def _tick(self, frame: Frame) -> None:
        if not self._publishing:                    # configured, never activated yet
            return
        stamp = frame.stamp_ns
        start = time.perf_counter()
        try:
            state = self._decoder.state(frame.items['joints'], frame.items['odom'])
            self._last_velocity, self._last_stamp_ns = state.joint_velocity_radps, stamp
            if self.estopped and not self._estop_answered:
                self._estop_answered = True
                self.get_logger().error(f'emergency stop: the safe command answers stamp '
                                        f'{stamp} ns')
            if not self.active or self.estopped:
                guarded = self._guard.reject(stamp, self.estopped or 'controller inactive '
                                             '(lifecycle)', state.joint_velocity_radps)
            elif isinstance(frame.partner, NoPlan):
                guarded = self._guard.reject(
                    stamp, f'the planner had no plan for stamp {frame.partner.stamp_ns} (see '
                    'its log)', state.joint_velocity_radps)
            else:
                guarded = self._guard.compute(state, frame.partner)
        except BipedError as exc:           # the message itself is unusable
            guarded = self._guard.reject(stamp, str(exc))
        self._delay(start)
        elapsed = time.perf_counter() - start
        self._command_pub.publish(self._command.encode(stamp, guarded.torque_nm))
        self._report_safety(guarded)
        self._ticks += 1
        out = guarded.control
        if out is not None and self._ticks % self._introspection_every == 0:
            self._publish_internals(out, elapsed, guarded.safe)
        self.loop_stats.tick(elapsed, None if not self.loop_stats.due else {
            'stance': out.stance_side.value if out else '', 'safe_mode': str(guarded.safe),
            'cause': guarded.cause})

    def _report_safety(self, guarded: GuardedOutput) -> None:
        if guarded.entered:
            self.get_logger().error(f'safe mode (joint damping) at stamp {guarded.stamp_ns}: '
                                    f'{guarded.cause}')
            self.loop_stats.fault(f'safe mode: {guarded.cause}')
        elif guarded.left:
            self.get_logger().info(f'safe mode left at stamp {guarded.stamp_ns}')
            self.loop_stats.publish({'safe_mode': 'False'})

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
        self._com = odometry_template(names.ODOM_FRAME, names.COM_FRAME)
        self._grf = wrench_stamped_template(names.ODOM_FRAME)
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
        self._com.set('pose', out.body.com_position_world.tolist() + [0.0, 0.0, 0.0, 1.0])
        self._com.set('twist', out.body.com_velocity_world.tolist() + [0.0, 0.0, 0.0])
        return self._com.serialize(out.stamp_ns)

    def grf(self, out: ControlOutput) -> bytes:
        self._grf.set('wrench', out.predicted_grf_world.tolist() + [0.0, 0.0, 0.0])
        return self._grf.serialize(out.stamp_ns)

    def status(self, out: ControlOutput, compute_s: float, safe: bool) -> bytes:
        self._status.set('position', [compute_s, out.condition_number,
                                      float(out.stance_side.value == 'left'),
                                      float(out.saturated), float(out.predicted_grf_world[2]),
                                      float(safe), float(out.contact_corrected)])
        return self._status.serialize(out.stamp_ns)


def main(args: list[str] | None = None) -> int:
    return run_node('wbos_controller', WbosControllerNode, spin_events, args)


if __name__ == '__main__':
    raise SystemExit(main())
