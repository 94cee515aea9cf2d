"""The stack's parameter file (``config/biped.yaml``): which node declares which configs, and
the whole stack's configuration read from it without a ROS graph."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from biped_core.config import ControllerConfig, EstimatorConfig, PlannerConfig, WalkingConfig
from biped_ros.node_config import (ControllerNodeConfig, EstimatorNodeConfig,
                                   MessagePathConfig, PlannerNodeConfig, RecorderConfig,
                                   RobotTfConfig)
from biped_sim.config import SimConfig
from biped_sim.params_file import load_sections, section_names

NODE_SECTIONS: dict[str, tuple[type, ...]] = {
    'sim_bridge': (SimConfig, MessagePathConfig),
    'state_estimator': (EstimatorConfig, EstimatorNodeConfig, MessagePathConfig),
    'wbos_controller': (ControllerConfig, ControllerNodeConfig, MessagePathConfig),
    'foot_placement_planner': (PlannerConfig, PlannerNodeConfig, MessagePathConfig),
    'recorder': (RecorderConfig,),
    'robot_tf': (RobotTfConfig,),
}


@dataclass(frozen=True)
class StackConfig:
    sim: SimConfig = field(default_factory=SimConfig)
    walking: WalkingConfig = field(default_factory=WalkingConfig)
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    estimator_node: EstimatorNodeConfig = field(default_factory=EstimatorNodeConfig)
    controller_node: ControllerNodeConfig = field(default_factory=ControllerNodeConfig)
    planner_node: PlannerNodeConfig = field(default_factory=PlannerNodeConfig)
    recorder: RecorderConfig = field(default_factory=RecorderConfig)
    robot_tf: RobotTfConfig = field(default_factory=RobotTfConfig)
    message_path: MessagePathConfig = field(default_factory=MessagePathConfig)

    @property
    def estimator_in_loop(self) -> EstimatorConfig | None:
        """The estimator the core runner uses (None: the simulator's true base,
        ``sensing.ground_truth``)."""
        return None if self.estimator_node.sensing.ground_truth else self.estimator

    @property
    def controller(self) -> ControllerConfig:
        return self.walking.controller

    @property
    def planner(self) -> PlannerConfig:
        return self.walking.planner


def load_stack_config(path: Path, overrides: Mapping[str, Any] | None = None) -> StackConfig:
    """Read the stack's parameter file and apply ``overrides`` (flat dotted names, the keys
    of ``biped params``); unknown keys raise ConfigError with the valid ones."""
    nodes = load_sections(path, NODE_SECTIONS, overrides)
    controller = nodes['wbos_controller']
    estimator = nodes['state_estimator']
    return StackConfig(
        sim=nodes['sim_bridge'][SimConfig],
        walking=WalkingConfig(controller[ControllerConfig],
                              nodes['foot_placement_planner'][PlannerConfig]),
        estimator=estimator[EstimatorConfig],
        estimator_node=estimator[EstimatorNodeConfig],
        controller_node=controller[ControllerNodeConfig],
        planner_node=nodes['foot_placement_planner'][PlannerNodeConfig],
        recorder=nodes['recorder'][RecorderConfig],
        robot_tf=nodes['robot_tf'][RobotTfConfig],
        message_path=controller[MessagePathConfig])


def stack_keys() -> list[str]:
    """Every parameter name ``--set`` accepts for the stack (scenario keys aside)."""
    return sorted(set().union(*(section_names(c) for c in NODE_SECTIONS.values())))
