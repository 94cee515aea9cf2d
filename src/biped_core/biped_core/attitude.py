"""The base attitude: the gyro integrated, pulled slowly toward the IMU's own attitude.

A complementary filter (R. Mahony, T. Hamel, J.-M. Pflimlin, "Nonlinear Complementary
Filters on the Special Orthogonal Group", IEEE TAC 2008, with the IMU's attitude as the
reference): the gyro is precise over seconds (noise 0.005 deg/s/sqrt(Hz), bias 8 deg/h on
the 3DM-GX5-25) and the IMU's attitude estimate is right on average but wanders by tenths of
a degree from moment to moment (its filter takes body accelerations for gravity). So

    R <- R exp(w dt)                      integrate the gyro (body rates)
    R <- R exp(log(R^T R_imu) dt / tau)   move a fraction dt / tau toward the IMU

An error of the IMU's attitude is low-passed with time constant tau; a gyro bias b leaves
an error of about b tau. tau = 0 passes the IMU's attitude through.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from .quaternion import rotation_matrix_xyzw


class AttitudeFilter:
    def __init__(self, time_constant_s: float) -> None:
        self._tau = time_constant_s
        self._R: np.ndarray | None = None

    def reset(self) -> None:
        self._R = None

    def update(self, dt_s: float, gyro_body: np.ndarray,
               imu_quat_xyzw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rotation base to world, its quaternion x, y, z, w) after this sample."""
        R_imu = rotation_matrix_xyzw(imu_quat_xyzw)
        if self._R is None or self._tau <= 0.0:
            self._R = R_imu
            return R_imu, np.asarray(imu_quat_xyzw, dtype=float)
        R = self._R @ pin.exp3(gyro_body * dt_s)
        R = R @ pin.exp3(pin.log3(R.T @ R_imu) * min(1.0, dt_s / self._tau))
        quat = pin.Quaternion(R).normalized()
        self._R = quat.toRotationMatrix()          # stays orthonormal
        return self._R, quat.coeffs().copy()
