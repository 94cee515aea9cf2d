"""TakeExecutor: messages between nodes of one process are taken from their queues at once,
one thread runs every callback, and the executor waits when nothing has come."""
from __future__ import annotations

import itertools
import os
import time

import pytest

pytest.importorskip('rclpy', reason='the executor is rclpy\'s')

import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from biped_ros.executor import TakeExecutor  # noqa: E402

_domains = itertools.count(85 + os.getpid() % 10)   # 0-101: see docs/ros.md, Discovery


@pytest.fixture
def context():
    ctx = Context()
    rclpy.init(context=ctx, domain_id=next(_domains))
    yield ctx
    rclpy.shutdown(context=ctx)


def test_in_process_messages_are_delivered_by_the_next_spin_in_publish_order(context):
    a = rclpy.create_node('a', context=context, enable_rosout=False)
    b = rclpy.create_node('b', context=context, enable_rosout=False)
    got: list[bytes] = []
    b.create_subscription(String, '/t', got.append, 10, raw=True)
    pub = a.create_publisher(String, '/t', 10)
    executor = TakeExecutor(context)
    executor.add_node(a)
    executor.add_node(b)
    deadline = time.monotonic() + 10
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        executor.spin_once(0.01)
    for i in range(5):
        pub.publish(String(data=str(i)))
    executor.spin_once(0.0)                  # delivered synchronously: one spin takes all
    assert got == [serialize_message(String(data=str(i))) for i in range(5)]
    a.destroy_node()
    b.destroy_node()


def test_spin_once_waits_for_its_timeout_when_nothing_comes(context):
    """(The service poll is set 1 s apart: at the default 10 ms a slow first call, which
    polls the services, leaves less than the timeout until the next poll, and the wait is
    cut to that, as it should be.)"""
    node = rclpy.create_node('idle', context=context, enable_rosout=False)
    node.create_subscription(String, '/nothing', lambda _: None, 10, raw=True)
    executor = TakeExecutor(context, service_period_s=1.0)
    executor.add_node(node)
    executor.spin_once(0.0)                  # the first call also polls the services
    start = time.monotonic()
    executor.spin_once(0.005)
    assert 0.003 < time.monotonic() - start < 0.5
    node.destroy_node()


def test_a_shut_down_context_ends_the_spin():
    """SIGINT/SIGTERM shut the context down (rclpy's handlers): a node waiting in its own
    loop (the bridge's) must leave it, not outlive its run."""
    from rclpy.executors import ExternalShutdownException
    context = Context()
    rclpy.init(context=context, domain_id=next(_domains))
    node = rclpy.create_node('leaving', context=context, enable_rosout=False)
    executor = TakeExecutor(context)
    executor.add_node(node)
    node.destroy_node()
    rclpy.shutdown(context=context)
    with pytest.raises(ExternalShutdownException):
        executor.spin_once(0.01)


@pytest.fixture
def two_contexts():
    """A server's and a client's context on one domain (a client in the server's own
    context would be served by the executor under test)."""
    domain = next(_domains)
    server_ctx, client_ctx = Context(), Context()
    rclpy.init(context=server_ctx, domain_id=domain)
    rclpy.init(context=client_ctx, domain_id=domain)
    yield server_ctx, client_ctx
    rclpy.shutdown(context=server_ctx)
    rclpy.shutdown(context=client_ctx)


def trigger_server(context: Context, names: tuple[str, ...], answer=None):
    """A node in ``context`` with a std_srvs/Trigger service of each name (``answer``, or
    one that succeeds)."""
    from std_srvs.srv import Trigger

    def succeed(_request, response):
        response.success = True
        return response
    server = rclpy.create_node('server', context=context, enable_rosout=False)
    for name in names:
        server.create_service(Trigger, name, answer or succeed)
    return server


def trigger_client(context: Context, name: str):
    """A client of ``name`` in ``context``, its service found: (node, client, its
    executor)."""
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import Trigger
    node = rclpy.create_node('client', context=context, enable_rosout=False)
    client = node.create_client(Trigger, name)
    client_side = SingleThreadedExecutor(context=context)
    client_side.add_node(node)
    assert client.wait_for_service(timeout_sec=10.0)
    return node, client, client_side


def spin_until_answered(executor: TakeExecutor, client_side, futures: list,
                        timeout_s: float = 10.0) -> bool:
    """Spin the server's and the client's executors until every future is done."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not all(f.done() for f in futures):
        executor.spin_once(0.005)
        client_side.spin_once(timeout_sec=0.005)
    return all(f.done() for f in futures)


def test_services_are_answered_through_their_own_wait_set(two_contexts):
    """The services are served at every service poll, apart from rclpy's executor (set
    here never to poll): every pending request is answered, by the callback, in one poll."""
    from std_srvs.srv import Trigger
    server_ctx, client_ctx = two_contexts
    calls: list[int] = []

    def answer(_request, response):
        calls.append(len(calls))
        response.success, response.message = True, f'call {len(calls)}'
        return response
    server = trigger_server(server_ctx, ('/poke',), answer)
    executor = TakeExecutor(server_ctx, service_period_s=0.0, others_period_s=1e9)
    executor.add_node(server)
    executor._next_others_poll = float('inf')      # rclpy's executor never polls
    client_node, client, client_side = trigger_client(client_ctx, '/poke')
    futures = [client.call_async(Trigger.Request()) for _ in range(3)]
    spin_until_answered(executor, client_side, futures)
    assert sorted(f.result().message for f in futures) == ['call 1', 'call 2', 'call 3']
    assert calls == [0, 1, 2]
    server.destroy_node()
    client_node.destroy_node()


def test_only_a_service_with_a_request_is_taken_from_and_it_is_answered_at_the_next_poll(
        two_contexts, monkeypatch):
    """The middleware counts each service's requests (biped_native._rcl.RequestWatch): a
    poll takes only from the service that has one, answers it, and takes from none when no
    request came."""
    from std_srvs.srv import Trigger
    import biped_ros.executor as executor_module
    server_ctx, client_ctx = two_contexts
    server = trigger_server(server_ctx, ('/asked', '/idle'))
    taken: list[str] = []
    serve = executor_module.serve
    monkeypatch.setattr(executor_module, 'serve',
                        lambda service: taken.append(service.srv_name) or serve(service))
    executor = TakeExecutor(server_ctx, service_period_s=0.0, others_period_s=1e9)
    executor.add_node(server)
    for _ in range(5):
        executor.spin_once(0.0)
    assert taken == []                       # nothing asked: no take attempt at all
    client_node, client, client_side = trigger_client(client_ctx, '/asked')
    future = client.call_async(Trigger.Request())
    spin_until_answered(executor, client_side, [future])
    assert future.done() and future.result().success
    assert set(taken) == {'/asked'} and '/idle' not in taken
    server.destroy_node()
    client_node.destroy_node()


def test_a_request_that_came_before_the_executor_watched_its_service_is_answered(
        two_contexts):
    """A request already waiting when the executor starts watching its service (the
    middleware counts the unread ones when the callback is set), and a service watched again
    after the nodes' entities are listed again, are both answered."""
    from std_srvs.srv import Trigger
    server_ctx, client_ctx = two_contexts
    server = trigger_server(server_ctx, ('/early',))
    client_node, client, client_side = trigger_client(client_ctx, '/early')
    first = client.call_async(Trigger.Request())
    time.sleep(0.5)                                  # in the server's queue by now
    executor = TakeExecutor(server_ctx, service_period_s=0.0, others_period_s=1e9)
    executor.add_node(server)

    def until_done(future) -> bool:
        return spin_until_answered(executor, client_side, [future]) and future.result().success
    assert until_done(first)
    executor._refresh()                              # watched again
    assert until_done(client.call_async(Trigger.Request()))
    server.destroy_node()
    client_node.destroy_node()


def test_a_qos_event_reaches_its_callback_without_rclpy_s_executor():
    """An incompatible QoS pair (a reliable reader, a best-effort writer): the subscription's
    event callback runs from the take executor's own wait set of events."""
    from rclpy.event_handler import SubscriptionEventCallbacks
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    context = Context()
    rclpy.init(context=context, domain_id=next(_domains))
    try:
        node = rclpy.create_node('events', context=context, enable_rosout=False)
        seen: list = []
        node.create_subscription(
            String, '/mismatch', lambda _: None,
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE),
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=seen.append))
        node.create_publisher(String, '/mismatch',
                              QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        executor = TakeExecutor(context, service_period_s=0.0, others_period_s=0.0)
        executor.add_node(node)
        deadline = time.monotonic() + 10.0
        while not seen and time.monotonic() < deadline:
            executor.spin_once(0.01)
        assert seen and seen[0].total_count >= 1
        assert not executor._rclpy_needed            # the events alone: rclpy's never polls
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_a_compiled_stream_feeds_its_path_and_leaves_python_only_the_events(
        context, robot, stack_config, monkeypatch):
    """A state stream into a compiled message path is drained by one compiled loop
    (biped_native._rcl.Stream): the first message of each source goes through Python (the
    source is learned), every later one of that source goes to the path without Python; a
    second publisher's message is dropped and counted, a malformed one refused and explained
    by the reference; a subscription destroyed leaves the loop."""
    from geometry_msgs.msg import PoseStamped  # noqa: F401  (the message packages load)
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    from biped_wire import paths
    from biped_ros.synced import Input, NativeInputs
    from biped_ros.wbos_controller import STATUS_NAMES
    from biped_wire.cdr import read_joint_state, read_odometry
    from sample_messages import joints_bytes, odom_bytes, plan_bytes

    m = paths.module()
    path = paths.controller_path(robot, stack_config.controller, 'wbos_controller',
                                 'realtime', 10, STATUS_NAMES)
    ticked, refused, received = [], [], []
    node = rclpy.create_node('ctl', context=context, enable_rosout=False)
    inputs = [Input(JointState, '/joint_states', 'joints', read_joint_state, 10),
              Input(Odometry, '/odom', 'odom', read_odometry, 10),
              Input(MultiDOFJointTrajectory, '/planner/swing_reference', 'plan',
                    lambda d: d, 10)]

    def on_ready() -> bool:
        while path.tick(True, '') != m.TICK_NONE:
            ticked.append(path.stamp_ns)
        return True
    native = NativeInputs(node, path, inputs, on_ready)
    receive, refuse = native.receive, native._refused
    monkeypatch.setattr(native, 'receive', lambda k, d: (received.append(k), receive(k, d)))
    monkeypatch.setattr(native, '_refused',
                        lambda item, status, d: (refused.append((item.topic, status)),
                                                 refuse(item, status, d)))
    source = rclpy.create_node('src', context=context, enable_rosout=False)
    other = rclpy.create_node('other', context=context, enable_rosout=False)
    pubs = {i.topic: source.create_publisher(i.msg_type, i.topic, 10) for i in inputs}
    second = other.create_publisher(JointState, '/joint_states', 10)
    executor = TakeExecutor(context)
    for n in (node, source, other):
        executor.add_node(n)
    deadline = time.monotonic() + 10
    while min(p.get_subscription_count() for p in [*pubs.values(), second]) < 1 and \
            time.monotonic() < deadline:
        executor.spin_once(0.01)

    def publish(stamp_ns: int) -> None:
        pubs['/planner/swing_reference'].publish(plan_bytes(stamp_ns))
        pubs['/joint_states'].publish(joints_bytes(robot.joint_names, stamp_ns))
        pubs['/odom'].publish(odom_bytes(stamp_ns))
        executor.spin_once(0.0)

    publish(1_000_000)
    assert ticked == [1_000_000] and sorted(received) == [0, 1, 2]    # the sources learned
    publish(2_000_000)
    publish(3_000_000)
    assert ticked == [1_000_000, 2_000_000, 3_000_000]
    assert sorted(received) == [0, 1, 2]                      # ... and Python not called again
    second.publish(joints_bytes(robot.joint_names, 4_000_000))
    executor.spin_once(0.0)
    assert native.sources.dropped == {'/joint_states': 1} and ticked[-1] == 3_000_000
    pubs['/odom'].publish(b'garbage')
    executor.spin_once(0.0)
    assert refused == [('/odom', m.PUT_MALFORMED)]
    # a subscription destroyed: the compiled loop over the streams never takes from it again
    # (its rcl subscription is gone), the others go on
    odom_sub = next(s for s in node.subscriptions if s.topic_name == '/odom')
    assert node.destroy_subscription(odom_sub)
    pubs['/planner/swing_reference'].publish(plan_bytes(5_000_000))
    pubs['/odom'].publish(odom_bytes(5_000_000))
    executor.spin_once(0.0)
    assert len(executor._streams) == 2 and native.stream(2).taken == 4   # the plans
    for n in (node, source, other):
        n.destroy_node()


def test_compiled_ticks_publish_the_ordinary_ones_and_leave_python_the_rest(
        context, robot, stack_config):
    """NativeInputs.tick_compiled (biped_native._rcl.Ticker): a frame whose tick is ordinary
    is ticked and its command published by compiled code, the same bytes the path gives
    Python; Python gets the first tick (the statistics start there), each tick whose status
    is due (its values are Python's), a tick with something to say (safe mode entered and
    left: an invalid estimate) and, disabled, every tick; LoopStats counts them all."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    from biped_wire import paths
    from biped_ros.diagnostics import LoopStats, phase_of
    from biped_ros.synced import Input, NativeInputs
    from biped_ros.wbos_controller import STATUS_NAMES
    from biped_wire.cdr import read_joint_state, read_odometry
    from sample_messages import joints_bytes, odom_bytes, plan_bytes

    m = paths.module()
    path = paths.controller_path(robot, stack_config.controller, 'wbos_controller',
                                 'realtime', 1000, STATUS_NAMES)
    node = rclpy.create_node('ctl', context=context, enable_rosout=False)
    stats = LoopStats(node, 'ctl', every=4)
    command_pub = node.create_publisher(JointState, '/joint_commands', 100)
    internals = [node.create_publisher(JointState, f'/internal_{k}', 10) for k in range(5)]
    by_python: list[tuple[int, bool]] = []        # (stamp, entered or left safe mode)
    expected: list[bytes] = []

    def finish(status: int) -> bool:               # what the node's _tick_native does
        by_python.append((path.stamp_ns, path.entered or path.left))
        command_pub.publish(path.command)
        stats.kernel(path.kernel_time_s)
        stats.tick(path.compute_time_s)
        return True

    def on_ready() -> bool:
        acted = False
        while (status := path.tick(True, '')) != m.TICK_NONE:
            acted = finish(status)
        return acted
    inputs = [Input(JointState, '/joint_states', 'joints', read_joint_state, 10),
              Input(Odometry, '/odom', 'odom', read_odometry, 10),
              Input(MultiDOFJointTrajectory, '/planner/swing_reference', 'plan',
                    lambda d: d, 10)]
    native = NativeInputs(node, path, inputs, on_ready)
    ticker = native.tick_compiled([command_pub, *internals], finish)
    stats.attach(ticker)
    ticker.enabled = True
    source = rclpy.create_node('src', context=context, enable_rosout=False)
    pubs = {i.topic: source.create_publisher(i.msg_type, i.topic, 10) for i in inputs}
    heard: list[bytes] = []
    listener = rclpy.create_node('listener', context=context, enable_rosout=False)
    listener.create_subscription(JointState, '/joint_commands', heard.append, 100, raw=True)
    executor = TakeExecutor(context)
    for n in (node, source, listener):
        executor.add_node(n)
    deadline = time.monotonic() + 10
    while (min(p.get_subscription_count() for p in pubs.values()) < 1 or
           command_pub.get_subscription_count() < 1) and time.monotonic() < deadline:
        executor.spin_once(0.01)
    twin = paths.controller_path(robot, stack_config.controller, 'wbos_controller',
                                 'realtime', 1000, STATUS_NAMES)    # the same inputs, by hand
    said: list[bool] = []                           # by the twin: entered or left safe mode

    def publish(stamp_ns: int, valid: bool = True) -> None:
        messages = [(2, plan_bytes(stamp_ns)), (0, joints_bytes(robot.joint_names, stamp_ns)),
                    (1, odom_bytes(stamp_ns, valid=valid))]
        for k, data in messages:
            pubs[inputs[k].topic].publish(data)
            if twin.put(k, data) == m.PUT_READY:
                while twin.tick(True, '') != m.TICK_NONE:
                    expected.append(twin.command)
                    said.append(twin.entered or twin.left)
        executor.spin_once(0.0)

    count = 14           # stamps a third of the recovery time apart: left 3 ticks after 9
    spacing_ns = -(-round(stack_config.controller.safety.recovery_time_s * 1e9) // 3)
    for n in range(1, count):
        publish(n * spacing_ns, valid=n != 9)        # 9: safe mode entered, later left
        if n == count - 1:
            ticker.enabled = False
    publish(count * spacing_ns)                     # disabled: Python ticks it
    deadline = time.monotonic() + 10
    while len(heard) < count and time.monotonic() < deadline:
        executor.spin_once(0.01)
    assert heard == expected and len(heard) == count
    assert said[8] and sum(said) == 2                # entered at 9, left once after it
    # Python: the first tick, the due ones (a status every 4 from the node's phase: its
    # values are Python's), safe mode entered and left, the disabled one; the Ticker the rest
    first_due = 4 - phase_of('ctl', 4)
    python = sorted({1, count} | {n for n in range(1, count + 1) if said[n - 1]} |
                    {n for n in range(first_due, count + 1, 4)})
    assert by_python == [(n * spacing_ns, said[n - 1]) for n in python], (by_python, python)
    assert len(python) < count                      # the Ticker made the rest
    assert stats.ticks == count and stats.summary()['ticks'] == count and ticker.count == 0
    for n in (node, source, listener):
        n.destroy_node()


def test_deferred_work_runs_in_a_ticks_slack_and_never_waits_forever(context, monkeypatch):
    """TakeExecutor.later: one call a spin_until where LATER_S are left before the
    deadline; none in a tick without the room, unless it waited SERVICE_OVERDUE_S; a
    node's statistics go there, each node at a phase of its own."""
    from biped_ros import executor as ex
    from biped_ros.diagnostics import LoopStats, phase_of
    node = rclpy.create_node('slack', context=context, enable_rosout=False)
    executor = TakeExecutor(context, service_period_s=10.0)
    executor.add_node(node)
    ran: list[int] = []
    executor.later(lambda: ran.append(1))
    executor.later(lambda: ran.append(2))
    executor.spin_until(time.perf_counter() + ex.LATER_S / 3)      # no room: not run
    assert ran == []
    executor.spin_until(time.perf_counter() + 5 * ex.LATER_S)      # room: one of them
    assert ran == [1]
    monkeypatch.setattr(ex, 'SERVICE_OVERDUE_S', 0.0)              # waited long enough
    executor.spin_until(time.perf_counter() + ex.LATER_S / 3)
    assert ran == [1, 2]
    published: list[int] = []
    stats = LoopStats(node, 'slack', every=100)
    monkeypatch.setattr(stats, 'publish', lambda values, times=None, **_: published.append(
        len(times)))
    for _ in range(100 - phase_of('slack', 100)):                  # the first: at its phase
        stats.tick(1e-4)
    assert published == [] and len(executor._later) == 1
    executor.spin_once(0.0)
    assert published == [100 - phase_of('slack', 100)]
    assert phase_of('sim_bridge', 1000) != phase_of('wbos_controller', 1000)
    node.destroy_node()


def _planner_run(compiled_ticks: bool, frames: int, commands: dict[int, float]):
    """A planner node (compiled path and planner; its command ramps 0.025 m/s a frame) fed
    ``frames`` states 10 ms apart, one at a time, the feet loaded in turn every 30 (a
    touchdown each time), and /cmd_vel linear.x ``commands[k]`` before frame k: what it
    published on each topic, the stamps Python ticked, and the node's tick count."""
    from geometry_msgs.msg import (PointStamped, TransformStamped, Twist, Vector3,
                                   WrenchStamped)
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    from biped_core.side import Side
    from biped_ros import topics
    from biped_ros.foot_placement_planner import FootPlacementPlannerNode
    from biped_wire import names
    from sample_messages import joints_bytes, odom_bytes
    rclpy.init(domain_id=next(_domains), args=[
        '--ros-args', '-p', f'compiled_ticks:={str(compiled_ticks).lower()}',
        '-p', 'timing_mode:=lockstep', '-p', 'velocity.max_accel_mps2:=2.5'])
    try:
        node = FootPlacementPlannerNode()
        source = rclpy.create_node('states', enable_rosout=False)
        qos = topics.stream_qos('lockstep', 'reliable')
        joints = source.create_publisher(JointState, names.JOINT_STATES, qos)
        odom = source.create_publisher(Odometry, names.ODOM, qos)
        feet = [source.create_publisher(WrenchStamped, names.FOOT_CONTACT[side], qos)
                for side in Side]
        cmd_vel = source.create_publisher(Twist, names.CMD_VEL, topics.CMD_VEL_QOS)
        heard: dict[str, list[bytes]] = {}
        for msg_type, topic in ((MultiDOFJointTrajectory, names.SWING_REFERENCE),
                                (PointStamped, names.FOOT_TARGET),
                                (TransformStamped, names.TOUCHDOWN)):
            heard[topic] = []
            source.create_subscription(
                msg_type, topic, heard[topic].append,
                topics.event_qos() if topic == names.TOUCHDOWN else qos, raw=True)
        executor = TakeExecutor()
        for n in (node, source):
            executor.add_node(n)
        by_python: list[int] = []
        python_tick = node.loop_stats.tick

        def tick(*args, **kwargs):
            by_python.append(node._path.stamp_ns)
            python_tick(*args, **kwargs)
        node.loop_stats.tick = tick
        deadline = time.monotonic() + 10
        while (min(p.get_subscription_count() for p in (joints, odom, *feet, cmd_vel)) < 1 or
               node._reference_pub.get_subscription_count() < 1) and \
                time.monotonic() < deadline:
            executor.spin_once(0.01)
        names_ = node._model.joint_names            # knees bent: a step can reach
        bent = [0.8 if 'knee' in n else -0.4 if 'pitch' in n else 0.0 for n in names_]
        for k in range(frames):
            if k in commands:
                cmd_vel.publish(Twist(linear=Vector3(x=commands[k])))
                while node._velocity.request_mps != (commands[k], 0.0):
                    assert time.monotonic() < deadline
                    executor.spin_once(0.01)
            stamp = (k + 1) * 10_000_000
            joints.publish(joints_bytes(names_, stamp, position=bent))
            odom.publish(odom_bytes(stamp))
            loaded = (k // 30) % 2        # 0: the right foot (the first swing is the left)
            for side, pub in enumerate(feet):
                wrench = WrenchStamped()
                wrench.header.stamp.sec, wrench.header.stamp.nanosec = divmod(stamp, 10 ** 9)
                wrench.wrench.force.z = 300.0 if side == 1 - loaded else 0.0
                pub.publish(wrench)
            deadline = time.monotonic() + 10
            while len(heard[names.SWING_REFERENCE]) < k + 1:
                assert time.monotonic() < deadline, f'no reference for frame {k}'
                executor.spin_once(0.01)
        ticks = node.loop_stats.summary()['ticks']
        node.destroy_node()
        source.destroy_node()
    finally:
        rclpy.shutdown()
    return heard, by_python, ticks


def test_the_planners_compiled_ticks_publish_what_its_python_ticks_publish():
    """The planner node with compiled ticks (a steady velocity command held by its path):
    the same references, foot targets and touchdowns, byte for byte, as with every tick in
    Python, through ramps, a repeated request, a stale one and a clipped one; Python makes
    the first tick, every touchdown and every tick whose command ramps, the Ticker the
    steady ones."""
    from biped_ros.diagnostics import phase_of
    from biped_wire import names
    frames = 340
    commands = {20: 0.3, 150: 0.1, 185: 0.1, 250: 0.9}      # 0.9: clipped to the limit
    reference, python_all, _ = _planner_run(False, frames, commands)
    heard, by_python, ticks = _planner_run(True, frames, commands)
    assert heard == reference
    touchdowns = heard[names.TOUCHDOWN]
    assert len(touchdowns) >= 10 and heard[names.FOOT_TARGET]
    assert python_all == [(k + 1) * 10_000_000 for k in range(frames)]
    assert ticks == frames
    python = {s // 10_000_000 - 1 for s in by_python}       # frame numbers
    due = 1000 - phase_of('foot_placement_planner', 1000) - 1   # its statistics (a frame)
    assert {0, *range(30, frames, 30)} <= python            # the first tick, the touchdowns
    assert set(range(20, 31)) <= python                     # ramping up to 0.3 m/s
    assert set(range(70, 80)) <= python                     # stale at 70: ramping down
    steady = {5, 10, 15, 40, 50, 100, 110, 135, 140, 145, 195, 200, 205, 215, 220} - {due}
    assert not python & steady, sorted(python & steady)     # at 0 (none, stale) or 0.3, 0.1
    assert len(python) < frames // 3, sorted(python)


def test_a_drivers_compiled_state_publish_sends_what_the_reference_sends(context, robot):
    """StatePublisher compiled (biped_native's encoder, published by _rcl.Outbox in one
    call): /imu, /joint_states, both contacts and, when asked, /clock, the same bytes in the
    same order as the Python encoder and rclpy's publishes; a publisher the driver replaces
    is used, not the outbox's."""
    import numpy as np
    from rosgraph_msgs.msg import Clock
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import Imu, JointState
    from biped_core.sensors import SensorFrame
    from biped_core.side import Side
    from biped_ros.driver_io import StatePublisher
    from biped_wire import names
    node = rclpy.create_node('driver', context=context, enable_rosout=False)
    listener = rclpy.create_node('listener', context=context, enable_rosout=False)
    heard: list[tuple[str, bytes]] = []
    topics = [(Imu, names.IMU), (JointState, names.JOINT_STATES),
              *((WrenchStamped, names.FOOT_CONTACT[s]) for s in Side), (Clock, names.CLOCK)]
    for msg_type, topic in topics:
        listener.create_subscription(msg_type, topic, lambda m, t=topic: heard.append((t, m)),
                                     10, raw=True)
    sole = {s: f'{s.value[0]}_sole' for s in Side}
    n = len(robot.joint_names)
    publishers = {compiled: StatePublisher(node, robot.joint_names, sole, 'realtime',
                                           compiled=compiled, qos=10)
                  for compiled in (True, False)}
    executor = TakeExecutor(context)
    for nd in (node, listener):
        executor.add_node(nd)
    deadline = time.monotonic() + 10
    while min(p.joints.get_subscription_count() for p in publishers.values()) < 1 or \
            min(p.clock.get_subscription_count() for p in publishers.values()) < 1:
        assert time.monotonic() < deadline
        executor.spin_once(0.01)
    rng = np.random.default_rng(3)
    sent: dict[bool, list] = {}
    for compiled, publisher in publishers.items():
        got = []
        for k, clock in enumerate((True, False)):
            frame = SensorFrame(1_000_000 * (k + 1), rng.normal(size=4), rng.normal(size=3),
                                rng.normal(size=3), rng.normal(size=n), rng.normal(size=n),
                                {s: rng.normal(size=3) for s in Side})
            joints = publisher.publish(frame, rng.normal(size=n), clock)
            executor.spin_once(0.0)
            got.append(joints)
        rng = np.random.default_rng(3)                  # the same frames for the other
        sent[compiled], heard[:] = (got, list(heard)), []
    (joints_c, wire_c), (joints_p, wire_p) = sent[True], sent[False]
    state = [names.IMU, names.JOINT_STATES, *(names.FOOT_CONTACT[s] for s in Side)]
    assert [t for t, _ in wire_c] == [*state, names.CLOCK, *state]
    assert wire_c == wire_p and joints_c == joints_p
    assert joints_c == [d for t, d in wire_c if t == names.JOINT_STATES]   # the digest's
    # a publisher replaced by the driver (one that publishes nothing), the original destroyed:
    # the outbox is not used with it, the others still publish
    compiled = publishers[True]
    node.destroy_publisher(compiled.imu)
    compiled.imu = type('Silent', (), {'publish': lambda self, data: None})()
    compiled.publish(SensorFrame(9_000_000, *(rng.normal(size=k) for k in (4, 3, 3, n, n)),
                                 {s: rng.normal(size=3) for s in Side}), np.zeros(n), True)
    executor.spin_once(0.0)
    assert [t for t, _ in heard] == [*state[1:], names.CLOCK]
    for nd in (node, listener):
        nd.destroy_node()
