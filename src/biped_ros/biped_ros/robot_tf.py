"""robot_tf node: the robot's transform tree on /tf and /tf_static, as robot_state_publisher
publishes it, and the viewers' markers (docs/viewing.md).

From /odom (the estimate the controller walks on) and /joint_states: odom -> base_link and
every moving joint of the URDF (biped_core.urdf_tree), stamped with the state's stamp, at
``rate_hz`` of state time; the fixed joints once on /tf_static (transient local). From
/sim/odom, when a simulator publishes it: the true robot as a second tree of its own frames
(odom -> sim/base_link -> sim/l_hip ...), so a viewer shows estimate and truth side by
side. /viz/markers (visualization_msgs/MarkerArray, ``marker_rate_hz``): the planner's foot
target, the CoM and its ground point, the support polygon (the stance sole after each
touchdown; both soles before the first).

Off the control path: a process of its own, normal scheduling, best-effort subscriptions
that keep only the newest samples (a slow viewer's node never holds a driver back). It
wakes ``POLLS_PER_PERIOD`` times a /tf period, not for every message (a wake-up per 1 kHz
message cost a quarter of a CPU: bench/viewing_cost.py), takes what has queued, keeps the
1 kHz messages as bytes and decodes only what a transform due needs.
"""
from __future__ import annotations

import time
from collections import OrderedDict

from geometry_msgs.msg import Point, PointStamped, TransformStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from biped_core.errors import BipedError, ConfigError
from biped_core.robot import RobotConfig
from biped_core.urdf_tree import Edge, UrdfTree
from biped_wire import names
from biped_wire.cdr import (CdrReader, TfTemplate, read_joint_state, read_odometry,
                            read_transform_stamped)
from biped_wire.convert import set_stamp

from .node_config import NodeConfig, RobotTfConfig
from .topics import LATEST, TF_QOS, TF_STATIC_QOS
from .node_tools import run_node, urdf_path
from .params import declare_config

try:
    from tf2_msgs.msg import TFMessage
except ImportError as exc:       # a ROS 2 from PyPI without `make setup`'s tf2_msgs
    raise ImportError('tf2_msgs is not installed: with a ROS 2 from PyPI wheels, `make setup` '
                      'builds it (msgs/build.sh .venv); with a ROS 2 install, '
                      'apt install ros-jazzy-tf2-msgs') from exc

POLLS_PER_PERIOD = 4      # wake-ups per /tf period (lock-step runs faster than the clock)
# the 1 kHz states robot_tf reads: what queues while its process waits for the CPU (the
# recorder shares it). 256 states are 0.26 s of real time, 58 ms of a lock-step walk at 4.4x
# real time; with 32 a lock-step walk lost half of its trees (test_viewing.py)
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=256,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
# joint states kept to pair with a base pose of the same stamp: more than a queue of them
# (a drain takes every queued joint state before the base poses)
JOINT_HISTORY = 512
COLOURS = {'target': (1.0, 0.55, 0.0), 'com': (0.1, 0.4, 1.0), 'support': (0.1, 0.75, 0.2)}


class RobotTf(Node):
    def __init__(self) -> None:
        super().__init__('robot_tf')
        self.node_cfg = declare_config(self, NodeConfig)
        self.cfg = declare_config(self, RobotTfConfig)
        self.realtime = self.node_cfg.realtime     # biped_ros.node_tools.apply_realtime
        path = urdf_path(self.node_cfg)
        try:
            self.tree = UrdfTree(path.read_text(), str(path))
        except OSError as exc:
            raise ConfigError(f'robot_description_path: cannot read {path}: {exc}') from exc
        self.soles = list(declare_config(self, RobotConfig, prefix='robot.').sole_frames)
        self.period_ns = round(1e9 / self.cfg.rate_hz)
        self.marker_period_ns = round(1e9 / self.cfg.marker_rate_hz) \
            if self.cfg.marker_rate_hz else 0
        self._joints: OrderedDict[int, bytes] = OrderedDict()
        prefixes = ['', *([self.cfg.truth_prefix] if self.cfg.truth_prefix else [])]
        self._templates = {p: TfTemplate([(names.ODOM_FRAME, p + self.tree.root)] + [
            (e.parent, e.child) for e in self.tree.moving_edges({}, p)]) for p in prefixes}
        self._next_ns = {p: 0 for p in prefixes}               # next /tf due, per tree
        self._next_marker_ns = 0
        self._waiting: dict[str, tuple[int, bytes]] = {}     # base poses before their joints
        self._target = self._com = None
        self._stance: list[str] = list(self.soles)     # standing: both soles
        self._tf = self.create_publisher(TFMessage, names.TF, TF_QOS)
        self._static = self.create_publisher(TFMessage, names.TF_STATIC, TF_STATIC_QOS)
        self._markers = self.create_publisher(MarkerArray, names.MARKERS, 10)
        static = self.tree.static_edges()
        if self.cfg.truth_prefix:
            static += self.tree.static_edges(self.cfg.truth_prefix)
        self._static.publish(TfTemplate([(e.parent, e.child) for e in static]).serialize(
            0, [(e.translation_m, e.rotation_xyzw) for e in static]))
        sub = self.create_subscription
        sub(JointState, names.JOINT_STATES, self._on_joints, STATE_QOS, raw=True)
        sub(Odometry, names.ODOM, self._on_odom, STATE_QOS, raw=True)
        if self.cfg.truth_prefix:
            sub(Odometry, names.SIM_ODOM, self._on_truth, STATE_QOS, raw=True)
        if self.marker_period_ns:
            sub(PointStamped, names.FOOT_TARGET, self._keep('_target'), LATEST, raw=True)
            sub(Odometry, names.COM, self._keep('_com'), LATEST, raw=True)
            sub(TransformStamped, names.TOUCHDOWN, self._on_touchdown, 10, raw=True)
        self.get_logger().info(f'/tf at {self.cfg.rate_hz:g} Hz of state time from {path.name}'
                               f' ({len(self.tree.moving)} moving, {len(self.tree.fixed)} fixed '
                               f'joints); truth: {self.cfg.truth_prefix or "none"}')

    def _keep(self, attribute: str):
        def keep(data: bytes) -> None:
            setattr(self, attribute, data)
        return keep

    def _on_joints(self, data: bytes) -> None:
        stamp = CdrReader(data).stamp_ns()
        self._joints[stamp] = data
        while len(self._joints) > JOINT_HISTORY:
            self._joints.popitem(last=False)
        for prefix, waiting in list(self._waiting.items()):     # a base pose came first
            if waiting[0] == stamp:
                del self._waiting[prefix]
                self._publish(prefix, *waiting)

    def _on_odom(self, data: bytes) -> None:
        self._on_base('', data)

    def _on_truth(self, data: bytes) -> None:
        self._on_base(self.cfg.truth_prefix, data)

    def _on_base(self, prefix: str, data: bytes) -> None:
        """A base pose (prefix '': the estimate, else the truth): published with the joint
        states of its own stamp (the estimate of a tick is computed from them), waiting for
        them if they come later (separate writers: either may arrive first)."""
        stamp = CdrReader(data).stamp_ns()
        if stamp < self._next_ns[prefix]:
            return
        if stamp in self._joints:
            self._publish(prefix, stamp, data)
        else:
            self._waiting[prefix] = (stamp, data)

    def _publish(self, prefix: str, stamp: int, data: bytes) -> None:
        self._next_ns[prefix] = stamp - stamp % self.period_ns + self.period_ns
        base = self._base_edge(read_odometry(data), prefix)
        if base is None:
            return
        joints = read_joint_state(self._joints[stamp])
        positions = dict(zip(joints.name, joints.position.tolist()))
        edges = [base, *self.tree.moving_edges(positions, prefix)]
        self._tf.publish(self._templates[prefix].serialize(
            stamp, [(e.translation_m, e.rotation_xyzw) for e in edges]))
        if not prefix and self.marker_period_ns and stamp >= self._next_marker_ns:
            self._next_marker_ns = stamp - stamp % self.marker_period_ns + self.marker_period_ns
            self._publish_markers(stamp, base, positions)

    def _base_edge(self, odom, prefix: str) -> Edge | None:
        if odom.frame_id not in ('', names.ODOM_FRAME):
            self.get_logger().error(
                f'a base pose in frame {odom.frame_id!r} is not used: robot_tf places the '
                f'robot in {names.ODOM_FRAME!r}', throttle_duration_sec=5.0)
            return None
        return Edge(names.ODOM_FRAME, prefix + self.tree.root, odom.position,
                    odom.orientation_xyzw)

    def _on_touchdown(self, data: bytes) -> None:
        landed = read_transform_stamped(data).child_frame_id
        if landed in self.soles:
            self._stance = [landed]

    def _publish_markers(self, stamp: int, base: Edge, positions: dict[str, float]) -> None:
        markers = []
        if self._target is not None:
            p = deserialize_message(self._target, PointStamped).point
            markers.append(_marker('foot_target', 0, Marker.SPHERE, stamp, 0.05,
                                   COLOURS['target'], [p]))
        if self._com is not None:
            x, y, z = read_odometry(self._com).position
            p = Point(x=x, y=y, z=z)
            ground = Point(x=p.x, y=p.y, z=0.0)
            markers += [_marker('com', 0, Marker.SPHERE, stamp, 0.06, COLOURS['com'], [p]),
                        _marker('com', 1, Marker.LINE_LIST, stamp, 0.006, COLOURS['com'],
                                [p, ground])]
        soles = [self.tree.link_pose(base, positions, s)[0] for s in self._stance]
        points = [Point(x=float(t[0]), y=float(t[1]), z=float(t[2])) for t in soles]
        kind = Marker.LINE_STRIP if len(points) > 1 else Marker.SPHERE
        markers.append(_marker('support_polygon', 0, kind, stamp, 0.03, COLOURS['support'],
                               points))
        self._markers.publish(MarkerArray(markers=markers))


def _marker(ns: str, ident: int, kind: int, stamp: int, size: float, rgb, points) -> Marker:
    m = Marker(ns=ns, id=ident, type=kind, action=Marker.ADD)
    set_stamp(m, stamp)
    m.header.frame_id = names.ODOM_FRAME
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = m.scale.z = size
    m.color.r, m.color.g, m.color.b, m.color.a = (*rgb, 1.0)
    if kind == Marker.SPHERE:
        m.pose.position = points[0]
    else:
        m.points = list(points)
    return m


SERVICE_PERIOD_S = 0.1    # its parameter services answer within this (a poll is costly:
#                           bench/middleware_cost.py)


def spin_polling(nodes: list[RobotTf]) -> None:
    """Take what has queued ``POLLS_PER_PERIOD`` times a /tf period of the wall clock."""
    import rclpy
    from .executor import TakeExecutor
    executor = TakeExecutor(service_period_s=SERVICE_PERIOD_S)
    for node in nodes:
        executor.add_node(node)
    period_s = 1.0 / (nodes[0].cfg.rate_hz * POLLS_PER_PERIOD)
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.0)
        time.sleep(period_s)


def main(args=None) -> int:
    def make() -> RobotTf:
        try:
            return RobotTf()
        except ValueError as exc:           # a malformed URDF
            raise BipedError(str(exc)) from exc
    return run_node('robot_tf', make, spin_polling, args)


if __name__ == '__main__':
    raise SystemExit(main())
