"""``biped topic list|echo``: what ``ros2 topic list -t`` / ``ros2 topic echo`` give, for
installs without the ros2 CLI (the PyPI wheels have none). On a full ROS 2 install, use
``ros2 topic`` itself."""
from __future__ import annotations

import argparse
import time
from typing import Any

import yaml

from biped_core.errors import BipedError
from biped_ros.msgtypes import message_class


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest='topic_command', required=True)
    ls = sub.add_parser('list', help='topics and their types on this ROS_DOMAIN_ID')
    ls.add_argument('--wait', type=float, default=2.0, help='discovery time [s]')
    echo = sub.add_parser('echo', help='print messages of a topic as YAML')
    echo.add_argument('topic')
    echo.add_argument('--once', action='store_true', help='print one message and exit')
    echo.add_argument('--count', type=int, default=0, help='exit after N messages')
    echo.add_argument('--timeout', type=float, default=10.0,
                      help='give up if the topic is not found within this time [s]')


def to_plain(msg: Any) -> Any:
    """A message as plain Python data (what ``ros2 topic echo`` prints)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {field: to_plain(getattr(msg, field))
                for field in msg.get_fields_and_field_types()}
    if hasattr(msg, 'tolist'):                       # numpy arrays and array.array
        return msg.tolist()
    if isinstance(msg, (list, tuple)):
        return [to_plain(v) for v in msg]
    if isinstance(msg, bytes):
        return list(msg)
    return msg


def run(args: argparse.Namespace) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    rclpy.init()
    node = Node('biped_topic_cli', start_parameter_services=False)
    try:
        if args.topic_command == 'list':
            deadline = time.monotonic() + args.wait
            while time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.1)
            for name, types in sorted(node.get_topic_names_and_types()):
                print(f'{name} [{", ".join(types)}]')
            return 0
        return echo(node, args)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def echo(node, args: argparse.Namespace) -> int:
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    deadline = time.monotonic() + args.timeout
    types: list[str] = []
    while not types:
        types = dict(node.get_topic_names_and_types()).get(args.topic, [])
        if time.monotonic() > deadline:
            raise BipedError(f'topic {args.topic!r} not found within {args.timeout} s; known '
                             f'topics: {sorted(n for n, _ in node.get_topic_names_and_types())}')
        rclpy.spin_once(node, timeout_sec=0.1)
    publishers = node.get_publishers_info_by_topic(args.topic)
    reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
    qos = QoSProfile(depth=10, reliability=(ReliabilityPolicy.RELIABLE if reliable
                                            else ReliabilityPolicy.BEST_EFFORT))
    limit = 1 if args.once else args.count
    seen = [0]

    def show(msg) -> None:
        print(yaml.safe_dump(to_plain(msg), sort_keys=False, default_flow_style=None)
              + '---', flush=True)
        seen[0] += 1

    node.create_subscription(message_class(types[0]), args.topic, show, qos)
    while rclpy.ok() and (limit == 0 or seen[0] < limit):
        rclpy.spin_once(node, timeout_sec=0.1)
    return 0
