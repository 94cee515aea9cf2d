"""What a scenario does to the robot: sensor noise on the measured state and pushes on the
torso, and the terrain. Used by the scenario simulator (scenario_sim.py)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from biped_core.quaternion import tilt_of_xyzw
from biped_core.side import Side
from biped_core.state import RobotState

from .plant import MujocoSim
from .plant_model import Box
from .scenario import NoiseConfig, PushConfig, ScenarioConfig, TerrainConfig


NOISE_JOINT_KINDS = ('hip_roll', 'hip_pitch', 'knee')


class SensorNoise:
    """Zero-mean white noise on measured joint positions and velocities (paper V.A).

    Standard deviations per joint kind (NoiseConfig); passive joints get none (the
    controller does not read them). The draws come a block of ticks at a time, refilled in
    place (the bridge's compiled tick reads them, and the next one's index, where they are):
    the same numbers, in the same order, as n for the positions and n for the velocities a
    tick.
    """

    BLOCK = 256                 # ticks drawn at once

    def __init__(self, config: NoiseConfig, seed: int, joint_names: tuple[str, ...]) -> None:
        self._config = config
        self._rng = np.random.default_rng(seed)
        self._n = len(joint_names)
        self.draws = np.zeros(2 * self._n * self.BLOCK)
        self.counters = np.array([len(self.draws)], dtype=np.int64)    # the next draw
        kinds = [name[2:] for name in joint_names]
        self._pos_std = config.scale * np.array(
            [config.position_std_rad[NOISE_JOINT_KINDS.index(k)] if k in NOISE_JOINT_KINDS
             else 0.0 for k in kinds])
        self._vel_std = config.scale * np.array(
            [config.velocity_std_radps[NOISE_JOINT_KINDS.index(k)] if k in NOISE_JOINT_KINDS
             else 0.0 for k in kinds])

    @property
    def enabled(self) -> bool:
        return self._config.enabled

    @property
    def stds(self) -> tuple[np.ndarray, np.ndarray]:
        """(position, velocity) standard deviations per joint."""
        return self._pos_std, self._vel_std

    def _tick_draws(self) -> np.ndarray:
        """This tick's 2n draws: the positions' then the velocities'."""
        n2, draws = 2 * self._n, self.draws
        i = int(self.counters[0])
        if i + n2 > len(draws):
            draws[:] = self._rng.standard_normal(len(draws))
            i = 0
        self.counters[0] = i + n2
        return draws[i:i + n2]

    def measure_values(self, values: np.ndarray, n: int) -> np.ndarray:
        """:meth:`measure` on a state's values (biped_sim.plant.MujocoSim.observe_values: the
        n joint positions from 13, the velocities after them): the same draws, in order."""
        if not self._config.enabled:
            return values
        d = self._tick_draws()
        out = values.copy()
        out[13:13 + n] = values[13:13 + n] + self._pos_std * d[:n]
        out[13 + n:13 + 2 * n] = values[13 + n:13 + 2 * n] + self._vel_std * d[n:]
        return out

    def measure(self, state: RobotState) -> RobotState:
        if not self._config.enabled:
            return state
        n = state.joint_position_rad.shape[0]
        d = self._tick_draws()
        pos = state.joint_position_rad + self._pos_std * d[:n]
        vel = state.joint_velocity_radps + self._vel_std * d[n:]
        return RobotState(state.stamp_ns, state.base_position_world, state.base_quat_xyzw,
                          state.base_linear_velocity_body, state.base_angular_velocity_body,
                          pos, vel, state.foot_force_sole)


@dataclass(frozen=True)
class Push:
    time_s: float
    impulse_Ns: float            # applied: force x ticks x period
    direction_deg: float


class PushSchedule:
    """A constant force on the torso CoM for ``duration_s`` from ``time_s`` (whole ticks).
    It counts the ticks it has applied, so :meth:`applied` is the record of what happened
    (a run that ends early applies less)."""

    def __init__(self, config: PushConfig, control_period_s: float) -> None:
        self._config = config
        self._period_s = control_period_s
        self._applied_ticks = 0
        self.ticks = max(1, round(config.duration_s / control_period_s))
        self._start = round(config.time_s / control_period_s)
        self._force = (config.impulse_Ns / (self.ticks * control_period_s)
                       * np.array([math.cos(math.radians(config.direction_deg)),
                                   math.sin(math.radians(config.direction_deg)), 0.0]))

    @property
    def ticks_range(self) -> tuple[int, int]:
        """[first, end) of the ticks a push acts on (empty when disabled)."""
        if not self._config.enabled:
            return 0, 0
        return self._start, self._start + self.ticks

    def force_at(self, tick: int) -> np.ndarray | None:
        """World force [N] to apply during control tick ``tick``, or None."""
        if self._config.enabled and self._start <= tick < self._start + self.ticks:
            self._applied_ticks += 1
            return self._force
        return None

    def applied(self) -> list[Push]:
        if not self._applied_ticks:
            return []
        impulse = float(np.linalg.norm(self._force)) * self._applied_ticks * self._period_s
        return [Push(self._config.time_s, impulse, self._config.direction_deg)]


PARKED_DEPTH_M = 10.0     # an inactive obstacle waits this far below the floor


def obstacles(config: TerrainConfig) -> tuple[Box, ...]:
    """The terrain boxes the simulator builds (and only the simulator), parked below the
    floor until :class:`TerrainSchedule` raises them."""
    if not config.enabled:
        return ()
    h = config.obstacle_height_m
    return (Box((config.obstacle_x_m, config.obstacle_y_m, h / 2 - PARKED_DEPTH_M),
                (config.obstacle_length_m / 2, config.obstacle_width_m / 2, h / 2)),)


class TerrainSchedule:
    """Raises the obstacle after ``time_s`` at the first tick the right foot is off the
    ground and above the box top, so it never appears inside the robot. The controller
    and planner are never told: they meet the box as an early contact."""

    def __init__(self, config: TerrainConfig) -> None:
        self._config = config
        self.raised_at_s: float | None = None

    def first_tick(self, period_ns: int) -> int | None:
        """A tick at or before the first one :meth:`update` may act on (None: it never
        will again)."""
        cfg = self._config
        if not cfg.enabled or self.raised_at_s is not None:
            return None
        return max(0, int(cfg.time_s * 1e9) // period_ns - 1)

    def waiting(self, time_s: float) -> bool:
        """Whether :meth:`update` may raise the box at ``time_s`` (else it does nothing)."""
        cfg = self._config
        return cfg.enabled and self.raised_at_s is None and time_s >= cfg.time_s

    def update(self, sim: MujocoSim, state: RobotState) -> None:
        cfg = self._config
        if not self.waiting(state.time_s):
            return
        if not state.foot_force_sole[Side.RIGHT].any() and \
                sim.foot_lowest_point_m(Side.RIGHT) > cfg.obstacle_height_m + 0.01:
            sim.raise_obstacle(0, PARKED_DEPTH_M)
            self.raised_at_s = state.time_s


def has_fallen(state: RobotState, scenario: ScenarioConfig) -> bool:
    """Torso below ``fall_base_height_m`` or tilted beyond ``fall_tilt_rad``."""
    return bool(state.base_position_world[2] < scenario.fall_base_height_m
                or tilt_of_xyzw(state.base_quat_xyzw) > scenario.fall_tilt_rad)
