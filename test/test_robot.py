"""A robot is data (biped_core.robot, biped_cli.robots): the robot file names the joints and
frames, and the model and the simulator take every name from it."""
from __future__ import annotations

import numpy as np
import pytest

from biped_cli.robots import load_robot
from biped_core.errors import ConfigError
from biped_core.model import RobotModel
from biped_core.resources import default_urdf
from biped_core.robot import RobotConfig, legs, side_of
from biped_core.side import Side


def test_the_shipped_robot_file_is_the_papers_robot_the_default():
    robot = load_robot()
    assert robot.name == 'passive_foot_biped' and robot.config == RobotConfig()
    assert robot.urdf == default_urdf()
    leg = legs(robot.config)[Side.RIGHT]
    assert leg.actuated == ('r_hip_roll', 'r_hip_pitch', 'r_knee') and leg.passive == ('r_ankle',)
    assert side_of(robot.config, 'l_sole') is Side.LEFT


@pytest.mark.parametrize('change,message', [
    ({'actuated_joints': ('a', 'b', 'c')}, 'actuated_joints must name 6 joints'),
    ({'passive_joints': ('l_ankle',)}, 'passive_joints as many each leg'),
    ({'sole_frames': ('l_sole',)}, "got {'sole_frames': ['l_sole']}"),
    ({'passive_joints': ('l_knee', 'r_ankle')}, 'a joint is named twice'),
    ({'effort_limits_nm': (2.7,) * 5}, 'effort_limits_nm must give 6 positive limits'),
    ({'effort_limits_nm': (2.7,) * 5 + (0.0,)}, r'or none, got [2.7, 2.7, 2.7, 2.7, 2.7, 0.0]'),
])
def test_a_robot_that_cannot_be_a_biped_of_this_kind_is_refused_saying_why(change, message):
    with pytest.raises(ConfigError, match=message.replace('[', r'\[').replace('{', r'\{')):
        legs(RobotConfig(**change))


def test_an_unknown_robot_names_the_robots_there_are(tmp_path):
    with pytest.raises(ConfigError, match=r"unknown robot 'atlas'; valid: bolt, "
                                          r"passive_foot_biped, or the path of a robot file "
                                          r"\(.yaml\)"):
        load_robot('atlas')
    bad = tmp_path / 'mine.yaml'
    bad.write_text('urdf: robot.urdf\nrobot:\n  hips: [a]\n')
    with pytest.raises(ConfigError, match='robot file .*mine.yaml: .*hips'):
        load_robot(bad)


def renamed_robot(tmp_path):
    """The paper's URDF with every leg joint and link renamed (l_ -> left_, r_ -> right_),
    and its robot file: nothing of the stack may depend on the names."""
    text = default_urdf().read_text()
    for old, new in (('"l_', '"left_'), ('"r_', '"right_')):
        text = text.replace(old, new)
    urdf = tmp_path / 'renamed.urdf'
    urdf.write_text(text)
    rename = {'l_': 'left_', 'r_': 'right_'}

    def names(values):
        return tuple(rename[v[:2]] + v[2:] for v in values)
    d = RobotConfig()
    config = RobotConfig(base_frame='base_link', actuated_joints=names(d.actuated_joints),
                         passive_joints=names(d.passive_joints),
                         contact_frames=names(d.contact_frames),
                         sole_frames=names(d.sole_frames), foot_bodies=names(d.foot_bodies))
    (tmp_path / 'renamed.yaml').write_text(
        'urdf: renamed.urdf\nrobot:\n' + ''.join(
            f'  {k}: {list(v) if isinstance(v, tuple) else v}\n'
            for k, v in vars(config).items()))
    return urdf, config


def test_the_model_and_the_simulator_take_every_name_from_the_robot_file(tmp_path):
    from biped_sim.config import SimConfig
    from biped_sim.plant import MujocoSim
    urdf, config = renamed_robot(tmp_path)
    assert load_robot(tmp_path / 'renamed.yaml').config == config
    ours, theirs = RobotModel(default_urdf()), RobotModel(urdf, robot=config)
    assert theirs.actuated_names[0] == 'left_hip_roll'
    assert theirs.sole_frame_name[Side.RIGHT] == 'right_sole'
    assert theirs.total_mass_kg == ours.total_mass_kg
    np.testing.assert_array_equal(theirs.limits.effort_nm, ours.limits.effort_nm)
    # the same robot under other names: the same motion, tick for tick
    a, b = MujocoSim(default_urdf(), SimConfig()), MujocoSim(urdf, SimConfig(), robot=config)
    torque = np.array([1.0, -2.0, 3.0, -1.0, 2.0, -3.0])
    for _ in range(50):
        a.step(torque)
        b.step(torque)
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)
    assert {s: a.observe().foot_force_sole[s].tolist() for s in Side} == \
        {s: b.observe().foot_force_sole[s].tolist() for s in Side}


def test_a_urdf_s_legs_are_told_apart_by_where_they_leave_the_torso(tmp_path):
    """What the viewer colours and draws as feet needs no names: +y is left (REP 103)."""
    from biped_core.urdf_tree import UrdfTree
    urdf, _ = renamed_robot(tmp_path)
    tree = UrdfTree.from_file(urdf)
    assert tree.side_of('base_link') is None
    assert tree.side_of('left_sole') is Side.LEFT and tree.side_of('right_hip') is Side.RIGHT
    leaves = set(tree.links) - {j.parent for j in tree.joints}
    assert leaves == {'left_sole', 'right_sole'}


def test_the_whole_walk_takes_every_name_from_the_robot_file(tmp_path):
    """The core runner (simulator, estimator, planner, controller) on the renamed robot walks
    as on the paper's, tick for tick: no part of the cycle names a joint or a frame."""
    from conftest import core_run
    from biped_cli.stack import load_stack_config
    from biped_core.params import build
    from biped_core.resources import default_config
    from biped_sim.runner import CoreLoop
    from biped_sim.scenario import ScenarioConfig
    urdf, config = renamed_robot(tmp_path)
    stack = load_stack_config(default_config())
    renamed = CoreLoop(urdf, stack.sim, stack.walking, build(ScenarioConfig, {'duration_s': 2.0}),
                       estimator=stack.estimator, robot=config).run()
    paper = core_run(2.0)
    assert len(renamed.touchdowns) == len(paper.touchdowns) > 0
    for key in ('torque_nm', 'com_world', 'estimate_position_world'):
        np.testing.assert_array_equal(renamed.trace.arrays()[key], paper.trace.arrays()[key])


@pytest.mark.dds
def test_biped_walk_takes_a_robot_file_in_both_modes(tmp_path):
    """The renamed robot through biped walk: the core runner, and the nodes over DDS (each
    node's ``robot.`` section and URDF from the robot file), step for step the same walk;
    the bag's joints and touchdowns carry the robot's names."""
    import json
    import re
    import subprocess
    import sys
    from biped_bag.reader import Bag
    from biped_wire import names
    from biped_wire.cdr import read_joint_state, read_transform_stamped
    renamed_robot(tmp_path)
    walk = [sys.executable, '-m', 'biped_cli.main', 'walk', '--robot',
            str(tmp_path / 'renamed.yaml'), '--duration', '3', '--no-figures', '--no-progress']
    steps = {}
    for mode in ('core', 'dds'):
        proc = subprocess.run([*walk, '--mode', mode, '--out', str(tmp_path / mode)],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert 'flat: no fall, 3.0 s sim' in proc.stdout, proc.stdout
        steps[mode] = int(re.search(r'(\d+) steps', proc.stdout).group(1))
    assert steps['dds'] == steps['core'] > 0
    params = (tmp_path / 'dds' / 'params.yaml').read_text()
    assert 'robot.actuated_joints' in params and 'renamed.urdf' in params
    bag = Bag(tmp_path / 'dds' / 'bag')
    joints = read_joint_state(next(bag.messages([names.JOINT_STATES])).data)
    assert joints.name[0] == 'left_hip_roll'
    frames = {read_transform_stamped(m.data).child_frame_id
              for m in bag.messages([names.TOUCHDOWN])}
    assert frames <= {'left_sole', 'right_sole'} and frames
    report = json.loads((tmp_path / 'dds' / 'report.json').read_text())
    assert report['steps'] == steps['dds']


def test_the_robot_file_s_effort_limits_replace_the_urdf_s_in_the_model_and_the_plant():
    """A URDF's placeholder limits (example-robot-data's Bolt: 1000 N m) give way to the
    actuators' where the robot file names them; the URDF's stay otherwise."""
    from biped_sim.config import SimConfig
    from biped_sim.plant import MujocoSim
    limits = (2.7, 2.7, 2.7, 3.0, 3.0, 3.0)
    robot = RobotConfig(effort_limits_nm=limits)
    model = RobotModel(default_urdf(), robot=robot)
    np.testing.assert_array_equal(model.limits.effort_nm, limits)
    np.testing.assert_array_equal(model.model.effortLimit[6:], limits)
    plant = MujocoSim(default_urdf(), SimConfig(), robot=robot).model
    ids = [plant.actuator(n).id for n in robot.actuated_joints]
    np.testing.assert_array_equal(plant.actuator_ctrlrange[ids, 1], limits)
    joints = [plant.joint(n).id for n in robot.actuated_joints]
    np.testing.assert_array_equal(plant.jnt_actfrcrange[joints, 1], limits)
    urdf = RobotModel(default_urdf()).limits.effort_nm
    assert urdf.tolist() == [150.0, 150.0, 200.0, 150.0, 150.0, 200.0]


def test_bolt_from_its_published_urdf_and_meshes():
    """ODRI's Bolt, as example-robot-data publishes it (package:// meshes, no ankle, a round
    foot mesh): the control model, and the plant with the foot a sphere about the mesh, its
    own body, the actuators' effort limits, and no contact of the robot with itself."""
    from biped_sim.config import SimConfig
    from biped_sim.plant import MujocoSim
    from biped_sim.plant_model import foot_geom_name
    bolt = load_robot('bolt')
    assert bolt.urdf.name == 'bolt.urdf' and 'example-robot-data' in str(bolt.urdf)
    model = RobotModel(bolt.urdf, robot=bolt.config)
    assert model.total_mass_kg == pytest.approx(1.254, abs=0.01) and model.nv == 12
    np.testing.assert_array_equal(model.limits.effort_nm, [2.7] * 6)
    sim = MujocoSim(bolt.urdf, SimConfig(), robot=bolt.config)
    m = sim.model
    for side in Side:
        geom = m.geom(foot_geom_name(side))
        assert geom.type[0] == 2 and geom.size[0] == pytest.approx(0.016, abs=1e-4)   # sphere
        assert m.body(geom.bodyid[0]).name == bolt.config.foot_bodies[list(Side).index(side)]
    np.testing.assert_array_equal(m.actuator_ctrlrange, [[-2.7, 2.7]] * 6)
    state = sim.reset()
    assert min(sim.foot_lowest_point_m(s) for s in Side) == pytest.approx(0.0, abs=1e-9)
    for _ in range(20):
        sim.step(np.zeros(6))
    touching = {tuple(sorted((m.body(m.geom_bodyid[c.geom1]).name,
                              m.body(m.geom_bodyid[c.geom2]).name))) for c in sim.data.contact}
    assert touching <= {('FL_FOOT', 'world'), ('FR_FOOT', 'world')}, touching
    assert state.joint_position_rad.shape == (6,)


def test_a_package_that_is_not_installed_is_named_with_where_it_was_looked_for(tmp_path):
    from biped_sim.packages import resolve_package_uris
    with pytest.raises(ConfigError, match=r"my.urdf: package://no_such_pkg/: no package "
                                          r"'no_such_pkg' in the ament index of .*pip install"):
        resolve_package_uris('<mesh filename="package://no_such_pkg/m.stl"/>', 'my.urdf')
