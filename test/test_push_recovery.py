"""What "recovered" means (biped_sim.report.push_recovered), and a regression gate on the push
envelope: twice the paper's push in four directions at two phases of a swing, on the
estimate with the paper's sensor noise, as ``biped sweep push`` runs its trials."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from biped_sim.report import RECOVERY_WINDOW_S, push_recovered
from biped_sim.sweeps.push import (PUSH_TARGET_NS, PushCase, PushSweepConfig, _push_scenario,
                                   push_reference, run_push_trial)
from biped_sim.sweeps.trials import Plant, simulate
from biped_sim.trace import RunResult, Trace


@pytest.fixture(scope='module')
def plant(urdf_path, stack_config) -> Plant:
    return Plant(urdf_path, stack_config.sim, stack_config.walking,
                 stack_config.estimator_in_loop)


@pytest.mark.parametrize('vx_mps, seed', [(0.0, 1), (0.3, 0)])
def test_an_unpushed_walk_counts_as_recovered_whenever_the_push_would_have_been(
        plant, vx_mps, seed):
    """The test of recovery must not fail a robot that was never pushed: the gait's own
    stride-to-stride spread (sensor noise, the estimate) stays inside it. Extremes +- 0.02 m/s,
    the earlier definition, failed 20 % of these windows for standing seed 1."""
    config = PushSweepConfig(command_vx_mps=vx_mps)
    push_times = np.arange(6.0, 8.0, 0.1)
    _, result = simulate(plant, _push_scenario(config, seed, push_times[-1] + RECOVERY_WINDOW_S,
                                               {'enabled': False}))
    assert not result.fell and result.fault is None
    verdicts = [push_recovered(result, float(t)) for t in push_times]
    assert verdicts == [True] * len(push_times)


def test_a_drift_or_a_larger_sway_after_the_push_is_not_a_recovery(plant):
    """The same unpushed run, its velocity edited after the push time: a 0.06 m/s drift (away
    from the gait before the push), or the sideways sway doubled, each fails the test."""
    config = PushSweepConfig()
    _, result = simulate(plant, _push_scenario(config, 0, 6.0 + RECOVERY_WINDOW_S,
                                               {'enabled': False}))
    t_push = 6.0
    assert push_recovered(result, t_push) is True
    truth = {name: array.copy() for name, array in result.trace.arrays().items()
             if name in Trace.TRUTH}
    after = truth['time_s'] >= t_push

    def edited(velocity: np.ndarray) -> RunResult:
        trace = Trace(len(truth['time_s']))
        trace.extend_truth({**truth, 'com_velocity_world': velocity})
        return dataclasses.replace(result, trace=trace)

    drift = truth['com_velocity_world'].copy()
    t = truth['time_s']       # the drift away from the gait before the push (its windows)
    last_second = (t >= t_push + RECOVERY_WINDOW_S - 1.0) & (t < t_push + RECOVERY_WINDOW_S)
    away = np.sign(drift[last_second, 0].mean() - drift[(t >= t_push - 2.0) & (t < t_push), 0]
                   .mean()) or 1.0
    drift[after, 0] += away * 0.06
    assert push_recovered(edited(drift), t_push) is False
    sway = truth['com_velocity_world'].copy()
    mean_y = sway[after, 1].mean()
    sway[after, 1] = mean_y + 2.0 * (sway[after, 1] - mean_y)
    assert push_recovered(edited(sway), t_push) is False
    assert push_recovered(edited(truth['com_velocity_world']), t_push) is True


PUSH_GATE = [PushCase(direction, phase, seed=0, swing='right')
             for direction in (0.0, 90.0, 180.0, 270.0) for phase in (0.0, 0.5)]


@pytest.fixture(scope='module')
def reference(plant):
    return push_reference(plant, PushSweepConfig(), seed=0, swing='right')


@pytest.mark.parametrize('case', PUSH_GATE,
                         ids=[f'{c.direction_deg:.0f}deg-phase{c.phase}' for c in PUSH_GATE])
def test_twice_the_paper_push_is_recovered(plant, reference, case):
    trial = run_push_trial(plant, PushSweepConfig(), case, reference, PUSH_TARGET_NS)
    assert PUSH_TARGET_NS == pytest.approx(8.4)
    assert not trial.fell and trial.fault is None
    assert trial.recovered


def test_the_friction_guard_keeps_a_forward_push_while_walking_from_ending_in_a_fault(
        urdf_path):
    """Walking at 0.3 m/s, 8.4 N s forward at two thirds of a right swing: the posture and
    swing tasks then ask the stance foot for several times mu F_z sideways. Without the
    friction guard the foot slides and the unilateral guard finds no torque that keeps it
    pushing (a fault); with it the push is recovered (docs/wbos.md, "Guards beyond the
    paper"; one of the three such cases of `bench/band_levers.py`'s no_friction_guard)."""
    from biped_cli.stack import load_stack_config
    from biped_core.resources import default_config
    config = PushSweepConfig(command_vx_mps=0.3)
    case = PushCase(0.0, 4 / 6, seed=0, swing='right')
    outcomes = []
    for mu in (10.0, None):                      # 10: no cone binds; None: the default 0.7
        stack = load_stack_config(default_config(), {} if mu is None else
                                  {'safety.max_friction_ratio': mu})
        plant = Plant(urdf_path, stack.sim, stack.walking, stack.estimator_in_loop)
        reference = push_reference(plant, config, seed=0, swing='right')
        trial = run_push_trial(plant, config, case, reference, PUSH_TARGET_NS)
        outcomes.append((trial.recovered, trial.fault or ''))
    (free_recovered, free_fault), (guarded_recovered, guarded_fault) = outcomes
    assert not free_recovered and 'keeps the stance foot pushing' in free_fault
    assert guarded_recovered and guarded_fault == ''
