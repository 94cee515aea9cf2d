"""``biped topic list|echo``: what ``ros2 topic list -t`` / ``ros2 topic echo`` give, for
installs without the ros2 CLI (the PyPI wheels have none). On a full ROS 2 install, use
``ros2 topic`` itself."""
from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import yaml

from biped_core.errors import BipedError
from biped_ros.msgtypes import message_class


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest='topic_command', required=True)
    ls = sub.add_parser('list', help='topics and their types on this ROS_DOMAIN_ID')
    ls.add_argument('--settle', type=float, default=SETTLE_S,
                    help='discovery has settled when the graph has not changed for this '
                    'long [s]')
    ls.add_argument('--wait', type=float, default=MAX_WAIT_S,
                    help='list what is known after this long even if discovery has not '
                    'settled [s]')
    echo = sub.add_parser('echo', help='print messages of a topic as YAML')
    echo.add_argument('topic')
    echo.add_argument('--once', action='store_true', help='print one message and exit')
    echo.add_argument('--count', type=int, default=0, help='exit after N messages')
    echo.add_argument('--timeout', type=float, default=10.0,
                      help='give up if the topic is not found within this time [s]')


SETTLE_S = 1.5         # a fresh participant discovers the graph in bursts: wait for quiet
MAX_WAIT_S = 15.0      # ... within this bound (a loaded machine discovers slowly)


def settled_topics(node, spin_once, settle_s: float, wait_s: float,
                   clock=time.monotonic) -> tuple[list[tuple[str, list[str]]], bool]:
    """The graph's topics once discovery has settled: another node has been seen (a fresh
    participant can see nothing but itself for a while) and no node or topic appeared,
    vanished or changed type for ``settle_s``, within ``wait_s``. Returns (topics,
    settled)."""
    start = clock()
    me = node.get_name()
    last, changed = None, start
    while True:
        now = clock()
        topics = sorted((name, list(types)) for name, types in node.get_topic_names_and_types())
        others = sorted(n for n in node.get_node_names() if n != me)
        if (topics, others) != last:
            last, changed = (topics, others), now
        elif others and now - changed >= settle_s:
            return topics, True
        if now - start >= wait_s:
            return topics, False
        spin_once(0.1)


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
            topics, settled = settled_topics(
                node, lambda t: rclpy.spin_once(node, timeout_sec=t), args.settle, args.wait)
            if not settled:
                print(f'biped topic list: discovery had not settled after {args.wait} s (no '
                      'other node seen, or the graph kept changing); these are the '
                      f'{len(topics)} topics known so far', file=sys.stderr)
            for name, types in topics:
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
    publishers: list = []
    told = False
    # a publisher, not only the name: a topic seen first through a subscriber has no
    # publisher's QoS yet, and a reliable guess never matches a best-effort stream
    while not (types and publishers):
        known = dict(node.get_topic_names_and_types())
        types = known.get(args.topic, [])
        publishers = node.get_publishers_info_by_topic(args.topic) if types else []
        if types and publishers:
            break
        if time.monotonic() > deadline:
            raise BipedError(f'no publisher of {args.topic!r} within {args.timeout} s; known '
                             f'topics: {sorted(known)}')
        if not told:
            print(f'waiting for a publisher of {args.topic} (up to {args.timeout:.0f} s, '
                  f'{len(known)} topics known so far) ...', file=sys.stderr, flush=True)
            told = True
        rclpy.spin_once(node, timeout_sec=0.1)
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
    waiting_since = time.monotonic()
    while rclpy.ok() and (limit == 0 or seen[0] < limit):
        rclpy.spin_once(node, timeout_sec=0.1)
        if not seen[0] and waiting_since and time.monotonic() - waiting_since > 2.0:
            names = sorted({p.node_name for p in publishers})
            print(f'waiting for messages on {args.topic} ({types[0]}; publishers: '
                  f'{", ".join(names) or "none"}) ...', file=sys.stderr, flush=True)
            waiting_since = 0.0
    return 0
