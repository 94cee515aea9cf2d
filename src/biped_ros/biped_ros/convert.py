"""The one place where messages and core types are translated.

State: /joint_states (all joints, URDF order), /odom (base pose in odom, twist in base_link),
/foot_contact/{left,right} (force of the ground on the foot, sole frame). Commands:
/joint_commands, a JointState of named efforts stamped with the state it answers. Plans:
/planner/swing_reference, a MultiDOFJointTrajectory whose one joint name is the swing ankle
frame (``l_ankle`` / ``r_ankle``), with the reference position and velocity in odom.

Encoders keep one message object per topic and overwrite its fields: building a fresh
rclpy message costs up to 70 us (nav_msgs/Odometry). Decoders read the CDR bytes
(biped_ros.cdr).
"""
from __future__ import annotations

import array
from typing import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Transform, Twist, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from biped_core.errors import StateError
from biped_core.planner import SwingReference
from biped_core.side import Side
from biped_core.state import RobotState

from .cdr import JointStateData, OdometryData, SwingPointData, WrenchData
from .topics import BASE_FRAME, ODOM_FRAME


def ns_to_stamp(stamp_ns: int) -> Time:
    return Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)


def set_stamp(msg, stamp_ns: int) -> None:
    msg.header.stamp.sec = stamp_ns // 1_000_000_000
    msg.header.stamp.nanosec = stamp_ns % 1_000_000_000


def stamp_to_ns(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def doubles(values: np.ndarray) -> array.array:
    return array.array('d', np.ascontiguousarray(values, dtype=np.float64).tobytes())


class StateEncoder:
    """RobotState -> /joint_states, /odom, /foot_contact/* messages (reused objects)."""

    def __init__(self, joint_names: Sequence[str]) -> None:
        self.joints = JointState()
        self.joints.name = list(joint_names)
        self.odom = Odometry()
        self.odom.header.frame_id = ODOM_FRAME
        self.odom.child_frame_id = BASE_FRAME
        self.contacts = {side: WrenchStamped() for side in Side}
        for side, msg in self.contacts.items():
            msg.header.frame_id = side.prefix + 'sole'

    def joint_state(self, state: RobotState, effort: np.ndarray) -> JointState:
        msg = self.joints
        set_stamp(msg, state.stamp_ns)
        msg.position = doubles(state.joint_position_rad)
        msg.velocity = doubles(state.joint_velocity_radps)
        msg.effort = doubles(effort)
        return msg

    def odometry(self, state: RobotState) -> Odometry:
        msg = self.odom
        set_stamp(msg, state.stamp_ns)
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        p.x, p.y, p.z = state.base_position_world.tolist()
        q.x, q.y, q.z, q.w = state.base_quat_xyzw.tolist()
        lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
        lin.x, lin.y, lin.z = state.base_linear_velocity_body.tolist()
        ang.x, ang.y, ang.z = state.base_angular_velocity_body.tolist()
        return msg

    def contact(self, state: RobotState, side: Side) -> WrenchStamped:
        """Point foot: the force only; the torque about the sole origin is zero."""
        msg = self.contacts[side]
        set_stamp(msg, state.stamp_ns)
        f = msg.wrench.force
        f.x, f.y, f.z = state.foot_force_sole[side].tolist()
        return msg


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
    def __init__(self, names: Sequence[str]) -> None:
        self.msg = JointState()
        self.msg.name = list(names)

    def encode(self, stamp_ns: int, torque_nm: np.ndarray) -> JointState:
        set_stamp(self.msg, stamp_ns)
        self.msg.effort = doubles(torque_nm)
        return self.msg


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
    def __init__(self) -> None:
        self.msg = MultiDOFJointTrajectory()
        self.msg.header.frame_id = ODOM_FRAME
        point = MultiDOFJointTrajectoryPoint()
        point.transforms = [Transform()]
        point.velocities = [Twist()]
        point.transforms[0].rotation.w = 1.0
        self.msg.points = [point]

    def encode(self, ref: SwingReference, swing_time_s: float) -> MultiDOFJointTrajectory:
        msg = self.msg
        set_stamp(msg, ref.stamp_ns)
        msg.joint_names = [ref.stance_side.other.prefix + 'ankle']
        point = msg.points[0]
        t = point.transforms[0].translation
        t.x, t.y, t.z = ref.swing_position_world.tolist()
        v = point.velocities[0].linear
        v.x, v.y, v.z = ref.swing_velocity_world.tolist()
        ns = max(0, round(swing_time_s * 1e9))
        point.time_from_start.sec = ns // 1_000_000_000
        point.time_from_start.nanosec = ns % 1_000_000_000
        return msg


def swing_reference(data: SwingPointData) -> SwingReference:
    if len(data.joint_names) != 1 or data.joint_names[0] not in ('l_ankle', 'r_ankle') \
            or not data.translations or not data.linear_velocities:
        raise StateError(f'{data.joint_names}: a swing reference names one swing ankle '
                         "('l_ankle' or 'r_ankle') and has a point with a transform and a "
                         'velocity')
    swing = Side.LEFT if data.joint_names[0] == 'l_ankle' else Side.RIGHT
    return SwingReference(data.stamp_ns, swing.other, np.array(data.translations[0]),
                          np.array(data.linear_velocities[0]))
