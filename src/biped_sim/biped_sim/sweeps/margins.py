"""Sim-to-real margins sweep: each error alone, at a list of magnitudes, on the estimate.

A trial walks ``duration_s`` of the flat ground with the paper's lateral push (4.2 N s,
+y, at ``push_time_s``) while one thing is wrong: the controller's model (every link mass,
the torso CoM), the world (the friction coefficient), or the timing (actuation and sensing
delays). It reports whether the robot walked the whole time, the CoM height band and
whether the push was recovered (biped_sim.report.push_recovered). The nominal case (nothing
wrong) is the reference row.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from biped_core.params import build

from ..report import push_recovered, summarize
from ..scenario import ScenarioConfig
from .trials import Plant, simulate

PAPER_PUSH_NS = 4.2


@dataclass(frozen=True)
class MarginCase:
    family: str                          # 'nominal', 'mass', 'com', 'friction', 'delay'
    label: str                           # e.g. 'mass x1.1'
    overrides: dict[str, Any] = field(default_factory=dict)   # scenario keys
    magnitude: float = 0.0               # the number the figure's x axis shows
    goal: bool = False                   # a goal magnitude (past the bar's)
    push_required: bool = True           # the target: walk and recover the push, or walk

    def met(self, trial: 'MarginTrial') -> bool:
        return trial.walked and (bool(trial.push_recovered) or not self.push_required)


def default_cases() -> list[MarginCase]:
    """The bars and goals of the margins: masses +-10 % (+-20 %), torso CoM 1 cm (2 cm)
    forward and sideways, friction 0.6-1.2 (0.4-1.5) of nominal: each walks and recovers
    the push; delays 2 + 5 ms (5 + 10 ms): each walks without a fall."""
    cases = [MarginCase('nominal', 'nominal')]
    cases += [MarginCase('mass', f'mass x{s:g}', {'model_error.mass_scale': s}, s,
                         abs(s - 1.0) > 0.15) for s in (0.8, 0.9, 1.1, 1.2)]
    cases += [MarginCase('com', f'torso CoM {axis} +{cm:g} cm',
                         {'model_error.torso_com_offset_m':
                          [cm / 100, 0.0, 0.0] if axis == 'x' else [0.0, cm / 100, 0.0]},
                         cm, cm > 1.5) for axis in ('x', 'y') for cm in (1.0, 2.0)]
    cases += [MarginCase('friction', f'friction x{s:g}', {'friction_scale': s}, s,
                         s < 0.5 or s > 1.3) for s in (0.4, 0.6, 1.2, 1.5)]
    cases += [MarginCase('delay', f'delay {a:g} + {s:g} ms',
                         {'delay.actuation_ms': a, 'delay.sensing_ms': s}, a + s, a > 3,
                         push_required=False)           # the target: a 60 s walk, no fall
              for a, s in ((2.0, 5.0), (5.0, 10.0))]
    return cases


@dataclass(frozen=True)
class MarginsConfig:
    duration_s: float = 60.0
    push_time_s: float = 20.0
    push_Ns: float = PAPER_PUSH_NS
    seed: int = 0

    def scenario(self, case: MarginCase) -> ScenarioConfig:
        return build(ScenarioConfig, {
            'name': f'margins: {case.label}', 'duration_s': self.duration_s,
            'seed': self.seed, 'push.enabled': True, 'push.time_s': self.push_time_s,
            'push.impulse_Ns': self.push_Ns, 'push.direction_deg': 90.0, **case.overrides})


@dataclass(frozen=True)
class MarginTrial:
    case: MarginCase
    walked: bool                         # no fall, no fault, the whole duration
    walked_s: float
    fault: str | None
    com_band_m: float | None
    push_recovered: bool | None
    estimator_velocity_rms_mps: float | None


def run_margin_trial(plant: Plant, config: MarginsConfig, case: MarginCase) -> MarginTrial:
    _, result = simulate(plant, config.scenario(case))
    report = summarize(result)
    est = report.get('estimator') or {}
    velocity = (est.get('horizontal_velocity_error_mps') or {}).get('rms')
    walked = not result.fell and result.fault is None
    return MarginTrial(case, walked, result.fall_time_s if result.fell else result.sim_time_s,
                       result.fault, report['com_height_m']['band'],
                       push_recovered(result, config.push_time_s), velocity)
