"""biped_core.urdf_tree: the transform tree robot_tf publishes, held against Pinocchio."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from biped_core.errors import ConfigError
from biped_core.urdf_tree import Edge, UrdfTree, compose


def _pose(tree: UrdfTree, q_base: np.ndarray, positions: dict[str, float], link: str):
    base = Edge('odom', tree.root, tuple(q_base[:3]), tuple(q_base[3:7]))
    return tree.link_pose(base, positions, link)


def test_every_link_is_where_pinocchio_puts_it(urdf_path):
    tree = UrdfTree.from_file(urdf_path)
    model = pin.buildModelFromUrdf(str(urdf_path), pin.JointModelFreeFlyer())
    data = model.createData()
    names = [model.names[i] for i in range(2, model.njoints)]
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        q[:3] = rng.uniform(-1.0, 1.0, 3)
        pin.framesForwardKinematics(model, data, q)
        positions = dict(zip(names, q[7:]))
        for frame in ('l_sole', 'r_sole', 'l_shank', 'r_thigh', 'base_link'):
            t, xyzw = _pose(tree, q, positions, frame)
            placement = data.oMf[model.getFrameId(frame)]
            np.testing.assert_allclose(t, placement.translation, atol=1e-12)
            rotation = pin.Quaternion(xyzw[3], *xyzw[:3]).toRotationMatrix()
            np.testing.assert_allclose(rotation, placement.rotation, atol=1e-12)


def test_the_tree_splits_moving_and_fixed_joints_as_robot_state_publisher(urdf_path):
    tree = UrdfTree.from_file(urdf_path)
    assert tree.root == 'base_link'
    assert {j.name for j in tree.fixed} == {'l_sole_fixed', 'r_sole_fixed'}
    moving = tree.moving_edges({'l_knee': 0.7})
    assert len(moving) == 8 and {e.child for e in moving} >= {'l_foot', 'r_shank'}
    knee = next(e for e in moving if e.child == 'l_shank')
    assert knee.rotation_xyzw != (0.0, 0.0, 0.0, 1.0)          # the knee's 0.7 rad
    prefixed = tree.static_edges('sim/')
    assert {(e.parent, e.child) for e in prefixed} == {
        ('sim/l_foot', 'sim/l_sole'), ('sim/r_foot', 'sim/r_sole')}
    t, q = compose([])
    assert t.tolist() == [0.0, 0.0, 0.0] and q.tolist() == [0.0, 0.0, 0.0, 1.0]


@pytest.mark.parametrize('urdf, says', [
    ('<robot', 'is not XML'),
    ('<robot><link name="a"/><link name="b"/></robot>', 'one root link'),
    ('<robot><link name="a"/><link name="b"/><joint name="j" type="floating"><parent '
     'link="a"/><child link="b"/></joint></robot>', "type 'floating'"),
    ('<robot><link name="a"/><link name="b"/><joint name="j" type="fixed"><origin '
     'xyz="0 nan"/><parent link="a"/><child link="b"/></joint></robot>', 'xyz="0 nan"'),
])
def test_a_bad_urdf_is_named(urdf, says):
    with pytest.raises(ConfigError, match=says):
        UrdfTree(urdf, 'robot.urdf')


def test_an_unknown_link_names_the_links(urdf_path):
    with pytest.raises(ConfigError, match="no link 'l_toe'.*l_sole"):
        UrdfTree.from_file(urdf_path).chain('l_toe')


def test_origins_rotated_and_any_axis_as_pinocchio_reads_them():
    """rpy origins (fixed axes x, y, z), a tilted axis, a prismatic joint: our URDF has
    none of these, a user's robot may."""
    link = '<link name="{0}"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ' \
           'ixy="0" ixz="0" iyz="0"/></inertial></link>'
    joint = '<joint name="{0}" type="{1}"><parent link="{2}"/><child link="{3}"/><origin ' \
            'xyz="{4}" rpy="{5}"/><axis xyz="{6}"/><limit effort="1" velocity="1" ' \
            'lower="-3" upper="3"/></joint>'
    urdf = '<robot name="r">' + ''.join(link.format(n) for n in 'abcd') + \
        joint.format('j1', 'revolute', 'a', 'b', '0.1 -0.2 0.3', '0.4 -0.5 0.6', '0 0.6 0.8') + \
        joint.format('j2', 'prismatic', 'b', 'c', '0 0 -0.3', '0 1.2 0', '1 0 0') + \
        joint.format('j3', 'fixed', 'c', 'd', '0.05 0 0', '1.0 0.2 -0.3', '1 0 0') + '</robot>'
    tree = UrdfTree(urdf)
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    q = np.array([0.7, -0.25])
    pin.framesForwardKinematics(model, data, q)
    base = Edge('world', 'a', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    t, xyzw = tree.link_pose(base, {'j1': 0.7, 'j2': -0.25}, 'd')
    placement = data.oMf[model.getFrameId('d')]
    np.testing.assert_allclose(t, placement.translation, atol=1e-12)
    np.testing.assert_allclose(pin.Quaternion(xyzw[3], *xyzw[:3]).toRotationMatrix(),
                               placement.rotation, atol=1e-12)
