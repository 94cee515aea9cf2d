"""Frozen, validated configuration of the control core: the WBOS controller and the foot
placement planner.

Each leaf is declared with :func:`biped_core.params.param` (type, default, range, meaning,
and where the value comes from); the nodes declare the same schema as ROS 2 parameters and
the core runner builds it from ``config/biped.yaml``, so a value has one source.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .params import param


# --- quantities several nodes read: one definition, one key (written once, in the /**
# section of config/biped.yaml; biped_ros.node_specs.SHARED) ---------------------------------

def contact_force_n() -> float:
    return param(20.0, 'normal force above which a foot is in contact: the planner\'s '
                 'touchdown (the stance switch) and the estimator\'s stance [N]', 0.01, 5000.0)


def safe_damping_nm_per_radps() -> float:
    return param(5.0, 'safe mode: joint damping torque -d q_dot, clipped to the effort limits '
                 '(the drivers\' and the controller\'s safe command) [N m s/rad]', 0.0, 1e3)


def gyro_range_radps() -> float:
    return param(5.236, 'gyro range (3DM-GX5-25: 300 deg/s): the simulated readings saturate '
                 'at it, the estimator faults beyond it [rad/s]', 0.1, 1e3)


def accel_range_mps2() -> float:
    return param(78.45, 'accelerometer range (3DM-GX5-25: 8 g): the simulated readings '
                 'saturate at it, the estimator faults beyond it [m/s^2]', 1.0, 1e4)


@dataclass(frozen=True)
class ImuRangeConfig:
    """The IMU's ranges (``imu.*``), as the estimator reads them."""

    gyro_range_radps: float = gyro_range_radps()
    accel_range_mps2: float = accel_range_mps2()


# --- WBOS controller -----------------------------------------------------------------------

@dataclass(frozen=True)
class TaskConfig:
    com_height_m: float = param(0.9, 'desired CoM height z_CoM (paper V.A: 0.9 m)', 0.05, 3.0)
    pitch_rad: float = param(0.0, 'desired torso pitch (paper IV.A: constant)', -0.5, 0.5)
    roll_rad: float = param(0.0, 'desired torso roll (paper IV.A: constant)', -0.5, 0.5)


@dataclass(frozen=True)
class GainsConfig:
    kp: tuple[float, ...] = param(
        [400.0, 400.0, 400.0, 900.0, 900.0, 900.0],
        'k_p* of eq. (6) for r = [z_CoM, pitch, roll, x_foot, y_foot, z_foot] [1/s^2]',
        0.0, 1e5)
    kd: tuple[float, ...] = param(
        [80.0, 40.0, 40.0, 60.0, 60.0, 60.0],
        'k_d* of eq. (6) for the same task order [1/s]', 0.0, 1e4)


@dataclass(frozen=True)
class SafetyConfig:
    max_condition_number: float = param(
        1e6, 'largest accepted condition number of the 6x6 task-space matrix', 10.0, 1e12)
    min_normal_force_n: float = param(
        30.0, 'least stance normal force the z_CoM command may ask for (unilateral contact)',
        0.0, 300.0)
    max_friction_ratio: float = param(
        0.7, 'friction guard: largest |F_t| / F_z the tasks may ask of the stance foot; the '
        'posture and swing accelerations give way beyond it (docs/wbos.md)', 0.05, 10.0)
    recovery_time_s: float = param(
        0.1, 'safe mode is left after valid input for this long [s]', 0.0, 60.0)
    planner_timeout_s: float = param(
        0.05, 'safe mode when the newest swing reference is older than this (state time) [s]',
        0.002, 60.0)


@dataclass(frozen=True)
class ControllerConfig:
    backend: str = param('compiled', 'WBOS tick implementation: compiled (biped_native, C++ '
                         'against Pinocchio) or numpy (the reference); the same algorithm, '
                         'held to 1e-9 by tests (docs/compiled.md)',
                         choices=('compiled', 'numpy'))
    task: TaskConfig = field(default_factory=TaskConfig)
    gains: GainsConfig = field(default_factory=GainsConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    safe_damping_nm_per_radps: float = safe_damping_nm_per_radps()


# --- foot placement planner ----------------------------------------------------------------

@dataclass(frozen=True)
class SwingConfig:
    alpha_m: float = param(0.2, 'peak swing height alpha of z = alpha sin(w_f t) (IV.C, V)',
                           0.0, 0.5)
    omega_f_radps: float = param(30.0, 'swing angular frequency w_f (paper V: 30)', 5.0, 100.0)
    velocity_feedforward: float = param(
        0.0, 'fraction of the sine velocity fed forward as rdot_des (docs/planner.md)',
        0.0, 1.0)
    landing_depth_m: float = param(
        0.03, 'how far below lift-off height the descending reference may go (d <= alpha)',
        0.0, 0.5)
    horizontal_time_s: float = param(
        0.1, 'time over which the swing foot blends from lift-off to the moving target', 0.01,
        1.0)


@dataclass(frozen=True)
class PlacementConfig:
    lambda_scale: float = param(1.0, 'lambda = lambda_scale / omega in eq. (9)', 0.0, 3.0)
    station_gain: float = param(
        0.2, 'k_s of the station-keeping term k_s (xi - xi_home); 0 = the paper\'s eq. (9)',
        0.0, 2.0)
    lateral_offset_m: float = param(
        0.07, 'step offset to the swing side, heading frame, added to eq. (9)', 0.0, 0.3)
    max_leg_length_m: float = param(0.97, 'l of eq. (10): max torso-origin-to-ankle distance',
                                    0.05, 3.0)
    min_step_width_m: float = param(
        0.05, 'least lateral distance swing target to stance foot: the legs\' collision limit '
        '(two shank radii of the URDF, 2 x 0.025 m; closer, the shanks would touch)',
        0.0, 0.4)
    step_width_margin_m: float = param(
        0.075, 'targets narrower than min_step_width_m plus this land on a smooth saturation '
        'toward min_step_width_m (planner.step_width); 0 = a hard clip at min_step_width_m',
        0.0, 0.3)
    station_near_m: float = param(
        0.15, 'beyond this distance from the station point the station-keeping term grows '
        'with station_far_gain instead of station_gain (continuous: a gentle return from a '
        'push, a firm hold against drift; docs/planner.md); 0 = station_gain everywhere [m]',
        0.0, 5.0)
    station_far_gain: float = param(
        0.1, 'the station-keeping gain beyond station_near_m', 0.0, 2.0)
    station_damping_s: float = param(
        0.05, 'k_v of a term k_v (v_low-passed - v_command): the CoM velocity low-passed over '
        'damping_filter_s damps the return to station (0: none) [s]', 0.0, 2.0)
    damping_filter_s: float = param(
        0.2, 'time constant of that low-pass (a step) [s]', 0.01, 5.0)
    heading_gain: float = param(
        0.2, 'the foot target moves along the heading by this times the yaw error from the '
        'starting heading, opposite for the two feet, to hold the heading (no hip yaw); 0 = '
        'the yaw drifts [m/rad]', 0.0, 5.0)


@dataclass(frozen=True)
class VelocityConfig:
    """Velocity commands (/cmd_vel, heading frame; docs/planner.md): limits, ramp and the
    step time of the H-LIP step offset."""

    max_forward_mps: float = param(0.6, 'largest forward command (linear.x > 0) [m/s]',
                                   0.0, 2.0)
    max_backward_mps: float = param(0.4, 'largest backward command (linear.x < 0) [m/s]',
                                    0.0, 2.0)
    max_sideways_mps: float = param(0.4, 'largest sideways command (|linear.y|) [m/s]',
                                    0.0, 2.0)
    max_accel_mps2: float = param(
        0.25, 'the command the planner follows ramps toward the requested one at this rate, '
        'per axis [m/s^2]', 0.01, 10.0)
    timeout_s: float = param(
        0.5, 'a command older than this (state stamps) is stale: the planner ramps to a '
        'stop [s]', 0.01, 60.0)
    step_time_s: float = param(
        0.2, 'the step time T of the H-LIP offset T/2 v (the measured swing time here) [s]',
        0.05, 1.0)


@dataclass(frozen=True)
class GaitConfig:
    min_swing_time_s: float = param(0.05, 'touchdowns earlier than this are ignored [s]',
                                    0.0, 0.5)
    first_swing: str = param('left', 'leg that swings first', choices=('left', 'right'))


@dataclass(frozen=True)
class PlannerConfig:
    planner_backend: str = param(
        'compiled', 'planner implementation: compiled (biped_native, C++) or python (the '
        'reference); the same arithmetic, equal to the bit by tests (docs/compiled.md)',
        choices=('compiled', 'python'))
    swing: SwingConfig = field(default_factory=SwingConfig)
    placement: PlacementConfig = field(default_factory=PlacementConfig)
    gait: GaitConfig = field(default_factory=GaitConfig)
    velocity: VelocityConfig = field(default_factory=VelocityConfig)
    contact_force_n: float = contact_force_n()


# --- state estimation ----------------------------------------------------------------------

@dataclass(frozen=True)
class EstimatorConfig:
    """The floating-base Kalman filter (biped_core.estimator, docs/estimator.md): its noise
    model, the contact threshold, divergence detection and the sensors' valid ranges (from
    the IMU's datasheet: LORD MicroStrain 3DM-GX5-25, the IMU of MIT Cheetah 3)."""

    kalman_backend: str = param(
        'compiled', 'compiled (biped_native: the predict and correct steps in C++) or numpy '
        '(the reference); held to 1e-9 by tests', choices=('compiled', 'numpy'))
    attitude_time_constant_s: float = param(
        10.0, 'the gyro-integrated attitude follows the IMU\'s attitude with this time '
        'constant (0: the IMU\'s attitude as is) [s]', 0.0, 1000.0)
    acceleration_noise_mps2: float = param(
        0.1, 'process noise of the base velocity: accelerometer noise, bias and attitude '
        'error projected on gravity [m/s^2/sqrt(Hz)]', 1e-4, 100.0)
    position_noise_m: float = param(1e-3, 'process noise of the base position [m/sqrt(Hz)]',
                                    1e-6, 1.0)
    stance_foot_noise_mps: float = param(
        0.005, 'process noise of a stance ankle: how much it may move (slip) [m/s/sqrt(Hz)]',
        1e-5, 1.0)
    swing_foot_noise_mps: float = param(
        10.0, 'process noise of a swing ankle: it follows the leg kinematics [m/s/sqrt(Hz)]',
        0.1, 1e3)
    kinematics_noise_m: float = param(
        0.01, 'std of the leg kinematics (encoders, link lengths) [m]', 1e-5, 0.1)
    ground_height_noise_m: float = param(
        0.01, 'std of the flat-ground assumption for a stance ankle [m]', 1e-4, 1.0)
    ground_gate_m: float = param(
        0.005, 'a foot that anchors further than this from the flat ground (z = 0) stands on '
        'something unknown: its height is not used [m]', 0.0, 1.0)
    ground_gate_timeout_s: float = param(
        1.0, 'no foot on the ground for this long: the next foot that anchors is the ground '
        '(the height estimate may have drifted past the gate) [s]', 0.0, 60.0)
    contact_force_n: float = contact_force_n()
    contact_settle_s: float = param(
        0.03, 'a stance foot anchors the estimate after this long in contact (the ankle '
        'settles after a touchdown) [s]', 0.0, 1.0)
    divergence_nis: float = param(
        3.0, 'the estimate diverges when the stance feet\'s normalized innovation squared, '
        'averaged over divergence_time_s, exceeds this (the paper\'s noise scenario stays below '
        '0.8, a foot rolling over an obstacle\'s edge below 2.3; a stance foot slipping at '
        '0.5 m/s passes 3 within 0.15 s)',
        0.01, 1e6)
    slip_nis: float = param(
        2.5, 'a stance foot whose own normalized innovation squared (its 3 kinematics rows), '
        'averaged over slip_time_s, exceeds this slips: it is released and anchors again after '
        'contact_settle_s (the outlier rejection of Bloesch et al. 2013; the paper\'s noise '
        'scenario stays below 1.7, a foot sliding off an obstacle\'s edge passes 2.5 within '
        '15 ms)', 0.01, 1e6)
    slip_time_s: float = param(
        0.005, 'averaging time constant of a foot\'s innovation for slip detection [s]', 0.0,
        1.0)
    slip_limit: int = param(
        2, 'this many slips of one foot within one contact: the foot is sliding, the estimate '
        'diverges', 1, 1000)
    divergence_time_s: float = param(
        0.05, 'averaging time constant of the innovation for divergence detection [s]',
        0.0, 10.0)
    max_gap_s: float = param(0.05, 'sensor frames further apart than this are an input fault '
                             '[s]', 0.002, 10.0)
    imu: ImuRangeConfig = field(default_factory=ImuRangeConfig)
    joint_speed_range_radps: float = param(
        100.0, 'largest plausible actuated joint speed (the passive ankles, spinning freely at '
        'an impact, 10 times this) [rad/s]', 1.0, 1e3)
    joint_limit_margin_rad: float = param(
        0.2, 'actuated joint positions this far past the URDF limits are a fault (the '
        'passive ankles may be anywhere in [-pi, pi]) [rad]', 0.0, 3.2)
    foot_force_range_n: float = param(5000.0, 'largest plausible contact force [N]',
                                      1.0, 1e6)


@dataclass(frozen=True)
class SensingConfig:
    ground_truth: bool = param(
        False, 'simulation only, for comparison: /odom is the simulator\'s true base state '
        '(/sim/odom) instead of the estimate; joints stay measured')


# --- the controller's model of the robot ---------------------------------------------------

@dataclass(frozen=True)
class ModelErrorConfig:
    """How wrong the controller's and planner's model is (sim-to-real experiments): applied
    to the model they build from the URDF, never to the simulated robot."""

    mass_scale: float = param(1.0, 'every link mass and inertia of the model times this',
                              0.5, 2.0)
    torso_com_offset_m: tuple[float, ...] = param(
        [0.0, 0.0, 0.0], 'torso (base_link) centre of mass moved by this, base frame [m]',
        -0.1, 0.1)


# --- the robot driver's side (any driver: the simulator bridge or real hardware) -----------

@dataclass(frozen=True)
class DriverSafetyConfig:
    """What a robot driver does with /joint_commands (biped_core.safety.DriverSafety): whom it
    obeys, how long it keeps the last command, and its safe command (docs/safety.md). The
    driver clock is simulated time in lock-step and a monotonic clock in real time."""

    command_source: str = param('wbos_controller', '/joint_commands are accepted only with '
                                'this header.frame_id (the commanding node); others are '
                                'rejected and reported')
    command_token: str = param('', 'a per-run token the commander appends to its frame_id '
                               '(<command_source>/<token>; biped walk draws one per run) so '
                               'that another stack\'s or a spoofer\'s commands are rejected; '
                               'empty: the frame_id is the source alone')
    command_watchdog_s: float = param(0.03, 'safe mode when no valid command came for this '
                                      'long [s of the driver clock]; shorter gaps keep the '
                                      'last command (a biped falls in damping)', 0.001, 10.0)
    command_recovery_s: float = param(0.02, 'safe mode is left after valid commands for this '
                                      'long [s of the driver clock]', 0.0, 60.0)
    safe_damping_nm_per_radps: float = safe_damping_nm_per_radps()


# --- the walking stack ---------------------------------------------------------------------

@dataclass(frozen=True)
class WalkingConfig:
    """What :class:`biped_core.stack.WalkingStack` is built from."""

    controller: ControllerConfig = field(default_factory=ControllerConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
