"""The one control cycle (biped_core.stack): previous-plan rule, explicit kinematics."""
from __future__ import annotations

import numpy as np
import pytest

from biped_core.planner import FootPlacementPlanner
from biped_core.stack import Cycle, WalkingStack
from biped_core.state import RobotState
from biped_sim.runner import CoreLoop
from biped_sim.scenario import ScenarioConfig
from biped_core.params import build


@pytest.fixture(scope='module')
def cycles(urdf_path, stack_config) -> list[tuple[RobotState, Cycle]]:
    loop = CoreLoop(urdf_path, stack_config.sim, stack_config.walking,
                    build(ScenarioConfig, {'duration_s': 1.0, 'noise.enabled': True}),
                    message_path='python')
    out: list[tuple[RobotState, Cycle]] = []
    loop.run(on_cycle=lambda state, cycle: out.append((state, cycle)))
    return out


def test_the_command_answers_the_previous_plan_and_the_first_its_own(cycles):
    first = cycles[0][1]
    assert first.reference.stamp_ns == first.plan.stamp_ns == cycles[0][0].stamp_ns
    for (_, previous), (state, cycle) in zip(cycles, cycles[1:]):
        assert cycle.reference.stamp_ns == previous.plan.stamp_ns < state.stamp_ns
        np.testing.assert_array_equal(cycle.reference.swing_position_world,
                                      previous.plan.swing_position_world)
        assert cycle.command.control.stance_side is cycle.reference.stance_side


def test_the_planner_plans_the_same_with_the_controllers_kinematics(robot, stack_config,
                                                                    cycles):
    """In the stack the planner takes CoM and ankles from the controller's terms; a planner
    alone (its node) computes them itself: the plans are bit-identical."""
    alone = FootPlacementPlanner(robot, stack_config.planner)
    for state, cycle in cycles:
        own = alone.update(state)
        np.testing.assert_array_equal(own.swing_position_world, cycle.plan.swing_position_world)
        np.testing.assert_array_equal(own.foot_target_world, cycle.plan.foot_target_world)
        assert own.stance_side is cycle.plan.stance_side


def test_two_stacks_on_the_same_states_agree_whatever_ran_in_between(robot, stack_config,
                                                                     cycles):
    """No hidden per-tick state: a second stack, sharing the robot model with other work
    between its cycles, gives the same torques."""
    stack = WalkingStack(robot, stack_config.walking)
    other = WalkingStack(robot, stack_config.walking)
    for state, cycle in cycles[:200]:
        other.cycle(cycles[-1][0])                   # unrelated work on the same model
        np.testing.assert_array_equal(stack.cycle(state).command.torque_nm,
                                      cycle.command.torque_nm)


def test_the_params_file_gives_the_model_error_to_every_node_with_a_model(tmp_path):
    """A scenario's model_error reaches the estimator, controller and planner (their models),
    never the simulator; the bridge waits for the estimator's /joint_states subscription,
    except when /odom is the ground-truth relay."""
    from biped_cli.run.dds import params_tree
    from biped_core.params import build
    from biped_core.resources import default_config
    from biped_sim.scenario import ScenarioConfig
    from biped_cli.stack import load_stack_config
    scenario = build(ScenarioConfig, {'model_error.mass_scale': 1.1,
                                      'model_error.torso_com_offset_m': [0.01, 0.0, 0.0]})
    stack = load_stack_config(default_config())
    tree = params_tree(stack, scenario, 'lockstep', tmp_path / 'r.json', tmp_path / 'bag')
    for node in ('state_estimator', 'wbos_controller', 'foot_placement_planner'):
        params = tree[node]['ros__parameters']
        assert params['model_error.mass_scale'] == 1.1
        assert params['model_error.torso_com_offset_m'] == [0.01, 0.0, 0.0]
    bridge = tree['sim_bridge']['ros__parameters']
    assert 'model_error.mass_scale' not in bridge and bridge['scenario.model_error.mass_scale'] \
        == 1.1
    # the bridge waits for what the run starts, by name (their topics: node_specs)
    assert bridge['start_after'] == ['state_estimator', 'wbos_controller',
                                     'foot_placement_planner', 'recorder']
    truth = load_stack_config(default_config(), {'sensing.ground_truth': True})
    tree = params_tree(truth, scenario, 'lockstep', tmp_path / 'r.json', None)
    assert tree['sim_bridge']['ros__parameters']['start_after'] == [
        'state_estimator', 'wbos_controller', 'foot_placement_planner']
    assert tree['state_estimator']['ros__parameters']['sensing.ground_truth'] is True
