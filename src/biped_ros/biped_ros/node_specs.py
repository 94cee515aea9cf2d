"""What every node declares: its parameter sections, written once (ROS-free).

A node declares each of its sections with ``biped_ros.params.declare_config`` (a test holds
each node module's calls to its entry here: test_params.py); ``biped params`` and
docs/parameters.md list these sections; ``config/biped.yaml`` and ``biped walk --set`` may set
every key of a node's file sections (``biped_cli.stack``), and ``biped walk`` writes them
into each node's section of the run's params file. Three kinds of section are not set
from the file:

- ``NodeConfig``: the ``/**`` section every node reads (timing mode, statistics path, the
  real-time scheduling that biped walk places per run);
- sections with a prefix taken from the scenario file (``scenario.``, ``model_error.``) and
  from the robot file (``robot.``: biped_core.robot, docs/robots.md);
- the recorder's ``realtime.`` section (biped walk schedules the recorder).

And some keys of file sections are the run's own: biped walk sets them for each run
(:data:`PER_RUN`); the file or ``--set`` naming one is an error that says so.

Each node also declares its topics, in and out, with their QoS (:class:`Topic`): what the
README's node table shows, what a node's statistics must list as run (test_dds.py), and what
a driver waits for before its first tick (``start_after``: biped_ros.graph).
"""
from __future__ import annotations

from dataclasses import dataclass

from biped_core.config import (ControllerConfig, DriverSafetyConfig, EstimatorConfig,
                               ModelErrorConfig, PlannerConfig)
from biped_core.errors import ConfigError
from biped_core.robot import RobotConfig
from biped_core.side import Side
from biped_sim.config import SimConfig
from biped_sim.scenario import ScenarioConfig
from biped_wire import names
from biped_wire.names import RECORDED_TOPICS

from .node_config import (AdapterConfig, BridgeConfig, ControllerNodeConfig, DriverConfig,
                          EstimatorNodeConfig, LifecycleConfig, MessagePathConfig, NodeConfig,
                          PlannerNodeConfig,
                          RealtimeConfig, RecorderConfig, RobotTfConfig)


@dataclass(frozen=True)
class Section:
    """One config class a node declares, its parameters' names prefixed by ``prefix``."""

    config: type
    prefix: str = ''
    # written in the shipped config/biped.yaml: a node's section in a params file wins over
    # `-p name:=value` on the command line, so what runs, tests and users set with -p
    # (timeouts, stop_on_fall, the watchdog, autostart) is left to the schema's defaults
    shipped: bool = True

    @property
    def from_file(self) -> bool:
        """Whether config/biped.yaml and ``--set`` set it (module docstring)."""
        return self.config is not NodeConfig and not self.prefix


# the QoS of a topic's endpoints, by kind (biped_ros.topics.profile resolves each)
QOS: dict[str, str] = {
    'stream': 'a 1 kHz stream: real time best effort, keep last 5 (sensor data); lock-step '
              'reliable, transient local, keep last 100 (best effort with lockstep_streams: '
              'best_effort); subscriptions volatile',
    'plan': 'the swing reference: a stream, and subscribed as published (transient local '
            'in lock-step: the first plan, even if matched late)',
    'command': '/joint_commands: reliable, keep last 100; published transient local in '
               'lock-step with separate processes',
    'event': 'a rare event (a touchdown, a push): reliable, volatile, keep last 100',
    'cmd_vel': 'as teleop publishes it: reliable, volatile, keep last 10',
    'latched': 'read once, also by a late joiner: reliable, transient local, keep last 1',
    'tf': 'as tf2_ros publishes /tf: reliable, volatile, keep last 100',
    'tf_static': 'as tf2_ros publishes /tf_static: reliable, transient local, keep last 1',
    'system': "rclpy's default: reliable, volatile, keep last 10",
    'latest': 'off the control path: best effort, volatile, keep last 32 (what queues '
              'between polls)',
    'ros2_control': "ros2_control's SystemDefaultsQoS: reliable, volatile, keep last 10",
    'offered': 'what the topic\'s publishers offer (the recorder matches each)',
    'progress': 'the recorder\'s progress: reliable, volatile, keep last 1 (the newest '
                'always arrives)',
}
# when a topic is there ('' always)
CONDITIONS: dict[str, str] = {
    'estimate': 'the estimator estimates (sensing.ground_truth false)',
    'ground_truth': 'sensing.ground_truth: the estimator relays /sim/odom as /odom',
    'command': 'the scenario has a velocity command (the simulated operator\'s /cmd_vel)',
    'truth': 'robot_tf draws the simulator\'s true robot too (truth_prefix set)',
    'markers': 'robot_tf draws markers (marker_rate_hz above 0)',
    'published': 'once the topic has a publisher (the recorder subscribes then)',
    'paced': 'lock-step with recorder_lag_s above 0: the simulator keeps within that of the '
             'recorder (biped_ros.recorder_pace)',
}


@dataclass(frozen=True)
class Topic:
    """A topic a node subscribes or publishes: its name (biped_wire.names), its QoS (a key of
    :data:`QOS`) and when it is there (a key of :data:`CONDITIONS`; '' always)."""

    name: str
    qos: str
    when: str = ''


@dataclass(frozen=True)
class NodeSpec:
    """A node: its name, the module that declares its parameters, its sections, its topics."""

    name: str
    module: str                        # biped_ros.<module>: where its declare_config calls are
    sections: tuple[Section, ...]
    stack: bool = True                 # one of the nodes `biped walk` runs
    subscribes: tuple[Topic, ...] = ()
    publishes: tuple[Topic, ...] = ()
    # the conditions of which one holds in a run (the estimator: 'estimate' or 'ground_truth');
    # a driver waiting for this node takes the first whose endpoints it sees
    variants: tuple[str, ...] = ('',)

    def topics(self, conditions: frozenset[str] = frozenset()) -> tuple[set[str], set[str]]:
        """(subscribed, published) topic names where ``conditions`` hold."""
        def names_of(topics: tuple[Topic, ...]) -> set[str]:
            return {t.name for t in topics if not t.when or t.when in conditions}
        return names_of(self.subscribes), names_of(self.publishes)

    def file_sections(self, shipped_only: bool = False) -> tuple[type, ...]:
        """The sections the file sets (``shipped_only``: those config/biped.yaml writes)."""
        return tuple(s.config for s in self.sections
                     if s.from_file and (s.shipped or not shipped_only))


_SCENARIO = Section(ScenarioConfig, 'scenario.')
_MODEL_ERROR = Section(ModelErrorConfig, 'model_error.')
_ROBOT = Section(RobotConfig, 'robot.')
_MESSAGES = Section(MessagePathConfig)
_NODE = Section(NodeConfig)
_LIFECYCLE = Section(LifecycleConfig, shipped=False)
_DRIVER_SAFETY = Section(DriverSafetyConfig, shipped=False)


def _t(qos: str, *topics: str, when: str = '') -> tuple[Topic, ...]:
    return tuple(Topic(name, qos, when) for name in topics)


_CONTACTS = tuple(names.FOOT_CONTACT[side] for side in Side)
_SENSED = (names.JOINT_STATES, names.IMU, *_CONTACTS)          # what every driver publishes
_DIAGNOSTICS = _t('system', names.DIAGNOSTICS)                 # every node's loop statistics
_ADAPTER = AdapterConfig()

NODES: dict[str, NodeSpec] = {spec.name: spec for spec in (
    NodeSpec('sim_bridge', 'sim_bridge',
             (_NODE, Section(SimConfig), Section(BridgeConfig, shipped=False),
              _DRIVER_SAFETY, _SCENARIO, _ROBOT, _MESSAGES),
             subscribes=(*_t('command', names.JOINT_COMMANDS),
                         *_t('progress', names.RECORDER_PROGRESS, when='paced')),
             publishes=(*_t('stream', *_SENSED, names.SIM_ODOM, names.SIM_COM),
                        *_t('system', names.CLOCK, names.DIAGNOSTICS),
                        *_t('event', names.SIM_PUSH), *_t('latched', names.SIM_SCENARIO),
                        *_t('cmd_vel', names.CMD_VEL, when='command'))),
    NodeSpec('state_estimator', 'state_estimator',
             (_NODE, _LIFECYCLE, Section(EstimatorConfig), _MODEL_ERROR, _ROBOT,
              Section(EstimatorNodeConfig),
              _MESSAGES),
             subscribes=(*_t('stream', *_SENSED, when='estimate'),
                         *_t('stream', names.SIM_ODOM, when='ground_truth')),
             publishes=(*_t('stream', names.ODOM), *_t('latched', names.ROBOT_DESCRIPTION),
                        *_DIAGNOSTICS),
             variants=('estimate', 'ground_truth')),
    NodeSpec('wbos_controller', 'wbos_controller',
             (_NODE, _LIFECYCLE, _MODEL_ERROR, _ROBOT, Section(ControllerConfig),
              Section(ControllerNodeConfig),
              _MESSAGES),
             subscribes=(*_t('stream', names.JOINT_STATES, names.ODOM),
                         *_t('plan', names.SWING_REFERENCE)),
             publishes=(*_t('command', names.JOINT_COMMANDS),
                        *_t('stream', names.TASK_REFERENCE, names.TASK_STATE, names.COM,
                            names.GRF, names.STATUS), *_DIAGNOSTICS)),
    NodeSpec('foot_placement_planner', 'foot_placement_planner',
             (_NODE, _LIFECYCLE, _MODEL_ERROR, _ROBOT, Section(PlannerConfig),
              Section(PlannerNodeConfig), _MESSAGES),
             subscribes=(*_t('stream', names.JOINT_STATES, names.ODOM, *_CONTACTS),
                         *_t('cmd_vel', names.CMD_VEL)),
             publishes=(*_t('stream', names.SWING_REFERENCE, names.FOOT_TARGET),
                        *_t('event', names.TOUCHDOWN), *_DIAGNOSTICS)),
    NodeSpec('recorder', 'recorder', (Section(RecorderConfig), Section(RealtimeConfig,
                                                                       'realtime.')),
             subscribes=_t('offered', *RECORDED_TOPICS, when='published'),
             publishes=(*_DIAGNOSTICS, *_t('progress', names.RECORDER_PROGRESS))),
    NodeSpec('robot_tf', 'robot_tf', (_NODE, Section(RobotTfConfig), _ROBOT),
             subscribes=(*_t('latest', names.JOINT_STATES, names.ODOM),
                         *_t('latest', names.SIM_ODOM, when='truth'),
                         *_t('latest', names.FOOT_TARGET, names.COM, when='markers'),
                         *_t('system', names.TOUCHDOWN, when='markers')),
             publishes=(*_t('tf', names.TF), *_t('tf_static', names.TF_STATIC),
                        *_t('system', names.MARKERS))),
    NodeSpec('ros2_control_adapter', 'ros2_control_adapter',
             (_NODE, Section(AdapterConfig), _DRIVER_SAFETY, _ROBOT, _MESSAGES), stack=False,
             subscribes=(*_t('command', names.JOINT_COMMANDS),
                         *_t('stream', names.JOINT_STATES),
                         *_t('ros2_control', _ADAPTER.imu_topic, _ADAPTER.left_wrench_topic,
                             _ADAPTER.right_wrench_topic)),
             publishes=(*_t('stream', names.IMU, *_CONTACTS),
                        *_t('ros2_control', _ADAPTER.commands_topic), *_DIAGNOSTICS)),
    NodeSpec('driver_template', 'driver_template',
             (_NODE, Section(DriverConfig), _DRIVER_SAFETY, _ROBOT, _MESSAGES), stack=False,
             subscribes=_t('command', names.JOINT_COMMANDS),
             publishes=(*_t('stream', *_SENSED), *_t('system', names.CLOCK),
                        *_DIAGNOSTICS)),
)}


@dataclass(frozen=True)
class Peer:
    """A node a driver waits for before its first tick (``start_after``): its topics as its
    specification says, or, for ``NODE:/topic`` entries, those topics subscribed once they
    have a publisher (a recorder of its own list)."""

    name: str
    spec: NodeSpec


def peers(entries: tuple[str, ...] | list[str]) -> list[Peer]:
    """``start_after`` parsed: each entry a node name of :data:`NODES` (its topics), or
    ``NODE:/topic`` (that node subscribes ``/topic`` once it has a publisher)."""
    listed: dict[str, list[str]] = {}
    for entry in entries:
        name, _, topic = entry.partition(':')
        if not topic and name not in NODES:
            raise ConfigError(f'start_after {entry!r}: not a node of the stack; one of '
                              f'{sorted(NODES)}, or NODE:/topic (the node subscribes /topic '
                              'once it has a publisher)')
        if topic and not topic.startswith('/'):
            raise ConfigError(f'start_after {entry!r}: the topic must start with "/" '
                              '(NODE:/topic)')
        listed.setdefault(name, [])
        if topic:
            listed[name].append(topic)
    return [Peer(name, NODES[name] if not topics else
                 NodeSpec(name, '', (), stack=False,
                          subscribes=_t('offered', *topics, when='published')))
            for name, topics in listed.items()]


def start_entries(nodes: tuple[str, ...] | list[str], recorded: tuple[str, ...] | None
                  ) -> list[str]:
    """The ``start_after`` of a run that starts ``nodes`` and, unless ``recorded`` is None,
    a recorder of those topics (its name alone where they are its specification's)."""
    entries = [n for n in nodes if n in NODES]
    if recorded is not None:
        entries += ([names.RECORDER_NODE] if tuple(recorded) == RECORDED_TOPICS else
                    [f'{names.RECORDER_NODE}:{t}' for t in recorded])
    return entries


# keys biped walk sets for each run, from what it starts (file sections that hold them)
PER_RUN: dict[str, str] = {
    'result_path': 'where the bridge writes this run\'s result',
    'start_after': 'the nodes this run starts (and its recorder), for the driver to wait for',
    'command_token': 'a token drawn for each run',
    'bag_path': 'the run\'s bag directory (--out)',
    'autostart': 'false: biped walk drives the lifecycle transitions',
}


# one quantity that several nodes read: one key, written once in the /** section of
# config/biped.yaml (one definition each in biped_core.config); the nodes' values must agree
SHARED: dict[str, str] = {
    'contact_force_n': 'a foot is in contact above it: the planner\'s touchdown, the '
                       'estimator\'s stance',
    'safe_damping_nm_per_radps': 'the safe command\'s joint damping: every driver\'s and the '
                                 'controller\'s',
    'imu.gyro_range_radps': 'the gyro\'s range: the simulator saturates at it, the estimator '
                            'faults beyond it',
    'imu.accel_range_mps2': 'the accelerometer\'s range: the same',
}
# declared by several nodes, each its own value
PER_NODE: dict[str, str] = {
    'message_path': 'each node of the control path chooses its own',
    'compiled_ticks': 'each node of the control path chooses its own (the estimator\'s, the '
                      'controller\'s and the planner\'s ticks)',
    'introspection.publish_every': 'the controller\'s and the planner\'s internals, each its own '
                                   '(one --set decimates both)',
}


def stack_sections() -> dict[str, tuple[type, ...]]:
    """The file sections of the nodes biped walk runs: {node: config classes}."""
    return {name: spec.file_sections() for name, spec in NODES.items() if spec.stack}
