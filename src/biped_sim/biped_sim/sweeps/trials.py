"""One trial = one run of the core runner on a fresh simulator and stack."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from biped_core.config import EstimatorConfig, WalkingConfig
from biped_core.robot import RobotConfig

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


def simulate(plant: Plant, scenario: ScenarioConfig) -> tuple[CoreLoop, RunResult]:
    """One run on a fresh CoreLoop (the loop too: the terrain schedule says when the box
    rose)."""
    loop = CoreLoop(plant.urdf_path, plant.sim, plant.walking, scenario,
                    estimator=plant.estimator, robot=plant.robot)
    return loop, loop.run()
