"""The six walking tasks of eq. (4): r = [z_CoM, theta_pitch, theta_roll, x, y, z_foot].

Pitch and roll are the ZYX Euler angles of the torso. Yaw is not a task (the robot has six
actuators, section IV.A) and drifts, so pitch and roll are measured in the heading frame
(torso yaw removed). With omega_h = R_z(yaw)^T omega_world:
    pitch_dot = omega_h[1],  roll_dot = omega_h[0] / cos(pitch),
    yaw_dot = omega_h[2] + roll_dot sin(pitch).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dynamics import WholeBodyTerms
from .quaternion import yaw_pitch_roll
from .side import Side

TASK_NAMES = ('com_z', 'pitch', 'roll', 'foot_x', 'foot_y', 'foot_z')


@dataclass(frozen=True)
class TaskSpace:
    """Task values and their first-order kinematics: r_ddot = J v_dot + drift."""

    r: np.ndarray         # (6,)
    r_dot: np.ndarray     # (6,)
    jacobian: np.ndarray  # (6, 12)
    drift: np.ndarray     # (6,)


def heading_rotation(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def posture_task(terms: WholeBodyTerms) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                  np.ndarray]:
    """(r, r_dot, J (2, 12), drift (2,)) for [pitch, roll] in the heading frame."""
    yaw, pitch, roll = yaw_pitch_roll(terms.base_rotation_world)
    rz_t = heading_rotation(yaw).T
    omega_h = rz_t @ terms.base_angular_velocity_world
    alpha_h = rz_t @ terms.base_angular_drift
    J_h = rz_t @ terms.base_angular_jacobian                      # (3, 12)
    cos_p, sin_p = np.cos(pitch), np.sin(pitch)
    pitch_dot = omega_h[1]
    roll_dot = omega_h[0] / cos_p
    yaw_dot = omega_h[2] + roll_dot * sin_p
    J = np.vstack([J_h[1], J_h[0] / cos_p])
    drift = np.array([
        alpha_h[1] - yaw_dot * omega_h[0],
        (alpha_h[0] + yaw_dot * omega_h[1]) / cos_p
        + omega_h[0] * sin_p * pitch_dot / cos_p ** 2,
    ])
    return np.array([pitch, roll]), np.array([pitch_dot, roll_dot]), J, drift


def walking_task_space(terms: WholeBodyTerms, swing_side: Side) -> TaskSpace:
    """Stack the tasks of eq. (4): J_walking = [J_zCoM; J_posture; J_foot]."""
    r_post, rd_post, J_post, dr_post = posture_task(terms)
    foot = terms.feet[swing_side]
    com = terms.com
    return TaskSpace(
        r=np.concatenate([[com.position_world[2]], r_post, foot.position_world]),
        r_dot=np.concatenate([[com.velocity_world[2]], rd_post, foot.velocity_world]),
        jacobian=np.vstack([com.jacobian[2:3], J_post, foot.jacobian]),
        drift=np.concatenate([[com.drift[2]], dr_post, foot.drift]))
