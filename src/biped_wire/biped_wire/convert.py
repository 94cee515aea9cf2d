"""The one place where messages and core types are translated.

State: /joint_states (all joints, URDF order), /odom (base pose in odom, twist in base_link),
/foot_contact/{left,right} (force of the ground on the foot, sole frame). Commands:
/joint_commands, a JointState of named efforts stamped with the state it answers. Plans:
/planner/swing_reference, a MultiDOFJointTrajectory whose one joint name is the swing foot's
contact frame (the robot's ``contact_frames``: the paper's robot ``l_ankle`` / ``r_ankle``),
with the reference position and velocity in odom. The frame names are the robot's
(biped_core.robot): passed in, never written here.

Encoders pack the numbers into fixed-layout serialized templates and publish the bytes;
decoders read the CDR bytes (biped_wire.cdr): rclpy's Python message objects cost more than
a WBOS tick per message (`bench/message_cost.py`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from biped_core.errors import StateError
from biped_core.planner import SwingReference
from biped_core.sensors import SensorFrame
from biped_core.side import Side
from biped_core.state import RobotState

from .cdr import (JointStateData, OdometryData, SwingPointData, WrenchData,
                  joint_state_template, no_plan_template, odometry_template,
                  swing_reference_template, wrench_stamped_template)
from .names import BASE_FRAME, ODOM_FRAME


def set_stamp(msg, stamp_ns: int) -> None:
    msg.header.stamp.sec = stamp_ns // 1_000_000_000
    msg.header.stamp.nanosec = stamp_ns % 1_000_000_000


def stamp_to_ns(stamp) -> int:
    """A builtin_interfaces/Time (any object with ``sec`` and ``nanosec``) in nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class StateEncoder:
    """RobotState -> serialized /joint_states, /odom, /foot_contact/* (fixed templates)."""

    def __init__(self, joint_names: Sequence[str],
                 sole_frames: Mapping[Side, str] | None = None) -> None:
        """``sole_frames``: each foot's sensor frame (the robot's; none: no contacts)."""
        n = len(joint_names)
        self._joints = joint_state_template('', list(joint_names), n, n, n)
        self._odom = odometry_template(ODOM_FRAME, BASE_FRAME)
        self._contacts = {side: wrench_stamped_template(frame)
                          for side, frame in (sole_frames or {}).items()}

    def joint_state(self, state: RobotState | SensorFrame, effort: np.ndarray) -> bytes:
        t = self._joints
        t.set('position', state.joint_position_rad.tolist())
        t.set('velocity', state.joint_velocity_radps.tolist())
        t.set('effort', effort.tolist())
        return t.serialize(state.stamp_ns)

    def odometry(self, state: RobotState) -> bytes:
        return self.odometry_values(np.concatenate((
            state.base_position_world, state.base_quat_xyzw, state.base_linear_velocity_body,
            state.base_angular_velocity_body)), state.stamp_ns)

    def odometry_values(self, base: np.ndarray, stamp_ns: int) -> bytes:
        """:meth:`odometry` of a base as 13 values: position (world), orientation (x, y, z,
        w), linear and angular velocity (body)."""
        t = self._odom
        t.set('pose', base[0:7].tolist())
        t.set('twist', base[7:13].tolist())
        return t.serialize(stamp_ns)

    def contact(self, state: RobotState | SensorFrame, side: Side) -> bytes:
        """Point foot: the force only; the torque about the sole origin is zero."""
        t = self._contacts[side]
        t.set('wrench', state.foot_force_sole[side].tolist() + [0.0, 0.0, 0.0])
        return t.serialize(state.stamp_ns)


class StateDecoder:
    """RobotState from decoded messages, joints reordered by name to the model's order."""

    def __init__(self, joint_names: Sequence[str]) -> None:
        self._names = tuple(joint_names)
        self._cached_names: list[str] | None = None
        self._index = np.arange(len(self._names))

    def joints(self, msg: JointStateData) -> tuple[np.ndarray, np.ndarray]:
        if msg.name != self._cached_names:
            self._index = self._index_of(msg.name)
            self._cached_names = list(msg.name)
        n = len(msg.name)
        if msg.position.shape != (n,) or msg.velocity.shape != (n,):
            raise StateError(f'/joint_states has {n} names but {msg.position.size} positions '
                             f'and {msg.velocity.size} velocities')
        return msg.position[self._index], msg.velocity[self._index]

    def _index_of(self, names: list[str]) -> np.ndarray:
        missing = [n for n in self._names if n not in names]
        if missing:
            raise StateError(f'/joint_states lacks joint(s) {missing}; expected all of '
                             f'{list(self._names)}')
        return np.array([names.index(n) for n in self._names])

    def state(self, joints: JointStateData, odom: OdometryData,
              contacts: dict[Side, WrenchData] | None = None) -> RobotState:
        if not odom.valid:
            raise StateError('/odom: the state estimate is marked invalid (pose covariance[0] '
                             '< 0; the state_estimator\'s diagnostics say why)')
        pos, vel = self.joints(joints)
        return RobotState(
            stamp_ns=joints.stamp_ns,
            base_position_world=np.array(odom.position),
            base_quat_xyzw=np.array(odom.orientation_xyzw),
            base_linear_velocity_body=np.array(odom.linear),
            base_angular_velocity_body=np.array(odom.angular),
            joint_position_rad=pos, joint_velocity_radps=vel,
            foot_force_sole={side: np.array(m.force) for side, m in (contacts or {}).items()})


class CommandEncoder:
    """/joint_commands: named efforts; header.frame_id names the commanding node (the
    bridge accepts commands from its ``command_source`` only)."""

    def __init__(self, names: Sequence[str], source: str = '') -> None:
        self._template = joint_state_template(source, list(names), 0, 0, len(names))

    def encode(self, stamp_ns: int, torque_nm: np.ndarray) -> bytes:
        self._template.set('effort', torque_nm.tolist())
        return self._template.serialize(stamp_ns)


def command_torques(msg: JointStateData, names: Sequence[str]) -> np.ndarray:
    """Efforts in ``names`` order; unknown, missing or non-finite entries are rejected."""
    given = list(msg.name)
    unknown = sorted(set(given) - set(names))
    if unknown:
        raise StateError(f'/joint_commands names unknown joint(s) {unknown}; the actuated '
                         f'joints are {list(names)}')
    missing = [n for n in names if n not in given]
    if missing or msg.effort.shape != (len(given),):
        raise StateError(f'/joint_commands must give one effort for each of {list(names)}; '
                         f'missing {missing}, {msg.effort.size} efforts for {len(given)} names')
    torque = msg.effort[[given.index(n) for n in names]]
    if not np.all(np.isfinite(torque)):
        raise StateError(f'/joint_commands efforts are not finite: {torque}')
    return torque


class SwingReferenceEncoder:
    def __init__(self, swing_frames: Mapping[Side, str]) -> None:
        """``swing_frames``: each foot's contact frame, which names the swing foot."""
        self._templates = {side: swing_reference_template(swing_frames[side]) for side in Side}
        self._no_plan = no_plan_template(ODOM_FRAME)

    def no_plan(self, stamp_ns: int) -> bytes:
        """The answer to a state the planner could not plan for (no joint, no point)."""
        return self._no_plan.serialize(stamp_ns)

    def encode(self, ref: SwingReference, swing_time_s: float) -> bytes:
        t = self._templates[ref.stance_side.other]
        t.set('transform', ref.swing_position_world.tolist() + [0.0, 0.0, 0.0, 1.0])
        t.set('twist', ref.swing_velocity_world.tolist() + [0.0, 0.0, 0.0])
        t.set_duration('time_from_start', max(0, round(swing_time_s * 1e9)))
        return t.serialize(ref.stamp_ns)


@dataclass(frozen=True)
class NoPlan:
    """The planner answered the state of ``stamp_ns`` without a plan (its log says why)."""

    stamp_ns: int


def plan_message(data: SwingPointData, swing_frames: Mapping[Side, str]
                 ) -> SwingReference | NoPlan:
    """/planner/swing_reference: a plan, or the planner's explicit "no plan" (an empty
    trajectory). ``swing_frames``: each foot's contact frame (the robot's)."""
    if not data.joint_names and not data.translations:
        return NoPlan(data.stamp_ns)
    return swing_reference(data, swing_frames)


def swing_reference(data: SwingPointData, swing_frames: Mapping[Side, str]) -> SwingReference:
    name = data.joint_names[0] if len(data.joint_names) == 1 else None
    swing = Side.LEFT if name == swing_frames[Side.LEFT] else \
        Side.RIGHT if name == swing_frames[Side.RIGHT] else None
    if swing is None or not data.translations or not data.linear_velocities:
        raise StateError(f'{data.joint_names}: a swing reference names one swing foot '
                         f'({" or ".join(repr(f) for f in swing_frames.values())}) and has a '
                         'point with a transform and a velocity')
    return SwingReference(data.stamp_ns, swing.other, np.array(data.translations[0]),
                          np.array(data.linear_velocities[0]))
