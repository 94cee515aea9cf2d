"""Simulator wrapper: standing start, contact sensing, pushes with the requested impulse."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from biped_core.errors import StateError
from biped_core.params import build
from biped_sim.runner import CoreLoop
from biped_sim.scenario import ScenarioConfig
from biped_sim.scenario_sim import ScenarioSim
from biped_core.side import Side
from biped_sim.plant import MujocoSim


def test_reset_stands_on_both_soles_at_the_nominal_com_height(urdf_path, stack_config):
    sim = MujocoSim(urdf_path, stack_config.sim)
    state = sim.reset()
    assert sim.com_world()[2] == pytest.approx(0.9, abs=0.01)
    np.testing.assert_allclose(state.base_linear_velocity_body, 0.0)
    assert state.stamp_ns == 0
    for _ in range(5):
        sim.step(np.zeros(6))
    forces = sim.foot_forces_sole()
    assert sim.stamp_ns == 5_000_000 and sim.time_s == 0.005
    for side in Side:
        assert forces[side][2] > 10.0      # both feet carry weight


def test_step_rejects_wrong_or_non_finite_torques(urdf_path, stack_config):
    sim = MujocoSim(urdf_path, stack_config.sim)
    with pytest.raises(StateError, match='6 finite values'):
        sim.step(np.zeros(5))
    with pytest.raises(StateError, match='6 finite values'):
        sim.step(np.array([0, 0, np.nan, 0, 0, 0]))


def test_simulation_is_deterministic(urdf_path, stack_config):
    finals = []
    for _ in range(2):
        sim = MujocoSim(urdf_path, stack_config.sim)
        for k in range(200):
            sim.step(np.full(6, 5.0 * np.sin(0.05 * k)))
        finals.append(sim.data.qpos.copy())
    np.testing.assert_array_equal(finals[0], finals[1])


@pytest.mark.parametrize('direction_deg', [0.0, 90.0, 225.0])
def test_push_changes_robot_momentum_by_the_requested_impulse(urdf_path, stack_config,
                                                              direction_deg):
    """The scenario's push changes the momentum by the requested impulse (within 5 %).

    With gravity off and the robot lifted off the ground, only the push is external (joint
    torques are internal), so the CoM momentum change must equal the impulse.
    """
    push_time = 0.05
    scenario = build(ScenarioConfig, {'duration_s': push_time + 0.01, 'push.enabled': True,
                                      'push.time_s': push_time, 'push.impulse_Ns': 4.2,
                                      'push.direction_deg': direction_deg})
    # floating without gravity: no estimator (its flat-ground assumption does not hold)
    loop = CoreLoop(urdf_path, stack_config.sim, stack_config.walking, scenario, estimator=None)
    plant = loop.sim.plant
    plant.model.opt.gravity[:] = 0.0
    plant.data.qpos[2] += 1.0
    mujoco.mj_forward(plant.model, plant.data)
    result = loop.run()
    arrays = result.trace.arrays()
    v = arrays['com_velocity_world']
    before = v[np.searchsorted(arrays['time_s'], push_time - 0.0005)]
    delta = loop.stack.model.total_mass_kg * (v[-1] - before)
    angle = np.radians(direction_deg)
    expected = 4.2 * np.array([np.cos(angle), np.sin(angle), 0.0])
    assert np.linalg.norm(delta - expected) < 0.05 * 4.2
    assert result.pushes[0].impulse_Ns == pytest.approx(4.2)
    assert result.pushes[0].direction_deg == direction_deg


def test_the_compiled_state_read_is_the_reference_to_the_bit(urdf_path, stack_config):
    """MujocoSim.observe (biped_native._sim) against observe_reference (numpy, pinocchio's
    rotation) at every tick of a walk: contacts, swings, touchdowns."""
    loop = CoreLoop(urdf_path, stack_config.sim, stack_config.walking,
                    build(ScenarioConfig, {'duration_s': 1.5}), estimator=stack_config.estimator)
    plant, act, ticks = loop.sim.plant, loop.sim.act, []

    def compare_then_act(torque):
        got, want = plant.observe(), plant.observe_reference()
        for field in ('stamp_ns', 'base_position_world', 'base_quat_xyzw',
                      'base_linear_velocity_body', 'base_angular_velocity_body',
                      'joint_position_rad', 'joint_velocity_radps'):
            assert np.asarray(getattr(got, field)).tolist() == \
                np.asarray(getattr(want, field)).tolist(), field
        assert {s: f.tolist() for s, f in got.foot_force_sole.items()} == \
            {s: f.tolist() for s, f in want.foot_force_sole.items()}
        ticks.append(any(f[2] != 0.0 for f in got.foot_force_sole.values()))
        return act(torque)
    loop.sim.act = compare_then_act
    assert not loop.run().fell
    assert len(ticks) == 1500 and sum(ticks) > 1000       # the feet on the ground, pushing


@pytest.mark.parametrize('overrides', [
    {'duration_s': 1.5, 'push.enabled': True, 'push.time_s': 0.5, 'push.impulse_Ns': 4.2},
    {'duration_s': 0.2, 'fall_base_height_m': 0.995}])
def test_the_compiled_period_is_the_reference_to_the_bit(urdf_path, stack_config, overrides):
    """ScenarioSim.act (biped_native._sim.PlantPeriod: the torques, the push, MuJoCo's steps,
    the trace's row, the fall check) against act_reference (MujocoSim.step_reference,
    Trace.record_truth, has_fallen): the same walk, with a push, and a fall, to the bit."""
    runs = []
    for reference in (False, True):
        loop = CoreLoop(urdf_path, stack_config.sim, stack_config.walking,
                        build(ScenarioConfig, overrides), estimator=stack_config.estimator)
        if reference:
            loop.sim.act = loop.sim.act_reference
        runs.append(loop.run())
    compiled, reference = runs
    assert (compiled.fell, compiled.fall_time_s, compiled.sim_time_s) == \
        (reference.fell, reference.fall_time_s, reference.sim_time_s)
    got, want = compiled.trace.arrays(), reference.trace.arrays()
    assert got.keys() == want.keys()
    for name in got:
        assert got[name].tolist() == want[name].tolist(), name
    if 'push.enabled' in overrides:
        assert not compiled.fell and compiled.pushes[0].impulse_Ns == pytest.approx(4.2)
        assert len(got['time_s']) == 1500
    else:
        assert compiled.fell and compiled.fall_time_s == 0.0


def test_the_compiled_period_refuses_a_trace_row_beyond_the_trace(urdf_path, stack_config):
    sim = ScenarioSim(urdf_path, stack_config.sim, build(ScenarioConfig, {'duration_s': 0.002}))
    for _ in range(2):
        sim.sense()
        sim.act(np.zeros(6))
    sim.sense()
    with pytest.raises(IndexError, match='trace row 2 outside its 2 rows'):
        sim.act(np.zeros(6))


@pytest.mark.parametrize('overrides', [
    {'duration_s': 1.5, 'noise.enabled': True, 'terrain.enabled': True, 'terrain.time_s': 0.6,
     'terrain.obstacle_height_m': 0.01},
    {'duration_s': 0.5, 'delay.sensing_ms': 2.0}])
def test_the_compiled_sensing_is_the_reference_to_the_bit(urdf_path, stack_config, overrides):
    """ScenarioSim.sense (MujocoSim.observe_values and biped_native._sim.sensor_frame: the
    true state, the joint noise, the IMU's error model, the encoders' quantization, the
    contact forces) against sense_reference (observe_reference, SensorNoise.measure,
    Sensors.read): every frame of a walk with the paper's noise and the box rising under
    the right foot, and of one with a sensing delay, to the bit; the trace the same."""
    runs = []
    for reference in (False, True):
        loop = CoreLoop(urdf_path, stack_config.sim, stack_config.walking,
                        build(ScenarioConfig, overrides), estimator=stack_config.estimator)
        sim, frames = loop.sim, []
        sense = sim.sense_reference if reference else sim.sense

        def recorded(sense=sense, frames=frames):
            frame = sense()
            frames.append([frame.stamp_ns, *(np.asarray(getattr(frame, f)).tolist() for f in (
                'imu_orientation_xyzw', 'imu_angular_velocity_body',
                'imu_linear_acceleration_body', 'joint_position_rad', 'joint_velocity_radps')),
                {s: f.tolist() for s, f in frame.foot_force_sole.items()}])
            return frame
        sim.sense = recorded
        runs.append((loop.run(), frames, sim.terrain.raised_at_s))
    (compiled, got, raised), (reference, want, raised_reference) = runs
    assert not compiled.fell and len(got) == len(want) > 400
    assert got == want
    assert raised == raised_reference
    if 'noise.enabled' in overrides:
        assert raised is not None                  # the box rose during the walk
    for name, values in compiled.trace.arrays().items():
        assert values.tolist() == reference.trace.arrays()[name].tolist(), name


def test_the_truths_base_values_encode_the_odometry_of_its_state(urdf_path, stack_config):
    """/sim/odom from ScenarioSim.truth_base_values (13 values, no state built) is the
    message of the truth's state, byte for byte, along a walk."""
    from biped_wire.convert import StateEncoder
    loop = CoreLoop(urdf_path, stack_config.sim, stack_config.walking,
                    build(ScenarioConfig, {'duration_s': 0.5}), estimator=stack_config.estimator)
    sim, act, encoder, compared = loop.sim, loop.sim.act, StateEncoder(()), []

    def compare_then_act(torque):
        base, stamp_ns = sim.truth_base_values()
        assert encoder.odometry_values(base, stamp_ns) == encoder.odometry(sim.truth)
        compared.append(stamp_ns)
        return act(torque)
    sim.act = compare_then_act
    assert not loop.run().fell
    assert len(compared) == 500 and len(set(compared)) == 500
