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
from biped_core.quaternion import times_exp
from biped_core.sensors import SensorFrame
from biped_core.state import RobotState

from .config import EncoderConfig, ImuConfig

IMU_STREAM = 1          # np.random.default_rng((seed, IMU_STREAM))


class ImuModel:
    def __init__(self, config: ImuConfig, control_period_s: float, seed: int) -> None:
        ticks = 1.0 / (config.rate_hz * control_period_s)
        if abs(ticks - round(ticks)) > 1e-6 or round(ticks) < 1:
            raise ConfigError(f'imu.rate_hz = {config.rate_hz:g} must divide the control rate '
                              f'{1.0 / control_period_s:g} Hz (a whole number of control '
                              f'periods per sample)')
        self._cfg = config
        self.hold_ticks = round(ticks)
        dt = self.hold_ticks * control_period_s
        self._rng = np.random.default_rng((seed, IMU_STREAM))
        self._gyro_std = config.gyro_noise_density_radps * math.sqrt(config.rate_hz)
        self._accel_std = config.accel_noise_density_mps2 * math.sqrt(config.rate_hz)
        self._gyro_walk = config.gyro_bias_walk_radps * math.sqrt(dt)
        self._accel_walk = config.accel_bias_walk_mps2 * math.sqrt(dt)
        self._decay = math.exp(-dt / config.attitude_error_time_s)
        self._attitude_std = np.asarray(config.attitude_error_rad, dtype=float)
        if self._attitude_std.shape != (3,):
            raise ConfigError(f'imu.attitude_error_rad needs 3 values (x, y, z), got '
                              f'{list(config.attitude_error_rad)}')
        self.attitude_error = self._attitude_std * self._rng.standard_normal(3)
        self.gyro_bias = np.zeros(3)
        self.accel_bias = np.zeros(3)
        self._held: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._tick = 0

    def read(self, quat_xyzw: np.ndarray, angular_velocity_body: np.ndarray,
             acceleration_body: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(orientation xyzw, angular velocity, linear acceleration) as the IMU reports
        them this tick."""
        if not self._cfg.enabled:
            return quat_xyzw, angular_velocity_body, acceleration_body
        tick, self._tick = self._tick, self._tick + 1
        if self._held is not None and tick % self.hold_ticks:
            return self._held
        cfg, rng = self._cfg, self._rng
        draw = rng.standard_normal(12)
        self.attitude_error = (self._decay * self.attitude_error + self._attitude_std
                               * math.sqrt(1.0 - self._decay ** 2) * draw[0:3])
        self.gyro_bias += self._gyro_walk * draw[3:6]
        self.accel_bias += self._accel_walk * draw[6:9]
        noise = rng.standard_normal(6)
        orientation = times_exp(quat_xyzw, self.attitude_error)
        g, r = cfg.gyro_range_radps, cfg.accel_range_mps2     # saturation (min/max: np.clip's
        gyro = np.minimum(np.maximum(                         # wrapper costs more than both)
            angular_velocity_body + self.gyro_bias + self._gyro_std * noise[0:3], -g), g)
        accel = np.minimum(np.maximum(
            acceleration_body + self.accel_bias + self._accel_std * noise[3:6], -r), r)
        self._held = (orientation, gyro, accel)
        return self._held


class Sensors:
    """The robot's sensor frame of one tick from the true state (joints already carrying
    the scenario's noise) and the accelerometer's true reading."""

    def __init__(self, imu: ImuConfig, encoder: EncoderConfig, control_period_s: float,
                 seed: int) -> None:
        self.imu = ImuModel(imu, control_period_s, seed)
        self._resolution = encoder.resolution_rad

    def read(self, measured: RobotState, acceleration_body: np.ndarray) -> SensorFrame:
        orientation, gyro, accel = self.imu.read(
            measured.base_quat_xyzw, measured.base_angular_velocity_body, acceleration_body)
        position = measured.joint_position_rad
        if self._resolution > 0.0:
            position = np.round(position / self._resolution) * self._resolution
        return SensorFrame(measured.stamp_ns, orientation, gyro, accel, position,
                           measured.joint_velocity_radps, measured.foot_force_sole)
