"""What a robot senses each tick: the IMU, the joint encoders, the foot contact forces.

This is the input of the state estimator (biped_core.estimator), which turns it into the
RobotState the controller and planner use. The fields follow the ROS messages that carry
them (sensor_msgs/Imu: orientation x, y, z, w and body-frame rates; sensor_msgs/JointState;
geometry_msgs/WrenchStamped in the sole frame).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import StateError
from .side import Side
from .state import any_non_finite


@dataclass(frozen=True)
class SensorLimits:
    """What a reading may be: beyond the sensor's range it is a fault, not a measurement."""

    accel_range_mps2: float           # |linear acceleration| per axis [m/s^2]
    gyro_range_radps: float           # |angular velocity| per axis [rad/s]
    joint_lower_rad: np.ndarray       # (n,) joint position limits, with a margin
    joint_upper_rad: np.ndarray
    joint_speed_radps: np.ndarray     # (n,) |joint velocity| [rad/s]
    foot_force_n: float               # |contact force| per axis [N]
    _bounds: tuple[np.ndarray, np.ndarray] | None = field(  # bounds(), cached by check()
        default=None, repr=False, compare=False)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of every reading in SensorFrame.check's concatenated order."""
        n = self.joint_lower_rad.shape[0]
        ranges = ([1.0] * 4 + [self.gyro_range_radps] * 3 + [self.accel_range_mps2] * 3)
        upper = np.concatenate([ranges, self.joint_upper_rad, self.joint_speed_radps,
                                [self.foot_force_n] * 6])
        lower = -upper
        lower[10:10 + n] = self.joint_lower_rad
        return lower, upper


@dataclass(slots=True)
class SensorFrame:
    stamp_ns: int
    imu_orientation_xyzw: np.ndarray          # (4,) the IMU's attitude, base_link in world
    imu_angular_velocity_body: np.ndarray     # (3,) gyro [rad/s]
    imu_linear_acceleration_body: np.ndarray  # (3,) accelerometer, gravity included [m/s^2]
    joint_position_rad: np.ndarray            # (n,) encoders, model joint order
    joint_velocity_radps: np.ndarray          # (n,)
    foot_force_sole: dict[Side, np.ndarray]   # (3,) each [N]

    @property
    def time_s(self) -> float:
        return self.stamp_ns / 1e9

    def check(self, limits: SensorLimits) -> None:
        """Raise StateError naming the first unusable field: wrong size, not finite, out of
        the sensor's range, or a quaternion that is not unit. Fast when all is well (it
        runs every tick); the slow path finds the field."""
        n = limits.joint_lower_rad.shape[0]
        arrays = (self.imu_orientation_xyzw, self.imu_angular_velocity_body,
                  self.imu_linear_acceleration_body, self.joint_position_rad,
                  self.joint_velocity_radps, *self.foot_force_sole.values())
        try:
            shaped = (len(arrays) == 7 and arrays[0].shape == (4,) and arrays[1].shape == (3,)
                      and arrays[2].shape == (3,) and arrays[3].shape == (n,)
                      and arrays[4].shape == (n,) and arrays[5].shape == (3,)
                      and arrays[6].shape == (3,))
        except AttributeError:
            shaped = False
        if shaped:
            if limits._bounds is None:
                object.__setattr__(limits, '_bounds', limits.bounds())
            values = np.concatenate(arrays)
            lower, upper = limits._bounds
            q = arrays[0]
            # NaN fails both comparisons: the slow path below names it
            if bool(np.all(values >= lower)) and bool(np.all(values <= upper)) and \
                    abs(math.sqrt(float(q @ q)) - 1.0) <= 1e-3:
                return
        else:
            self._explain(n)
        if any_non_finite(np.concatenate(arrays)):
            self._explain(n)
        q = self.imu_orientation_xyzw
        norm = math.sqrt(float(q @ q))
        if abs(norm - 1.0) > 1e-3:
            raise StateError(f'imu.orientation has norm {norm:.6f}; a unit quaternion is required')
        for name, value, bound in (
                ('imu.linear_acceleration', self.imu_linear_acceleration_body,
                 limits.accel_range_mps2),
                ('imu.angular_velocity', self.imu_angular_velocity_body, limits.gyro_range_radps),
                *((f'foot_contact/{s.value}.force', f, limits.foot_force_n)
                  for s, f in self.foot_force_sole.items())):
            peak = float(np.max(np.abs(value)))
            if peak > bound:
                raise StateError(f'{name} reads {peak:.4g}, beyond the sensor range {bound:.4g}')
        speed = np.abs(self.joint_velocity_radps)
        if np.any(speed > limits.joint_speed_radps):
            i = int(np.flatnonzero(speed > limits.joint_speed_radps)[0])
            raise StateError(f'joint_states.velocity[{i}] reads {speed[i]:.4g}, beyond the '
                             f'plausible {limits.joint_speed_radps[i]:.4g} rad/s')
        position = self.joint_position_rad
        if float(np.max(limits.joint_lower_rad - position)) > 0.0 or \
                float(np.max(position - limits.joint_upper_rad)) > 0.0:
            i = int(np.flatnonzero((position < limits.joint_lower_rad) |
                                   (position > limits.joint_upper_rad))[0])
            raise StateError(f'joint_states.position[{i}] = {position[i]:.4f} rad is outside '
                             f'[{limits.joint_lower_rad[i]:.3f}, {limits.joint_upper_rad[i]:.3f}]')
        raise StateError('a sensor reading is outside its bounds')    # not reached

    def _explain(self, n: int) -> None:
        fields = {'imu.orientation': (self.imu_orientation_xyzw, 4),
                  'imu.angular_velocity': (self.imu_angular_velocity_body, 3),
                  'imu.linear_acceleration': (self.imu_linear_acceleration_body, 3),
                  'joint_states.position': (self.joint_position_rad, n),
                  'joint_states.velocity': (self.joint_velocity_radps, n),
                  **{f'foot_contact/{s.value}.force': (f, 3)
                     for s, f in self.foot_force_sole.items()}}
        if len(self.foot_force_sole) != 2:
            raise StateError(f'foot contact forces of '
                             f'{sorted(s.value for s in self.foot_force_sole)}; both feet '
                             'are needed')
        for name, (value, size) in fields.items():
            if np.shape(value) != (size,):
                raise StateError(f'{name} has shape {np.shape(value)}, expected ({size},)')
            if not np.all(np.isfinite(np.asarray(value, dtype=float))):
                raise StateError(f'{name} is not finite: {value}')
