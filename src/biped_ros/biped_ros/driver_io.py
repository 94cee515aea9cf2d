"""The topics a robot driver publishes, as one object any driver can use (the simulator
bridge here): /joint_states, /foot_contact/{left,right}, /imu and /clock, from what the
robot senses (biped_core.sensors.SensorFrame), as serialized templates (biped_wire.cdr) or
with ``compiled`` in one call of biped_native (biped_wire.paths); and /joint_commands as any
driver takes them (:class:`CommandIntake`). A driver publishes no /odom: the
state_estimator does, from these."""
from __future__ import annotations

import operator

from typing import Callable, Mapping

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from biped_core.errors import StateError
from biped_core.safety import CommandAuthority
from biped_core.sensors import SensorFrame
from biped_core.side import Side
from biped_wire import names
from biped_wire.cdr import JointStateData, clock_template, imu_template, read_joint_state
from biped_wire.convert import StateEncoder, command_torques

from . import topics


class StatePublisher:
    def __init__(self, node: Node, joint_names: tuple[str, ...],
                 sole_frames: Mapping[Side, str], timing_mode: str,
                 imu_topic: str = names.IMU,
                 contact_topics: dict[Side, str] | None = None,
                 qos: QoSProfile | None = None, compiled: bool = False) -> None:
        """``sole_frames``: the frame of each foot's force (the robot's); ``imu_topic``,
        ``contact_topics``, ``qos``: other names and QoS for those streams
        (a driver that publishes as ros2_control's broadcasters do); ``compiled``: encode
        them in one call of biped_native (the node's message_path)."""
        qos = qos or topics.stream_qos(timing_mode)
        self.joints = node.create_publisher(JointState, names.JOINT_STATES, qos)
        contact_topics = contact_topics or names.FOOT_CONTACT
        self.contacts = {s: node.create_publisher(WrenchStamped, contact_topics[s], qos)
                         for s in Side}
        self.imu = node.create_publisher(Imu, imu_topic, qos)
        self.clock = node.create_publisher(Clock, names.CLOCK, 10)
        self._encoder = StateEncoder(joint_names, sole_frames)
        self._imu = imu_template(names.BASE_FRAME)
        self._clock = clock_template()
        self._native = self._outbox = None
        if compiled:           # encoded and published in one compiled call (_rcl.Outbox)
            from biped_wire.paths import module
            from .sources import rcl_module
            m = module()
            self._native = m.SensorEncoder(list(joint_names), names.BASE_FRAME,
                                           *(sole_frames[s] for s in Side))
            self._clock_flag = m.SENSOR_CLOCK
            self._outbox_publishers = self._publishers()
            self._outbox = rcl_module().Outbox(*self._native.outbox, [
                p.handle.pointer for p in self._outbox_publishers])

    @property
    def native(self):
        """The compiled encoder (biped_native._paths.SensorEncoder), or None."""
        return self._native

    @property
    def outbox(self):
        """Its messages' compiled publish (biped_native._rcl.Outbox), or None."""
        return self._outbox

    @property
    def clock_flag(self) -> int:
        return self._clock_flag

    def _publishers(self) -> tuple:
        return (self.imu, self.joints, self.contacts[Side.LEFT], self.contacts[Side.RIGHT],
                self.clock)

    def publish(self, frame: SensorFrame, effort_nm: np.ndarray, clock: bool = True) -> bytes:
        """Publish the sensors of one tick; returns the /joint_states bytes (for a digest).
        ``effort_nm``: every joint's applied torque; ``clock``: /clock too this tick."""
        if self._native is not None:
            return self._publish_native(frame, effort_nm, clock)
        enc = self._encoder
        imu = self._imu
        imu.set('orientation', frame.imu_orientation_xyzw.tolist())
        imu.set('angular_velocity', frame.imu_angular_velocity_body.tolist())
        imu.set('linear_acceleration', frame.imu_linear_acceleration_body.tolist())
        self.imu.publish(imu.serialize(frame.stamp_ns))
        joints = enc.joint_state(frame, effort_nm)
        self.joints.publish(joints)
        for side in Side:
            self.contacts[side].publish(enc.contact(frame, side))
        if clock:
            self.clock.publish(self._clock.serialize(frame.stamp_ns))
        return joints

    def _publish_native(self, frame: SensorFrame, effort_nm: np.ndarray, clock: bool) -> bytes:
        enc = self._native
        forces = frame.foot_force_sole
        enc.encode(frame.stamp_ns, frame.imu_orientation_xyzw, frame.imu_angular_velocity_body,
                   frame.imu_linear_acceleration_body, frame.joint_position_rad,
                   frame.joint_velocity_radps, effort_nm, forces[Side.LEFT], forces[Side.RIGHT])
        current = self._publishers()
        if all(map(operator.is_, current, self._outbox_publishers)):
            self._outbox.publish(self._clock_flag if clock else 0)
            return enc.joints
        # a publisher was replaced (a driver's own, or one that publishes nothing): the
        # outbox holds the ones it was made with, so each goes through its publisher here
        messages = (enc.imu, enc.joints, enc.contact(0), enc.contact(1),
                    *((enc.clock(frame.stamp_ns),) if clock else ()))
        for publisher, data in zip(current, messages):
            publisher.publish(data)
        return messages[1]

    def flush(self, timeout_s: float = 2.0) -> None:
        """Wait until every reliable subscriber (a recorder) has acknowledged."""
        for pub in (self.joints, self.imu, *self.contacts.values()):
            pub.wait_for_all_acked(Duration(seconds=timeout_s))


def read_command(data: bytes, authority: CommandAuthority, actuated_names,
                 report: Callable[[str], None]) -> tuple[JointStateData, np.ndarray] | None:
    """A /joint_commands message as any driver takes it (docs/driver.md, K1-K4): decoded, from
    the one commander, one finite effort per actuated joint (``actuated_names`` order). None
    when rejected; ``report(text)`` says why (the first rejection of each foreign commander,
    every malformed command: throttle it)."""
    try:
        msg = read_joint_state(data)
        if not authority.accepts(msg.frame_id):
            if authority.first_rejection(msg.frame_id):
                report(f'rejected /joint_commands from {msg.frame_id!r}: only '
                       f'{authority.source!r} may command this robot')
            return None
        return msg, command_torques(msg, actuated_names)
    except StateError as exc:
        report(f'rejected command: {exc}')
        authority.invalid()
        return None


class CommandIntake:
    """/joint_commands as any driver takes them (docs/driver.md, K1-K4), compiled when
    ``compiled`` (biped_native's CommandReader): what it refuses is given to the reference,
    :func:`read_command`, which reports why exactly as it always does."""

    def __init__(self, authority: CommandAuthority, actuated_names,
                 report: Callable[[str], None], compiled: bool) -> None:
        self._authority = authority
        self._names = tuple(actuated_names)
        self._report = report
        self._reader = None
        if compiled:
            from biped_wire.paths import module
            self._reader = module().CommandReader(list(self._names))

    def read(self, data: bytes) -> tuple[int, np.ndarray] | None:
        """(stamp [ns], torques in actuated order: a fresh array), or None: rejected."""
        reader = self._reader
        if reader is not None and reader.read(data) == 0:
            authority = self._authority
            if authority.accepts(reader.frame_id):
                return reader.stamp_ns, np.array(reader.torque)
            if authority.first_rejection(reader.frame_id):
                self._report(f'rejected /joint_commands from {reader.frame_id!r}: only '
                             f'{authority.source!r} may command this robot')
            return None
        got = read_command(data, self._authority, self._names, self._report)
        return None if got is None else (got[0].stamp_ns, got[1])
