"""Dynamic similarity (biped_core.scaling): the stack's parameters for a robot of another
size, and the paper robot's untouched."""
from __future__ import annotations

import math

import pytest

from biped_core.errors import ConfigError
from biped_core.params import flatten, schema
from biped_core.resources import default_config
from biped_core.scaling import SCENARIO, STACK, Similarity


def stack_keys() -> set[str]:
    from biped_cli.stack import NODE_SECTIONS
    return {info.name for classes in NODE_SECTIONS.values() for cls in classes
            for info in schema(cls)}


def test_every_scaled_key_is_a_parameter_of_the_stack_or_of_a_scenario():
    from biped_sim.scenario import SCENARIO_KEYS
    assert set(STACK) <= stack_keys(), set(STACK) - stack_keys()
    assert set(SCENARIO) <= set(SCENARIO_KEYS), set(SCENARIO) - set(SCENARIO_KEYS)


def test_the_factors_keep_the_froude_number_and_the_proportions():
    s = Similarity(length=0.25, mass=0.04)
    f = s.factor
    assert f('velocity') ** 2 == pytest.approx(f('length'))          # v^2 / (g h) kept
    assert f('time') * f('frequency') == pytest.approx(1.0)
    assert f('stiffness') == pytest.approx(f('frequency') ** 2)
    assert f('acceleration') == 1.0
    assert f('impulse') == pytest.approx(f('force') * f('time'))      # N s
    assert f('damping') == pytest.approx(f('force') * f('length') * f('time'))   # N m s
    with pytest.raises(ConfigError, match="no dimension 'volume'"):
        f('volume')
    with pytest.raises(ConfigError, match='positive CoM height and mass'):
        Similarity.of(0.0, 1.0)


def test_the_paper_robot_s_size_changes_nothing_bit_for_bit():
    from biped_cli.robots import robot_stack_config, stack_values
    from biped_cli.stack import load_stack_config
    from biped_cli.robots import Robot
    from biped_core.robot import RobotConfig
    from biped_core.resources import default_urdf
    paper = load_stack_config(default_config())
    values = stack_values(paper)
    assert Similarity.of(0.9, 29.1).scaled(values, STACK) == \
        {k: values[k] for k in STACK if k in values}
    same = robot_stack_config(Robot('paper', default_urdf(), RobotConfig(),
                                    Similarity.of(0.9, 29.1)), default_config(), {}, {})
    assert flatten(same.walking) == flatten(paper.walking)
    assert flatten(same.sim) == flatten(paper.sim)


def test_a_smaller_robot_gets_its_height_and_faster_stiffer_tasks(tmp_path):
    from biped_cli.robots import Robot, robot_scenario, robot_stack_config
    from biped_core.robot import RobotConfig
    from biped_core.resources import default_urdf
    from biped_sim.scenario import scenario_path
    quarter = Robot('small', default_urdf(), RobotConfig(), Similarity(0.25, 0.5),
                    {'initial.knee_rad': 0.9, 'fall_tilt_rad': 0.8})
    stack = robot_stack_config(quarter, default_config(), {}, {'gains.kd': [1.0] * 6})
    assert stack.controller.task.com_height_m == pytest.approx(0.225)
    assert stack.controller.gains.kp[0] == pytest.approx(400.0 * 4)
    assert stack.controller.gains.kd == (1.0,) * 6                   # --set wins
    assert stack.planner.swing.omega_f_radps == pytest.approx(30.0 * 2)
    assert stack.planner.velocity.step_time_s == pytest.approx(0.2 * 0.5)
    assert stack.sim.initial.knee_rad == 0.9                          # the robot's own
    scen = robot_scenario(quarter, scenario_path('push'), {}).scenario
    assert scen.push.impulse_Ns == pytest.approx(4.2 * 0.5 * math.sqrt(0.25))
    assert scen.fall_base_height_m == pytest.approx(0.5 * 0.25)
    assert scen.fall_tilt_rad == 0.8
