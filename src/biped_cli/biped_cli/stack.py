"""The stack's parameter file (``config/biped.yaml``): which node declares which configs, and
the whole stack's configuration read from it without a ROS graph."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from biped_core.config import (ControllerConfig, DriverSafetyConfig, EstimatorConfig,
                               PlannerConfig, WalkingConfig)
from biped_core.errors import ConfigError
from biped_core.params import flatten, flatten_yaml
from biped_ros.node_config import (BridgeConfig, ControllerNodeConfig, EstimatorNodeConfig,
                                   MessagePathConfig, NodeConfig, PlannerNodeConfig,
                                   RecorderConfig, RobotTfConfig)
from biped_ros.node_specs import PER_RUN, SHARED, stack_sections
from biped_sim.config import SimConfig
from biped_sim.params_file import load_sections, read_yaml, section_names

# which node reads which sections of the file: what the nodes declare (biped_ros.node_specs)
NODE_SECTIONS: dict[str, tuple[type, ...]] = stack_sections()


@dataclass(frozen=True)
class StackConfig:
    sim: SimConfig = field(default_factory=SimConfig)
    bridge: BridgeConfig = field(default_factory=BridgeConfig)
    driver_safety: DriverSafetyConfig = field(default_factory=DriverSafetyConfig)
    walking: WalkingConfig = field(default_factory=WalkingConfig)
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    estimator_node: EstimatorNodeConfig = field(default_factory=EstimatorNodeConfig)
    controller_node: ControllerNodeConfig = field(default_factory=ControllerNodeConfig)
    planner_node: PlannerNodeConfig = field(default_factory=PlannerNodeConfig)
    recorder: RecorderConfig = field(default_factory=RecorderConfig)
    robot_tf: RobotTfConfig = field(default_factory=RobotTfConfig)
    # each node of the control path its own (the file's /** or the node's section)
    message_paths: Mapping[str, MessagePathConfig] = field(hash=False, default_factory=lambda: {
        name: MessagePathConfig() for name, classes in NODE_SECTIONS.items()
        if MessagePathConfig in classes})     # (a mapping: left out of the hash)

    @property
    def estimator_in_loop(self) -> EstimatorConfig | None:
        """The estimator the core runner uses (None: the simulator's true base,
        ``sensing.ground_truth``)."""
        return None if self.estimator_node.sensing.ground_truth else self.estimator

    @property
    def core_message_path(self) -> str:
        """The core runner's cycle: ``compiled`` when every node of the control path runs
        its compiled message path (the default), else ``python`` (the reference)."""
        compiled = all(c.message_path == 'compiled' for c in self.message_paths.values())
        return 'compiled' if compiled else 'python'

    @property
    def controller(self) -> ControllerConfig:
        return self.walking.controller

    @property
    def planner(self) -> PlannerConfig:
        return self.walking.planner


def load_stack_config(path: Path, overrides: Mapping[str, Any] | None = None) -> StackConfig:
    """Read the stack's parameter file and apply ``overrides`` (flat dotted names, the keys
    of ``biped params``); unknown keys raise ConfigError with the valid ones, and so does a
    key biped walk sets for each run (biped_ros.node_specs.PER_RUN)."""
    per_run = sorted(set(overrides or {}) & set(PER_RUN))
    if per_run:
        raise ConfigError('; '.join(f'{key} is set by biped walk for each run ({PER_RUN[key]})'
                                    for key in per_run) + ': it cannot be set with --set')
    nodes = load_sections(path, NODE_SECTIONS, overrides)
    check_common_section(path)
    check_shared(nodes)
    controller = nodes['wbos_controller']
    estimator = nodes['state_estimator']
    return StackConfig(
        sim=nodes['sim_bridge'][SimConfig],
        bridge=nodes['sim_bridge'][BridgeConfig],
        driver_safety=nodes['sim_bridge'][DriverSafetyConfig],
        walking=WalkingConfig(controller[ControllerConfig],
                              nodes['foot_placement_planner'][PlannerConfig]),
        estimator=estimator[EstimatorConfig],
        estimator_node=estimator[EstimatorNodeConfig],
        controller_node=controller[ControllerNodeConfig],
        planner_node=nodes['foot_placement_planner'][PlannerNodeConfig],
        recorder=nodes['recorder'][RecorderConfig],
        robot_tf=nodes['robot_tf'][RobotTfConfig],
        message_paths={name: configs[MessagePathConfig] for name, configs in nodes.items()
                       if MessagePathConfig in configs})


def check_common_section(path: Path) -> None:
    """Every key of the file's ``/**`` section is declared by some node of the stack (rclpy
    would pass over a misspelt one without a word)."""
    tree = read_yaml(path) or {}
    common = ((tree.get('/**') or {}).get('ros__parameters') or {})
    valid = set(stack_keys()) | section_names((NodeConfig,))
    unknown = sorted(set(flatten_yaml(common)) - valid)
    if unknown:
        raise ConfigError(f'{path}: /** sets {", ".join(unknown)}, which no node declares; '
                          f'valid: {", ".join(sorted(valid))}')


def check_shared(nodes: Mapping[str, Mapping[type, Any]]) -> None:
    """A quantity several nodes read (biped_ros.node_specs.SHARED) has one value: a node
    section that sets it apart from the others is an error that names them."""
    for key in SHARED:
        values = {node: flat[key] for node, configs in nodes.items()
                  for config in configs.values() if key in (flat := flatten(config))}
        if len(set(values.values())) > 1:
            given = ', '.join(f'{node} {value!r}' for node, value in values.items())
            raise ConfigError(f'{key} is one quantity ({SHARED[key]}), but the nodes have '
                              f'{given}: set it once, in the /** section')


def stack_keys() -> list[str]:
    """Every parameter name ``--set`` accepts for the stack (scenario keys aside)."""
    return sorted(set().union(*(section_names(c) for c in NODE_SECTIONS.values())))
