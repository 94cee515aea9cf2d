"""ros2_control_adapter: a robot driven by ros2_control plugs into this stack unchanged.

ros2_control side (the robot's controller manager):
  - ``joint_state_broadcaster`` publishes /joint_states: our contract's topic already;
  - ``imu_sensor_broadcaster`` publishes ``imu_topic`` (sensor_msgs/Imu): relayed to /imu;
  - two ``force_torque_sensor_broadcaster`` publish ``left_wrench_topic`` and
    ``right_wrench_topic`` (geometry_msgs/WrenchStamped; set their frame_id to l_sole and
    r_sole): relayed to /foot_contact/left and /right;
  - a ``JointGroupEffortController`` subscribes ``commands_topic``
    (std_msgs/Float64MultiArray, one effort per joint in the order of its ``joints``
    parameter): our /joint_commands, checked (biped_core.safety.DriverSafety: whom to obey,
    names, finite values) and reordered to ``joints``.

A JointGroupEffortController keeps its last command when commands stop; the contract wants
the safe command (joint damping) after the watchdog, so the adapter keeps the watchdog: on
every /joint_states it decides, and while no valid command has come for
``command_watchdog_s`` it sends the damping torque of the measured joint velocities itself.
A driver of its own kind (biped_ros.driver_node): the controller manager's loop is the
robot's, so it has no loop of its own and publishes no /joint_states; its hardware is the
effort controller (:class:`EffortController`). docs/driver.md, "ros2_control".
"""
from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray

from biped_core.errors import ConfigError, StateError
from biped_core.robot import RobotConfig
from biped_core.model import RobotModel
from biped_core.side import Side
from biped_wire import names
from biped_wire.cdr import read_joint_state

from . import topics
from .driver_node import DriverNode
from .node_config import AdapterConfig
from .node_tools import run_node, spin_events, urdf_path
from .params import declare_config


class EffortController:
    """The adapter's hardware: ros2_control's JointGroupEffortController, one effort per
    joint of its ``joints``, in that order (the sensors are relayed, not read: no read())."""

    def __init__(self, node: DriverNode, model: RobotModel, config: AdapterConfig) -> None:
        self.joint_names, self.actuated_names = model.joint_names, model.actuated_names
        self.sole_frames = model.sole_frame_name
        self.effort_limit_nm = np.asarray(model.limits.effort_nm, dtype=float)
        actuated = list(self.actuated_names)
        joints = list(config.joints) or actuated      # empty: the robot file's order
        unknown = sorted(set(joints) ^ set(actuated))
        if unknown or len(joints) != len(actuated):
            raise ConfigError(f'joints {joints} must name the actuated joints '
                              f'{actuated}, each once (differ: {unknown})')
        self._order = [actuated.index(j) for j in joints]   # ours -> theirs
        self._out = node.create_publisher(Float64MultiArray, config.commands_topic,
                                          topics.ROS2_CONTROL)
        self._message = Float64MultiArray()

    def write(self, torque_nm: np.ndarray, periods: int = 1) -> None:
        self._message.data = torque_nm[self._order].tolist()
        self._out.publish(self._message)

    hold_safe = write


class Ros2ControlAdapterNode(DriverNode):
    def __init__(self) -> None:
        super().__init__('ros2_control_adapter')
        self.cfg = declare_config(self, AdapterConfig)
        model = RobotModel(urdf_path(self.node_config),
                           robot=declare_config(self, RobotConfig, prefix='robot.'))
        self.attach(EffortController(self, model, self.cfg), None, None, publish_state=False)
        qos = topics.ROS2_CONTROL
        stream = topics.stream_qos('realtime')
        self._imu = self.create_publisher(Imu, names.IMU, stream)
        self._wrench = {s: self.create_publisher(WrenchStamped, names.FOOT_CONTACT[s], stream)
                        for s in Side}
        self.create_subscription(Imu, self.cfg.imu_topic, self._imu.publish, qos, raw=True)
        for side, topic in ((Side.LEFT, self.cfg.left_wrench_topic),
                            (Side.RIGHT, self.cfg.right_wrench_topic)):
            self.create_subscription(WrenchStamped, topic, self._wrench[side].publish, qos,
                                     raw=True)
        self.create_subscription(JointState, names.JOINT_STATES, self._on_state,
                                 topics.stream_subscription_qos('realtime'), raw=True)
        self._command: np.ndarray | None = None
        self._joint_index: np.ndarray | None = None

    def command_accepted(self, stamp_ns: int, torque_nm: np.ndarray) -> None:
        """Passed on at once (the effort controller keeps it) unless the robot is held
        safe."""
        self._command = torque_nm
        if not self.safety.supervisor.safe:
            self.hardware.write(torque_nm)

    def _on_state(self, data: bytes) -> None:
        """The watchdog, once per /joint_states: damping while commands are missing."""
        start = time.perf_counter()
        try:
            msg = read_joint_state(data)
            if self._joint_index is None:
                self._joint_index = np.array([list(msg.name).index(n)
                                              for n in self.hardware.actuated_names])
            velocity = msg.velocity[self._joint_index]
        except (StateError, ValueError, IndexError) as exc:
            self.report_error(f'/joint_states unusable for the watchdog: {exc}')
            return
        decision = self.safety.decide(time.monotonic_ns(), self._command, velocity)
        self.report_safety(decision, msg.stamp_ns / 1e9)
        if decision.safe:
            self.hardware.hold_safe(decision.torque_nm)
        self.loop_stats.tick(time.perf_counter() - start)


def main(args: list[str] | None = None) -> int:
    return run_node('ros2_control_adapter', Ros2ControlAdapterNode, spin_events, args)


if __name__ == '__main__':
    raise SystemExit(main())
