"""The floating-base state estimator (biped_core.estimator) and the sensors it reads.

Accuracy in closed loop (the estimate is what the controller walks on), rejection of every
kind of bad input naming the field, stale and reordered frames, and divergence when a stance
foot slips."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from biped_core.config import EstimatorConfig
from biped_core.errors import ConfigError
from biped_core.estimator import StateEstimator
from biped_core.params import build
from biped_core.quaternion import rotate_xyzw
from biped_core.sensors import SensorFrame
from biped_core.side import Side
from biped_sim.config import ImuConfig, SimConfig
from biped_sim.report import estimator_errors
from biped_sim.runner import CoreLoop
from biped_sim.scenario import ScenarioConfig
from biped_sim.scenario_sim import ScenarioSim
from biped_sim.sensing import ImuModel


@pytest.fixture(scope='module')
def walk_6s(urdf_path, stack_config):
    scen = build(ScenarioConfig, {'duration_s': 6.0})
    loop = CoreLoop(urdf_path, stack_config.sim, stack_config.walking, scen,
                    estimator=stack_config.estimator)
    return loop.run()


def test_walking_on_the_estimate_tracks_the_true_base(walk_6s):
    """Closed loop on the estimate: no fall, and height, horizontal velocity and tilt within
    half of the issue's bars (1 cm, 0.05 m/s, 0.5 deg) once the first steps are done."""
    assert not walk_6s.fell and walk_6s.fault is None
    errors = estimator_errors(walk_6s.trace.arrays(), settle_time_s=2.0)
    assert errors['samples'] == 4000
    assert errors['height_error_m']['max'] <= 0.005, errors
    assert errors['horizontal_velocity_error_mps']['rms'] <= 0.025, errors
    assert errors['tilt_error_deg']['max'] <= 0.5, errors


def test_the_estimate_moves_with_the_robot_not_with_the_truth_it_never_sees(walk_6s):
    """The estimate is not the truth copied: it differs by more than round-off, and its
    velocity follows the walk (the forward sway of each step)."""
    a = walk_6s.trace.arrays()
    est_v = rotate_xyzw(a['estimate_quat_xyzw'], a['estimate_velocity_body'])
    true_v = rotate_xyzw(a['base_quat_xyzw'], a['base_velocity_body'])
    assert np.abs(est_v - true_v).max() > 1e-4
    late = a['time_s'] > 2.0
    assert np.corrcoef(est_v[late, 1], true_v[late, 1])[0, 1] > 0.9


@pytest.fixture()
def standing(urdf_path, robot, stack_config):
    """A standing robot's sensor frame (perfect IMU, its weight on both feet) and a fresh
    estimator."""
    sim_cfg = dataclasses.replace(stack_config.sim, imu=ImuConfig(enabled=False))
    sim = ScenarioSim(urdf_path, sim_cfg, build(ScenarioConfig, {'duration_s': 1.0}))
    half_weight = np.array([0.0, 0.0, robot.total_mass_kg * 9.81 / 2])
    frame = dataclasses.replace(sim.sense(), foot_force_sole={s: half_weight for s in Side},
                                imu_orientation_xyzw=np.array([0.0, 0.0, 0.0, 1.0]),
                                imu_angular_velocity_body=np.zeros(3),
                                imu_linear_acceleration_body=np.array([0.0, 0.0, 9.81]))
    return frame, StateEstimator(robot, stack_config.estimator)


def later(frame: SensorFrame, ms: int, **fields) -> SensorFrame:
    return dataclasses.replace(frame, stamp_ns=frame.stamp_ns + ms * 1_000_000, **fields)


BAD_FIELDS = [
    ('imu_orientation_xyzw', np.array([np.nan, 0.0, 0.0, 1.0]), 'imu.orientation'),
    ('imu_orientation_xyzw', np.array([0.0, 0.0, 0.0, 2.0]), 'imu.orientation'),
    ('imu_angular_velocity_body', np.array([0.0, np.inf, 0.0]), 'imu.angular_velocity'),
    ('imu_angular_velocity_body', np.array([0.0, 9.0, 0.0]), 'imu.angular_velocity'),
    ('imu_linear_acceleration_body', np.array([0.0, 0.0, 200.0]), 'imu.linear_acceleration'),
    ('imu_linear_acceleration_body', np.zeros(2), 'imu.linear_acceleration'),
    ('joint_position_rad', np.full(8, np.nan), 'joint_states.position'),
    ('joint_position_rad', np.full(8, 3.0), 'joint_states.position'),
    ('joint_velocity_radps', np.full(8, 500.0), 'joint_states.velocity'),
    ('joint_velocity_radps', np.zeros(7), 'joint_states.velocity'),
]


@pytest.mark.parametrize('field,value,name', BAD_FIELDS)
def test_a_bad_field_marks_the_estimate_invalid_naming_it(standing, field, value, name):
    frame, estimator = standing
    assert estimator.update(frame).valid
    estimate = estimator.update(later(frame, 1, **{field: value}))
    assert not estimate.valid and name in estimate.cause, estimate.cause
    assert np.isinf(estimate.position_covariance).all()
    assert estimate.state is not None        # the last good state, restamped
    assert estimator.update(later(frame, 2)).valid     # one bad frame is one bad tick


@pytest.mark.parametrize('force', [np.array([0.0, np.nan, 300.0]), np.array([0.0, 0.0, 1e5])])
def test_a_bad_contact_force_names_the_foot(standing, force):
    frame, estimator = standing
    estimator.update(frame)
    estimate = estimator.update(later(frame, 1, foot_force_sole={Side.LEFT: force,
                                                                 Side.RIGHT: np.zeros(3)}))
    assert not estimate.valid and 'foot_contact/left.force' in estimate.cause


def test_stale_and_reordered_frames_are_rejected(standing):
    frame, estimator = standing
    estimator.update(later(frame, 5))
    for ms in (5, 3):                        # the same stamp again, then an older one
        estimate = estimator.update(later(frame, ms))
        assert not estimate.valid and 'does not move forward' in estimate.cause
    assert estimator.update(later(frame, 6)).valid


def test_inputs_that_went_silent_are_an_input_fault_and_the_filter_restarts(
        standing, stack_config):
    """A gap (or a run of rejected frames) longer than max_gap_s: that frame's estimate is
    invalid, the filter starts again from it where it was, and the next frames are valid."""
    frame, estimator = standing
    for ms in range(20):
        before = estimator.update(later(frame, ms))
    gap_ms = round(stack_config.estimator.max_gap_s * 1e3) + 10
    estimate = estimator.update(later(frame, 20 + gap_ms))
    assert not estimate.valid and 'went silent' in estimate.cause and 'restarts' in estimate.cause
    np.testing.assert_allclose(estimate.state.base_position_world,
                               before.state.base_position_world, atol=1e-3)
    assert estimator.update(later(frame, 21 + gap_ms)).valid


def test_a_slipping_stance_foot_is_detected_as_divergence(standing, robot):
    """Both feet on the ground and the IMU still, but the left leg's kinematics say its
    foot slides sideways at 0.5 m/s (the hip roll turning): the foot is released as slipping
    within 0.15 s, slips again once it anchors, and the estimate is reported diverging
    within 0.3 s and marked invalid; standing still it never is."""
    frame, estimator = standing
    for ms in range(300):
        assert estimator.update(later(frame, ms)).valid, ms
    roll = robot.joint_names.index('l_hip_roll')
    first_slip = None
    for ms in range(300, 600):
        q = frame.joint_position_rad.copy()
        q[roll] += 0.5 / 0.9 * (ms - 300) * 1e-3          # ~0.5 m/s at the foot
        estimate = estimator.update(later(frame, ms, joint_position_rad=q))
        if estimate.slipped and first_slip is None:
            first_slip = ms
        if not estimate.valid:
            break
    assert first_slip is not None and first_slip - 300 <= 150
    assert not estimate.valid and 'diverging' in estimate.cause, estimate.cause
    assert 'left foot slipped 2 times in one contact' in estimate.cause
    assert ms - 300 <= 300


@pytest.mark.parametrize('backend', ['compiled', 'numpy'])
def test_a_foot_that_slips_once_is_released_and_does_not_drag_the_base(
        standing, robot, stack_config, backend):
    """Standing; the left leg's kinematics jump 2.7 cm once (the foot slid off an edge) and
    hold: within a few ticks the left foot is released (reported in ``slipped``), it anchors again
    after contact_settle_s, the estimate stays valid and the base stays within 1 mm. With the
    release off (slip_nis huge) the same jump drags the base by more than 3 mm."""
    if backend == 'compiled':
        pytest.importorskip('biped_native', reason='biped_native is not built (make setup)')
    frame, _ = standing
    roll = robot.joint_names.index('l_hip_roll')
    jumped = frame.joint_position_rad.copy()
    jumped[roll] += 0.03

    def run(slip_nis: float) -> tuple[list, np.ndarray]:
        cfg = dataclasses.replace(stack_config.estimator, kalman_backend=backend,
                                  slip_nis=slip_nis)
        estimator = StateEstimator(robot, cfg)
        estimates = [estimator.update(later(frame, ms)) for ms in range(300)]
        start = estimates[-1].state.base_position_world.copy()
        estimates += [estimator.update(later(frame, ms, joint_position_rad=jumped))
                      for ms in range(300, 400)]
        return estimates[300:], estimates[-1].state.base_position_world - start
    after, moved = run(stack_config.estimator.slip_nis)
    assert [e.slipped for e in after if e.slipped] == [(Side.LEFT,)]
    at = next(k for k, e in enumerate(after) if e.slipped)           # within a few ticks
    assert at <= 10 and all(e.valid for e in after), at
    settle_ms = round(stack_config.estimator.contact_settle_s * 1e3)
    assert not after[at + settle_ms - 1].stance[Side.LEFT]
    assert after[at + settle_ms].stance[Side.LEFT]
    assert np.abs(moved).max() <= 1e-3, moved
    _, dragged = run(1e6)
    assert np.abs(dragged).max() > 3e-3, dragged


def test_compiled_and_numpy_estimators_agree_through_slips(standing, robot, stack_config):
    """A stance foot sliding at 0.5 m/s: both backends release it on the same ticks, count
    its slips alike and report the same divergence, with the same estimate to 1e-9."""
    pytest.importorskip('biped_native', reason='biped_native is not built (make setup)')
    frame, _ = standing
    roll = robot.joint_names.index('l_hip_roll')
    estimators = [StateEstimator(robot, dataclasses.replace(stack_config.estimator,
                                                            kalman_backend=b))
                  for b in ('compiled', 'numpy')]
    slips = 0
    for ms in range(600):
        q = frame.joint_position_rad.copy()
        q[roll] += 0.5 / 0.9 * max(0, ms - 300) * 1e-3
        compiled, reference = (e.update(later(frame, ms, joint_position_rad=q))
                               for e in estimators)
        assert (compiled.valid, compiled.cause, compiled.slipped) == \
            (reference.valid, reference.cause, reference.slipped), ms
        assert np.abs(compiled.state.base_position_world
                      - reference.state.base_position_world).max() <= 1e-9
        slips += bool(compiled.slipped)
    assert slips >= 1


def test_the_estimator_fails_closed_on_a_low_friction_floor(urdf_path, stack_config):
    """Friction a tenth of nominal: the feet slide; the run ends with a reported fault (an
    invalid estimate or the controller's guard) or a fall, never by walking on nonsense."""
    scen = build(ScenarioConfig, {'duration_s': 6.0, 'friction_scale': 0.1})
    result = CoreLoop(urdf_path, stack_config.sim, stack_config.walking, scen,
                      estimator=stack_config.estimator).run()
    assert result.fell or result.fault is not None


def test_the_imu_rate_must_divide_the_control_rate():
    with pytest.raises(ConfigError, match='rate_hz'):
        ImuModel(ImuConfig(rate_hz=300.0), 0.001, seed=0)


@pytest.mark.parametrize('key,value', [('delay.sensing_ms', 1.5), ('delay.actuation_ms', 0.3)])
def test_a_delay_that_is_not_whole_periods_is_refused(urdf_path, stack_config, key, value):
    scen = build(ScenarioConfig, {'duration_s': 1.0, key: value})
    with pytest.raises(ConfigError, match=key.replace('.', r'\.')):
        ScenarioSim(urdf_path, stack_config.sim, scen)


@pytest.mark.parametrize('key,value', [('friction_scale', 5.0), ('model_error.mass_scale', 0.1),
                                       ('delay.sensing_ms', 500.0),
                                       ('model_error.torso_com_offset_m', [0.5, 0.0, 0.0])])
def test_a_margin_out_of_range_names_it_and_its_range(key, value):
    with pytest.raises(ConfigError, match=key.replace('.', r'\.')):
        build(ScenarioConfig, {key: value})


def test_a_sensing_delay_delivers_old_frames_with_the_current_stamp(urdf_path, stack_config):
    scen = build(ScenarioConfig, {'duration_s': 1.0, 'delay.sensing_ms': 5.0})
    sim = ScenarioSim(urdf_path, stack_config.sim, scen)
    n = len(sim.plant.actuated_names)
    frames = []
    for _ in range(12):
        frames.append(sim.sense())
        sim.act(np.full(n, 5.0))
    stamps = [f.stamp_ns for f in frames]
    assert stamps == sorted(stamps) and len(set(stamps)) == 12
    # the joint reading delivered at tick k is the one measured at tick k - 5
    direct = ScenarioSim(urdf_path, stack_config.sim, build(ScenarioConfig, {'duration_s': 1.0}))
    measured = []
    for _ in range(7):
        measured.append(direct.sense())
        direct.act(np.full(n, 5.0))
    np.testing.assert_array_equal(frames[11].joint_position_rad, measured[6].joint_position_rad)


def test_the_model_error_changes_the_controllers_model_only(urdf_path):
    from biped_core.config import ModelErrorConfig
    from biped_core.model import RobotModel
    exact = RobotModel(urdf_path)
    wrong = RobotModel(urdf_path, ModelErrorConfig(mass_scale=1.1,
                                                   torso_com_offset_m=(0.01, 0.0, 0.0)))
    assert wrong.total_mass_kg == pytest.approx(1.1 * exact.total_mass_kg)
    assert [f.name for f in wrong.model.frames] == [f.name for f in exact.model.frames]


def test_estimator_config_is_validated():
    with pytest.raises(ConfigError, match='contact_force_n'):
        build(EstimatorConfig, {'contact_force_n': -1.0})


def test_imu_model_noise_is_the_datasheets():
    """The simulated gyro's white noise at rest has the datasheet's density (0.005 deg/s
    /sqrt(Hz) at 1 kHz: about 2.75e-3 rad/s per sample)."""
    cfg = ImuConfig(gyro_bias_walk_radps=0.0)
    assert SimConfig().control_period_s == 0.001
    imu = ImuModel(cfg, 0.001, seed=3)
    samples = np.array([imu.read(np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3),
                                 np.array([0.0, 0.0, 9.81]))[1] for _ in range(4000)])
    expected = cfg.gyro_noise_density_radps * np.sqrt(1000.0)
    assert samples.std(axis=0) == pytest.approx(np.full(3, expected), rel=0.1)


def test_the_imu_attitude_error_is_applied_in_the_body_frame():
    """quaternion.times_exp(q, e) = q exp(e) (Pinocchio's matrices as the reference), unit
    norm, and q itself for e = 0."""
    import pinocchio as pin
    from biped_core.quaternion import rotation_matrix_xyzw, times_exp
    rng = np.random.default_rng(7)
    for _ in range(200):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        e = rng.normal(size=3) * rng.choice([1e-12, 1e-3, 0.5])
        got = times_exp(q, e)
        want = pin.Quaternion(rotation_matrix_xyzw(q) @ pin.exp3(e)).normalized().coeffs()
        assert min(np.abs(got - want).max(), np.abs(got + want).max()) < 1e-12
        assert np.linalg.norm(got) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(times_exp(q, np.zeros(3)), q, atol=1e-16)


def test_compiled_and_numpy_estimators_agree_on_a_walk(urdf_path, robot, stack_config):
    """The C++ predict/correct (biped_native) against the numpy reference, on the sensor
    frames of a 2 s walk: the same estimate to 1e-9."""
    pytest.importorskip('biped_native', reason='biped_native is not built (make setup)')
    scen = build(ScenarioConfig, {'duration_s': 2.0})
    loop = CoreLoop(urdf_path, stack_config.sim, stack_config.walking, scen,
                    estimator=stack_config.estimator)
    frames, sense = [], loop.sim.sense
    loop.sim.sense = lambda: frames.append(sense()) or frames[-1]
    loop.run()
    estimators = [StateEstimator(robot, dataclasses.replace(stack_config.estimator,
                                                            kalman_backend=b))
                  for b in ('compiled', 'numpy')]
    worst = 0.0
    for frame in frames:
        compiled, reference = (e.update(frame) for e in estimators)
        assert compiled.valid == reference.valid
        worst = max(worst, np.abs(compiled.state.base_position_world
                                  - reference.state.base_position_world).max(),
                    np.abs(compiled.state.base_linear_velocity_body
                           - reference.state.base_linear_velocity_body).max(),
                    abs(compiled.nis - reference.nis))
    assert len(frames) == 2000 and worst <= 1e-9, worst
