"""Measured robot state: what a simulator or a real robot's estimator provides each tick.

Quaternions here are (x, y, z, w), the order of geometry_msgs and Pinocchio. MuJoCo's
(w, x, y, z) is converted in exactly one place, :mod:`biped_core.quaternion`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import StateError
from .side import Side


def any_non_finite(values: np.ndarray) -> bool:
    """True if some value is NaN or infinite: one dot product with zeros is NaN exactly
    then (a fraction of ``np.isfinite(...).all()``'s cost; this runs every tick)."""
    return math.isnan(float(values @ np.zeros(values.size)))


@dataclass(slots=True)
class RobotState:
    """State at ``stamp_ns``: floating base, joints in ``joint_names`` order, foot contacts.

    Conventions are those of the ROS messages that carry the state, so a state passes through
    DDS bit-exact: ``base_linear_velocity_body`` and ``base_angular_velocity_body`` are in the
    base frame (nav_msgs/Odometry twist is in ``child_frame_id``; Pinocchio's free-flyer
    velocity is local too), ``foot_force_sole`` is the force of the ground on each foot in
    its sole frame (geometry_msgs/WrenchStamped, ``l_sole``/``r_sole``) [N]. Time is an
    integer nanosecond stamp (builtin_interfaces/Time) and ``time_s`` is derived from it the
    same way everywhere.

    Per-tick value types in the core are slotted dataclasses (cheap to build) and are never
    mutated after construction.
    """

    stamp_ns: int
    base_position_world: np.ndarray          # (3,) [m]
    base_quat_xyzw: np.ndarray               # (4,)
    base_linear_velocity_body: np.ndarray    # (3,) [m/s]
    base_angular_velocity_body: np.ndarray   # (3,) [rad/s]
    joint_position_rad: np.ndarray           # (n_joints,)
    joint_velocity_radps: np.ndarray         # (n_joints,)
    foot_force_sole: dict[Side, np.ndarray]  # (3,) each [N]

    @property
    def time_s(self) -> float:
        return self.stamp_ns / 1e9

    def validate(self, n_joints: int) -> None:
        """Raise StateError naming the first unusable field. Fast when the state is fine (a
        few microseconds: it runs every tick)."""
        arrays = (self.base_position_world, self.base_quat_xyzw,
                  self.base_linear_velocity_body, self.base_angular_velocity_body,
                  self.joint_position_rad, self.joint_velocity_radps,
                  *self.foot_force_sole.values())
        try:
            shaped = (arrays[0].shape == (3,) and arrays[1].shape == (4,)
                      and arrays[2].shape == (3,) and arrays[3].shape == (3,)
                      and arrays[4].shape == (n_joints,) and arrays[5].shape == (n_joints,)
                      and all(f.shape == (3,) for f in arrays[6:]))
        except AttributeError:
            shaped = False
        if not shaped:
            self._explain(n_joints)
        if any_non_finite(np.concatenate(arrays)):
            self._explain(n_joints)
        q = self.base_quat_xyzw
        norm = math.sqrt(float(q @ q))
        if abs(norm - 1.0) > 1e-3:
            raise StateError(f'base_quat_xyzw has norm {norm:.6f}; a unit quaternion is '
                             'required (|norm - 1| <= 1e-3)')

    def _explain(self, n_joints: int) -> None:
        """The slow path: which field is wrong."""
        fields = {'base_position_world': (self.base_position_world, 3),
                  'base_quat_xyzw': (self.base_quat_xyzw, 4),
                  'base_linear_velocity_body': (self.base_linear_velocity_body, 3),
                  'base_angular_velocity_body': (self.base_angular_velocity_body, 3),
                  'joint_position_rad': (self.joint_position_rad, n_joints),
                  'joint_velocity_radps': (self.joint_velocity_radps, n_joints),
                  **{f'foot_force_sole[{side.value}]': (force, 3)
                     for side, force in self.foot_force_sole.items()}}
        for name, (value, size) in fields.items():
            if np.shape(value) != (size,):
                raise StateError(f'{name} has shape {np.shape(value)}, expected ({size},)')
            if not np.all(np.isfinite(value)):
                raise StateError(f'{name} is not finite: {value}')
            if not isinstance(value, np.ndarray):
                raise StateError(f'{name} must be a numpy array, got {type(value).__name__}')
