"""Benchmark: what the middleware's primitives cost a control process here (docs/realtime.md).

In one rclpy process, with subscriptions as the composed container has them: a take from
an empty queue, a serialized publish to one in-process reader (and with the take), a wait
set rebuilt and waited on with nothing to wait for, one poll of rclpy's executor over
four nodes' entities against one poll of the same nodes' services alone (the take
executor's, biped_ros.waitset.ServiceWait), and a sleep of 200 us (each wake-up of a
thread costs CPU on a VM).
Then, against a reader in another process that drains like the recorder, the publisher's
CPU per message at 1 kHz, 8 topics a tick, per QoS. Writes
``bench/results/middleware_cost.json``. Asserts nothing.

    .venv/bin/python bench/middleware_cost.py [--ticks 3000]
"""
from __future__ import annotations

import argparse
import os
import resource
import struct
import subprocess
import sys
import time
from pathlib import Path

from benchlib import save

QOS_NAMES = ('best_effort', 'reliable', 'reliable_transient_local')


def qos(name: str, reader: bool = False):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    if name == 'best_effort':
        return QoSProfile(depth=1000 if reader else 5, reliability=ReliabilityPolicy.BEST_EFFORT)
    if reader:
        return QoSProfile(depth=1000, history=HistoryPolicy.KEEP_ALL,
                          reliability=ReliabilityPolicy.RELIABLE)
    return QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL
                      if name == 'reliable_transient_local' else DurabilityPolicy.VOLATILE)


def hold_cpu_latency() -> None:
    """As the nodes do (biped_ros.realtime): keep the CPUs out of deep idle states."""
    try:
        fd = os.open('/dev/cpu_dma_latency', os.O_WRONLY)
        os.write(fd, struct.pack('i', 0))
        hold_cpu_latency.fd = fd
    except OSError:
        pass


def message_joint_state() -> bytes:
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    return serialize_message(JointState(name=[f'joint_{i}' for i in range(8)],
                                        position=[0.1] * 8, velocity=[0.0] * 8,
                                        effort=[0.0] * 8))


def per_call_us(call, count: int) -> float:
    start = time.perf_counter()
    for _ in range(count):
        call()
    return (time.perf_counter() - start) / count * 1e6


def in_process(count: int) -> dict[str, float]:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    rclpy.init()
    nodes = [rclpy.create_node(f'n{i}') for i in range(4)]
    subs = [n.create_subscription(JointState, f'/t{k}', lambda _: None, qos_profile_sensor_data,
                                  raw=True) for n in nodes for k in range(3)]
    pub = nodes[0].create_publisher(JointState, '/t0', qos_profile_sensor_data)
    data = message_joint_state()
    time.sleep(0.5)
    sub = subs[0]
    ws = _rclpy.WaitSet(len(subs), 0, 0, 0, 0, 0, nodes[0].context.handle)

    def wait_zero():
        ws.clear_entities()
        for s in subs:
            ws.add_subscription(s.handle)
        ws.wait(0)

    def publish_take():
        pub.publish(data)
        sub.handle.take_message(sub.msg_type, True)
    executor = SingleThreadedExecutor()
    for n in nodes:
        executor.add_node(n)
    from biped_ros.waitset import ServiceWait, serve
    services = [s for n in nodes for s in n.services]
    service_wait = ServiceWait(nodes[0].context)
    cpu0 = time.process_time()
    for _ in range(count // 10):
        wait_zero()
    wait_cpu = (time.process_time() - cpu0) / (count // 10) * 1e6
    cpu0 = time.process_time()
    for _ in range(200):
        time.sleep(0.0002)
    sleep_cpu = (time.process_time() - cpu0) / 200 * 1e6
    out = {'take_empty_us': per_call_us(lambda: sub.handle.take_message(sub.msg_type, True),
                                        count),
           'publish_one_local_reader_us': per_call_us(lambda: pub.publish(data), count),
           'publish_and_take_us': per_call_us(publish_take, count),
           f'wait_set_{len(subs)}_subscriptions_wait_0_wall_us':
               per_call_us(wait_zero, count // 10),
           f'wait_set_{len(subs)}_subscriptions_wait_0_cpu_us': wait_cpu,
           'executor_poll_4_nodes_us': per_call_us(lambda: executor.spin_once(timeout_sec=0.0),
                                                   max(count // 20, 50)),
           f'service_poll_4_nodes_{len(services)}_services_us':
               per_call_us(lambda: service_wait.ready(services), max(count // 20, 50)),
           'service_wait_set_1_service_us':
               per_call_us(lambda: service_wait.ready(services[:1]), max(count // 20, 50)),
           f'service_take_attempts_4_nodes_{len(services)}_services_us':
               per_call_us(lambda: [serve(s) for s in services], max(count // 20, 50)),
           'sleep_200us_wall_us': per_call_us(lambda: time.sleep(0.0002), 200),
           'sleep_200us_cpu_us': sleep_cpu}
    rclpy.shutdown()
    return out


def reader(name: str, topics: int, seconds: float) -> None:
    """The other process: drains like the recorder (one wait, 5 ms batches)."""
    import rclpy
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from sensor_msgs.msg import JointState
    hold_cpu_latency()
    rclpy.init()
    node = rclpy.create_node('bench_reader')
    subs = [node.create_subscription(JointState, f'/m{k}', lambda _: None, qos(name, True),
                                     raw=True) for k in range(topics)]
    ws = _rclpy.WaitSet(len(subs), 0, 0, 0, 0, 0, node.context.handle)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        ws.clear_entities()
        for s in subs:
            ws.add_subscription(s.handle)
        ws.wait(50_000_000)
        time.sleep(0.005)
        for s in subs:
            while s.handle.take_message(s.msg_type, True) is not None:
                pass


def to_another_process(name: str, topics: int, ticks: int) -> float:
    """The publisher's CPU per message [us], ``topics`` messages a 1 ms tick."""
    import rclpy
    from sensor_msgs.msg import JointState
    other = subprocess.Popen([sys.executable, __file__, '--reader', name, '--topics',
                              str(topics), '--seconds', str(ticks / 1000 + 8)])
    hold_cpu_latency()
    rclpy.init()
    node = rclpy.create_node('bench_writer')
    pubs = [node.create_publisher(JointState, f'/m{k}', qos(name)) for k in range(topics)]
    data = message_joint_state()
    deadline = time.monotonic() + 15
    while any(p.get_subscription_count() < 1 for p in pubs) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.5)
    before = resource.getrusage(resource.RUSAGE_SELF)
    next_tick = time.perf_counter()
    for _ in range(ticks):
        for p in pubs:
            p.publish(data)
        next_tick += 0.001
        left = next_tick - time.perf_counter()
        if left > 0:
            time.sleep(left)
    after = resource.getrusage(resource.RUSAGE_SELF)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    rclpy.shutdown()
    other.kill()
    other.wait()
    return cpu / ticks / topics * 1e6


def baseline(topics: int, ticks: int) -> float:
    """The same loop with no reader: the publishes' and the sleeps' own CPU [us/message]."""
    import rclpy
    from sensor_msgs.msg import JointState
    rclpy.init()
    node = rclpy.create_node('bench_alone')
    pubs = [node.create_publisher(JointState, f'/m{k}', qos('best_effort'))
            for k in range(topics)]
    data = message_joint_state()
    before = resource.getrusage(resource.RUSAGE_SELF)
    next_tick = time.perf_counter()
    for _ in range(ticks):
        for p in pubs:
            p.publish(data)
        next_tick += 0.001
        left = next_tick - time.perf_counter()
        if left > 0:
            time.sleep(left)
    after = resource.getrusage(resource.RUSAGE_SELF)
    rclpy.shutdown()
    return ((after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)) \
        / ticks / topics * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--ticks', type=int, default=3000)
    parser.add_argument('--topics', type=int, default=8)
    parser.add_argument('--domain', type=int, default=76)
    parser.add_argument('--out', type=Path, default=Path('bench/results/middleware_cost.json'))
    parser.add_argument('--reader', choices=QOS_NAMES, help=argparse.SUPPRESS)
    parser.add_argument('--writer', choices=QOS_NAMES, help=argparse.SUPPRESS)
    parser.add_argument('--seconds', type=float, default=0.0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.reader:
        reader(args.reader, args.topics, args.seconds)
        return
    if args.writer:                      # a fresh rclpy context per QoS
        print(to_another_process(args.writer, args.topics, args.ticks))
        return
    os.environ['ROS_DOMAIN_ID'] = str(args.domain)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    hold_cpu_latency()
    local = in_process(args.ticks)
    for key, value in local.items():
        print(f'  {key:45s} {value:8.2f}', flush=True)
    alone = baseline(args.topics, args.ticks)
    remote = {}
    for name in QOS_NAMES:
        proc = subprocess.run([sys.executable, __file__, '--writer', name, '--topics',
                               str(args.topics), '--ticks', str(args.ticks)],
                              capture_output=True, text=True, env=os.environ, check=True)
        remote[name] = float(proc.stdout.strip().splitlines()[-1])
        print(f'  publish to another process, {name:26s} {remote[name]:6.1f} us CPU per '
              f'message ({alone:.1f} with no reader)', flush=True)
    save(args.out, {'ticks': args.ticks, 'topics': args.topics, 'in_process': local,
                    'per_message_cpu_us_with_no_reader': alone,
                    'per_message_cpu_us_to_another_process': remote})
    print(f'-> {args.out}')


if __name__ == '__main__':
    main()
