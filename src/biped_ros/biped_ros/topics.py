"""QoS of the stack's topics (their names, and the README's topic table, are
biped_wire.names)."""
from __future__ import annotations

from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)

RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
RELIABLE_LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                              reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
BEST_EFFORT_DEEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                              reliability=ReliabilityPolicy.BEST_EFFORT,
                              durability=DurabilityPolicy.VOLATILE)
LOCKSTEP_STREAMS = ('reliable', 'best_effort')

LATEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=32,  # what queues between polls
                    reliability=ReliabilityPolicy.BEST_EFFORT,
                    durability=DurabilityPolicy.VOLATILE)
TF_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,       # as tf2_ros publishes
                    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
TF_STATIC_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
LATCHED_ONCE = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)   # read once
SYSTEM = QoSProfile(depth=10)        # rclpy's default: /clock, /diagnostics, markers
# what ros2_control's broadcasters publish and its controllers subscribe with:
# rclcpp::SystemDefaultsQoS (reliable, keep last 10)
ROS2_CONTROL = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def stream_qos(timing_mode: str, lockstep_streams: str = 'reliable') -> QoSProfile:
    """QoS the 1 kHz streams are published with. Real time wants the newest sample
    (sensor-data profile: best effort, keep last 5). Lock-step must lose nothing between the
    nodes. Nodes in separate processes (``lockstep_streams: reliable``): reliable, a deep
    queue, and transient local, so a transient-local subscription that matches a moment late
    (the recorder, or the controller a moment after the planner's first plan: discovery
    between two nodes can take seconds on a loaded machine and the bridge cannot see it)
    still receives every sample from the first. The whole control path in one process
    (``best_effort``, what biped walk sets then): the nodes' samples are delivered in-process,
    synchronously, and cannot be lost; reliability would only be paid on every publish (the
    recorder's acknowledgements: a quarter of the lock-step tick, docs/realtime.md), and what
    the recorder might miss its sequence numbers count (the bag then says it is incomplete)."""
    if timing_mode != 'lockstep':
        return qos_profile_sensor_data
    return BEST_EFFORT_DEEP if lockstep_streams == 'best_effort' else RELIABLE_LATCHED


def stream_subscription_qos(timing_mode: str, lockstep_streams: str = 'reliable') -> QoSProfile:
    """QoS the nodes subscribe to the state streams with: volatile, so any driver's or
    player's publisher matches (a transient-local subscription rejects a volatile
    publisher). The bridge starts only when these subscriptions are matched."""
    if timing_mode != 'lockstep':
        return qos_profile_sensor_data
    return BEST_EFFORT_DEEP if lockstep_streams == 'best_effort' else RELIABLE


def plan_subscription_qos(timing_mode: str, lockstep_streams: str = 'reliable') -> QoSProfile:
    """The controller's subscription to /planner/swing_reference: in lock-step with separate
    processes transient local, to receive the first plan even if it matched the planner
    late (the bridge cannot see that match); its publisher is always the planner."""
    return stream_qos(timing_mode, lockstep_streams)


def command_qos(timing_mode: str, lockstep_streams: str = 'reliable') -> QoSProfile:
    """QoS /joint_commands are published with: always reliable (a lost command is a missed
    tick); in lock-step with separate processes also transient local, as the streams (the
    recorder gets the first ones); in real time volatile (a restarted driver must not get
    old commands)."""
    if timing_mode == 'lockstep' and lockstep_streams == 'reliable':
        return RELIABLE_LATCHED
    return RELIABLE


# the recorder's progress (biped_ros.recorder_pace): whoever waits for it gets the newest
PROGRESS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)

# /cmd_vel as teleop and navigation publish it: reliable, volatile, keep last 10
CMD_VEL_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)


def command_subscription_qos() -> QoSProfile:
    """The driver's subscription to /joint_commands: reliable and volatile, so it matches
    every commander (and a foreign one is seen and rejected, not silently incompatible)."""
    return RELIABLE


def event_qos() -> QoSProfile:
    """Rare events (touchdowns, pushes): reliable."""
    return RELIABLE


def profile(kind: str, timing_mode: str, lockstep_streams: str = 'reliable',
            subscription: bool = False) -> QoSProfile | None:
    """The QoS of an endpoint of ``kind`` (biped_ros.node_specs.QOS) in this timing; None for
    'offered' (the recorder takes what each topic's publishers offer)."""
    if kind == 'stream':
        return (stream_subscription_qos if subscription else stream_qos)(timing_mode,
                                                                         lockstep_streams)
    if kind == 'plan':
        return stream_qos(timing_mode, lockstep_streams)
    if kind == 'command':
        return (command_subscription_qos() if subscription else
                command_qos(timing_mode, lockstep_streams))
    fixed = {'event': event_qos(), 'cmd_vel': CMD_VEL_QOS, 'latched': LATCHED_ONCE,
             'tf': TF_QOS, 'tf_static': TF_STATIC_QOS, 'system': SYSTEM, 'latest': LATEST,
             'ros2_control': ROS2_CONTROL, 'progress': PROGRESS, 'offered': None}
    if kind not in fixed:
        raise KeyError(f'QoS kind {kind!r}: one of stream, plan, command, {", ".join(fixed)}')
    return fixed[kind]


def describe(qos: QoSProfile) -> str:
    """'reliable/transient_local/100': what a node's statistics say of an endpoint."""
    return (f'{qos.reliability.name.lower()}/{qos.durability.name.lower()}/'
            f'{qos.depth}')
