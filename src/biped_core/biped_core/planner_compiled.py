"""The foot placement planner compiled (biped_native, planner_kernel.cpp): eqs. (9)-(10), the
gait's contact-driven switching and the swing reference of :mod:`biped_core.planner`, the
same arithmetic in the same order, so a plan equals the Python one to the bit
(test_planner_compiled.py, every tick of walks with commands and pushes). The velocity
command (biped_core.velocity: limits, ramp, timeout, its messages) stays Python; the kernel
follows the command it is given each tick.

``planner_backend`` chooses: ``compiled`` (the default) or ``python`` (the reference).
Asking for the compiled one when biped_native is not built is an error, never a silent
fallback (biped_core.compiled.native).
"""
from __future__ import annotations

import math

import numpy as np

from .compiled import Layout, native
from .config import PlannerConfig
from .dynamics import BodyKinematics, body_kinematics
from .model import GRAVITY_MPS2, RobotModel
from .planner import FootPlacementPlanner, PlannerOutput
from .side import Side
from .state import RobotState
from .velocity import VelocityCommand


def kernel_params(config: PlannerConfig):
    """biped_native.PlannerParams of ``config``."""
    out = native('planner backend', 'planner_backend: python').PlannerParams()
    placement, swing = config.placement, config.swing
    for name in ('lambda_scale', 'station_gain', 'station_near_m', 'station_far_gain',
                 'station_damping_s', 'damping_filter_s',
                 'lateral_offset_m', 'heading_gain', 'min_step_width_m',
                 'step_width_margin_m', 'max_leg_length_m'):
        setattr(out, name, getattr(placement, name))
    for name in ('alpha_m', 'omega_f_radps', 'velocity_feedforward', 'landing_depth_m',
                 'horizontal_time_s'):
        setattr(out, name, getattr(swing, name))
    out.step_time_s = config.velocity.step_time_s
    out.min_swing_time_s = config.gait.min_swing_time_s
    out.contact_force_n = config.contact_force_n
    out.first_swing_left = Side(config.gait.first_swing) is Side.LEFT
    out.gravity_mps2 = GRAVITY_MPS2
    return out


def plan_layout() -> Layout:
    """The kernel's output buffer by name (PLAN_OUT of planner_kernel.hpp)."""
    return Layout(native('planner backend', 'planner_backend: python').PLAN_OUT)


class CompiledPlanner:
    """FootPlacementPlanner's interface (command, update, velocity), its update one call."""

    def __init__(self, model: RobotModel, config: PlannerConfig) -> None:
        module = native('planner backend', 'planner_backend: python')
        self._model = model
        self._kernel = module.PlannerKernel(kernel_params(config))
        self._size = module.PLAN_SIZE
        self._o = plan_layout()
        self.velocity = VelocityCommand(config.velocity)

    def command(self, vx_mps: float, vy_mps: float, stamp_ns: int) -> None:
        """As FootPlacementPlanner.command."""
        self.velocity.request(vx_mps, vy_mps, stamp_ns)

    def update(self, state: RobotState, body: BodyKinematics | None = None) -> PlannerOutput:
        """As FootPlacementPlanner.update; the arrays of the output are views of one fresh
        buffer."""
        if body is None:
            body = body_kinematics(self._model, *self._model.configuration(state))
        com, com_vel, feet = body.com_position_world, body.com_velocity_world, body.feet_world
        left, right = feet[Side.LEFT], feet[Side.RIGHT]
        kernel, stamp = self._kernel, state.stamp_ns
        if not kernel.started:
            self.velocity.limit_to_reach(kernel.start(stamp, com, state.base_quat_xyzw, left,
                                                      right, state.base_position_world))
        command = self.velocity.update(stamp)
        forces = state.foot_force_sole
        out = np.empty(self._size)
        kernel.update(stamp, state.base_quat_xyzw, float(forces[Side.LEFT][2]),
                      float(forces[Side.RIGHT][2]), com, com_vel, left, right,
                      state.base_position_world, command.vx_mps, command.vy_mps, out)
        o, values = self._o, out.tolist()
        stance = Side.LEFT if values[o.stance_left] else Side.RIGHT
        last = values[o.last_swing]
        return PlannerOutput(
            stamp_ns=stamp, stance_side=stance, step_index=int(values[o.step_index]),
            touchdown=bool(values[o.touchdown]),
            last_swing_duration_s=None if math.isnan(last) else last,
            swing_time_s=values[o.swing_time], foot_target_world=out[o.target],
            swing_position_world=out[o.position], swing_velocity_world=out[o.velocity],
            com_position_world=com, com_velocity_world=com_vel, stance_foot_world=feet[stance],
            target_clipped=bool(values[o.clipped]), command=command)


def planner_for(model: RobotModel, config: PlannerConfig
                ) -> FootPlacementPlanner | CompiledPlanner:
    """The planner ``config.planner_backend`` names."""
    if config.planner_backend == 'compiled':
        return CompiledPlanner(model, config)
    return FootPlacementPlanner(model, config)
