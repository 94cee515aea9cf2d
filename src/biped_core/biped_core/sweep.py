"""Sweeps past the paper (issue 5): the push-recovery envelope and unknown-terrain success.

Push sweep. A case is (direction, swing phase, seed). The seed draws the sensor noise at the
paper's level (NoiseConfig, ``noise_scale`` times), so the envelope holds for noisy sensing.
One unperturbed reference run per seed gives the anchor: the left foot's first touchdown at
or after ``anchor_after_s`` (past the 5 s settling), and the right swing that follows it.
A trial replays that run (same seed: identical up to the push) with a push at

    t_push = t_anchor + phase * T_swing,    phase in [0, 1), rounded to the control tick,

and lasts until t_push + 5 s (report.RECOVERY_WINDOW_S) + ``margin_s``, or a fall. Only
the right swing is pushed: the gait is left-right symmetric, so a push at direction d during
the left swing is the mirror of one at -d during the right swing, and the directions cover
the whole circle.

Terrain sweep. A trial walks onto one box that only the simulator knows (TerrainConfig),
whose height, position and raise time are drawn from the seed; success is no fall (and no
controller fault) within ``duration_s`` after the box rises. Each trial also counts the right
touchdowns that stood on the box, so a box the foot never meets shows in the result.

Pure core: no ROS, no processes, no clock. The CLI (biped_cli.sweep_cmd) runs trials in
parallel by driving :class:`PushCaseRun` objects.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from .config import StackConfig
from .errors import BipedError
from .params import build
from .report import RECOVERY_WINDOW_S, push_recovered
from .runner import CoreLoop, RunResult
from .scenario import PushConfig, ScenarioConfig, TerrainConfig
from .side import Side

PAPER_PUSH_NS = PushConfig().impulse_Ns     # paper V.B: 2100 N x 0.002 s
PUSH_TARGET_NS = 2.0 * PAPER_PUSH_NS        # issue 5: twice the paper's push, every direction
TERRAIN_TARGET_RATE = 0.9                   # issue 5: >= 90 % success up to 3 cm
ANCHOR_SIDE = Side.LEFT                     # the anchor touchdown lands this foot
MIN_OBSTACLE_HEIGHT_M = 0.001               # TerrainConfig.obstacle_height_m's lower bound
RAISE_SLACK_S = 1.0                         # the box rises within this of its time_s (a
#                                             right swing starts every 0.4 s)


@dataclass(frozen=True)
class Plant:
    """What every trial simulates: the robot description and the stack configuration."""

    urdf_path: Path
    stack: StackConfig


def simulate(plant: Plant, scenario: ScenarioConfig) -> tuple[CoreLoop, RunResult]:
    """One run on a fresh CoreLoop (the loop too: the terrain schedule says when the box
    rose)."""
    loop = CoreLoop(plant.urdf_path, plant.stack, scenario)
    return loop, loop.run()


# --- bisection on the impulse ------------------------------------------------------------

@dataclass(frozen=True)
class BisectionConfig:
    max_impulse_Ns: float = 40.0    # upper bound of the search [N s]
    tolerance_Ns: float = 0.1       # bracket width at which the bisection stops [N s]
    checks: int = 2                 # spot checks below the result (monotonicity) [trials]


@dataclass(frozen=True)
class BisectionStep:
    impulse_Ns: float
    recovered: bool
    stage: str                      # 'upper', 'bisect' or 'check'


class ImpulseBisection:
    """Largest recovered impulse in [0, max] for one case, to ``tolerance_Ns``.

    Assumption: recovery is monotone in the impulse (recovered below a threshold, not above),
    and an impulse of 0 is recovered (the unperturbed gait). The upper bound is tried first
    (recovered there: the threshold is censored at the bound). The bisection then keeps
    ``low`` = largest recovered and ``high`` = smallest failed impulse, which alone can never
    reveal a non-monotone case, so ``checks`` more trials are spread evenly below the result.
    The threshold is the largest recovered impulse below every failed one: a failure found
    by a check lowers it (conservative), and :attr:`monotone` says whether that happened.
    """

    def __init__(self, config: BisectionConfig) -> None:
        self._config = config
        self._low = 0.0
        self._high = config.max_impulse_Ns
        self._checks: list[float] | None = None     # set when the bracketing is over
        self.steps: list[BisectionStep] = []

    @property
    def stage(self) -> str:
        if self._checks is not None:
            return 'check'
        return 'bisect' if self.steps else 'upper'

    def next_impulse(self) -> float | None:
        """The impulse to try next [N s], or None when the search is over."""
        if self._checks is None:
            if not self.steps:
                return self._high
            if self._high - self._low > self._config.tolerance_Ns:
                return 0.5 * (self._low + self._high)
            n = self._config.checks if self._low > 0.0 else 0
            self._checks = [self._low * (i + 1) / (n + 1) for i in range(n)]
        return self._checks[0] if self._checks else None

    def record(self, impulse_Ns: float, recovered: bool) -> None:
        """The outcome of the trial at :meth:`next_impulse`."""
        self.steps.append(BisectionStep(impulse_Ns, recovered, self.stage))
        if self._checks is not None:
            self._checks.pop(0)
        elif recovered:
            self._low = impulse_Ns
        else:
            self._high = impulse_Ns

    def trials_left(self) -> int:
        """At most this many more trials (for a progress bar)."""
        if self._checks is not None:
            return len(self._checks)
        width = self._high - self._low
        halvings = math.ceil(math.log2(width / self._config.tolerance_Ns)) \
            if width > self._config.tolerance_Ns else 0
        return (0 if self.steps else 1) + halvings + self._config.checks

    @property
    def threshold_Ns(self) -> float:
        lowest_failure = min((s.impulse_Ns for s in self.steps if not s.recovered),
                             default=math.inf)
        return max((s.impulse_Ns for s in self.steps
                    if s.recovered and s.impulse_Ns < lowest_failure), default=0.0)

    @property
    def monotone(self) -> bool:
        """No failure seen below a recovered impulse."""
        highest_recovered = max((s.impulse_Ns for s in self.steps if s.recovered),
                                default=0.0)
        return all(s.impulse_Ns > highest_recovered for s in self.steps if not s.recovered)

    @property
    def at_upper_bound(self) -> bool:
        return self.threshold_Ns >= self._config.max_impulse_Ns


def bisect(recovers: Callable[[float], bool], config: BisectionConfig) -> ImpulseBisection:
    """Run the whole search serially against ``recovers(impulse [N s]) -> bool``."""
    search = ImpulseBisection(config)
    while (impulse := search.next_impulse()) is not None:
        search.record(impulse, recovers(impulse))
    return search


# --- push trials -------------------------------------------------------------------------

@dataclass(frozen=True)
class PushSweepConfig:
    directions: int = 8             # evenly spaced from 0 deg (+x forward), 90 = +y left
    phases: int = 4                 # evenly spaced in [0, 1) of the right swing
    seeds: int = 2                  # sensor-noise realisations 0 .. seeds - 1
    noise_scale: float = 1.0        # NoiseConfig.scale; 0 = no noise (seeds then coincide)
    bisection: BisectionConfig = field(default_factory=BisectionConfig)
    anchor_after_s: float = 6.0     # anchor touchdown at or after this time [s]
    margin_s: float = 0.2           # a trial runs this long past the recovery window [s]
    push_duration_s: float = PushConfig().duration_s     # paper V.B: 0.002 s

    def cases(self) -> list[PushCase]:
        return [PushCase(360.0 * d / self.directions, p / self.phases, s)
                for d in range(self.directions) for p in range(self.phases)
                for s in range(self.seeds)]


@dataclass(frozen=True)
class PushCase:
    direction_deg: float
    phase: float                    # fraction of the right swing at the push, [0, 1)
    seed: int


@dataclass(frozen=True)
class PushReference:
    """The unperturbed run of one seed: where the pushed swing is."""

    seed: int
    anchor_touchdown_s: float       # the left foot lands: the right swing starts [s]
    swing_duration_s: float         # that right swing's duration [s]
    control_period_s: float


@dataclass(frozen=True)
class PushTrial:
    impulse_Ns: float
    push_time_s: float
    recovered: bool                 # report.push_recovered (a fault counts as not)
    fell: bool
    fall_time_s: float | None
    fault: str | None
    stage: str = ''                 # the bisection stage that asked for it


def _push_scenario(config: PushSweepConfig, seed: int, duration_s: float,
                   push: dict[str, float | bool]) -> ScenarioConfig:
    return build(ScenarioConfig, {
        'name': 'sweep_push', 'seed': seed, 'duration_s': duration_s,
        'noise.enabled': config.noise_scale > 0.0, 'noise.scale': config.noise_scale,
        **{f'push.{k}': v for k, v in push.items()}})


def push_reference(plant: Plant, config: PushSweepConfig, seed: int) -> PushReference:
    """Anchor touchdown and swing duration of ``seed``'s unperturbed run."""
    duration = config.anchor_after_s + 1.0
    _, result = simulate(plant, _push_scenario(config, seed, duration, {'enabled': False}))
    tds = result.touchdowns
    for td, following in zip(tds, tds[1:]):
        if td.time_s >= config.anchor_after_s and td.side is ANCHOR_SIDE:
            return PushReference(seed, td.time_s, following.time_s - td.time_s,
                                 plant.stack.sim.control_period_s)
    raise BipedError(f'the reference run of seed {seed} has no {ANCHOR_SIDE.value} touchdown '
                     f'followed by another in [{config.anchor_after_s}, {duration}] s (fell: '
                     f'{result.fell}, fault: {result.fault}); lower noise_scale')


def push_time_s(reference: PushReference, phase: float) -> float:
    """t_anchor + phase T_swing on the control tick grid [s]."""
    tick = round((reference.anchor_touchdown_s + phase * reference.swing_duration_s)
                 / reference.control_period_s)
    return tick * reference.control_period_s


def push_scenario(config: PushSweepConfig, case: PushCase, reference: PushReference,
                  impulse_Ns: float) -> ScenarioConfig:
    """The trial: ``case.seed``'s reference run with the push, to the recovery window's
    end plus ``margin_s``."""
    t_push = push_time_s(reference, case.phase)
    return _push_scenario(config, case.seed, t_push + RECOVERY_WINDOW_S + config.margin_s,
                          {'enabled': True, 'time_s': t_push, 'impulse_Ns': impulse_Ns,
                           'duration_s': config.push_duration_s,
                           'direction_deg': case.direction_deg})


def run_push_trial(plant: Plant, config: PushSweepConfig, case: PushCase,
                   reference: PushReference, impulse_Ns: float) -> PushTrial:
    t_push = push_time_s(reference, case.phase)
    _, result = simulate(plant, push_scenario(config, case, reference, impulse_Ns))
    recovered = result.fault is None and bool(push_recovered(result, t_push))
    return PushTrial(impulse_Ns, t_push, recovered, result.fell, result.fall_time_s,
                     result.fault)


@dataclass(frozen=True)
class PushCaseResult:
    case: PushCase
    push_time_s: float
    threshold_Ns: float             # largest recovered impulse below every failure
    at_upper_bound: bool            # recovered at max_impulse_Ns: a censored threshold
    monotone: bool
    trials: tuple[PushTrial, ...]   # every step, in order


class PushCaseRun:
    """The bisection of one case, driven by whoever runs its trials (serially or not)."""

    def __init__(self, case: PushCase, reference: PushReference,
                 config: PushSweepConfig) -> None:
        self.case = case
        self.reference = reference
        self._search = ImpulseBisection(config.bisection)
        self._trials: list[PushTrial] = []

    def next_impulse(self) -> float | None:
        return self._search.next_impulse()

    def trials_left(self) -> int:
        return self._search.trials_left()

    def record(self, trial: PushTrial) -> None:
        stage = self._search.stage
        self._search.record(trial.impulse_Ns, trial.recovered)
        self._trials.append(dataclasses.replace(trial, stage=stage))

    def result(self) -> PushCaseResult:
        s = self._search
        return PushCaseResult(self.case, push_time_s(self.reference, self.case.phase),
                              s.threshold_Ns, s.at_upper_bound, s.monotone,
                              tuple(self._trials))


def run_push_case(plant: Plant, config: PushSweepConfig, case: PushCase,
                  reference: PushReference) -> PushCaseResult:
    run = PushCaseRun(case, reference, config)
    while (impulse := run.next_impulse()) is not None:
        run.record(run_push_trial(plant, config, case, reference, impulse))
    return run.result()


@dataclass(frozen=True)
class DirectionEnvelope:
    direction_deg: float
    robust_threshold_Ns: float      # min over phases and seeds of the case thresholds
    worst_phase: float
    worst_seed: int
    target_met: bool                # robust threshold >= PUSH_TARGET_NS
    censored: bool                  # every case recovered at the upper bound
    monotone: bool                  # every case of the direction


def envelope(results: list[PushCaseResult]) -> list[DirectionEnvelope]:
    """The robust threshold per direction, in increasing direction."""
    out = []
    for direction in sorted({r.case.direction_deg for r in results}):
        cases = [r for r in results if r.case.direction_deg == direction]
        worst = min(cases, key=lambda r: (r.threshold_Ns, r.case.phase, r.case.seed))
        out.append(DirectionEnvelope(
            direction, worst.threshold_Ns, worst.case.phase, worst.case.seed,
            worst.threshold_Ns >= PUSH_TARGET_NS, all(r.at_upper_bound for r in cases),
            all(r.monotone for r in cases)))
    return out


# --- terrain trials ----------------------------------------------------------------------

@dataclass(frozen=True)
class TerrainSweepConfig:
    height_bounds_m: tuple[float, ...] = (0.01, 0.02, 0.03)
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
    raised = loop.terrain.raised_at_s
    end = result.fall_time_s if result.fall_time_s is not None else result.sim_time_s
    walked = min(end - raised, config.duration_s) if raised is not None else 0.0
    # a fall or fault ends the run, so walking the whole duration is the success criterion
    success = raised is not None and \
        walked >= config.duration_s - 0.5 * plant.stack.sim.control_period_s
    return TerrainTrial(case, obstacle, raised, result.fell, result.fall_time_s,
                        result.fault, walked, *steps_on_box(result, raised, obstacle.height_m),
                        success)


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
    target_met: bool                # rate >= TERRAIN_TARGET_RATE
    box_step_fraction: float        # right touchdowns after the rise that were on the box


def terrain_rates(trials: list[TerrainTrial]) -> list[TerrainRate]:
    """Success rate per height bound, in increasing bound."""
    out = []
    for bound in sorted({t.case.height_bound_m for t in trials}):
        picked = [t for t in trials if t.case.height_bound_m == bound]
        successes = sum(t.success for t in picked)
        rate = successes / len(picked)
        right_steps = sum(t.right_steps for t in picked)
        out.append(TerrainRate(bound, len(picked), successes, rate, rate >= TERRAIN_TARGET_RATE,
                               sum(t.steps_on_box for t in picked) / max(right_steps, 1)))
    return out
