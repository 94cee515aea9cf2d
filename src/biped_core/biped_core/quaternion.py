"""The one place where quaternion orders and free-joint velocity conventions are converted.

MuJoCo free joint: qpos = [p_world, q_wxyz], qvel = [v_world, omega_body].
Pinocchio free-flyer: q = [p_world, q_xyzw], v = [R^T v_world, omega_body] (local frame).
ROS geometry_msgs: (x, y, z, w).
"""
from __future__ import annotations

import numpy as np


def wxyz_to_xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    return np.array([quat_wxyz[1], quat_wxyz[2], quat_wxyz[3], quat_wxyz[0]])


def xyzw_to_wxyz(quat_xyzw: np.ndarray) -> np.ndarray:
    return np.array([quat_xyzw[3], quat_xyzw[0], quat_xyzw[1], quat_xyzw[2]])


def rotation_matrix_xyzw(quat_xyzw: np.ndarray) -> np.ndarray:
    """Rotation matrix (body to world) of a unit quaternion (x, y, z, w)."""
    x, y, z, w = quat_xyzw
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def yaw_pitch_roll(rotation_world_body: np.ndarray) -> tuple[float, float, float]:
    """ZYX Euler angles (yaw, pitch, roll) [rad] of a body-to-world rotation."""
    r = rotation_world_body
    pitch = float(np.arcsin(np.clip(-r[2, 0], -1.0, 1.0)))
    roll = float(np.arctan2(r[2, 1], r[2, 2]))
    yaw = float(np.arctan2(r[1, 0], r[0, 0]))
    return yaw, pitch, roll
