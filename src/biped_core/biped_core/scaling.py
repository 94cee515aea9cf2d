"""Dynamic similarity: the stack's parameters for a biped of another size (docs/robots.md).

config/biped.yaml and the scenarios were tuned for the paper's robot (Wang et al., "Whole-body
operational space control and foot placement for a passive-foot 3D biped": 29.1 kg, CoM
0.9 m above the ground). Two bipeds walk alike when they are dynamically similar: the same
Froude number v^2 / (g h), the same proportions. With L the ratio of a robot's nominal CoM
height to the paper robot's, M the ratio of its mass, and the same gravity, time scales by
T = sqrt(L), and each parameter by its dimension:

    length                      L        (heights, offsets, leg length, step widths)
    time                        T        (time constants, step time)
    frequency                   1 / T    (the swing's w_f; a task's k_d [1/s])
    stiffness                   1 / T^2  (a task's k_p [1/s^2])
    velocity                    sqrt(L)  (velocity limits and commands)
    acceleration                1        (gravity is the same)
    force                       M        (contact thresholds, force ranges)
    damping                     M L^2/T  (a joint's N m s / rad)
    impulse                     M sqrt(L) (a push of the same effect)

The operational-space tasks are accelerations (eq. 6: r_ddot* = k_p e + k_d e_dot): their
gains carry no mass. With L = M = 1 every factor is exactly 1.0 and every value unchanged.
Parameters not named below (sensor noise, timeouts of communication, solver settings,
angles) are the same for any size.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from .errors import ConfigError

PAPER_COM_HEIGHT_M = 0.9        # paper V.A
PAPER_MASS_KG = 29.1            # paper II

# the stack's parameters (the keys of `biped params`) by dimension
STACK: dict[str, str] = {
    'task.com_height_m': 'length',
    'gains.kp': 'stiffness',
    'gains.kd': 'frequency',
    'safety.min_normal_force_n': 'force',
    'safety.recovery_time_s': 'time',
    'contact_force_n': 'force',
    'safe_damping_nm_per_radps': 'damping',
    'swing.alpha_m': 'length',
    'swing.omega_f_radps': 'frequency',
    'swing.landing_depth_m': 'length',
    'swing.horizontal_time_s': 'time',
    'placement.lateral_offset_m': 'length',
    'placement.max_leg_length_m': 'length',
    'placement.min_step_width_m': 'length',
    'placement.step_width_margin_m': 'length',
    'placement.station_damping_s': 'time',
    'placement.damping_filter_s': 'time',
    'placement.heading_gain': 'length',
    'gait.min_swing_time_s': 'time',
    'velocity.max_forward_mps': 'velocity',
    'velocity.max_backward_mps': 'velocity',
    'velocity.max_sideways_mps': 'velocity',
    'velocity.step_time_s': 'time',
    'contact.torsional_friction_m': 'length',
    'contact_settle_s': 'time',
    'foot_force_range_n': 'force',
}
# a scenario's (biped_sim.scenario), by dimension
SCENARIO: dict[str, str] = {
    'fall_base_height_m': 'length',
    'push.impulse_Ns': 'impulse',
    'terrain.obstacle_height_m': 'length',
    'terrain.obstacle_x_m': 'length',
    'terrain.obstacle_y_m': 'length',
    'terrain.obstacle_length_m': 'length',
    'terrain.obstacle_width_m': 'length',
    'command.vx_mps': 'velocity',
    'command.vy_mps': 'velocity',
    'command.profile_vx_mps': 'velocity',
    'command.profile_vy_mps': 'velocity',
}


@dataclass(frozen=True)
class Similarity:
    """A robot's size against the paper's: L (CoM height) and M (mass) ratios."""

    length: float = 1.0
    mass: float = 1.0

    @classmethod
    def of(cls, com_height_m: float, mass_kg: float) -> 'Similarity':
        if not (com_height_m > 0.0 and mass_kg > 0.0):
            raise ConfigError(f'a robot\'s size needs a positive CoM height and mass, got '
                              f'{com_height_m} m and {mass_kg} kg')
        return cls(com_height_m / PAPER_COM_HEIGHT_M, mass_kg / PAPER_MASS_KG)

    def factor(self, dimension: str) -> float:
        L, M = self.length, self.mass
        T = math.sqrt(L)
        factors = {'length': L, 'time': T, 'frequency': 1.0 / T, 'stiffness': 1.0 / L,
                   'velocity': T, 'acceleration': 1.0, 'force': M, 'damping': M * L * T,
                   'impulse': M * T}
        if dimension not in factors:
            raise ConfigError(f'no dimension {dimension!r}; one of {sorted(factors)}')
        return factors[dimension]

    def scaled(self, values: Mapping[str, Any], table: Mapping[str, str]) -> dict[str, Any]:
        """The entries of ``values`` that ``table`` names, each times its dimension's
        factor (lists element by element)."""
        out: dict[str, Any] = {}
        for key, dimension in table.items():
            if key not in values:
                continue
            k, value = self.factor(dimension), values[key]
            out[key] = [v * k for v in value] if isinstance(value, (list, tuple)) \
                else value * k
        return out
