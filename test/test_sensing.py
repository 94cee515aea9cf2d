"""The simulated IMU (biped_sim.sensing.ImuModel) is the array formulation of its model,
computed on floats with its draws taken a block at a time: the same numbers, bit for bit."""
from __future__ import annotations

import math

import numpy as np
import pytest

from biped_core.params import build
from biped_core.quaternion import times_exp
from biped_sim.config import ImuConfig
from biped_sim.sensing import IMU_STREAM, ImuModel


def array_imu(config: ImuConfig, period_s: float, seed: int):
    """The model as numpy arrays, one draw of 12 and one of 6 per sample: the
    specification ImuModel is held to."""
    rng = np.random.default_rng((seed, IMU_STREAM))
    hold = round(1.0 / (config.rate_hz * period_s))
    dt = hold * period_s
    gyro_std = config.gyro_noise_density_radps * math.sqrt(config.rate_hz)
    accel_std = config.accel_noise_density_mps2 * math.sqrt(config.rate_hz)
    decay = math.exp(-dt / config.attitude_error_time_s)
    attitude_std = np.asarray(config.attitude_error_rad, dtype=float)
    state = {'e': attitude_std * rng.standard_normal(3), 'gb': np.zeros(3), 'ab': np.zeros(3),
             'held': None, 'tick': 0}

    def read(quat, w, a):
        tick = state['tick']
        state['tick'] += 1
        if state['held'] is not None and tick % hold:
            return state['held']
        draw = rng.standard_normal(12)
        state['e'] = (decay * state['e'] + attitude_std * math.sqrt(1.0 - decay ** 2)
                      * draw[0:3])
        state['gb'] += config.gyro_bias_walk_radps * math.sqrt(dt) * draw[3:6]
        state['ab'] += config.accel_bias_walk_mps2 * math.sqrt(dt) * draw[6:9]
        noise = rng.standard_normal(6)
        g, r = config.gyro_range_radps, config.accel_range_mps2
        gyro = np.minimum(np.maximum(w + state['gb'] + gyro_std * noise[0:3], -g), g)
        accel = np.minimum(np.maximum(a + state['ab'] + accel_std * noise[3:6], -r), r)
        state['held'] = (times_exp(quat, state['e']), gyro, accel)
        return state['held']
    return read


@pytest.mark.parametrize('overrides', [{}, {'rate_hz': 500.0},
                                       {'gyro_range_radps': 0.5, 'accel_range_mps2': 12.0}])
def test_the_imu_model_is_its_array_formulation_bit_for_bit(overrides):
    config = build(ImuConfig, overrides)
    imu, spec = ImuModel(config, 0.001, seed=5), array_imu(config, 0.001, seed=5)
    rng = np.random.default_rng(1)
    for _ in range(3 * ImuModel.BLOCK + 17):          # across refills of the block
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        w, a = rng.normal(size=3), rng.normal(size=3) * 10.0
        for got, want in zip(imu.read(q, w, a), spec(q, w, a)):
            assert got.tolist() == want.tolist()


def test_a_disabled_imu_reports_the_truth():
    imu = ImuModel(build(ImuConfig, {'enabled': False}), 0.001, seed=0)
    q, w, a = np.array([0.0, 0.0, 0.0, 1.0]), np.ones(3), np.full(3, 9.81)
    assert all(x is y for x, y in zip(imu.read(q, w, a), (q, w, a)))


@pytest.mark.parametrize('imu', [{'rate_hz': 250.0}, {'enabled': False}])
def test_the_compiled_sensor_frame_is_the_reference_to_the_bit(imu):
    """Sensors.read_values (one compiled call, biped_native._sim.sensor_frame) against
    Sensors.read on the same measured states: an IMU sampled every fourth tick and held
    between, and none; the encoders quantized, the contact forces as measured."""
    from biped_core.side import Side
    from biped_core.state import RobotState
    from biped_sim.config import EncoderConfig
    from biped_sim.sensing import Sensors
    config, encoder = build(ImuConfig, imu), build(EncoderConfig, {})
    compiled, reference = (Sensors(config, encoder, 0.001, 5, joints=4) for _ in range(2))
    rng = np.random.default_rng(1)
    for tick in range(40):
        v = rng.standard_normal(13 + 8 + 6 + 3)
        v[3:7] /= np.linalg.norm(v[3:7])
        state = RobotState(tick * 1_000_000, v[0:3], v[3:7], v[7:10], v[10:13], v[13:17],
                           v[17:21], {Side.LEFT: v[21:24], Side.RIGHT: v[24:27]})
        got = compiled.read_values(state.stamp_ns, v, (Side.LEFT, Side.RIGHT))
        want = reference.read(state, v[27:30])
        for field in ('stamp_ns', 'imu_orientation_xyzw', 'imu_angular_velocity_body',
                      'imu_linear_acceleration_body', 'joint_position_rad',
                      'joint_velocity_radps'):
            assert np.asarray(getattr(got, field)).tolist() == \
                np.asarray(getattr(want, field)).tolist(), (tick, field)
        assert {s: f.tolist() for s, f in got.foot_force_sole.items()} == \
            {s: f.tolist() for s, f in want.foot_force_sole.items()}
    if config.enabled:        # held: the same reading on the ticks between two samples
        assert got.imu_angular_velocity_body.tolist() != v[10:13].tolist()


def test_the_compiled_sensor_frame_refuses_a_state_of_another_size():
    from biped_core.side import Side
    from biped_sim.config import EncoderConfig
    from biped_sim.sensing import Sensors
    sensors = Sensors(build(ImuConfig, {}), build(EncoderConfig, {}), 0.001, 5, joints=4)
    with pytest.raises(ValueError, match='30 values'):
        sensors.read_values(0, np.zeros(29), (Side.LEFT, Side.RIGHT))
