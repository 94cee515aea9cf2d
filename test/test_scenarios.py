"""The paper's experiments as scenarios (section V): files parse, noise and terrain act on
the simulator side only."""
from __future__ import annotations

import numpy as np
import pytest

from biped_cli.stack import load_stack_config
from biped_sim.disturbance import SensorNoise
from biped_core.params import build
from biped_core.resources import default_config, default_urdf
from biped_sim.scenario import scenario_path
from biped_sim.runner import CoreLoop
from biped_sim.scenario import NoiseConfig, ScenarioConfig, load_scenario
from biped_core.side import Side
from biped_sim.plant import MujocoSim


@pytest.mark.parametrize('name', ['flat', 'noise', 'swing_height', 'push', 'terrain'])
def test_every_scenario_file_parses(name):
    loaded = load_scenario(scenario_path(name))
    assert loaded.scenario.name == name
    load_stack_config(default_config(), loaded.parameter_overrides)


def test_noise_has_the_calibrated_per_joint_standard_deviations(urdf_path, stack_config):
    sim = MujocoSim(urdf_path, stack_config.sim)
    truth = sim.observe()
    config = NoiseConfig(enabled=True)
    noise = SensorNoise(config, 1, sim.joint_names)
    samples = np.array([noise.measure(truth).joint_position_rad - truth.joint_position_rad
                        for _ in range(4000)])
    std = samples.std(axis=0)
    for i, name in enumerate(sim.joint_names):
        kind = name[2:]
        expected = {'hip_roll': 0, 'hip_pitch': 1, 'knee': 2}.get(kind)
        if expected is None:
            assert std[i] == 0.0                     # passive ankle: not measured noisily
        else:
            assert std[i] == pytest.approx(config.position_std_rad[expected], rel=0.05)


def run(duration, **scenario):
    scen = build(ScenarioConfig, {'duration_s': duration, **scenario})
    stack = load_stack_config(default_config())
    loop = CoreLoop(default_urdf(), stack.sim, stack.walking, scen)
    return loop, loop.run()


def test_terrain_is_unknown_to_controller_and_planner_until_the_foot_meets_it():
    """Same run with and without the box: identical until the box is touched, then the
    right foot lands early (a shorter swing), and the robot keeps walking."""
    box = {'terrain.enabled': True, 'terrain.time_s': 2.0, 'terrain.obstacle_height_m': 0.015}
    flat_loop, flat = run(4.0)
    box_loop, boxed = run(4.0, **box)
    raised = box_loop.sim.terrain.raised_at_s
    assert raised is not None and raised >= 2.0
    assert not boxed.fell
    t_box = raised
    before = flat.trace.arrays()['time_s'] < t_box
    np.testing.assert_array_equal(flat.trace.arrays()['torque_nm'][before],
                                  boxed.trace.arrays()['torque_nm'][before])
    after = [td for td in boxed.touchdowns if td.time_s > t_box and td.side is Side.RIGHT]
    flat_after = [td for td in flat.touchdowns if td.time_s > t_box and td.side is Side.RIGHT]
    assert after[0].swing_duration_s < flat_after[0].swing_duration_s     # early landing
    flat_z = flat_after[0].position_world[2]
    assert any(td.position_world[2] > flat_z + 0.01 for td in after)     # stood on the box
    # the planner and controller hold no terrain: their constructors never saw it
    for component in (box_loop.stack.planner, box_loop.stack.controller):
        assert not hasattr(component, 'terrain')


def test_push_of_the_paper_is_recovered_and_a_huge_push_is_not():
    """Paper V.B: 4.2 N s to the left at the torso is recovered (report's `recovered`), in
    the settled gait (past the first 5 s, as the push sweep: the recovery test compares with
    the gait of the 2 s before the push)."""
    from biped_sim.report import summarize
    push = {'push.enabled': True, 'push.time_s': 6.0, 'push.direction_deg': 90.0}
    _, paper = run(11.1, **push)
    assert summarize(paper)['pushes'] == [{'time_s': 6.0, 'impulse_Ns': pytest.approx(4.2),
                                           'direction_deg': 90.0, 'recovered': True}]
    _, huge = run(11.1, **push, **{'push.impulse_Ns': 60.0})
    # it falls, or the controller gives up first (no torque keeps the stance foot down)
    assert huge.fell or huge.fault is not None
    assert summarize(huge)['pushes'][0]['recovered'] is False
