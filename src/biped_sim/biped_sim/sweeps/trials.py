"""One trial = one run of the core runner on a fresh simulator and stack."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from biped_core.config import EstimatorConfig, WalkingConfig
from biped_core.params import build, flatten
from biped_core.robot import RobotConfig
from biped_core.scaling import SCENARIO, Similarity

from ..config import SimConfig
from ..runner import CoreLoop
from ..scenario import ScenarioConfig
from ..trace import RunResult


@dataclass(frozen=True)
class Plant:
    """What every trial simulates: the robot (its URDF and names) and the stack
    configuration."""

    urdf_path: Path
    sim: SimConfig
    walking: WalkingConfig
    estimator: EstimatorConfig | None = EstimatorConfig()   # None: the true base state
    robot: RobotConfig = RobotConfig()                      # the paper's by default
    # a robot of another size: each trial's scenario scaled to it (biped_core.scaling), but
    # for what a sweep varies (SWEPT: given in the robot's own units), then the robot
    # file's own scenario keys
    similarity: Similarity | None = None
    scenario_parameters: tuple[tuple[str, Any], ...] = ()
    message_path: str = 'compiled'          # the core runner's cycle (biped_sim.runner)


SWEPT = ('push.impulse_Ns', 'terrain.obstacle_height_m')


def robot_scenario(plant: Plant, scenario: ScenarioConfig) -> ScenarioConfig:
    """``scenario`` for the plant's robot (unchanged for the paper's)."""
    if plant.similarity is None and not plant.scenario_parameters:
        return scenario
    values = flatten(scenario)
    table = {k: d for k, d in SCENARIO.items() if k not in SWEPT}
    scaled = {} if plant.similarity is None else plant.similarity.scaled(values, table)
    return build(ScenarioConfig, {**values, **scaled, **dict(plant.scenario_parameters)})


def simulate(plant: Plant, scenario: ScenarioConfig) -> tuple[CoreLoop, RunResult]:
    """One run on a fresh CoreLoop (the loop too: the terrain schedule says when the box
    rose)."""
    loop = CoreLoop(plant.urdf_path, plant.sim, plant.walking, robot_scenario(plant, scenario),
                    estimator=plant.estimator, robot=plant.robot,
                    message_path=plant.message_path)
    return loop, loop.run()
