"""The topics a robot driver publishes, as one object any driver can use (the simulator
bridge here): /joint_states, /foot_contact/{left,right}, /imu and /clock, from what the
robot senses (biped_core.sensors.SensorFrame), as serialized templates (biped_ros.cdr).
A driver publishes no /odom: the state_estimator does, from these."""
from __future__ import annotations

from typing import Callable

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

from . import topics
from .cdr import JointStateData, clock_template, imu_template, read_joint_state
from .convert import StateEncoder, command_torques


class StatePublisher:
    def __init__(self, node: Node, joint_names: tuple[str, ...], timing_mode: str,
                 imu_topic: str = topics.IMU,
                 contact_topics: dict[Side, str] | None = None,
                 qos: QoSProfile | None = None) -> None:
        """``imu_topic``, ``contact_topics``, ``qos``: other names and QoS for those streams
        (a driver that publishes as ros2_control's broadcasters do)."""
        qos = qos or topics.stream_qos(timing_mode)
        self.joints = node.create_publisher(JointState, topics.JOINT_STATES, qos)
        contact_topics = contact_topics or topics.FOOT_CONTACT
        self.contacts = {s: node.create_publisher(WrenchStamped, contact_topics[s], qos)
                         for s in Side}
        self.imu = node.create_publisher(Imu, imu_topic, qos)
        self.clock = node.create_publisher(Clock, topics.CLOCK, 10)
        self._encoder = StateEncoder(joint_names)
        self._imu = imu_template(topics.BASE_FRAME)
        self._clock = clock_template()

    def publish(self, frame: SensorFrame, effort_nm: np.ndarray, clock: bool = True) -> bytes:
        """Publish the sensors of one tick; returns the /joint_states bytes (for a digest).
        ``effort_nm``: every joint's applied torque; ``clock``: /clock too this tick."""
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
