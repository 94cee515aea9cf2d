"""The one place where quaternion orders and free-joint velocity conventions are converted.

MuJoCo free joint: qpos = [p_world, q_wxyz], qvel = [v_world, omega_body].
Pinocchio free-flyer: q = [p_world, q_xyzw], v = [R^T v_world, omega_body] (local frame).
ROS geometry_msgs: (x, y, z, w).
"""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin


def wxyz_to_xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    return np.array([quat_wxyz[1], quat_wxyz[2], quat_wxyz[3], quat_wxyz[0]])


def xyzw_to_wxyz(quat_xyzw: np.ndarray) -> np.ndarray:
    return np.array([quat_xyzw[3], quat_xyzw[0], quat_xyzw[1], quat_xyzw[2]])


def rotation_matrix_xyzw(quat_xyzw: np.ndarray) -> np.ndarray:
    """Rotation matrix (body to world) of a unit quaternion (x, y, z, w)."""
    x, y, z, w = quat_xyzw.tolist()
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


def yaw_pitch_roll(rotation_world_body: np.ndarray) -> tuple[float, float, float]:
    """ZYX Euler angles (yaw, pitch, roll) [rad] of a body-to-world rotation."""
    r20 = float(rotation_world_body[2, 0])
    pitch = math.asin(min(1.0, max(-1.0, -r20)))
    roll = math.atan2(float(rotation_world_body[2, 1]), float(rotation_world_body[2, 2]))
    yaw = math.atan2(float(rotation_world_body[1, 0]), float(rotation_world_body[0, 0]))
    return yaw, pitch, roll


def yaw_of_xyzw(quat_xyzw: np.ndarray) -> float:
    """ZYX yaw [rad] of a unit quaternion (x, y, z, w), equal to yaw_pitch_roll's."""
    x, y, z, w = quat_xyzw.tolist()
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaws_of_xyzw(quats_xyzw: np.ndarray) -> np.ndarray:
    """ZYX yaw [rad] of each unit quaternion (N, 4) (x, y, z, w): yaw_of_xyzw for whole
    recordings at once."""
    x, y, z, w = quats_xyzw[:, 0], quats_xyzw[:, 1], quats_xyzw[:, 2], quats_xyzw[:, 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def times_exp(quat_xyzw: np.ndarray, rotation_vector_body) -> np.ndarray:
    """q exp(e), normalized: the attitude q (x, y, z, w) rotated by the body-frame rotation
    vector e (an array or 3 floats; Hamilton product in floats: the simulated IMU applies it
    at its rate)."""
    ex, ey, ez = (rotation_vector_body.tolist() if isinstance(rotation_vector_body, np.ndarray)
                  else rotation_vector_body)
    theta = math.sqrt(ex * ex + ey * ey + ez * ez)
    k = 0.5 if theta < 1e-9 else math.sin(0.5 * theta) / theta
    bx, by, bz, bw = k * ex, k * ey, k * ez, math.cos(0.5 * theta)
    x, y, z, w = quat_xyzw.tolist()
    rx = w * bx + x * bw + y * bz - z * by
    ry = w * by - x * bz + y * bw + z * bx
    rz = w * bz + x * by - y * bx + z * bw
    rw = w * bw - x * bx - y * by - z * bz
    n = math.sqrt(rx * rx + ry * ry + rz * rz + rw * rw)
    return np.array([rx / n, ry / n, rz / n, rw / n])


def tilt_of_xyzw(quat_xyzw: np.ndarray) -> float:
    """Angle [rad] between the body z axis and the world z axis."""
    x, y, _, _ = quat_xyzw.tolist()
    return math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (x * x + y * y))))


def rotate_xyzw(quat_xyzw: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Each vector (N, 3) rotated by its unit quaternion (N, 4) (x, y, z, w): body to world,
    for whole recordings at once."""
    u, w = quat_xyzw[:, :3], quat_xyzw[:, 3:4]
    t = 2.0 * np.cross(u, vectors)
    return vectors + w * t + np.cross(u, t)
