"""Whole-body terms of one tick, computed once with Pinocchio and shared by all tasks.

Notation follows the paper (section III): A mass matrix, b Coriolis/centrifugal, g gravity
(h = b + g), J Jacobians in the world frame for the 12 velocity coordinates v of the
ankle-locked model, and "drift" = J-dot v, the task acceleration when v-dot = 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .model import RobotModel
from .side import Side

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class PointKinematics:
    """A point on the robot: position, velocity, Jacobian and drift, all in world frame."""

    position_world: np.ndarray  # (3,) [m]
    velocity_world: np.ndarray  # (3,) [m/s]
    jacobian: np.ndarray        # (3, 12)
    drift: np.ndarray           # (3,) J-dot v [m/s^2]


@dataclass(frozen=True)
class WholeBodyTerms:
    q: np.ndarray                          # (13,)
    v: np.ndarray                          # (12,)
    A: np.ndarray                          # (12, 12) mass matrix
    A_inv: np.ndarray                      # (12, 12)
    h: np.ndarray                          # (12,) b + g
    com: PointKinematics
    base_rotation_world: np.ndarray        # (3, 3)
    base_angular_velocity_world: np.ndarray  # (3,)
    base_angular_jacobian: np.ndarray      # (3, 12) world angular velocity
    base_angular_drift: np.ndarray         # (3,)
    base_position_world: np.ndarray        # (3,)
    feet: dict[Side, PointKinematics]      # ankle points, the contact points of the model


def compute_terms(model: RobotModel, q: np.ndarray, v: np.ndarray) -> WholeBodyTerms:
    """Everything the WBOS controller needs at (q, v), in few Pinocchio passes."""
    m, d = model.model, model.data
    pin.computeAllTerms(m, d, q, v)                 # M, nle, joint Jacobians, CoM, J_com
    A = d.M.copy()
    A = 0.5 * (A + A.T)
    h = d.nle.copy()
    J_com = d.Jcom.copy()
    A_inv = pin.computeMinverse(m, d, q).copy()
    A_inv = 0.5 * (A_inv + A_inv.T)
    pin.forwardKinematics(m, d, q, v, model.zero_velocity)   # accelerations with v_dot = 0
    pin.updateFramePlacements(m, d)
    pin.centerOfMass(m, d, pin.KinematicLevel.ACCELERATION, True)
    com = PointKinematics(d.com[0].copy(), d.vcom[0].copy(), J_com, d.acom[0].copy())
    feet = {side: _point(model, model.contact_frame_id[side]) for side in Side}
    base_id = model.base_frame_id
    J_base = pin.getFrameJacobian(m, d, base_id, _LWA)
    return WholeBodyTerms(
        q=q, v=v, A=A, A_inv=A_inv, h=h, com=com,
        base_rotation_world=d.oMf[base_id].rotation.copy(),
        base_angular_velocity_world=pin.getFrameVelocity(m, d, base_id, _LWA).angular.copy(),
        base_angular_jacobian=J_base[3:].copy(),
        base_angular_drift=pin.getFrameClassicalAcceleration(m, d, base_id,
                                                             _LWA).angular.copy(),
        base_position_world=d.oMf[base_id].translation.copy(),
        feet=feet)


def gravity_vector(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """g of eq. (1) alone (the controller only needs h = b + g)."""
    return pin.computeGeneralizedGravity(model.model, model.data, q).copy()


def _point(model: RobotModel, frame_id: int) -> PointKinematics:
    m, d = model.model, model.data
    return PointKinematics(
        position_world=d.oMf[frame_id].translation.copy(),
        velocity_world=pin.getFrameVelocity(m, d, frame_id, _LWA).linear.copy(),
        jacobian=pin.getFrameJacobian(m, d, frame_id, _LWA)[:3].copy(),
        drift=pin.getFrameClassicalAcceleration(m, d, frame_id, _LWA).linear.copy())


def com_and_feet(model: RobotModel, q: np.ndarray,
                 v: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[Side, np.ndarray],
                                         np.ndarray]:
    """Light kinematics for the planner: CoM position and velocity, ankle points, base pose.

    Returns (com_world (3,), com_velocity_world (3,), {side: ankle_world (3,)},
    base_rotation_world (3, 3)).
    """
    m, d = model.model, model.data
    pin.centerOfMass(m, d, q, v)
    pin.updateFramePlacements(m, d)
    feet = {side: d.oMf[model.contact_frame_id[side]].translation.copy() for side in Side}
    return (d.com[0].copy(), d.vcom[0].copy(), feet,
            d.oMf[model.base_frame_id].rotation.copy())
