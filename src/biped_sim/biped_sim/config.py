"""Configuration of the simulated robot: MuJoCo physics, foot-ground contact, the initial
pose, its sensors, and the control period the simulator steps with (the one source of that
period)."""
from __future__ import annotations

from dataclasses import dataclass, field

from biped_core.config import accel_range_mps2, gyro_range_radps
from biped_core.params import param


# --- simulator -----------------------------------------------------------------------------

@dataclass(frozen=True)
class PhysicsConfig:
    substeps: int = param(1, 'MuJoCo steps per control tick (timestep = period / substeps)',
                          1, 20)
    integrator: str = param('implicitfast', 'MuJoCo integrator',
                            choices=('Euler', 'implicit', 'implicitfast', 'RK4'))
    solver_iterations: int = param(50, 'MuJoCo constraint solver iterations', 1, 1000)
    solver_tolerance: float = param(1e-10, 'MuJoCo solver tolerance', 0.0, 1e-2)
    cone: str = param('elliptic', 'friction cone', choices=('pyramidal', 'elliptic'))
    impratio: float = param(
        10.0, 'MuJoCo frictional-to-normal impedance ratio (elliptic cones): at 1, MuJoCo\'s '
        'soft friction lets a loaded stance foot creep about 5 mm/s, which a leg-kinematics '
        'estimator reads as base velocity; 10 stiffens friction (docs/estimator.md)',
        1.0, 1000.0)
    noslip_iterations: int = param(
        10, 'iterations of MuJoCo\'s noslip solver, which removes the slip its soft friction '
        'leaves inside the friction cone: with impratio 10 alone a loaded stance foot still '
        'crept about 1 mm/s and the estimate drifted 1.4 mm/s; with it 0.9 mm/s (three '
        'iterations give all of it; docs/estimator.md); 0 = off', 0, 1000)


@dataclass(frozen=True)
class ContactConfig:
    friction: float = param(1.0, 'sliding friction coefficient foot-ground', 0.05, 5.0)
    torsional_friction_m: float = param(
        0.02, 'torsional friction (MuJoCo condim 4): resists foot yaw (paper section II)',
        0.0, 0.2)
    solref_timeconst_s: float = param(0.005, 'contact stiffness time constant (solref[0])',
                                      0.0005, 0.1)
    solref_dampratio: float = param(1.0, 'contact damping ratio (solref[1])', 0.1, 10.0)


@dataclass(frozen=True)
class InitialPoseConfig:
    hip_roll_rad: float = param(0.0, 'initial hip roll of the left leg, the right\'s its '
                                'negative: a pose symmetric about the sagittal plane (standing '
                                'pose)', -0.5, 0.5)
    hip_pitch_rad: float = param(-0.35, 'initial hip pitch, both legs', -1.5, 0.9)
    knee_rad: float = param(0.7, 'initial knee, both legs (its sign: the URDF\'s knee axis)',
                            -2.3, 2.3)


# --- the robot's sensors (biped_sim.sensing) ------------------------------------------------

@dataclass(frozen=True)
class ImuConfig:
    """The torso IMU. Defaults: LORD MicroStrain 3DM-GX5-25 datasheet (the IMU of MIT
    Cheetah 3): gyro noise density 0.005 deg/s/sqrt(Hz), in-run bias stability 8 deg/h;
    accelerometer noise density 25 ug/sqrt(Hz), bias stability 0.04 mg; attitude (its own
    filter) 0.25 deg RMS roll and pitch, 0.8 deg RMS heading; ranges 300 deg/s and 8 g;
    output up to 1 kHz. The bias random walks reach the bias stability in about 100 s."""

    enabled: bool = param(True, 'model the IMU\'s errors (false: a perfect IMU)')
    rate_hz: float = param(1000.0, 'output rate; between samples the last one is held [Hz]',
                           10.0, 10000.0)
    gyro_noise_density_radps: float = param(
        8.7e-5, 'gyro white noise density (0.005 deg/s/sqrt(Hz)) [rad/s/sqrt(Hz)]', 0.0, 0.1)
    gyro_bias_walk_radps: float = param(
        3.9e-6, 'gyro bias random walk [rad/s/sqrt(s)]', 0.0, 0.1)
    accel_noise_density_mps2: float = param(
        2.5e-4, 'accelerometer white noise density (25 ug/sqrt(Hz)) [m/s^2/sqrt(Hz)]',
        0.0, 1.0)
    accel_bias_walk_mps2: float = param(
        3.9e-5, 'accelerometer bias random walk [m/s^2/sqrt(s)]', 0.0, 1.0)
    attitude_error_rad: tuple[float, ...] = param(
        [0.0044, 0.0044, 0.014], 'RMS error of the IMU\'s own attitude estimate about x, y, z '
        '(0.25, 0.25, 0.8 deg) [rad]', 0.0, 0.5)
    attitude_error_time_s: float = param(
        1.0, 'correlation time of the attitude error (first-order Gauss-Markov) [s]',
        0.001, 1000.0)
    gyro_range_radps: float = gyro_range_radps()            # shared: biped_core.config
    accel_range_mps2: float = accel_range_mps2()


@dataclass(frozen=True)
class EncoderConfig:
    resolution_rad: float = param(
        9.59e-5, 'joint encoder resolution, positions are quantized to it (16 bit per turn; '
        '0: not quantized) [rad]', 0.0, 0.1)


@dataclass(frozen=True)
class SimConfig:
    control_period_s: float = param(0.001, 'control period, shared by all nodes [s]',
                                    0.0002, 0.01)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    initial: InitialPoseConfig = field(default_factory=InitialPoseConfig)
    imu: ImuConfig = field(default_factory=ImuConfig)
    encoder: EncoderConfig = field(default_factory=EncoderConfig)

    @property
    def physics_timestep_s(self) -> float:
        return self.control_period_s / self.physics.substeps
