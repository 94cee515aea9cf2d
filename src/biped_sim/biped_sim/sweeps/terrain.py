"""Terrain sweep. A trial walks onto one box that only the simulator knows (TerrainConfig),
whose height, position and raise time are drawn from the seed; success is no fall (and no
controller fault) within ``duration_s`` after the box rises. Each trial also counts the right
touchdowns that stood on the box, so a box the foot never meets shows in the result.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from biped_core.params import build
from biped_core.side import Side

from ..scenario import ScenarioConfig, TerrainConfig
from ..trace import RunResult
from .trials import Plant, simulate

# the success rate a height bound must reach: the first (bound, rate) whose bound is at or
# above it; higher bounds are measured, with no target
TERRAIN_TARGETS = ((0.03, 0.95), (0.04, 0.80))
MIN_OBSTACLE_HEIGHT_M = 0.001               # TerrainConfig.obstacle_height_m's lower bound
RAISE_SLACK_S = 1.0                         # the box rises within this of its time_s (a
#                                             right swing starts every 0.4 s)


@dataclass(frozen=True)
class TerrainSweepConfig:
    height_bounds_m: tuple[float, ...] = (0.01, 0.02, 0.03, 0.04, 0.05)
    seeds: int = 20
    duration_s: float = 20.0        # walking required after the box rises [s]
    raise_after_s: float = 6.0      # the box rises after this plus the drawn jitter [s]
    raise_jitter_s: float = 1.0     # raise time jitter, uniform in [0, this) [s]
    position_jitter_m: float = 0.03     # box centre jitter in x and y, uniform +- this [m]

    def cases(self) -> list[TerrainCase]:
        return [TerrainCase(b, s) for b in self.height_bounds_m for s in range(self.seeds)]


@dataclass(frozen=True)
class TerrainCase:
    height_bound_m: float
    seed: int


@dataclass(frozen=True)
class Obstacle:
    height_m: float
    x_m: float                      # box centre, world [m]
    y_m: float
    time_s: float                   # rises at the first right swing after this [s]


def draw_obstacle(config: TerrainSweepConfig, case: TerrainCase) -> Obstacle:
    """Height uniform in (0, bound] (at least 1 mm), centre jittered around TerrainConfig's
    nominal spot under the right foot, raise time jittered. The draws depend on the seed
    only, so a seed gives the same relative height and spot at every bound."""
    rng = np.random.default_rng(case.seed)
    u = rng.random()
    dx, dy = rng.uniform(-1.0, 1.0, 2) * config.position_jitter_m
    dt = rng.random() * config.raise_jitter_s
    nominal = TerrainConfig()
    return Obstacle(max(case.height_bound_m * (1.0 - u), MIN_OBSTACLE_HEIGHT_M),
                    nominal.obstacle_x_m + float(dx), nominal.obstacle_y_m + float(dy),
                    config.raise_after_s + float(dt))


@dataclass(frozen=True)
class TerrainTrial:
    case: TerrainCase
    obstacle: Obstacle
    raised_at_s: float | None
    fell: bool
    fall_time_s: float | None
    fault: str | None
    walked_s: float                 # on its feet after the box rose, up to duration_s [s]
    right_steps: int                # right touchdowns after the box rose
    steps_on_box: int               # of which with the foot up on the box
    success: bool
    cause: str = ''                 # why it failed (failure_cause), '' for a success


def run_terrain_trial(plant: Plant, config: TerrainSweepConfig,
                      case: TerrainCase) -> TerrainTrial:
    obstacle = draw_obstacle(config, case)
    scenario = build(ScenarioConfig, {
        'name': 'sweep_terrain', 'seed': case.seed,
        'duration_s': obstacle.time_s + RAISE_SLACK_S + config.duration_s,
        'terrain.enabled': True, 'terrain.time_s': obstacle.time_s,
        'terrain.obstacle_height_m': obstacle.height_m,
        'terrain.obstacle_x_m': obstacle.x_m, 'terrain.obstacle_y_m': obstacle.y_m})
    loop, result = simulate(plant, scenario)
    raised = loop.sim.terrain.raised_at_s
    end = result.fall_time_s if result.fall_time_s is not None else result.sim_time_s
    walked = min(end - raised, config.duration_s) if raised is not None else 0.0
    # a fall or fault ends the run, so walking the whole duration is the success criterion
    success = raised is not None and \
        walked >= config.duration_s - 0.5 * plant.sim.control_period_s
    return TerrainTrial(case, obstacle, raised, result.fell, result.fall_time_s,
                        result.fault, walked, *steps_on_box(result, raised, obstacle.height_m),
                        success, '' if success else failure_cause(result, raised))


def failure_cause(result: RunResult, raised_at_s: float | None) -> str:
    """A short label of why a trial ended early: the fault's kind (its text up to the first
    colon after the time: e.g. the controller's guard, an invalid estimate and its reason) or
    a fall, with how long after the rise."""
    if raised_at_s is None:
        return 'the box never rose'
    if result.fault is not None:
        text = result.fault.split(' s: ', 1)[-1]
        kind, _, detail = text.partition(': ')
        if kind.startswith('state estimate invalid') and detail:
            kind = f'estimate invalid ({detail.split(":")[0].split(" (")[0]})'
        else:
            kind = kind.split(' (')[0]
        return kind[:90]
    return 'fell' if result.fell else 'ended early'


def steps_on_box(result: RunResult, raised_at_s: float | None,
                 height_m: float) -> tuple[int, int]:
    """(right touchdowns after the box rose, those with the ankle at least half the box
    height above the last right touchdown before it: the foot stood on the box, not beside
    it or sunk into it)."""
    right = [td for td in result.touchdowns if td.side is Side.RIGHT]
    if raised_at_s is None:
        return 0, 0
    before = [td.position_world[2] for td in right if td.time_s < raised_at_s]
    after = [td.position_world[2] for td in right if td.time_s >= raised_at_s]
    if not before:
        return len(after), 0
    return len(after), sum(1 for z in after if z > before[-1] + 0.5 * height_m)


@dataclass(frozen=True)
class TerrainRate:
    height_bound_m: float
    trials: int
    successes: int
    rate: float
    target_met: bool | None         # rate >= target_rate (None: no target)
    box_step_fraction: float        # right touchdowns after the rise that were on the box
    causes: dict[str, int] = field(default_factory=dict)   # failure_cause -> trials
    target_rate: float | None = None    # this bound's target (TERRAIN_TARGETS), None: none


def target_rate(bound_m: float) -> float | None:
    """The success rate TERRAIN_TARGETS asks of obstacles up to ``bound_m``."""
    return next((rate for top, rate in TERRAIN_TARGETS if bound_m <= top + 1e-12), None)


def terrain_rates(trials: list[TerrainTrial]) -> list[TerrainRate]:
    """Success rate per height bound, in increasing bound."""
    out = []
    for bound in sorted({t.case.height_bound_m for t in trials}):
        picked = [t for t in trials if t.case.height_bound_m == bound]
        successes = sum(t.success for t in picked)
        rate = successes / len(picked)
        right_steps = sum(t.right_steps for t in picked)
        causes = Counter(t.cause for t in picked if not t.success)
        goal = target_rate(bound)
        out.append(TerrainRate(bound, len(picked), successes, rate,
                               None if goal is None else rate >= goal,
                               sum(t.steps_on_box for t in picked) / max(right_steps, 1),
                               dict(causes.most_common()), goal))
    return out
