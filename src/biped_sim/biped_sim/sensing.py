"""The simulated robot's sensors: what its driver reads each tick (biped_core.sensors).

    IMU        attitude = truth x exp(e), e a first-order Gauss-Markov rotation vector
               (the error of the IMU's own attitude filter, body frame);
               gyro = truth + bias + white noise, accelerometer the same; biases random
               walk; readings saturate at the ranges and are held between samples
    encoders   positions quantized to the resolution (after the scenario's joint noise)
    contacts   the true contact forces

Parameters: biped_sim.config.ImuConfig (defaults from a named datasheet), EncoderConfig.
The draws come from their own stream of the scenario's seed, so a run is reproducible and
turning the joint noise on or off does not change the IMU's errors.
"""
from __future__ import annotations

import math

import numpy as np

from biped_core.errors import ConfigError
from biped_core.sensors import SensorFrame
from biped_core.state import RobotState

from .config import EncoderConfig, ImuConfig
from .plant import compiled_sim

IMU_STREAM = 1          # np.random.default_rng((seed, IMU_STREAM))


class ImuModel:
    """The IMU's errors, sample by sample, with the random draws taken from the seed's stream
    a block at a time: the same numbers, in the same order, as one draw of 12 and one of 6
    per sample (test_sensing.py holds it to the array formulation bit for bit). A sample's
    arithmetic is biped_native._sim.imu_sample (a tenth of the Python's cost)."""

    DRAWS = 18                  # per sample: attitude, gyro bias, accel bias (+3 unused), noise
    BLOCK = 256                 # samples drawn at once

    def __init__(self, config: ImuConfig, control_period_s: float, seed: int) -> None:
        ticks = 1.0 / (config.rate_hz * control_period_s)
        if abs(ticks - round(ticks)) > 1e-6 or round(ticks) < 1:
            raise ConfigError(f'imu.rate_hz = {config.rate_hz:g} must divide the control rate '
                              f'{1.0 / control_period_s:g} Hz (a whole number of control '
                              f'periods per sample)')
        self._cfg = config
        self._sample = compiled_sim().imu_sample
        self.hold_ticks = round(ticks)
        dt = self.hold_ticks * control_period_s
        self._rng = np.random.default_rng((seed, IMU_STREAM))
        decay = math.exp(-dt / config.attitude_error_time_s)
        attitude_std = np.asarray(config.attitude_error_rad, dtype=float)
        if attitude_std.shape != (3,):
            raise ConfigError(f'imu.attitude_error_rad needs 3 values (x, y, z), got '
                              f'{list(config.attitude_error_rad)}')
        # the Gauss-Markov drive per axis: std sqrt(1 - decay^2), as (std * k) * draw
        k = math.sqrt(1.0 - decay ** 2)
        self._constants = np.array(
            [decay, *(float(a) * k for a in attitude_std.tolist()),
             config.gyro_bias_walk_radps * math.sqrt(dt),
             config.accel_bias_walk_mps2 * math.sqrt(dt),
             config.gyro_noise_density_radps * math.sqrt(config.rate_hz),
             config.accel_noise_density_mps2 * math.sqrt(config.rate_hz),
             config.gyro_range_radps, config.accel_range_mps2, 0.0])
        # attitude error, gyro bias, accel bias (updated in place by each sample)
        self._state = np.concatenate([attitude_std * self._rng.standard_normal(3),
                                      np.zeros(6)])
        # the draws, refilled in place a block at a time (the bridge's compiled tick reads
        # them, and the counters, where they are): [its tick, the next draw's index]
        self.draws = np.zeros(self.DRAWS * self.BLOCK)
        self.counters = np.array([0, len(self.draws)], dtype=np.int64)
        self._held: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.held_values = np.zeros(10)    # the compiled frame's held sample (Sensors.read_values)

    @property
    def attitude_error(self) -> np.ndarray:
        """The IMU's attitude error now (rotation vector, body frame) [rad]."""
        return self._state[0:3].copy()

    @property
    def gyro_bias(self) -> np.ndarray:
        return self._state[3:6].copy()

    @property
    def accel_bias(self) -> np.ndarray:
        return self._state[6:9].copy()

    @property
    def constants(self) -> np.ndarray:
        """The sample's constants (biped_native._sim.imu_sample's)."""
        return self._constants

    @property
    def state(self) -> np.ndarray:
        """Attitude error, gyro bias, accel bias (updated in place by each sample)."""
        return self._state

    def _sample_draws(self) -> int:
        """The index of this sample's 18 draws in the block (refilled when used up)."""
        counters = self.counters
        i = int(counters[1])
        if i + self.DRAWS > len(self.draws):
            self.draws[:] = self._rng.standard_normal(self.DRAWS * self.BLOCK)
            i = 0
        counters[1] = i + self.DRAWS
        return i

    def _next_tick(self) -> int:
        tick = int(self.counters[0])
        self.counters[0] = tick + 1
        return tick

    def due(self) -> int:
        """This tick's draws for a new sample (their index in :attr:`draws`), or -1: the
        held sample (:meth:`read`'s schedule, for the compiled frame)."""
        tick = self._next_tick()
        if tick and tick % self.hold_ticks:
            return -1
        return self._sample_draws()

    @property
    def enabled(self) -> bool:
        return self._cfg.enabled

    def read(self, quat_xyzw: np.ndarray, angular_velocity_body: np.ndarray,
             acceleration_body: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(orientation xyzw, angular velocity, linear acceleration) as the IMU reports
        them this tick."""
        if not self._cfg.enabled:
            return quat_xyzw, angular_velocity_body, acceleration_body
        tick = self._next_tick()
        if self._held is not None and tick % self.hold_ticks:
            return self._held
        i = self._sample_draws()
        v = self._sample(self._state, self._constants, self.draws, i,
                         np.ascontiguousarray(quat_xyzw, dtype=float),
                         np.ascontiguousarray(angular_velocity_body, dtype=float),
                         np.ascontiguousarray(acceleration_body, dtype=float))
        self._held = (v[0:4], v[4:7], v[7:10])
        return self._held


class Sensors:
    """The robot's sensor frame of one tick from the true state (joints already carrying
    the scenario's noise) and the accelerometer's true reading."""

    def __init__(self, imu: ImuConfig, encoder: EncoderConfig, control_period_s: float,
                 seed: int, joints: int = 0) -> None:
        self.imu = ImuModel(imu, control_period_s, seed)
        self._resolution = encoder.resolution_rad
        self._joints = joints                     # read_values's joint count
        self._frame = compiled_sim().sensor_frame

    @property
    def resolution_rad(self) -> float:
        return self._resolution

    def read_values(self, stamp_ns: int, measured: np.ndarray, feet: tuple) -> SensorFrame:
        """:meth:`read` on a measured state's values (biped_sim.plant.MujocoSim.observe_values,
        the accelerometer's reading last), in one compiled call (biped_native._sim.sensor_frame,
        :meth:`read`'s arithmetic to the bit); ``feet``: the sides in the values' order."""
        imu, n = self.imu, self._joints
        at = imu.due() if imu.enabled else -1
        v = self._frame(measured, n, len(feet), self._resolution, imu.enabled, imu.state,
                        imu.constants, imu.draws, at, imu.held_values)
        forces, end = {}, 10 + 2 * n
        for side in feet:
            forces[side], end = v[end:end + 3], end + 3
        return SensorFrame(stamp_ns, v[0:4], v[4:7], v[7:10], v[10:10 + n], v[10 + n:10 + 2 * n],
                           forces)

    def read(self, measured: RobotState, acceleration_body: np.ndarray) -> SensorFrame:
        orientation, gyro, accel = self.imu.read(
            measured.base_quat_xyzw, measured.base_angular_velocity_body, acceleration_body)
        position = measured.joint_position_rad
        if self._resolution > 0.0:
            position = np.rint(position / self._resolution) * self._resolution
        return SensorFrame(measured.stamp_ns, orientation, gyro, accel, position,
                           measured.joint_velocity_radps, measured.foot_force_sole)
