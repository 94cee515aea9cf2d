"""Seeing the robot (docs/viewing.md): robot_tf's /tf and /tf_static during a DDS walk, with
the standard tf2_msgs type, in every bag, and biped view's scene."""
from __future__ import annotations

import itertools
import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip('rclpy', reason='the ROS 2 wheels are not installed (make setup)')
tf2_msgs = pytest.importorskip('tf2_msgs.msg', reason='tf2_msgs is not built (make setup)')

from biped_cli.view import view_cmd  # noqa: E402
from biped_cli.view.view_sources import stamp_ns  # noqa: E402

_domains = itertools.count(50 + os.getpid() % 8)   # 0-101: see docs/ros.md, Discovery
FEET = ('l_sole', 'r_sole')


def listen(domain: int, stop: threading.Event, heard: dict) -> None:
    """An independent ROS 2 subscriber of /tf and /tf_static (the tf2_ros QoS)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('tf_listener', context=context)
    static = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(tf2_msgs.TFMessage, '/tf',
                             lambda m: heard['tf'].append(m), 100)
    node.create_subscription(tf2_msgs.TFMessage, '/tf_static',
                             lambda m: heard['static'].append(m), static)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    heard['ready'].set()
    while not stop.is_set():
        executor.spin_once(timeout_sec=0.05)
    node.destroy_node()
    rclpy.shutdown(context=context)


def frame_pose(edges: dict[str, tuple], frame: str, root: str = 'odom'):
    """Compose the received transforms from ``root`` down to ``frame``."""
    chain = []
    while frame != root:
        assert frame in edges, f'no transform to {frame} (have {sorted(edges)})'
        parent, placement = edges[frame]
        chain.append(placement)
        frame = parent
    pose = pin.SE3.Identity()
    for placement in reversed(chain):
        pose = pose * placement
    return pose


def se3(transform) -> pin.SE3:
    t, r = transform.translation, transform.rotation
    return pin.SE3(pin.Quaternion(r.w, r.x, r.y, r.z).toRotationMatrix(),
                   np.array([t.x, t.y, t.z]))


@pytest.fixture(scope='module')
def walk_with_tf(tmp_path_factory):
    """A 4 s lock-step DDS walk, recorded, with an independent /tf listener."""
    domain = next(_domains)
    out = tmp_path_factory.mktemp('tf') / 'w'
    heard = {'tf': [], 'static': [], 'ready': threading.Event()}
    stop = threading.Event()
    listener = threading.Thread(target=listen, args=(domain, stop, heard), daemon=True)
    listener.start()
    assert heard['ready'].wait(30)
    environment = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    try:
        walk = subprocess.run([sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds',
                               '--duration', '4.0', '--out', str(out), '--no-figures',
                               '--no-progress'], env=environment, capture_output=True,
                              text=True, timeout=300)
    finally:
        stop.set()
        listener.join(10)
    assert walk.returncode == 0, walk.stdout + walk.stderr
    return out, heard


def trees(messages) -> tuple[dict, dict]:
    """/tf messages as the trees of each moment: stamp -> {child: (parent, SE3)}, the
    estimate's and the truth's (sim/ frames)."""
    estimate, truth = {}, {}
    for m in messages:
        for t in m.transforms:
            tree = truth if t.child_frame_id.startswith('sim/') else estimate
            tree.setdefault(stamp_ns(t.header.stamp), {})[t.child_frame_id] = \
                (t.header.frame_id, se3(t.transform))
    return estimate, truth


def test_tf_puts_the_feet_where_the_recorded_state_puts_them(walk_with_tf, urdf_path):
    """Every /tf tree, as recorded (100 Hz of state time: at least half of them in the bag)
    and as an independent tf2_ros-QoS subscriber heard it (a sample: at several times real
    time, a Python listener sharing two CPUs with the stack keeps what it can), puts the
    feet where the recorded state of that stamp does."""
    from rclpy.serialization import deserialize_message
    from biped_bag.reader import Bag
    from biped_wire.cdr import read_joint_state, read_odometry
    out, heard = walk_with_tf
    assert heard['static'], 'no /tf_static received'
    static = {t.child_frame_id: (t.header.frame_id, se3(t.transform))
              for m in heard['static'] for t in m.transforms}
    assert set(FEET) <= set(static) and {'sim/l_sole', 'sim/r_sole'} <= set(static)
    bag = Bag(out / 'bag')
    recorded = trees(deserialize_message(m.data, tf2_msgs.TFMessage)
                     for m in bag.messages(['/tf']))
    listened = trees(heard['tf'])

    def decoded(topic: str, read) -> dict:
        return {d.stamp_ns: d for d in (read(m.data) for m in bag.messages([topic]))}
    odom = decoded('/odom', read_odometry)
    joints = decoded('/joint_states', read_joint_state)
    true = decoded('/sim/odom', read_odometry)
    model = pin.buildModelFromUrdf(str(urdf_path), pin.JointModelFreeFlyer())
    data = model.createData()
    names = [model.names[i] for i in range(2, model.njoints)]

    def feet(base, joint_state) -> dict[str, np.ndarray]:
        positions = dict(zip(joint_state.name, joint_state.position))
        q = np.concatenate([base.position, base.orientation_xyzw,
                            [positions[n] for n in names]])
        pin.framesForwardKinematics(model, data, q)
        return {f: data.oMf[model.getFrameId(f)].translation.copy() for f in FEET}

    for (estimate, truth), least, every in ((recorded, 200, 10), (listened, 40, 2)):
        checked = 0
        for tree, state, prefix in ((estimate, odom, ''), (truth, true, 'sim/')):
            stamps = sorted(s for s in tree if s in state and s in joints)
            assert len(stamps) > least, (len(stamps), len(tree), least)
            for stamp in stamps[::every]:
                edges = {**static, **tree[stamp]}
                expected = feet(state[stamp], joints[stamp])
                for foot in FEET:
                    got = frame_pose(edges, prefix + foot).translation
                    assert np.linalg.norm(got - expected[foot]) < 1e-3, (stamp, foot, got)
                    checked += 1
        assert checked > 80


def test_a_walk_bag_has_the_tree_and_an_independent_reader_decodes_it(walk_with_tf):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    out, _ = walk_with_tf
    typestore = get_typestore(Stores.ROS2_JAZZY)
    seen: dict[str, list] = {}
    with AnyReader([out / 'bag'], default_typestore=typestore) as reader:
        wanted = [c for c in reader.connections
                  if c.topic in ('/tf', '/tf_static', '/robot_description', '/viz/markers')]
        for connection, _, raw in reader.messages(connections=wanted):
            seen.setdefault(connection.topic, []).append(
                reader.deserialize(raw, connection.msgtype))
    assert set(seen) == {'/tf', '/tf_static', '/robot_description', '/viz/markers'}
    assert '<robot' in seen['/robot_description'][0].data
    frames = {t.child_frame_id for m in seen['/tf'] for t in m.transforms}
    assert {'base_link', 'l_shank', 'r_foot', 'sim/base_link', 'sim/l_shank'} <= frames
    assert {t.child_frame_id for t in seen['/tf_static'][0].transforms} >= set(FEET)
    spaces = {mk.ns for m in seen['/viz/markers'] for mk in m.markers}
    assert spaces == {'foot_target', 'com', 'support_polygon'}


def free_port() -> int:
    import socket
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def test_the_view_of_a_bag_places_every_link_where_its_transforms_do(walk_with_tf):
    """biped view's scene without a browser: each link's frame in the scene is where the
    bag's /tf and /tf_static put it, for the estimate and the truth, at any moment."""
    import viser
    from biped_cli.view.view_scene import RobotScene
    from biped_cli.view.view_sources import BagTimeline
    from biped_core.urdf_tree import UrdfTree
    out, _ = walk_with_tf
    timeline = BagTimeline(out / 'bag')
    assert timeline.end_ns - timeline.start_ns > 3.5e9
    tree = UrdfTree(timeline.urdf)
    server = viser.ViserServer(host='127.0.0.1', port=free_port(), verbose=False)
    try:
        robot = RobotScene(server, tree, 'estimate')
        truth = RobotScene(server, tree, 'truth', 'sim/', rgb=(0, 200, 0), opacity=0.3)
        before = None
        for t_s in (0.5, 2.0, 3.5):
            estimate, true, marks = timeline.at(timeline.start_ns + round(t_s * 1e9))
            robot.show(estimate)
            truth.show(true)
            assert robot.placed == truth.placed == len(tree.links)
            for scene, tree_, prefix in ((robot, estimate, ''), (truth, true, 'sim/')):
                edges = {child: (parent, pin.SE3(pin.Quaternion(q[3], *q[:3])
                                                 .toRotationMatrix(), np.array(t)))
                         for child, (parent, t, q) in tree_.items()}
                for link in ('l_sole', 'r_sole', 'base_link', 'r_thigh'):
                    want = frame_pose(edges, prefix + link)
                    frame = scene.frames[link]
                    np.testing.assert_allclose(frame.position, want.translation, atol=1e-6)
                    w, x, y, z = frame.wxyz
                    np.testing.assert_allclose(
                        pin.Quaternion(w, x, y, z).toRotationMatrix(), want.rotation, atol=1e-6)
            assert {m.ns for m in marks} == {'foot_target', 'com', 'support_polygon'}
            now = robot.frames['l_sole'].position.copy()
            assert before is None or np.linalg.norm(now - before) > 1e-3   # it walks
            before = now
    finally:
        server.stop()


def test_a_bag_without_tf_is_refused_naming_what_it_has(tmp_path):
    golden = Path(__file__).resolve().parent / 'golden' / 'flat_2s'
    proc = subprocess.run([sys.executable, '-m', 'biped_cli.main', 'view', str(golden),
                           '--port', str(free_port())], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert 'has no /tf (recorded with --no-tf, or without robot_tf)' in proc.stderr
    assert "'/joint_states'" in proc.stderr


CHROMIUM = next((b for b in view_cmd.CHROMIUM if __import__('shutil').which(b)), None)
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason='no Chromium on this machine (.ci/run installs Debian\'s '
    'chromium); the scene it would draw is tested without a browser above')


def robot_pixels(png: Path) -> tuple[int, int, np.ndarray]:
    """Pixels of the left leg's red and the right leg's blue in the picture of the 3-D view."""
    import imageio.v3 as iio
    image = iio.imread(png)[..., :3].astype(int)
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    red = (r - b > 60) & (r - g > 60)
    blue = (b - r > 60) & (b - g > 20)
    return int(red.sum()), int(blue.sum()), image


def view_screenshot(png: Path, *args: str, env=None, timeout: float = 180) -> None:
    proc = subprocess.run([sys.executable, '-m', 'biped_cli.main', 'view', *args,
                           '--port', str(free_port()), '--screenshot', str(png)],
                          capture_output=True, text=True, timeout=timeout, env=env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert png.is_file()


@needs_chromium
def test_biped_view_draws_a_bag_in_a_browser_and_its_moments_differ(walk_with_tf, tmp_path):
    out, _ = walk_with_tf
    shots = [tmp_path / f'bag_{t}.png' for t in ('0.5', '3.0')]
    for shot, t in zip(shots, ('0.5', '3.0')):
        view_screenshot(shot, str(out / 'bag'), '--time', t)
    (red0, blue0, a), (red1, blue1, b) = robot_pixels(shots[0]), robot_pixels(shots[1])
    assert min(red0, blue0, red1, blue1) > 300, (red0, blue0, red1, blue1)  # both legs drawn
    changed = np.abs(a - b).sum(axis=2) > 60
    assert changed.sum() > 200, changed.sum()                # the robot moved between them


@needs_chromium
def test_biped_view_draws_a_live_walk(tmp_path):
    domain = next(_domains)
    environment = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    # on the wall clock: it outlasts the screenshots (lock-step runs several times faster)
    walk = subprocess.Popen([sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds',
                             '--timing', 'realtime', '--duration', '200.0',
                             '--out', str(tmp_path / 'w'),
                             '--no-figures', '--no-progress', '--no-bag'], env=environment,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        shots = [tmp_path / 'live_0.png', tmp_path / 'live_1.png']
        for shot in shots:
            view_screenshot(shot, env=environment)
            assert walk.poll() is None, walk.communicate()[0]
    finally:
        walk.send_signal(__import__('signal').SIGINT)
        try:
            walk.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            walk.kill()
            walk.communicate()
    (red0, blue0, a), (red1, blue1, b) = robot_pixels(shots[0]), robot_pixels(shots[1])
    assert min(red0, blue0, red1, blue1) > 300, (red0, blue0, red1, blue1)
    assert (np.abs(a - b).sum(axis=2) > 60).sum() > 200      # two moments of the walk
