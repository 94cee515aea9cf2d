"""The six walking tasks of eq. (4): r = [z_CoM, theta_pitch, theta_roll, x, y, z_foot].

Pitch and roll are the ZYX Euler angles of the torso. Yaw is not a task (the robot has six
actuators, section IV.A) and drifts, so pitch and roll are measured in the heading frame
(torso yaw removed). With omega_h = R_z(yaw)^T omega_world:
    pitch_dot = omega_h[1],  roll_dot = omega_h[0] / cos(pitch),
    yaw_dot = omega_h[2] + roll_dot sin(pitch).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .dynamics import WholeBodyTerms
from .side import Side

TASK_NAMES = ('com_z', 'pitch', 'roll', 'foot_x', 'foot_y', 'foot_z')


@dataclass(slots=True)
class TaskSpace:
    """Task values and their first-order kinematics: r_ddot = J v_dot + drift."""

    r: np.ndarray         # (6,)
    r_dot: np.ndarray     # (6,)
    jacobian: np.ndarray  # (6, 12)
    drift: np.ndarray     # (6,)


def posture_rows(terms: WholeBodyTerms, jacobian_rows: np.ndarray
                 ) -> tuple[float, float, float, float, float, float]:
    """[pitch, roll] in the heading frame: writes their Jacobian (2, 12) into
    ``jacobian_rows`` and returns (pitch, roll, pitch_dot, roll_dot, pitch_drift,
    roll_drift). Scalar math: this runs every tick.

    The torso's angular Jacobian is [0, R, 0] and its angular drift is zero (free-flyer
    body), so J_h = R_z^T [0, R, 0] and the drift comes only from the heading rotation:
    d/dt omega_h = R_z^T omega_dot - yaw_dot e_z x omega_h.
    """
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = terms.base_rotation_world.tolist()
    pitch = math.asin(min(1.0, max(-1.0, -r20)))
    roll = math.atan2(r21, r22)
    yaw = math.atan2(r10, r00)
    cy, sy = math.cos(yaw), math.sin(yaw)
    wxw, wyw, wzw = terms.base_angular_velocity_world.tolist()
    wx = cy * wxw + sy * wyw                                   # omega_h = R_z^T omega_world
    wy = -sy * wxw + cy * wyw
    wz = wzw
    cos_p, sin_p = math.cos(pitch), math.sin(pitch)
    pitch_dot = wy
    roll_dot = wx / cos_p
    yaw_dot = wz + roll_dot * sin_p
    jacobian_rows[:, :3] = 0.0
    jacobian_rows[:, 6:] = 0.0
    # rows of R_z^T R: heading x row and heading y row
    jacobian_rows[0, 3:6] = (-sy * r00 + cy * r10, -sy * r01 + cy * r11, -sy * r02 + cy * r12)
    jacobian_rows[1, 3:6] = ((cy * r00 + sy * r10) / cos_p, (cy * r01 + sy * r11) / cos_p,
                             (cy * r02 + sy * r12) / cos_p)
    return (pitch, roll, pitch_dot, roll_dot, -yaw_dot * wx,
            yaw_dot * wy / cos_p + wx * sin_p * pitch_dot / cos_p ** 2)


def walking_task_space(terms: WholeBodyTerms, swing_side: Side) -> TaskSpace:
    """Stack the tasks of eq. (4): J_walking = [J_zCoM; J_posture; J_foot]."""
    jacobian = np.empty((6, terms.v.shape[0]))
    pitch, roll, pitch_dot, roll_dot, pitch_drift, roll_drift = posture_rows(terms,
                                                                             jacobian[1:3])
    foot = terms.feet[swing_side]
    com = terms.com
    jacobian[0] = com.jacobian[2]
    jacobian[3:] = foot.jacobian
    fx, fy, fz = foot.position_world.tolist()
    vx, vy, vz = foot.velocity_world.tolist()
    ax, ay, az = foot.drift.tolist()
    return TaskSpace(r=np.array([float(com.position_world[2]), pitch, roll, fx, fy, fz]),
                     r_dot=np.array([float(com.velocity_world[2]), pitch_dot, roll_dot,
                                     vx, vy, vz]),
                     jacobian=jacobian,
                     drift=np.array([float(com.drift[2]), pitch_drift, roll_drift,
                                     ax, ay, az]))
