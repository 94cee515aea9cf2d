"""Frozen, validated configuration of every component.

The YAML file ``config/biped.yaml`` has one ``ros__parameters`` section per node (and ``/**``
for values shared by all, above all ``control_period_s``). The core reads the same file through
:func:`load_stack_config`, so a value has exactly one source whether the stack runs in one
process or as ROS 2 nodes. Every parameter cites where its value comes from.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from .errors import ConfigError
from .params import build, flatten_yaml, param, schema


# --- simulator -----------------------------------------------------------------------------

@dataclass(frozen=True)
class PhysicsConfig:
    substeps: int = param(1, 'MuJoCo steps per control tick (timestep = period / substeps)',
                          1, 20)
    integrator: str = param('implicitfast', 'MuJoCo integrator',
                            choices=('Euler', 'implicit', 'implicitfast', 'RK4'))
    solver_iterations: int = param(50, 'MuJoCo constraint solver iterations', 1, 1000)
    solver_tolerance: float = param(1e-10, 'MuJoCo solver tolerance', 0.0, 1e-2)
    cone: str = param('elliptic', 'friction cone', choices=('pyramidal', 'elliptic'))


@dataclass(frozen=True)
class ContactConfig:
    friction: float = param(1.0, 'sliding friction coefficient foot-ground', 0.05, 5.0)
    torsional_friction_m: float = param(
        0.02, 'torsional friction (MuJoCo condim 4): resists foot yaw (paper section II)',
        0.0, 0.2)
    solref_timeconst_s: float = param(0.005, 'contact stiffness time constant (solref[0])',
                                      0.0005, 0.1)
    solref_dampratio: float = param(1.0, 'contact damping ratio (solref[1])', 0.1, 10.0)


@dataclass(frozen=True)
class InitialPoseConfig:
    hip_roll_rad: float = param(0.0, 'initial hip roll, both legs (standing pose)', -0.5, 0.5)
    hip_pitch_rad: float = param(-0.35, 'initial hip pitch, both legs', -1.5, 0.9)
    knee_rad: float = param(0.7, 'initial knee, both legs', 0.05, 2.3)


@dataclass(frozen=True)
class SimConfig:
    control_period_s: float = param(0.001, 'control period, shared by all nodes [s]',
                                    0.0002, 0.01)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    initial: InitialPoseConfig = field(default_factory=InitialPoseConfig)

    @property
    def physics_timestep_s(self) -> float:
        return self.control_period_s / self.physics.substeps


# --- WBOS controller -----------------------------------------------------------------------

@dataclass(frozen=True)
class TaskConfig:
    com_height_m: float = param(0.9, 'desired CoM height z_CoM (paper V.A: 0.9 m)', 0.5, 1.05)
    pitch_rad: float = param(0.0, 'desired torso pitch (paper IV.A: constant)', -0.5, 0.5)
    roll_rad: float = param(0.0, 'desired torso roll (paper IV.A: constant)', -0.5, 0.5)


@dataclass(frozen=True)
class GainsConfig:
    kp: tuple[float, ...] = param(
        [400.0, 400.0, 400.0, 900.0, 900.0, 900.0],
        'k_p* of eq. (6) for r = [z_CoM, pitch, roll, x_foot, y_foot, z_foot] [1/s^2]',
        0.0, 1e5)
    kd: tuple[float, ...] = param(
        [40.0, 40.0, 40.0, 60.0, 60.0, 60.0],
        'k_d* of eq. (6) for the same task order [1/s]', 0.0, 1e4)


@dataclass(frozen=True)
class SafetyConfig:
    max_condition_number: float = param(
        1e6, 'largest accepted condition number of the 6x6 task-space matrix', 10.0, 1e12)
    min_normal_force_n: float = param(
        30.0, 'least stance normal force the z_CoM command may ask for (unilateral contact)',
        0.0, 300.0)
    damping_nm_per_radps: float = param(
        5.0, 'safe mode: joint damping torque -d q_dot, clipped to the effort limits', 0.0, 1e3)
    recovery_time_s: float = param(
        0.1, 'safe mode is left after valid input for this long [s]', 0.0, 60.0)
    planner_timeout_s: float = param(
        0.05, 'safe mode when the newest swing reference is older than this (state time) [s]',
        0.002, 60.0)


@dataclass(frozen=True)
class IntrospectionConfig:
    publish_every: int = param(1, 'wbos_controller node: publish the /wbos/* internals every '
                               'N ticks (1 = every tick; larger lowers the CPU load)', 1, 1000)


@dataclass(frozen=True)
class ControllerConfig:
    task: TaskConfig = field(default_factory=TaskConfig)
    gains: GainsConfig = field(default_factory=GainsConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    introspection: IntrospectionConfig = field(default_factory=IntrospectionConfig)


# --- foot placement planner ----------------------------------------------------------------

@dataclass(frozen=True)
class SwingConfig:
    alpha_m: float = param(0.2, 'peak swing height alpha of z = alpha sin(w_f t) (IV.C, V)',
                           0.0, 0.5)
    omega_f_radps: float = param(30.0, 'swing angular frequency w_f (paper V: 30)', 5.0, 100.0)
    velocity_feedforward: float = param(
        0.0, 'fraction of the sine velocity fed forward as rdot_des (docs/planner.md)',
        0.0, 1.0)
    landing_depth_m: float = param(
        0.03, 'how far below lift-off height the descending reference may go (d <= alpha)',
        0.0, 0.5)
    horizontal_time_s: float = param(
        0.1, 'time over which the swing foot blends from lift-off to the moving target', 0.01,
        1.0)


@dataclass(frozen=True)
class PlacementConfig:
    lambda_scale: float = param(1.0, 'lambda = lambda_scale / omega in eq. (9)', 0.0, 3.0)
    station_gain: float = param(
        0.3, 'k_s of the station-keeping term k_s (xi - xi_home); 0 = the paper\'s eq. (9)',
        0.0, 2.0)
    lateral_offset_m: float = param(
        0.07, 'step offset to the swing side, heading frame, added to eq. (9)', 0.0, 0.3)
    max_leg_length_m: float = param(0.97, 'l of eq. (10): max torso-origin-to-ankle distance',
                                    0.5, 1.0)
    min_step_width_m: float = param(
        0.1, 'least lateral distance swing target to stance foot (legs must not cross)',
        0.0, 0.4)


@dataclass(frozen=True)
class GaitConfig:
    touchdown_force_n: float = param(20.0, 'normal force that counts as a contact event [N]',
                                     1.0, 500.0)
    min_swing_time_s: float = param(0.05, 'touchdowns earlier than this are ignored [s]',
                                    0.0, 0.5)
    first_swing: str = param('left', 'leg that swings first', choices=('left', 'right'))


@dataclass(frozen=True)
class PlannerConfig:
    swing: SwingConfig = field(default_factory=SwingConfig)
    placement: PlacementConfig = field(default_factory=PlacementConfig)
    gait: GaitConfig = field(default_factory=GaitConfig)


# --- node-level parameters (used by the ROS 2 nodes, not by the core) ----------------------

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


PROGRESS_PREFIX = 'biped-progress'   # sim_bridge stdout line `<prefix> <sim time>`, read by
#                                      `biped walk --mode dds` for its progress bar


@dataclass(frozen=True)
class BridgeConfig:
    """sim_bridge node: lock-step waits, start-up, where to write the run result."""

    command_timeout_s: float = param(2.0, 'lock-step: longest wait for a command [s]',
                                     0.01, 600.0)
    peer_timeout_s: float = param(30.0, 'longest wait for controller and planner to appear, '
                                  'and for the first command (their discovery of each other)',
                                  0.1, 600.0)
    discovery_settle_s: float = param(1.0, 'extra wait after peers matched, so no early '
                                      'sample is lost (see CONVENTIONS.md)', 0.0, 10.0)
    result_path: str = param('', 'write the run result (JSON) here at the end; empty = no')
    state_subscribers: int = param(2, 'subscribers of /joint_states to wait for before the '
                                   'first tick (controller and planner; 3 with a recorder)',
                                   0, 100)
    recorded_topics: tuple[str, ...] = param(
        (), 'topics the recorder (node `recorder`) must have subscribed before the first tick, '
        'those that have a publisher (biped walk sets its recorder\'s topics); empty = no '
        'recorder to wait for')
    stop_on_fall: bool = param(True, 'end the run at a fall (commanding stops); false keeps '
                               'simulating to the end (e.g. to test a controller restart)')
    command_source: str = param('wbos_controller', '/joint_commands are accepted only with '
                                'this header.frame_id (the commanding node); others are '
                                'rejected and reported')
    command_watchdog_s: float = param(0.03, 'realtime: safe mode when no valid command came '
                                      'for this long [s of wall time]; shorter gaps keep the '
                                      'last command (a biped falls in damping)', 0.001, 10.0)
    command_recovery_s: float = param(0.02, 'safe mode is left after valid commands for this '
                                      'long [s]', 0.0, 60.0)
    safe_wait_s: float = param(0.005, 'lock-step in safe mode: wait this long for a command '
                               'before applying the safe torque [s]', 0.0, 10.0)
    safe_damping_nm_per_radps: float = param(5.0, 'safe mode: joint damping -d q_dot, clipped '
                                             'to the effort limits', 0.0, 1e3)
    realtime_warmup_s: float = param(
        1.0, 'realtime mode: lock-step ticks before following the wall clock (start-up while '
        'the nodes warm up)', 0.0, 60.0)


RECORDED_TOPICS = (
    '/clock', '/joint_states', '/imu', '/odom', '/foot_contact/left', '/foot_contact/right',
    '/joint_commands', '/planner/swing_reference', '/planner/foot_target', '/planner/touchdown',
    '/wbos/task_reference', '/wbos/task_state', '/wbos/com', '/wbos/grf', '/wbos/status',
    '/sim/com', '/sim/push', '/sim/scenario', '/diagnostics', '/rosout')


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
    batch_period_s: float = param(0.005, 'after a wake-up, let messages queue this long before '
                                  'draining every queue (fewer wake-ups, less CPU) [s]',
                                  0.0, 0.1)


# --- the whole stack -----------------------------------------------------------------------

NODE_SECTIONS: dict[str, type] = {
    'sim_bridge': SimConfig,
    'wbos_controller': ControllerConfig,
    'foot_placement_planner': PlannerConfig,
    'recorder': RecorderConfig,
}


@dataclass(frozen=True)
class StackConfig:
    sim: SimConfig
    controller: ControllerConfig
    planner: PlannerConfig
    recorder: RecorderConfig = field(default_factory=RecorderConfig)


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e-8`` / ``1.0e6`` as floats (YAML 1.2, as rclpy does)."""


_Loader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$'),
    list('-+0123456789'))


def parse_yaml(text: str) -> Any:
    """Parse YAML text (a file or a ``--set`` value) with the project's float rules."""
    return yaml.load(text, Loader=_Loader)


def read_yaml(path: Path) -> Any:
    try:
        with open(path, encoding='utf-8') as f:
            return parse_yaml(f.read()) or {}
    except FileNotFoundError as exc:
        raise ConfigError(f'configuration file {path} does not exist') from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f'configuration file {path} is not valid YAML: {exc}') from exc


def node_parameters(tree: Mapping[str, Any], node: str) -> dict[str, Any]:
    """Flat parameters a ROS 2 node ``node`` would receive from a params file tree.

    ``/**`` applies to every node, then the node's own section; only names the node declares
    are taken from ``/**`` (as rclpy does), every name of the node's own section must exist.
    """
    cls = NODE_SECTIONS[node]
    names = {i.name for i in schema(cls)}
    flat: dict[str, Any] = {}
    for section in ('/**', node):
        body = tree.get(section, {}) or {}
        if not isinstance(body, Mapping) or \
                not isinstance(body.get('ros__parameters', {}), Mapping):
            raise ConfigError(f'section {section!r} must be a mapping with ros__parameters')
        params = flatten_yaml(body.get('ros__parameters', {}) or {})
        for key, value in params.items():
            if section == '/**' and key not in names:
                continue
            flat[key] = value
    return flat


def load_stack_config(path: Path, overrides: Mapping[str, Any] | None = None) -> StackConfig:
    """Read ``config/biped.yaml`` and apply ``overrides`` (flat dotted names, see README).

    An override key must name exactly one node's parameter; unknown keys raise ConfigError
    with the list of valid keys.
    """
    tree = read_yaml(path)
    unknown_sections = sorted(set(tree) - set(NODE_SECTIONS) - {'/**'})
    if unknown_sections:
        raise ConfigError(f'{path}: unknown section(s) {unknown_sections}; valid: '
                          f'{["/**", *NODE_SECTIONS]}')
    flat = {node: node_parameters(tree, node) for node in NODE_SECTIONS}
    for key, value in (overrides or {}).items():
        owners = [n for n, cls in NODE_SECTIONS.items()
                  if key in {i.name for i in schema(cls)}]
        if not owners:
            raise ConfigError(f'unknown parameter {key!r}; valid: {", ".join(stack_keys())}')
        for node in owners:
            flat[node][key] = value
    return StackConfig(sim=build(SimConfig, flat['sim_bridge']),
                       controller=build(ControllerConfig, flat['wbos_controller']),
                       planner=build(PlannerConfig, flat['foot_placement_planner']),
                       recorder=build(RecorderConfig, flat['recorder']))


def stack_keys() -> list[str]:
    """Every parameter name ``--set`` accepts for the stack (scenario keys aside)."""
    return sorted({i.name for cls in NODE_SECTIONS.values() for i in schema(cls)})
