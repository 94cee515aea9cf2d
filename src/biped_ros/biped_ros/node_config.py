"""Configuration of the ROS 2 nodes themselves (not of the control core): what every node
declares, the simulator bridge's start-up and timing, the controller node's introspection,
the recorder, and the topics recorded by default. ROS-free (no rclpy import), so the
``biped`` command and the benchmarks can read it without a ROS graph.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from biped_core.config import SensingConfig
from biped_core.params import param
from biped_wire.names import RECORDED_TOPICS


@dataclass(frozen=True)
class IntrospectionConfig:
    publish_every: int = param(10, 'publish the introspection topics every N ticks (1 = '
                               'every tick; each is a message every recorder and viewer pays '
                               'for: docs/realtime.md, message budget)', 1, 1000)


@dataclass(frozen=True)
class RealtimeConfig:
    """Real-time hygiene of the node's process (biped_ros.realtime, docs/realtime.md)."""

    enabled: bool = param(True, 'SCHED_FIFO scheduling and locked memory where the process '
                          'may set them (else one warning, normal scheduling); false: normal '
                          'scheduling')
    priority: int = param(0, 'SCHED_FIFO priority of the process; 0 = the node\'s default '
                          '(sim_bridge, wbos_controller 80, foot_placement_planner 70, '
                          'recorder 40)', 0, 99)
    cpus: str = param('', 'CPUs the process runs on, comma-separated (e.g. "1"); empty = any')
    lock_memory: bool = param(True, 'lock the process memory (mlockall) when enabled')
    cpu_latency_us: int = param(
        0, 'hold /dev/cpu_dma_latency at this many us while the node runs (enabled or not), '
        'so idle CPUs stay out of deep idle states (as cyclictest does; 0 = poll); -1 = '
        'leave the idle states alone', -1, 10000)


@dataclass(frozen=True)
class MessagePathConfig:
    """How a node of the control path handles its 1 kHz messages (every node declares it)."""

    message_path: str = param('compiled', 'compiled: each message is one call into '
                              'biped_native (decode, synchronize, check, kernel, encode; needs '
                              'the compiled backends); python: the reference (biped_wire.cdr, '
                              'biped_core.sync and the backends\' own code; docs/realtime.md)',
                              choices=('compiled', 'python'))
    compiled_ticks: bool = param(True, 'with message_path compiled: a node\'s ordinary tick '
                                 '(nothing to log, no fault, no change of mode) goes from its '
                                 'streams through its path to its publishers in compiled code '
                                 '(biped_native._rcl.Ticker); the rest, and every tick when '
                                 'false, through the node\'s Python (docs/realtime.md)')


@dataclass(frozen=True)
class LifecycleConfig:
    """The managed nodes' start (biped_ros.managed)."""

    autostart: bool = param(True, 'configure and activate at start (false: wait for lifecycle '
                            'transitions, as biped walk drives them)')


@dataclass(frozen=True)
class NodeConfig:
    """Parameters every node of the stack declares (``/**`` section of config/biped.yaml)."""

    timing_mode: str = param('lockstep', 'lockstep: physics waits for each command; '
                             'realtime: physics follows the wall clock',
                             choices=('lockstep', 'realtime'))
    robot_description_path: str = param('', 'URDF file; empty = the installed '
                                        'passive_foot_biped.urdf')
    stats_path: str = param('', "write the node's loop statistics (tick count, compute time "
                            'p50/p99, deadline misses) as JSON here at exit; empty = no')
    lockstep_streams: str = param('reliable', 'lock-step: the 1 kHz streams\' reliability: '
                                  'reliable (transient local: nodes in separate processes) or '
                                  'best_effort (the whole control path in one process, whose '
                                  'in-process delivery cannot lose a sample; biped walk sets '
                                  'it then; docs/realtime.md)', choices=('reliable',
                                                                         'best_effort'))
    realtime: RealtimeConfig = field(default_factory=RealtimeConfig)


PROGRESS_PREFIX = 'biped-progress'   # sim_bridge stdout line `<prefix> <sim time>`, read by
#                                      `biped walk --mode dds` for its progress bar
HEADROOM_PREFIX = 'biped-headroom'   # sim_bridge stdout line after the real-time warm-up
RESULT_PREFIX = 'biped-result'       # sim_bridge stdout line at the end: its result as JSON
RECORDING_FAILED = 3          # the recorder's exit code: the recording stopped early (full disk)
FAILURE_PREFIX = 'recorder: recording stopped: '     # and its one line on stdout then


@dataclass(frozen=True)
class BridgeConfig:
    """sim_bridge node: lock-step waits, start-up, where to write the run result."""

    command_timeout_s: float = param(2.0, 'lock-step: longest wait for a command [s]',
                                     0.01, 600.0)
    peer_timeout_s: float = param(30.0, 'longest wait for controller and planner to appear, '
                                  'and for the first command (their discovery of each other)',
                                  0.1, 600.0)
    discovery_settle_s: float = param(1.0, 'extra wait after peers matched, so no early '
                                      'sample is lost (docs/ros.md, Discovery)', 0.0, 10.0)
    result_path: str = param('', 'write the run result (JSON) here at the end; empty = no')
    start_after: tuple[str, ...] = param(
        ('state_estimator', 'wbos_controller', 'foot_placement_planner'),
        'the nodes to wait for before the first tick: each one\'s topics (its node '
        'specification, biped_ros.node_specs) in the graph and matched (add recorder to '
        'record from the first tick; NODE:/topic: NODE subscribes /topic once it has a '
        'publisher); empty: only a commander (a conformance kit)')
    stop_on_fall: bool = param(True, 'end the run at a fall (commanding stops); false keeps '
                               'simulating to the end (e.g. to test a controller restart)')
    safe_wait_s: float = param(0.005, 'lock-step in safe mode: wait this long for a command '
                               'before applying the safe torque [s]', 0.0, 10.0)
    realtime_warmup_s: float = param(
        1.0, 'realtime mode: lock-step ticks before following the wall clock (start-up while '
        'the nodes warm up; the second half measures the headroom)', 0.0, 60.0)
    missed_limit: float = param(
        0.01, 'realtime mode: a run that misses more than this fraction of its deadlines did '
        'not keep real time (biped walk says so and exits 4)', 0.0, 1.0)
    truth_every: int = param(10, 'publish the simulator\'s truth (/sim/odom, /sim/com) every N '
                             'ticks: off the control path (the bridge\'s trace keeps every '
                             'tick for the outcome; a ground-truth relay gets /sim/odom every '
                             'tick); 1 = every tick', 1, 1000)
    clock_every: int = param(10, 'publish /clock every N ticks (as a simulator\'s /clock '
                             'publish rate below its physics rate; 1 = every tick)', 1, 1000)
    recorder_lag_s: float = param(
        0.2, 'lock-step: before a tick, wait while the recorder (/recorder/progress) is more '
        'than this much simulated time behind, so its queues never overflow and the bag '
        'loses nothing (biped_ros.recorder_pace); 0 = never wait', 0.0, 10.0)
    recorder_timeout_s: float = param(
        5.0, 'lock-step: a recorder that stays behind this long is no longer waited for '
        '(a warning; its bag counts what it missed) [s]', 0.1, 600.0)


@dataclass(frozen=True)
class DriverConfig:
    """A robot driver on the wall clock (driver_template): its control period."""

    control_period_s: float = param(0.001, 'the driver\'s tick: read, publish, decide, write '
                                    '(1 kHz) [s]', 1e-4, 0.1)


@dataclass(frozen=True)
class RobotTfConfig:
    """robot_tf node: the transform tree and the viewers' markers (docs/viewing.md)."""

    rate_hz: float = param(100.0, '/tf per second of state time (odom -> base_link and every '
                           'moving joint, from /odom and /joint_states)', 1.0, 1000.0)
    truth_prefix: str = param('sim/', 'frame prefix of the simulator\'s true robot (odom -> '
                              '<prefix>base_link ..., from /sim/odom); empty = no truth tree')
    marker_rate_hz: float = param(20.0, '/viz/markers per second of state time (foot target, '
                                  'CoM and its ground point, support polygon); 0 = none',
                                  0.0, 1000.0)


@dataclass(frozen=True)
class RecorderConfig:
    """recorder node: what to record and how the bag is written (docs/bags.md)."""

    bag_path: str = param('', 'bag directory to create (must not exist or be empty); empty = '
                          'bags/rosbag2_<YYYY_MM_DD-HH_MM_SS>')
    topics: tuple[str, ...] = param(list(RECORDED_TOPICS), 'topics to record (each is '
                                    'subscribed as soon as a publisher appears)')
    compression: str = param('zstd', 'MCAP chunk compression', choices=('zstd', 'lz4', 'none'))
    chunk_size_bytes: int = param(1 << 20, 'MCAP chunk size before compression [bytes]',
                                  4096, 1 << 30)
    flush_interval_s: float = param(1.0, 'close a chunk at least this often: what a SIGKILL '
                                    'can lose at most [s of log time]', 0.01, 60.0)
    discovery_period_s: float = param(0.05, 'how often to look for publishers of topics not '
                                      'yet subscribed [s]', 0.001, 10.0)
    queue_depth: int = param(1000, 'subscription queue depth of best-effort topics (reliable '
                             'ones keep all samples)', 1, 100000)
    volatile_qos: str = param('best_effort', 'best_effort: every volatile topic subscribed '
                              'best effort whatever its publishers offer, so a reliable writer '
                              'keeps no acknowledgement timers for the recorder on every '
                              'publish (what the recorder misses its sequence numbers count); '
                              'offered: reliable where every publisher is, as rosbag2 adapts. '
                              'Latched topics stay reliable', choices=('offered', 'best_effort'))
    batch_period_s: float = param(0.005, 'after a wake-up, let messages queue this long before '
                                  'draining every queue (fewer wake-ups, less CPU) [s]',
                                  0.0, 0.1)
    max_file_size_bytes: int = param(0, 'split the bag into <bag>_0.mcap, <bag>_1.mcap, ... '
                                     'once a file is this large (0: no limit; rosbag2\'s '
                                     '--max-bag-size) [bytes]', 0, 1 << 50)
    max_file_duration_s: float = param(0.0, 'split the bag once a file spans this much log '
                                       'time (0: no limit; rosbag2\'s --max-bag-duration) [s]',
                                       0.0, 1e7)
    min_free_bytes: int = param(32 << 20, 'stop recording (and close the bag) when the file '
                                'system would have less free than this: room for closing the '
                                'bag and for the run\'s trace and report [bytes]', 0, 1 << 50)


@dataclass(frozen=True)
class ControllerNodeConfig:
    """wbos_controller node parameters beside the core's ControllerConfig: /wbos/*, the
    command token."""

    introspection: IntrospectionConfig = field(default_factory=IntrospectionConfig)
    command_token: str = param('', 'appended to the commands\' frame_id (<node>/<token>): the '
                               'driver\'s command_token (biped walk draws one per run)')
    added_delay_s: float = param(0.0, 'busy time added to every tick [s]: a controller made '
                                 'slow on purpose, to see what late commands do (tests, '
                                 'benchmarks); 0 = none', 0.0, 1.0)


@dataclass(frozen=True)
class PlannerNodeConfig:
    """foot_placement_planner node parameters beside the core's PlannerConfig:
    /planner/foot_target (the swing reference and the touchdowns are never decimated)."""

    introspection: IntrospectionConfig = field(default_factory=IntrospectionConfig)


@dataclass(frozen=True)
class EstimatorNodeConfig:
    """state_estimator node parameters beside the core's EstimatorConfig."""

    sensing: SensingConfig = field(default_factory=SensingConfig)


@dataclass(frozen=True)
class AdapterConfig:
    """ros2_control_adapter node: the ros2_control controllers and broadcasters it bridges
    (docs/driver.md)."""

    commands_topic: str = param('/effort_controller/commands', "the JointGroupEffortController's "
                                'commands topic (std_msgs/Float64MultiArray)')
    joints: tuple[str, ...] = param(
        (), "the JointGroupEffortController's joints parameter, in its order; empty: the "
        "robot file's actuated joints in the controller's order (left leg, then right)")
    imu_topic: str = param('/imu_sensor_broadcaster/imu', "the imu_sensor_broadcaster's topic")
    left_wrench_topic: str = param('/left_foot_force_torque_sensor_broadcaster/wrench',
                                   'the left foot force_torque_sensor_broadcaster\'s topic')
    right_wrench_topic: str = param('/right_foot_force_torque_sensor_broadcaster/wrench',
                                    'the right foot force_torque_sensor_broadcaster\'s topic')
