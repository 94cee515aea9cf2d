"""Floating-base state estimation from the IMU, the joint encoders and the foot contacts.

The linear Kalman filter of MIT Cheetah 3 (G. Bledt, M. J. Powell, B. Katz, J. Di Carlo,
P. M. Wensing, S. Kim, "MIT Cheetah 3: Design and Control of a Robust, Dynamic Quadruped
Robot", IROS 2018), after M. Bloesch et al., "State Estimation for Legged Robots:
Consistent Fusion of Leg Kinematics and IMU", RSS 2012. The attitude is the gyro's, kept
on the IMU's own attitude estimate (biped_core.attitude); the filter estimates, in the odom
frame (world, z up, the robot's start below its torso),

    x = [p (3), v (3), p_left (3), p_right (3)]       base position and velocity, ankle points

    predict   p += v dt + a dt^2 / 2,  v += a dt,  a = R a_imu + g,  ankles kept
              (an ankle in swing gets a large process noise, so it follows the kinematics)
    correct   p_i - p = R fk_i(q)       leg kinematics from the encoders, both legs
              p_i,z = h_ankle           an anchored stance ankle stands on the ground
                                        (flat ground at z = 0; a foot that anchors more
                                        than ``ground_gate_m`` off it stands on something
                                        else, and gives no height)

A stance foot whose own kinematics disagree with the filter (its normalized innovation
squared above ``slip_nis``) slips: it is released, as a swing foot, and anchors again after
``contact_settle_s`` (the outlier rejection of M. Bloesch et al., "State Estimation for
Legged Robots on Unstable and Slippery Terrain", IROS 2013): a foot sliding off an
obstacle's edge then moves itself, not the base estimate.

A foot anchors the estimate once it has been in contact for ``contact_settle_s``; a swing
(or settling) ankle gets a large process noise, so it follows the kinematics, and an
anchored one a small one, so the base moves against it. The base velocity is observed
through the anchored ankles' positions only: the stance-leg velocity pseudo-measurement of
Bloesch et al. was tried and made the estimate worse here (the passive ankle keeps moving a
little through stance, docs/estimator.md).

Assumptions: the stance foot does not slip (its process noise allows a little; a slip is
released, above); the ground is flat and at z = 0. A foot that keeps sliding breaks the
first: it slips ``slip_limit`` times in one contact, or the stance feet's normalized
innovation squared, averaged, stays above ``divergence_nis``: the estimate is reported
diverging and marked invalid, as a rejected input is (docs/estimator.md). Time is the
frames' stamps.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
import pinocchio as pin

from .attitude import AttitudeFilter
from .compiled import Layout, native
from .config import EstimatorConfig
from .errors import ConfigError, StateError
from .model import GRAVITY_MPS2, RobotModel
from .sensors import SensorFrame, SensorLimits
from .side import Side
from .state import RobotState

N_X = 12
P_, V_ = slice(0, 3), slice(3, 6)
FOOT = {Side.LEFT: slice(6, 9), Side.RIGHT: slice(9, 12)}
GRAVITY_WORLD = np.array([0.0, 0.0, -GRAVITY_MPS2])
_DIAG = np.diag_indices(N_X)
_EYE3 = np.diag_indices(3)
PASSIVE_SPEED_FACTOR = 10.0    # a passive ankle spins freely at an impact: 10x the range
_BASE_AT_ORIGIN = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


@dataclass(slots=True)
class Estimate:
    state: RobotState | None             # None until the first good frame
    position_covariance: np.ndarray      # (3, 3) of the base position, world [m^2]
    velocity_covariance_body: np.ndarray  # (3, 3) of the base velocity, base frame
    valid: bool                          # False: do not act on it (cause says why)
    cause: str
    stance: dict[Side, bool]
    nis: float                           # normalized innovation squared of the stance feet
    slipped: tuple[Side, ...] = ()       # the stance feet released this tick (slip_nis)


class StateEstimator:
    """One ``update(frame)`` per tick; keeps the last good estimate."""

    def __init__(self, model: RobotModel, config: EstimatorConfig) -> None:
        self._model = model
        self._cfg = config
        self._data = model.model.createData()
        full = model.full
        margin = config.joint_limit_margin_rad
        # actuated joints within their limits (with the margin); the passive ankles turn as
        # far as the ground makes them (past their URDF limits on an obstacle's edge)
        passive = np.ones(len(model.joint_names), dtype=bool)
        passive[model.actuated_index] = False
        lower = np.where(passive, -np.pi, np.array(full.lowerPositionLimit[7:]) - margin)
        upper = np.where(passive, np.pi, np.array(full.upperPositionLimit[7:]) + margin)
        self.limits = SensorLimits(
            accel_range_mps2=config.imu.accel_range_mps2,
            gyro_range_radps=config.imu.gyro_range_radps,
            joint_lower_rad=lower, joint_upper_rad=upper,
            joint_speed_radps=np.where(passive, PASSIVE_SPEED_FACTOR, 1.0)
            * config.joint_speed_range_radps,
            foot_force_n=config.foot_force_range_n)
        self.ankle_height_m = ankle_above_sole(model)
        self._x = np.zeros(N_X)
        self._P = np.eye(N_X)
        self._last_stamp_ns: int | None = None
        self._last: RobotState | None = None
        self._nis_mean = 0.0
        self._contact_since_ns: dict[Side, int | None] = {s: None for s in Side}
        self._slips: dict[Side, int] = {s: 0 for s in Side}      # in the current contact
        self._slip_nis: dict[Side, float] = {s: 0.0 for s in Side}  # averaged, per foot
        self._slipped: list[Side] = []                            # this tick
        self._on_ground: dict[Side, bool | None] = {s: None for s in Side}
        self._foothold_z: dict[Side, float | None] = {s: None for s in Side}   # last anchor
        self._grounded_ns: int | None = None           # when a foot last stood on the ground
        self._q: dict[tuple[bool, bool], np.ndarray] = {}     # process noise by stance
        self._h: dict[tuple[bool, bool], tuple[np.ndarray, np.ndarray]] = {}   # H, noise
        self._attitude = AttitudeFilter(config.attitude_time_constant_s)
        # the update in C++ (biped_native), or numpy (the reference)
        self._native = None
        if config.kalman_backend == 'compiled':
            self._native, self._out = self._native_kernel(native('estimator backend'))

    @property
    def config(self) -> EstimatorConfig:
        return self._cfg

    def _native_kernel(self, module):
        model = self._model
        kernel = module.EstimatorKernel(model.model.saveToString(),
                                        model.contact_frame_id[Side.LEFT],
                                        model.contact_frame_id[Side.RIGHT],
                                        self.native_params())
        self._layout, self._status = Layout(module.EST_OUT), dict(module.EST_STATUS)
        return kernel, np.zeros(module.EST_SIZE)

    def native_params(self):
        """The compiled update's parameters (biped_native EstimatorParams): each the config
        field of its name, but the model's ankle height and gravity; a parameter of neither
        is an error (a C++ field would otherwise stay unset)."""
        params = native('estimator backend').EstimatorParams()
        derived = {'ankle_height_m': self.ankle_height_m, 'gravity_mps2': GRAVITY_MPS2}
        config = {f.name: getattr(self._cfg, f.name) for f in fields(self._cfg)}
        for name in (n for n in dir(type(params)) if not n.startswith('_')):
            if name in derived:
                setattr(params, name, derived[name])
            elif name in config:
                value = config[name]
                setattr(params, name, int(value) if isinstance(value, int) else float(value))
            else:
                raise ConfigError(f'biped_native EstimatorParams.{name} is no field of '
                                  f'EstimatorConfig: rebuild biped_native (`make setup`)')
        return params

    def update(self, frame: SensorFrame) -> Estimate:
        try:
            self._check(frame)
        except StateError as exc:
            return self.reject(frame.stamp_ns, str(exc))
        if self._native is not None:
            return self._update_native(frame)
        last = self._last_stamp_ns
        gap_s = 0.0 if last is None else (frame.stamp_ns - last) / 1e9
        restart = gap_s > self._cfg.max_gap_s
        if restart:                    # no good frame for too long: start again from this one
            self._attitude.reset()
            self._contact_since_ns = {s: None for s in Side}
            self._slips = {s: 0 for s in Side}
            self._slip_nis = {s: 0.0 for s in Side}
            self._on_ground = {s: None for s in Side}
            self._foothold_z = {s: None for s in Side}
            self._nis_mean = 0.0
        first = last is None or restart
        dt_s = 0.0 if first else gap_s
        R, quat = self._attitude.update(dt_s, frame.imu_angular_velocity_body,
                                        frame.imu_orientation_xyzw)
        rel = self._legs(frame)                                     # base frame
        stance = self._anchored(frame)
        if first:
            self._initialise(R, rel, self._x[:2].copy() if restart else np.zeros(2))
        else:
            self._predict(dt_s, R, frame.imu_linear_acceleration_body, stance)
        nis = self._correct(frame.stamp_ns, dt_s, R, rel, stance)
        self._last_stamp_ns = frame.stamp_ns
        state = RobotState(
            stamp_ns=frame.stamp_ns, base_position_world=self._x[P_].copy(),
            base_quat_xyzw=quat,
            base_linear_velocity_body=R.T @ self._x[V_],
            base_angular_velocity_body=np.asarray(frame.imu_angular_velocity_body, dtype=float),
            joint_position_rad=frame.joint_position_rad,
            joint_velocity_radps=frame.joint_velocity_radps,
            foot_force_sole=frame.foot_force_sole)
        self._last = state
        cause = self._divergence(dt_s, nis)
        if restart:
            cause = self._restart_cause(gap_s)
        return Estimate(state, self._P[P_, P_].copy(), R.T @ self._P[V_, V_] @ R, not cause,
                        cause, stance, nis, tuple(self._slipped))

    def _update_native(self, frame: SensorFrame) -> Estimate:
        """The same update in one call of biped_native's EstimatorKernel."""
        out, forces, o = self._out, frame.foot_force_sole, self._layout
        status = self._native.update(
            frame.stamp_ns, frame.imu_orientation_xyzw, frame.imu_angular_velocity_body,
            frame.imu_linear_acceleration_body,
            frame.joint_position_rad[self._model.actuated_index],
            float(forces[Side.LEFT][2]), float(forces[Side.RIGHT][2]), out)
        self._last_stamp_ns = frame.stamp_ns
        state = RobotState(
            stamp_ns=frame.stamp_ns, base_position_world=out[o.position].copy(),
            base_quat_xyzw=out[o.quat_xyzw].copy(),
            base_linear_velocity_body=out[o.velocity_body].copy(),
            base_angular_velocity_body=np.asarray(frame.imu_angular_velocity_body, dtype=float),
            joint_position_rad=frame.joint_position_rad,
            joint_velocity_radps=frame.joint_velocity_radps, foot_force_sole=forces)
        self._last = state
        self._nis_mean = float(out[o.nis_mean])
        slipped = tuple(s for s, flag in zip(Side, out[o.slipped]) if flag)
        self._slips = {s: int(n) for s, n in zip(Side, out[o.slips])}
        cause = ''
        if status == self._status['restarted']:
            cause = self._restart_cause(float(out[o.gap_s]))
        elif status == self._status['diverging']:
            cause = self._diverging_cause()
        return Estimate(state, out[o.position_cov].reshape(3, 3).copy(),
                        out[o.velocity_cov].reshape(3, 3).copy(), not cause, cause,
                        {Side.LEFT: bool(out[o.stance_left]),
                         Side.RIGHT: bool(out[o.stance_right])},
                        float(out[o.nis]), slipped)

    def _restart_cause(self, gap_s: float) -> str:
        return (f'sensor frames {gap_s * 1e3:.1f} ms apart (limit '
                f'{self._cfg.max_gap_s * 1e3:.0f} ms): inputs went silent; the filter '
                f'restarts from this frame')

    def _diverging_cause(self) -> str:
        cfg = self._cfg
        sliding = [s for s in Side if self._slips[s] >= cfg.slip_limit]
        if sliding:
            return (f'estimate diverging: the {sliding[0].value} foot slipped '
                    f'{self._slips[sliding[0]]} times in one contact (slip_limit '
                    f'{cfg.slip_limit}): a foot sliding')
        return (f'estimate diverging: the stance feet disagree with the leg kinematics '
                f'(normalized innovation {self._nis_mean:.2f} averaged over '
                f'{cfg.divergence_time_s * 1e3:.0f} ms > {cfg.divergence_nis:.2f}): a foot '
                f'slipping, or a wrong model')

    # --- steps -----------------------------------------------------------------------------
    def _check(self, frame: SensorFrame) -> None:
        last = self._last_stamp_ns
        if last is not None and frame.stamp_ns <= last:
            raise StateError(f'sensor frame stamp {frame.stamp_ns} ns does not move forward '
                             f'(last {last} ns): stale or reordered input')
        frame.check(self.limits)

    def _anchored(self, frame: SensorFrame) -> dict[Side, bool]:
        """A foot anchors the estimate once its normal force has stayed above
        ``contact_force_n`` for ``contact_settle_s``: the first milliseconds after a touchdown
        the ankle still moves (impact, the foot rocking flat), and a foot that moves breaks
        the no-slip assumption."""
        cfg, since = self._cfg, self._contact_since_ns
        anchored = {}
        for s in Side:
            if float(frame.foot_force_sole[s][2]) < cfg.contact_force_n:
                since[s] = None
                self._slips[s] = 0
            elif since[s] is None:
                since[s] = frame.stamp_ns
            anchored[s] = since[s] is not None and \
                frame.stamp_ns - since[s] >= cfg.contact_settle_s * 1e9
        return anchored

    def _legs(self, frame: SensorFrame) -> dict[Side, np.ndarray]:
        """Ankle points relative to the base, base frame, from the encoders alone."""
        m, d, model = self._model.model, self._data, self._model
        q = np.concatenate([_BASE_AT_ORIGIN, frame.joint_position_rad[model.actuated_index]])
        pin.forwardKinematics(m, d, q)
        return {s: pin.updateFramePlacement(m, d, f).translation.copy()
                for s, f in model.contact_frame_id.items()}

    def _initialise(self, R: np.ndarray, rel: dict[Side, np.ndarray],
                    horizontal_m: np.ndarray) -> None:
        """Standing on flat ground at ``horizontal_m`` (x, y; the origin at the start, where
        the filter was after a restart), at rest: the lower ankle at its height above the
        sole."""
        lowest = min(float((R @ r)[2]) for r in rel.values())
        self._x[:] = 0.0
        self._x[:2] = horizontal_m
        self._x[2] = self.ankle_height_m - lowest
        for s, r in rel.items():
            self._x[FOOT[s]] = self._x[P_] + R @ r
        self._P = np.diag([1e-6] * 3 + [1e-4] * 3 + [1e-6] * 6)

    def _predict(self, dt: float, R: np.ndarray, accel_body: np.ndarray,
                 stance: dict[Side, bool]) -> None:
        """x <- F x + [a dt^2/2, a dt, 0], P <- F P F^T + Q with F = I + dt (p <- v)."""
        a = R @ accel_body + GRAVITY_WORLD
        x = self._x
        x[P_] += x[V_] * dt + 0.5 * dt * dt * a
        x[V_] += a * dt
        P = self._P
        P[P_] += dt * P[V_]                      # F P
        P[:, P_] += dt * P[:, V_]                # (F P) F^T
        q = self._process_noise(stance)
        P[_DIAG] += q * dt

    def _process_noise(self, stance: dict[Side, bool]) -> np.ndarray:
        key = (stance[Side.LEFT], stance[Side.RIGHT])
        q = self._q.get(key)
        if q is None:
            cfg = self._cfg
            q = np.empty(N_X)
            q[P_] = cfg.position_noise_m ** 2
            q[V_] = cfg.acceleration_noise_mps2 ** 2
            for s, on in zip(Side, key):
                q[FOOT[s]] = (cfg.stance_foot_noise_mps if on else cfg.swing_foot_noise_mps) ** 2
            self._q[key] = q
        return q

    def _grounded(self, stamp_ns: int, R: np.ndarray, rel: dict[Side, np.ndarray],
                  stance: dict[Side, bool]) -> dict[Side, bool]:
        """The anchored feet that stand on the ground (z = 0), decided once as each
        anchors: its ankle at most ``ground_gate_m`` above the flat-ground height (the
        ground is the lowest surface the feet stand on: an ankle below it is on the ground,
        and the height estimate had drifted up). A foot higher (an unknown box) anchors the
        kinematics but not the height. When no foot has stood on the ground for
        ``ground_gate_timeout_s`` (the estimate may have drifted past the gate), the next
        foot to anchor no higher than the other foot's last foothold is the ground."""
        cfg = self._cfg
        for s in Side:
            if not stance[s]:
                self._on_ground[s] = None
                continue
            if self._on_ground[s] is None:
                z = self._x[2] + float(R[2] @ rel[s])
                stale = self._grounded_ns is None or \
                    stamp_ns - self._grounded_ns > cfg.ground_gate_timeout_s * 1e9
                if stale:
                    other = self._foothold_z[s.other]
                    self._on_ground[s] = other is None or z <= other + cfg.ground_gate_m
                else:
                    self._on_ground[s] = z - self.ankle_height_m <= cfg.ground_gate_m
            self._foothold_z[s] = float(self._x[FOOT[s].start + 2])
        if any(self._on_ground[s] for s in Side):
            self._grounded_ns = stamp_ns
        return {s: bool(self._on_ground[s]) for s in Side}

    def _measurement(self, grounded: dict[Side, bool]) -> tuple[np.ndarray, np.ndarray]:
        """H and the measurement variances: both legs' kinematics (3 rows each), then the
        height of each anchored ankle on the ground (1 row each)."""
        key = (grounded[Side.LEFT], grounded[Side.RIGHT])
        stance = grounded
        cached = self._h.get(key)
        if cached is not None:
            return cached
        cfg = self._cfg
        rows: list[np.ndarray] = []
        noise: list[float] = []
        for s in Side:
            for i in range(3):
                row = np.zeros(N_X)
                row[P_.start + i], row[FOOT[s].start + i] = -1.0, 1.0
                rows.append(row)
                noise.append(cfg.kinematics_noise_m ** 2)
        for s in Side:
            if stance[s]:
                row = np.zeros(N_X)
                row[FOOT[s].start + 2] = 1.0
                rows.append(row)
                noise.append(cfg.ground_height_noise_m ** 2)
        self._h[key] = (np.array(rows), np.array(noise))
        return self._h[key]

    def _correct(self, stamp_ns: int, dt_s: float, R: np.ndarray, rel: dict[Side, np.ndarray],
                 stance: dict[Side, bool]) -> float:
        """The Kalman update; returns the anchored feet's normalized innovation squared
        (their kinematics rows, a foot released this tick included)."""
        nis = self._release_slipping(stamp_ns, dt_s, R, rel, stance)
        grounded = self._grounded(stamp_ns, R, rel, stance)
        H, noise = self._measurement(grounded)
        z = [R @ rel[Side.LEFT], R @ rel[Side.RIGHT]]
        z += [np.array([self.ankle_height_m])] * (grounded[Side.LEFT] + grounded[Side.RIGHT])
        innovation = np.concatenate(z) - H @ self._x
        PHt = self._P @ H.T
        S = H @ PHt
        S[np.diag_indices_from(S)] += noise
        K = np.linalg.solve(S, PHt.T).T                             # P H^T S^-1 (S symmetric)
        self._x += K @ innovation
        self._P -= K @ PHt.T
        self._P = 0.5 * (self._P + self._P.T)
        return nis

    def _release_slipping(self, stamp_ns: int, dt_s: float, R: np.ndarray,
                          rel: dict[Side, np.ndarray], stance: dict[Side, bool]) -> float:
        """A stance foot whose kinematics rows alone give a normalized innovation squared,
        averaged over ``slip_time_s`` (white encoder noise averages out, a slip grows), above
        ``slip_nis`` slips: it leaves ``stance`` for this tick, its state starts again from
        the kinematics (correlated as the base is, plus the kinematics noise), and it anchors
        again after ``contact_settle_s`` of this contact. Returns the anchored feet's
        normalized innovation squared (divergence: a foot that keeps sliding)."""
        cfg, P, x = self._cfg, self._P, self._x
        total = 0.0
        keep = math.exp(-dt_s / cfg.slip_time_s) if cfg.slip_time_s > 0 else 0.0
        self._slipped = []
        for s in Side:
            if not stance[s]:
                self._slip_nis[s] = 0.0
                continue
            f = FOOT[s]
            y = R @ rel[s] - (x[f] - x[P_])
            S = P[f, f] + P[P_, P_] - P[f, P_] - P[P_, f]
            S[_EYE3] += cfg.kinematics_noise_m ** 2
            nis = float(y @ np.linalg.solve(S, y))
            total += nis
            mean = keep * self._slip_nis[s] + (1.0 - keep) * nis
            self._slip_nis[s] = mean
            if mean <= cfg.slip_nis:
                continue
            self._slip_nis[s] = 0.0
            x[f] = x[P_] + R @ rel[s]
            P[f, :] = P[P_, :]
            P[:, f] = P[:, P_]
            P[f, f] += cfg.kinematics_noise_m ** 2 * np.eye(3)
            stance[s] = False
            self._contact_since_ns[s] = stamp_ns
            self._on_ground[s] = None
            self._slips[s] += 1
            self._slipped.append(s)
        return total

    def _divergence(self, dt_s: float, nis: float) -> str:
        """The stance feet's NIS, averaged over ``divergence_time_s`` (an exponential
        moving average), above ``divergence_nis``: the legs keep disagreeing with the
        filter, as when a stance foot slips. The threshold is empirical: the kinematics
        noise is conservative, so a consistent walk averages well below 1 (docs/estimator.md)."""
        cfg = self._cfg
        keep = math.exp(-dt_s / cfg.divergence_time_s) if cfg.divergence_time_s > 0 else 0.0
        self._nis_mean = keep * self._nis_mean + (1.0 - keep) * nis
        if self._nis_mean <= cfg.divergence_nis and \
                max(self._slips.values()) < cfg.slip_limit:
            return ''
        return self._diverging_cause()

    def reject(self, stamp_ns: int, cause: str) -> Estimate:
        """The invalid estimate of a tick whose input is unusable (``cause`` says why): the
        last good state, restamped, infinite covariances; the filter is left as it was."""
        last = self._last
        state = None if last is None else RobotState(
            stamp_ns, last.base_position_world, last.base_quat_xyzw,
            last.base_linear_velocity_body, last.base_angular_velocity_body,
            last.joint_position_rad, last.joint_velocity_radps, last.foot_force_sole)
        return Estimate(state, np.full((3, 3), np.inf), np.full((3, 3), np.inf), False, cause,
                        {s: False for s in Side}, float('nan'))


def ankle_above_sole(model: RobotModel) -> float:
    """Height of the contact point (the paper's robot: the ankle axis) above the sole when
    the foot is flat [m] (the stance contact point's height on flat ground): the robot's
    ``contact_height_m`` where it gives one (a round foot with no sole frame below it)."""
    if model.robot.contact_height_m >= 0.0:
        return model.robot.contact_height_m
    full = model.full
    data = full.createData()
    pin.framesForwardKinematics(full, data, pin.neutral(full))
    side = Side.LEFT
    ankle = data.oMf[full.getFrameId(model.contact_frame_name[side])].translation
    sole = data.oMf[full.getFrameId(model.sole_frame_name[side])].translation
    return float(ankle[2] - sole[2])
