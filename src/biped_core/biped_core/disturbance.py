"""What a scenario does to the robot: sensor noise on the measured state and pushes on the
torso. Used identically by the core runner and the simulator bridge node."""
from __future__ import annotations

import math

import numpy as np

from .quaternion import tilt_of_xyzw
from .scenario import NoiseConfig, PushConfig, ScenarioConfig
from .state import RobotState


class SensorNoise:
    """Zero-mean white noise on measured joint positions and velocities (paper V.A)."""

    def __init__(self, config: NoiseConfig, seed: int) -> None:
        self._config = config
        self._rng = np.random.default_rng(seed)

    def measure(self, state: RobotState) -> RobotState:
        cfg = self._config
        if not cfg.enabled:
            return state
        n = state.joint_position_rad.shape[0]
        pos = state.joint_position_rad + self._rng.normal(0.0, cfg.scale * cfg.position_std_rad,
                                                          n)
        vel = state.joint_velocity_radps + self._rng.normal(
            0.0, cfg.scale * cfg.velocity_std_radps, n)
        return RobotState(state.stamp_ns, state.base_position_world, state.base_quat_xyzw,
                          state.base_linear_velocity_body, state.base_angular_velocity_body,
                          pos, vel, state.foot_force_sole)


class PushSchedule:
    """A constant force on the torso CoM for ``duration_s`` from ``time_s`` (whole ticks)."""

    def __init__(self, config: PushConfig, control_period_s: float) -> None:
        self._config = config
        self._period_s = control_period_s
        self.ticks = max(1, round(config.duration_s / control_period_s))
        self._start = round(config.time_s / control_period_s)
        self._force = (config.impulse_Ns / (self.ticks * control_period_s)
                       * np.array([math.cos(math.radians(config.direction_deg)),
                                   math.sin(math.radians(config.direction_deg)), 0.0]))

    def force_at(self, tick: int) -> np.ndarray | None:
        """World force [N] during control tick ``tick``, or None."""
        if self._config.enabled and self._start <= tick < self._start + self.ticks:
            return self._force
        return None

    def applied_impulse_Ns(self, ticks_applied: int) -> float:
        return float(np.linalg.norm(self._force)) * ticks_applied * self._period_s


def has_fallen(state: RobotState, scenario: ScenarioConfig) -> bool:
    """Torso below ``fall_base_height_m`` or tilted beyond ``fall_tilt_rad``."""
    return bool(state.base_position_world[2] < scenario.fall_base_height_m
                or tilt_of_xyzw(state.base_quat_xyzw) > scenario.fall_tilt_rad)
