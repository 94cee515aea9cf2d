"""Foot placement planner, eqs. (9)-(10) and section IV.C.

Every control tick, until touchdown:
    rho = xi + lambda xi_dot,  lambda = lambda_scale / omega,  omega = sqrt(g / z_CoM)   (9)
plus (beyond the paper, docs/planner.md) a weak station-keeping term k_s (xi - xi_home)
that bounds the drift the bare eq. (9) leaves (our robot otherwise settles into a steady walk
at about 0.08 m/s), damped by k_v times the CoM velocity low-passed over a step, a lateral
offset toward the swing side in the heading frame (so the feet do not land on the same spot
when stepping in place), a heading term (no hip yaw: the feet hold the starting yaw), a
least step width (legs must not cross), and the reachable space of eq. (10):
||r_foot - r_torso|| <= l. A velocity command (/cmd_vel, biped_core.velocity) moves
xi_home and shifts eq. (9) to the H-LIP step of that velocity (``_target``).

Swing reference (docs/planner.md):
    z(t) = max(z_0 + alpha sin(omega_f t), z_0 - d) for omega_f t <= 3 pi / 2, then z_0 - d,
with the landing depth d <= alpha: after the apex the reference keeps pushing the foot down
until the contact event ends the swing, d bounding how hard (d = alpha is the plain sine);
the vertical velocity fed forward is ``velocity_feedforward`` times the sine's, because
the full 6 m/s initial velocity would pull the stance foot off the unilateral ground.
Horizontally the foot blends from its lift-off point p_0 to the moving target:
    p(t) = p_0 + s(t) (rho(t) - p_0),  s = (1 - cos(pi min(t / T_h, 1))) / 2.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import PlannerConfig
from .dynamics import BodyKinematics, body_kinematics
from .gait import GaitStateMachine
from .model import GRAVITY_MPS2, RobotModel
from .quaternion import yaw_of_xyzw
from .side import Side
from .state import RobotState
from .velocity import CommandStatus, VelocityCommand


@dataclass(slots=True)
class SwingReference:
    """What the controller needs of a plan (carried over DDS on /planner/swing_reference)."""

    stamp_ns: int                          # stamp of the state the plan answers
    stance_side: Side
    swing_position_world: np.ndarray       # (3,) reference of the swing ankle [m]
    swing_velocity_world: np.ndarray       # (3,) [m/s]


@dataclass(slots=True)
class PlannerOutput:
    """The walking reference for the controller, and what a user wants to see of it."""

    stamp_ns: int
    stance_side: Side
    step_index: int
    touchdown: bool
    last_swing_duration_s: float | None
    swing_time_s: float                    # time since the swing started [s]
    foot_target_world: np.ndarray          # (3,) rho of eq. (9) at ground height z_0
    swing_position_world: np.ndarray       # (3,) reference of the swing ankle
    swing_velocity_world: np.ndarray       # (3,)
    com_position_world: np.ndarray         # (3,)
    com_velocity_world: np.ndarray         # (3,)
    stance_foot_world: np.ndarray          # (3,) stance ankle point (the landing point at
    #                                        a touchdown)
    target_clipped: bool                   # eq. (10) or the step-width limit was active
    command: CommandStatus                 # the velocity command followed (heading frame)

    @property
    def swing_side(self) -> Side:
        return self.stance_side.other

    @property
    def time_s(self) -> float:
        return self.stamp_ns / 1e9

    def reference(self) -> SwingReference:
        return SwingReference(self.stamp_ns, self.stance_side, self.swing_position_world,
                              self.swing_velocity_world)


def step_width(demanded_m: float, least_m: float, margin_m: float) -> float:
    """The lateral distance the swing foot lands from the stance foot, for the one eq. (9)
    asks: as asked down to ``least_m + margin_m``; below, a smooth saturation (continuous
    with its slope) that approaches the legs' collision limit ``least_m`` the further across
    the target is asked, and never passes it:
        w = least + margin exp((d - least - margin) / margin)
    A step needed for a push toward the stance foot lands near the limit; a target a little
    narrower than the margin (walking, or the other foot near an obstacle) stays close to
    least + margin."""
    knee = least_m + margin_m
    if demanded_m >= knee:
        return demanded_m
    if margin_m <= 0.0:
        return least_m
    return least_m + margin_m * math.exp((demanded_m - knee) / margin_m)


class FootPlacementPlanner:
    def __init__(self, model: RobotModel, config: PlannerConfig) -> None:
        self._model = model
        self._config = config
        self._gait: GaitStateMachine | None = None
        self._liftoff_world = np.zeros(3)
        self._ground_z_m = 0.0
        self._home_world = np.zeros(2)
        self.velocity = VelocityCommand(config.velocity)
        self._last_ns: int | None = None
        self._heading_rad = 0.0
        self._slow_velocity = np.zeros(2)     # CoM velocity, low-passed (damping_filter_s)

    def command(self, vx_mps: float, vy_mps: float, stamp_ns: int) -> None:
        """A velocity command (heading frame [m/s]) received with the state stamped
        ``stamp_ns`` (biped_core.velocity: limited, ramped, timed out)."""
        self.velocity.request(vx_mps, vy_mps, stamp_ns)

    def update(self, state: RobotState, body: BodyKinematics | None = None) -> PlannerOutput:
        """Plan for the state at ``state.time_s`` (the only clock the planner uses).

        ``body``: the CoM and ankle points of this very state if the caller has them (the
        walking stack passes the controller's, biped_core.stack); else computed here.
        """
        cfg = self._config
        t = state.time_s
        if body is None:
            body = body_kinematics(self._model, *self._model.configuration(state))
        com, com_vel, feet = body.com_position_world, body.com_velocity_world, body.feet_world
        if self._gait is None:
            self._gait = GaitStateMachine(cfg.gait, t, cfg.contact_force_n)
            self._home_world = com[:2].copy()
            self._heading_rad = yaw_of_xyzw(state.base_quat_xyzw)
            self._start_swing(feet[self._gait.phase.stance_side.other], feet)
            self.velocity.limit_to_reach(self._reach_speed_mps(state.base_position_world))
        command = self.velocity.update(state.stamp_ns)
        swing_side = self._gait.phase.stance_side.other
        phase = self._gait.update(t, float(state.foot_force_sole[swing_side][2]))
        if phase.touchdown:
            self._start_swing(feet[phase.stance_side.other], feet)
        swing_side = phase.stance_side.other
        stance_foot = feet[phase.stance_side]
        yaw = yaw_of_xyzw(state.base_quat_xyzw)
        velocity_world = self._follow(command, yaw, state.stamp_ns, com_vel)
        target, clipped = self._target(com, com_vel, stance_foot, state.base_position_world,
                                       swing_side, yaw, velocity_world)
        swing_t = t - phase.swing_start_s
        pos, vel = self._swing_reference(swing_t, target)
        return PlannerOutput(
            stamp_ns=state.stamp_ns, stance_side=phase.stance_side,
            step_index=phase.step_index,
            touchdown=phase.touchdown, last_swing_duration_s=phase.last_swing_duration_s,
            swing_time_s=swing_t, foot_target_world=target, swing_position_world=pos,
            swing_velocity_world=vel, com_position_world=com, com_velocity_world=com_vel,
            stance_foot_world=stance_foot, target_clipped=clipped, command=command)

    def _reach_speed_mps(self, torso_world: np.ndarray) -> float:
        """The speed whose steady step offset T v / 2 is half of the horizontal reach of
        eq. (10) at the starting height (the other half is left to the feedback terms)."""
        length = self._config.placement.max_leg_length_m
        dz = float(torso_world[2]) - self._ground_z_m
        reach = math.sqrt(max(length * length - dz * dz, 0.0))
        return reach / self._config.velocity.step_time_s

    def _follow(self, command: CommandStatus, yaw: float, stamp_ns: int,
                com_vel: np.ndarray) -> tuple[float, float]:
        """The command in the world frame; the station point moves with it; the CoM
        velocity low-passed over ``placement.damping_filter_s``."""
        c, s = math.cos(yaw), math.sin(yaw)
        vx = c * command.vx_mps - s * command.vy_mps
        vy = s * command.vx_mps + c * command.vy_mps
        if self._last_ns is not None:
            dt = (stamp_ns - self._last_ns) / 1e9
            self._home_world[0] += vx * dt
            self._home_world[1] += vy * dt
            a = min(dt / self._config.placement.damping_filter_s, 1.0)
            lp = self._slow_velocity
            lp[0] += a * (float(com_vel[0]) - lp[0])
            lp[1] += a * (float(com_vel[1]) - lp[1])
        self._last_ns = stamp_ns
        return vx, vy

    def _start_swing(self, swing_foot_world: np.ndarray,
                     feet: dict[Side, np.ndarray]) -> None:
        self._liftoff_world = swing_foot_world.copy()
        # Ground height estimate: the lower ankle at lift-off (the planner knows no terrain).
        self._ground_z_m = float(min(f[2] for f in feet.values()))

    def _target(self, com: np.ndarray, com_vel: np.ndarray, stance_foot: np.ndarray,
                torso_world: np.ndarray, swing_side: Side, yaw: float,
                command_world: tuple[float, float]) -> tuple[np.ndarray, bool]:
        """rho of eq. (9) with the velocity command, offset, step-width limit and eq. (10).
        Scalar math: this runs every tick and 2-vectors are cheaper as floats than as numpy
        arrays.

        With a command v (world frame), eq. (9) acts on the velocity error around the
        touchdown velocity v_0 of the steady LIP step of time T that averages v, and the foot
        lands T v / 2 ahead (the H-LIP step of Xiong and Ames, 2021):
            rho = xi + lambda (xi_dot - v_0) + T v / 2,  v_0 = v (w T / 2) coth(w T / 2)
        which is eq. (9) itself for v = 0."""
        cfg = self._config.placement
        cx, cy, cz = com.tolist()
        vx, vy, _ = com_vel.tolist()
        omega = math.sqrt(GRAVITY_MPS2 / max(cz - self._ground_z_m, 0.1))
        lam = cfg.lambda_scale / omega
        hx, hy = self._home_world.tolist()
        ux, uy = command_world
        half = 0.5 * self._config.velocity.step_time_s
        touchdown = omega * half / math.tanh(omega * half)                 # v_0 / v
        kx, ky = self._station(cx - hx, cy - hy)
        rx = cx + lam * (vx - touchdown * ux) + half * ux + kx
        ry = cy + lam * (vy - touchdown * uy) + half * uy + ky
        if cfg.station_damping_s:          # the return to station, damped (docs/planner.md)
            fx, fy = self._slow_velocity.tolist()
            rx += cfg.station_damping_s * (fx - ux)
            ry += cfg.station_damping_s * (fy - uy)
        lx, ly = -math.sin(yaw), math.cos(yaw)                               # heading y axis
        sign = swing_side.sign
        rx += sign * cfg.lateral_offset_m * lx
        ry += sign * cfg.lateral_offset_m * ly
        # heading: no hip yaw, but a foot landing ahead of or behind its hip changes the yaw
        # the next stance carries (the hip roll-pitch product); the step moves along the
        # heading x axis (ly, -lx) against the yaw error, in opposite senses for the two feet
        turn = cfg.heading_gain * sign * math.remainder(yaw - self._heading_rad, math.tau)
        rx -= turn * ly
        ry += turn * lx
        sx, sy, _ = stance_foot.tolist()
        width = (lx * (rx - sx) + ly * (ry - sy)) * sign
        landed = step_width(width, cfg.min_step_width_m, cfg.step_width_margin_m)
        clipped = landed != width
        if clipped:
            rx += (landed - width) * sign * lx
            ry += (landed - width) * sign * ly
        rx, ry, reach_clipped = self._reachable(rx, ry, torso_world)       # eq. (10)
        return np.array([rx, ry, self._ground_z_m]), clipped or reach_clipped

    def _station(self, ax: float, ay: float) -> tuple[float, float]:
        """The station-keeping term for the CoM (ax, ay) away from the station point:
        k_s (xi - xi_home) within ``station_near_m``, beyond it growing with
        ``station_far_gain`` (continuous; docs/planner.md)."""
        cfg = self._config.placement
        near, gain = cfg.station_near_m, cfg.station_gain
        if near > 0.0:
            away = math.sqrt(ax * ax + ay * ay)
            if away > near:
                scaled = (gain * near + cfg.station_far_gain * (away - near)) / away
                return scaled * ax, scaled * ay
        return gain * ax, gain * ay

    def _reachable(self, rx: float, ry: float,
                   torso_world: np.ndarray) -> tuple[float, float, bool]:
        """Project rho into Omega of eq. (10): ||r_foot - r_torso|| <= l at ground height."""
        length = self._config.placement.max_leg_length_m
        tx, ty, tz = torso_world.tolist()
        dz = tz - self._ground_z_m
        max_horizontal = math.sqrt(max(length * length - dz * dz, 0.0))
        ox, oy = rx - tx, ry - ty
        # not math.hypot: CPython's own algorithm, which libm's hypot differs from in the
        # last bit (the compiled planner, planner_compiled.py, computes the same as this)
        dist = math.sqrt(ox * ox + oy * oy)
        if dist <= max_horizontal:
            return rx, ry, False
        scale = max_horizontal / dist
        return tx + ox * scale, ty + oy * scale, True

    def _swing_reference(self, t: float, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        sw = self._config.swing
        phase = sw.omega_f_radps * t
        depth = sw.landing_depth_m
        if phase <= 1.5 * math.pi and sw.alpha_m * math.sin(phase) > -depth:
            z = self._ground_z_m + sw.alpha_m * math.sin(phase)
            z_dot = sw.velocity_feedforward * sw.alpha_m * sw.omega_f_radps * math.cos(phase)
        else:
            z, z_dot = self._ground_z_m - min(depth, sw.alpha_m), 0.0
        blend = min(t / sw.horizontal_time_s, 1.0)
        s = 0.5 * (1.0 - math.cos(math.pi * blend))
        s_dot = (0.5 * math.pi / sw.horizontal_time_s * math.sin(math.pi * blend)
                 if blend < 1.0 else 0.0)
        px, py, _ = self._liftoff_world.tolist()
        tx, ty, _ = target.tolist()
        dx, dy = tx - px, ty - py
        return (np.array([px + s * dx, py + s * dy, z]),
                np.array([s_dot * dx, s_dot * dy, z_dot]))
