"""foot_placement_planner node: state in, swing reference out (eqs. 9-10, section IV.C).

Subscribes /joint_states, /odom, /foot_contact/{left,right} and /cmd_vel (linear x and y in
the heading frame; angular z is ignored: no hip yaw); publishes /planner/swing_reference
(stamped with the state it answers), /planner/foot_target (rho of eq. 9) and
/planner/touchdown (pose of the sole that just landed, at each contact event).

With the compiled path and planner, a tick that needs nothing of Python (a steady velocity
command, no touchdown, statistics not due) is made and published in compiled code
(compiled_ticks; biped_ros.synced.NativeInputs.tick_compiled); this node finishes the rest.
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np

from geometry_msgs.msg import PointStamped, TransformStamped, Twist, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from biped_core.config import ModelErrorConfig, PlannerConfig
from biped_core.robot import RobotConfig
from biped_core.dynamics import BodyKinematics
from biped_core.errors import BipedError
from biped_core.model import RobotModel
from biped_core.planner_compiled import kernel_params, plan_layout, planner_for
from biped_core.side import Side
from biped_core.state import RobotState
from biped_core.velocity import CommandStatus, VelocityCommand
from biped_core.sync import Frame, StampSync, TimingPolicy
from biped_wire import names
from biped_wire.cdr import (point_stamped_template, read_joint_state, read_odometry,
                            read_wrench_stamped)
from biped_wire import paths
from biped_wire.convert import StateDecoder, SwingReferenceEncoder, set_stamp

from . import topics
from .diagnostics import LoopStats
from .node_config import MessagePathConfig, PlannerNodeConfig
from .managed import ManagedStackNode
from .node_tools import run_node, spin_events, urdf_path
from .params import declare_config
from .synced import Input, NativeInputs, SyncedInputs


class FootPlacementPlannerNode(ManagedStackNode):
    """A managed node (biped_ros.managed): inactive, it answers every state with "no
    plan"."""

    def __init__(self) -> None:
        super().__init__('foot_placement_planner')

    def configure(self) -> None:
        node_cfg = self.node_cfg
        # the model may be made wrong on purpose (scenario model_error: docs/margins.md)
        model_error = declare_config(self, ModelErrorConfig, prefix='model_error.')
        self._model = RobotModel(urdf_path(node_cfg), model_error,
                                 declare_config(self, RobotConfig, prefix='robot.'))
        planner_config = declare_config(self, PlannerConfig)
        self._target_every = \
            declare_config(self, PlannerNodeConfig).introspection.publish_every
        self._ticks = 0                     # the Python planner's plans (the path counts its own)
        self._touchdowns = 0
        self._decoder = StateDecoder(self._model.joint_names)
        mode = node_cfg.timing_mode
        self.loop_stats = LoopStats(self, 'foot_placement_planner')
        streams = node_cfg.lockstep_streams
        sub_qos = topics.stream_subscription_qos(mode, streams)
        inputs = [Input(JointState, names.JOINT_STATES, 'joints', read_joint_state, sub_qos),
                  Input(Odometry, names.ODOM, 'odom', read_odometry, sub_qos),
                  *(Input(WrenchStamped, names.FOOT_CONTACT[side], side.value,
                          read_wrench_stamped, sub_qos) for side in Side)]
        # compiled: decoding, the synchronizer, the kinematics and (planner_backend:
        # compiled) the planner in biped_native (biped_wire.paths), the velocity command here;
        # python: the reference
        self._path = None
        self._path_plans = self._compiled_ticks = False
        path_cfg = declare_config(self, MessagePathConfig)
        if path_cfg.message_path == 'compiled':
            self._native = paths.module()
            self._path = paths.planner_path(self._model, mode, self._target_every)
            if planner_config.planner_backend == 'compiled':
                self._path.use_planner(kernel_params(planner_config))   # the path plans
                self._path_plans, self._plan_out = True, plan_layout()
                self._compiled_ticks = path_cfg.compiled_ticks
            self.inputs = NativeInputs(self, self._path, inputs, self._tick_native,
                                       on_wait=self.loop_stats.warn,
                                       on_foreign=self.loop_stats.fault)
        else:
            self.inputs = SyncedInputs(
                self, StampSync(TimingPolicy(mode), ('joints', 'odom',
                                                     *(s.value for s in Side))),
                inputs, self._tick, on_wait=self.loop_stats.warn, on_foreign=self.loop_stats.fault)
        # the planner itself where the path does not plan; the velocity command either way
        self._planner = None if self._path_plans else planner_for(self._model, planner_config)
        self._velocity = VelocityCommand(planner_config.velocity) if self._planner is None \
            else self._planner.velocity
        self._reference = SwingReferenceEncoder(self._model.contact_frame_name)
        self._state_ns = 0                  # stamp of the last state: a command's clock
        self._warned_turn = False
        self._clip_note = ''
        self.create_subscription(Twist, names.CMD_VEL, self._on_cmd_vel, topics.CMD_VEL_QOS)

    def _on_cmd_vel(self, msg: Twist) -> None:
        if msg.angular.z != 0.0 and not self._warned_turn:
            self._warned_turn = True
            self.get_logger().warn(f'cmd_vel angular.z = {msg.angular.z:g} rad/s ignored: '
                                   'this robot has no hip yaw; it holds its heading '
                                   '(placement.heading_gain) and linear x, y stay in it')
        path = self._path if self._path_plans else None
        try:
            self._velocity.request(msg.linear.x, msg.linear.y, self._state_ns if path is None
                                   else max(path.planned_stamp_ns, 0))
        except BipedError as exc:
            self.get_logger().error(f'rejected cmd_vel: {exc}', throttle_duration_sec=1.0)
            self.loop_stats.fault(f'rejected cmd_vel: {exc}')
        if path is not None:              # the next plan goes by Python: it holds it again
            path.release_command()

    def create_publishers(self) -> None:
        qos = topics.stream_qos(self.node_cfg.timing_mode, self.node_cfg.lockstep_streams)
        self._target = point_stamped_template(names.ODOM_FRAME)
        self._reference_pub = self.create_publisher(MultiDOFJointTrajectory,
                                                    names.SWING_REFERENCE, qos)
        self._target_pub = self.create_publisher(PointStamped, names.FOOT_TARGET, qos)
        self._touchdown_pub = self.create_publisher(TransformStamped, names.TOUCHDOWN,
                                                    topics.event_qos())
        if self._compiled_ticks:                  # the path's message order
            self.loop_stats.attach(self.inputs.tick_compiled(
                [self._reference_pub, self._target_pub], self._tick_native))

    def _tick(self, frame: Frame) -> None:
        if not self._publishing:                    # configured, never activated yet
            return
        if not self.active:
            self._reference_pub.publish(self._reference.no_plan(frame.stamp_ns))
            return
        msgs = frame.items
        start = time.perf_counter()
        try:
            state = self._decoder.state(msgs['joints'], msgs['odom'],
                                        {side: msgs[side.value] for side in Side})
        except BipedError as exc:
            self._no_plan(frame.stamp_ns, str(exc), self._reference.no_plan(frame.stamp_ns))
            return
        self._plan(state, None, start)

    def _tick_native(self, status: int | None = None) -> bool:
        """Every frame the compiled path has (decoded and its kinematics computed there),
        planned here; ``status``: of a frame the compiled tick took (NativeInputs.
        tick_compiled), finished here. Returns whether it acted on one."""
        path, acted, m = self._path, False, self._native
        while True:
            planned = False
            if status is None:
                if (stamp := path.next()) < 0:
                    return acted
                acted = True
                if not self._publishing:            # configured, never activated yet
                    continue
                if not self.active:
                    self._reference_pub.publish(path.no_plan())
                    continue
                start = time.perf_counter()
                problem = path.decode()
            else:                   # decoded, and at a touchdown planned, by the compiled tick
                acted, stamp = True, path.stamp_ns
                start = time.perf_counter() - path.fast_time_s
                problem = path.decode() if status == m.PLAN_TICK_UNDECODED else ''
                planned, status = status == m.PLAN_TICK_TOUCHDOWN, None
            if problem:
                self._no_plan(stamp, problem, path.no_plan())
            elif self._path_plans:
                self._plan_native(stamp, start, planned)
            else:
                self._plan(*paths.planner_inputs(path, len(self._model.joint_names)),
                           start)

    def _plan_native(self, stamp_ns: int, start: float, planned: bool) -> None:
        """The decoded frame planned by the path's compiled planner (``planned``: already,
        by the compiled tick with the command it holds): the reference's bytes in one call;
        the velocity command followed here (biped_core.velocity), and held by the path while
        it is steady."""
        path, velocity = self._path, self._velocity
        if (last := path.planned_stamp_ns) >= 0:
            velocity.followed(last)                 # the compiled ticks followed it to there
        if not path.planning:
            velocity.limit_to_reach(path.start_plan())
        command = velocity.update(stamp_ns)
        # planned: by the compiled tick, with the held command (the one update returns)
        reference = path.planned_reference() if planned else \
            path.plan(command.vx_mps, command.vy_mps)
        if (steady := velocity.steady()) is None:
            path.release_command()
        else:
            path.hold_command(steady.vx_mps, steady.vy_mps, steady.received_ns is not None,
                              steady.received_ns or 0, steady.timeout_ns)
        self.loop_stats.kernel(path.plan_time_s)     # the planner's update, timed by the path
        elapsed = time.perf_counter() - start
        self._reference_pub.publish(reference)
        o = self._plan_out
        values = path.plan_values.tolist()
        stance = Side.LEFT if values[o.stance_left] else Side.RIGHT
        ankles = path.body_values
        self._publish_extras(stamp_ns, bool(values[o.touchdown]), values[o.target], stance,
                             ankles[6:9] if stance is Side.LEFT else ankles[9:12],
                             path.target_due)
        self._follow_up(command, stance, int(values[o.step_index]), elapsed)

    def _no_plan(self, stamp_ns: int, cause: str, no_plan: bytes) -> None:
        """No plan for this state: say why, and answer explicitly (the controller does not
        wait for a plan that never comes)."""
        self.get_logger().error(f'no plan for stamp {stamp_ns}: {cause}',
                                throttle_duration_sec=1.0)
        self.loop_stats.fault(cause)
        self._reference_pub.publish(no_plan)

    def _plan(self, state: RobotState, body: BodyKinematics | None, start: float) -> None:
        """Plan for ``state`` (``body``: its kinematics, when the message path has them)
        and publish the reference and what a user sees of it."""
        try:
            self._state_ns = state.stamp_ns
            kernel = time.perf_counter()
            plan = self._planner.update(state, body)
            self.loop_stats.kernel(time.perf_counter() - kernel)
        except BipedError as exc:
            self._no_plan(state.stamp_ns, str(exc), self._reference.no_plan(state.stamp_ns))
            return
        elapsed = time.perf_counter() - start
        if self._path is not None:
            swing_ns = max(0, round(plan.swing_time_s * 1e9))
            self._reference_pub.publish(self._path.reference(
                plan.stance_side is Side.LEFT, plan.swing_position_world,
                plan.swing_velocity_world, swing_ns))
        else:
            self._reference_pub.publish(self._reference.encode(plan.reference(),
                                                               plan.swing_time_s))
        self._ticks += 1
        self._publish_extras(plan.stamp_ns, plan.touchdown, plan.foot_target_world,
                             plan.stance_side, plan.stance_foot_world,
                             self._ticks % self._target_every == 0)
        self._follow_up(plan.command, plan.stance_side, plan.step_index, elapsed)

    def _follow_up(self, command: CommandStatus, stance: Side, step_index: int,
                   elapsed: float) -> None:
        """What a user sees of a plan besides its messages: the command's clipping and
        staleness, the tick's statistics."""
        if command.clipped != self._clip_note:       # each new clipping: a WARN
            self._clip_note = command.clipped
            if command.clipped:
                self.get_logger().warn(f'cmd_vel clipped: {command.clipped}')
                self.loop_stats.warn(f'cmd_vel clipped: {command.clipped}')
        if command.stale:
            self.get_logger().warn('cmd_vel stale (none for velocity.timeout_s): stopping',
                                   throttle_duration_sec=5.0)
        self.loop_stats.tick(elapsed, None if not self.loop_stats.due else {
            'stance': stance.value, 'steps': str(step_index),
            'cmd_vel': f'{command.vx_mps:+.3f} {command.vy_mps:+.3f}'
                       + (' (clipped)' if command.clipped else '')
                       + (' (stale)' if command.stale else '')})

    def _publish_extras(self, stamp_ns: int, touchdown: bool, target_world, stance: Side,
                        stance_foot_world: np.ndarray, target_due: bool) -> None:
        """The foot target every ``publish_every`` plans (``target_due``), and each
        touchdown."""
        if target_due:
            if self._path is not None:
                self._target_pub.publish(self._path.foot_target(np.asarray(target_world)))
            else:
                self._target.set('point', list(target_world))
                self._target_pub.publish(self._target.serialize(stamp_ns))
        if touchdown:
            self._touchdowns += 1
            landed = TransformStamped()
            set_stamp(landed, stamp_ns)
            landed.header.frame_id = names.ODOM_FRAME
            landed.child_frame_id = self._model.sole_frame_name[stance]
            t = landed.transform.translation
            t.x, t.y, t.z = stance_foot_world.tolist()          # the ankle that just landed
            landed.transform.rotation.w = 1.0
            self._touchdown_pub.publish(landed)

    def own_stats(self) -> dict[str, Any]:
        """The steps, counted where they are decided: what a run without a bag reports."""
        return {'touchdowns': self._touchdowns}


def main(args: list[str] | None = None) -> int:
    return run_node('foot_placement_planner', FootPlacementPlannerNode, spin_events, args)


if __name__ == '__main__':
    raise SystemExit(main())
