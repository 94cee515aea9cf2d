"""driver_template: a robot driver that meets the driver contract (docs/driver.md), in the
three calls of the hardware boundary (biped_ros.driver_node.Hardware). For a robot, replace
:class:`InMemoryPlant`'s ``read``, ``write`` and ``hold_safe`` with the robot's; the node,
its topics, the watchdog, the safe command and the 1 kHz loop are DriverNode's, and
`biped conformance` passes on it as it is.

As shipped it drives a robot hung from its torso in memory, each joint a damped inertia, so
it runs anywhere:

    ros2 run biped_ros driver_template --ros-args --params-file config/biped.yaml

Real time only (a robot has no lock-step): it ticks on the monotonic clock every
``control_period_s`` and stamps each tick's messages alike with that clock.
"""
from __future__ import annotations

import time

import numpy as np

from biped_core.model import RobotModel
from biped_core.robot import RobotConfig
from biped_core.sensors import SensorFrame
from biped_core.side import Side

from .driver_node import DriverNode
from .node_config import DriverConfig
from .node_tools import make_executor, run_node, urdf_path
from .params import declare_config

GRAVITY_BODY = np.array([0.0, 0.0, 9.81])      # a hanging, upright torso's accelerometer


class InMemoryPlant:
    """Stands in for the hardware: a torso hung still in the air, every joint a unit inertia
    with viscous friction, driven by the applied torque, from zero (within the URDF's
    limits); the feet touch nothing."""

    def __init__(self, model: RobotModel, period_s: float) -> None:
        self.joint_names, self.actuated_names = model.joint_names, model.actuated_names
        self.sole_frames = model.sole_frame_name
        self.effort_limit_nm = np.asarray(model.limits.effort_nm, dtype=float)
        self._actuated = np.asarray(model.actuated_index)
        self._dt = period_s
        full = model.full
        self.position_rad = np.clip(0.0, full.lowerPositionLimit[7:],
                                    full.upperPositionLimit[7:])
        self.velocity_radps = np.zeros(len(self.joint_names))

    # --- HARDWARE CALL 1 of 3: read the sensors, all for this tick, stamped alike (S1) ------
    def read(self) -> SensorFrame:
        return SensorFrame(time.monotonic_ns(), np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3),
                           GRAVITY_BODY.copy(), self.position_rad.copy(),
                           self.velocity_radps.copy(), {s: np.zeros(3) for s in Side})

    # --- HARDWARE CALL 2 of 3: the motor drivers' torques (actuated joints, model order) ---
    def write(self, torque_nm: np.ndarray, periods: int = 1) -> None:
        acceleration = -2.0 * self.velocity_radps       # one period of the hung robot
        acceleration[self._actuated] += torque_nm
        self.velocity_radps += acceleration * self._dt
        self.position_rad += self.velocity_radps * self._dt

    # --- HARDWARE CALL 3 of 3: the safe command (joint damping), every safe tick ------------
    def hold_safe(self, torque_nm: np.ndarray, periods: int = 1) -> None:
        self.write(torque_nm, periods)       # a robot: also brakes, a drive's own damping


class DriverTemplateNode(DriverNode):
    def __init__(self) -> None:
        super().__init__('driver_template')
        period_s = declare_config(self, DriverConfig).control_period_s
        self.model = RobotModel(urdf_path(self.node_config),
                                robot=declare_config(self, RobotConfig, prefix='robot.'))
        self.attach(InMemoryPlant(self.model, period_s), period_s, None)
        self.timing = self.realtime_timing(self.safety_config.command_source)


def spin_driver(nodes: list) -> None:
    """The driver's loop on the monotonic clock; messages are served between ticks."""
    executor = make_executor(nodes)
    nodes[0].run(lambda timeout_s: executor.spin_once(timeout_sec=timeout_s),
                 executor.spin_until)


def main(args: list[str] | None = None) -> int:
    return run_node('driver_template', DriverTemplateNode, spin_driver, args)


if __name__ == '__main__':
    raise SystemExit(main())
