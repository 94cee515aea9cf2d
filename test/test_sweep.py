"""The sweeps: the impulse bisection, the push timing, terrain determinism and the
``biped sweep`` command line."""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from biped_cli.main import main
from biped_sim.trace import RunResult, Touchdown, Trace
from biped_sim.scenario import ScenarioConfig
from biped_core.side import Side
from biped_sim.sweeps.bisection import BisectionConfig, ImpulseBisection, bisect
from biped_sim.sweeps.push import (PUSH_TARGET_NS, PushCase, PushCaseResult, PushReference,
                                   PushSweepConfig, envelope, push_reference, push_scenario,
                                   push_time_s)
from biped_sim.sweeps.terrain import (Obstacle, TerrainCase, TerrainSweepConfig, TerrainTrial,
                                      draw_obstacle, failure_cause, run_terrain_trial,
                                      steps_on_box, terrain_rates)
from biped_sim.sweeps.trials import Plant, simulate

BISECTION = BisectionConfig(max_impulse_Ns=40.0, tolerance_Ns=0.1, checks=2)
HALVINGS = 9                                  # ceil(log2(40 / 0.1))


@pytest.fixture(scope='module')
def plant(urdf_path, stack_config) -> Plant:
    return Plant(urdf_path, stack_config.sim, stack_config.walking)


def test_bisection_finds_a_monotone_threshold_to_the_tolerance():
    true_threshold = 13.37
    search = bisect(lambda impulse: impulse <= true_threshold, BISECTION)
    assert true_threshold - BISECTION.tolerance_Ns <= search.threshold_Ns <= true_threshold
    assert search.monotone and not search.at_upper_bound
    assert [s.stage for s in search.steps] == ['upper'] + ['bisect'] * HALVINGS + ['check'] * 2
    checks = [s.impulse_Ns for s in search.steps[-2:]]
    assert checks == pytest.approx([search.threshold_Ns / 3, 2 * search.threshold_Ns / 3])


def test_trials_left_counts_the_trials_of_a_full_search():
    search = bisect(lambda impulse: impulse <= 5.0, BISECTION)
    assert ImpulseBisection(BISECTION).trials_left() == len(search.steps) == \
        1 + HALVINGS + BISECTION.checks
    assert search.trials_left() == 0 and search.next_impulse() is None


def test_recovering_at_the_upper_bound_is_a_censored_threshold():
    search = bisect(lambda impulse: True, BISECTION)
    assert search.threshold_Ns == BISECTION.max_impulse_Ns and search.at_upper_bound
    assert [s.stage for s in search.steps] == ['upper', 'check', 'check']


def test_failing_at_the_smallest_impulse_gives_a_zero_threshold():
    search = bisect(lambda impulse: False, BISECTION)
    assert search.threshold_Ns == 0.0 and search.monotone
    assert len(search.steps) == 1 + HALVINGS                  # no checks below zero
    assert min(s.impulse_Ns for s in search.steps) <= BISECTION.tolerance_Ns


def test_a_failure_below_the_bisection_result_lowers_the_threshold():
    """Non-monotone recovery (a failure pocket around 10 N s): the bisection alone finds
    about 20 N s; the check at 10 N s fails, so the threshold drops to the check at 5."""
    config = dataclasses.replace(BISECTION, checks=3)
    search = bisect(lambda impulse: impulse <= 20.0 and not 9.0 < impulse < 11.0, config)
    assert not search.monotone
    assert [s.impulse_Ns for s in search.steps[-3:]] == [5.0, 10.0, 15.0]     # 20 x k / 4
    assert search.threshold_Ns == 5.0


def test_the_bar_is_decided_by_a_trial_at_it_not_by_the_tolerance():
    """A true threshold just above the bar (8.5 N s for a bar of 8.4, tolerance 0.5 N s):
    the bisection alone stops at 8.25 N s, under the bar; with the bar as target it is
    tried right after the upper bound, recovers, and the threshold is at least the bar."""
    plain = BisectionConfig(max_impulse_Ns=12.0, tolerance_Ns=0.5, checks=0)
    recovers = lambda impulse: impulse <= 8.5                          # noqa: E731
    assert bisect(recovers, plain).threshold_Ns == 8.25
    aimed = dataclasses.replace(plain, target_Ns=8.4)
    search = bisect(recovers, aimed)
    assert search.threshold_Ns >= 8.4 and search.monotone
    assert [s.stage for s in search.steps][:2] == ['upper', 'target']
    assert search.steps[1].impulse_Ns == 8.4 and search.steps[1].recovered
    assert ImpulseBisection(aimed).trials_left() >= len(search.steps)
    failing = bisect(lambda impulse: impulse <= 8.0, aimed)           # under the bar
    assert failing.threshold_Ns < 8.4 and failing.steps[1].stage == 'target'
    assert [s.stage for s in bisect(lambda impulse: True, aimed).steps] == ['upper']


def _case_result(direction: float, phase: float, seed: int, threshold: float) -> PushCaseResult:
    return PushCaseResult(PushCase(direction, phase, seed), 6.0, threshold, False, True, ())


def test_the_robust_threshold_is_the_minimum_over_phases_and_seeds():
    results = [_case_result(0.0, 0.0, 0, 12.0), _case_result(0.0, 0.5, 1, 9.0),
               _case_result(0.0, 0.5, 0, 10.0), _case_result(90.0, 0.0, 0, 3.0)]
    forward, left = envelope(results)
    assert (forward.direction_deg, forward.robust_threshold_Ns) == (0.0, 9.0)
    assert (forward.worst_phase, forward.worst_seed) == (0.5, 1)
    assert forward.target_met == (9.0 >= PUSH_TARGET_NS) and not left.target_met


@pytest.mark.parametrize('swing', ['right', 'left'])
def test_the_push_lands_at_the_requested_phase_of_either_swing(plant, swing):
    config = PushSweepConfig(anchor_after_s=2.0)
    reference = push_reference(plant, config, seed=0, swing=swing)
    case = PushCase(direction_deg=90.0, phase=0.5, seed=0, swing=swing)
    t_push = push_time_s(reference, case.phase)
    scenario = push_scenario(config, case, reference, impulse_Ns=5.0)
    _, result = simulate(plant, dataclasses.replace(scenario, duration_s=t_push + 0.05))
    arrays = result.trace.arrays()
    # the trace's CoM velocity at time t is the state at t: the push during the tick
    # [t_push, t_push + T) shows first at t_push + T
    jump = np.abs(np.diff(arrays['com_velocity_world'][:, 1]))
    t_jump = arrays['time_s'][1:][jump > 0.05]
    assert t_jump[0] == pytest.approx(t_push + reference.control_period_s, abs=1e-9)
    assert (t_push - reference.anchor_touchdown_s) / reference.swing_duration_s == \
        pytest.approx(0.5, abs=reference.control_period_s / reference.swing_duration_s)
    last = [td for td in result.touchdowns if td.time_s <= t_push][-1]
    assert last.side is Side(swing).other and last.time_s == reference.anchor_touchdown_s


def test_a_terrain_trial_is_deterministic_for_a_seed(plant):
    config = TerrainSweepConfig(duration_s=0.3, raise_after_s=1.5, raise_jitter_s=0.2)
    case = TerrainCase(height_bound_m=0.02, seed=3)
    first, again = run_terrain_trial(plant, config, case), run_terrain_trial(plant, config, case)
    assert first == again and first.raised_at_s is not None
    assert 0.0 < first.obstacle.height_m <= 0.02
    other = draw_obstacle(config, TerrainCase(0.02, 4))
    assert other != first.obstacle
    lower = draw_obstacle(config, TerrainCase(0.01, 3))          # same seed: same draws
    assert lower.height_m == pytest.approx(first.obstacle.height_m / 2)
    assert (lower.x_m, lower.y_m, lower.time_s) == \
        (first.obstacle.x_m, first.obstacle.y_m, first.obstacle.time_s)


def test_only_touchdowns_up_on_the_box_count_as_steps_on_it():
    def right(time_s: float, z: float) -> Touchdown:
        return Touchdown(time_s, Side.RIGHT, 0.2, np.array([0.06, -0.07, z]))
    touchdowns = [right(5.6, 0.046), right(6.0, 0.046),                 # before the box
                  Touchdown(6.2, Side.LEFT, 0.2, np.array([0.06, 0.07, 0.046])),
                  right(6.4, 0.047), right(6.8, 0.066), right(7.2, 0.065)]
    result = RunResult(ScenarioConfig(), 8.0, False, None, touchdowns, [], Trace(0))
    assert steps_on_box(result, raised_at_s=6.1, height_m=0.02) == (3, 2)
    assert steps_on_box(result, raised_at_s=None, height_m=0.02) == (0, 0)


def test_a_tiny_push_sweep_runs_end_to_end_through_the_cli(tmp_path: Path):
    out = tmp_path / 'sweep'
    proc = subprocess.run(
        [sys.executable, '-m', 'biped_cli.main', 'sweep', 'push', '--directions', '1',
         '--phases', '1', '--seeds', '1', '--max-impulse', '20', '--tolerance', '10',
         '--checks', '0', '--swings', 'right', '--jobs', '1', '--out', str(out),
         '--set', 'safety.max_friction_ratio=0.7'],
        capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / 'sweep_push.json').read_text())
    assert report['target_Ns'] == 8.4 and report['paper_push_Ns'] == 4.2
    (case,) = report['cases']
    stages = [t['stage'] for t in case['trials']]
    assert stages[0] == 'upper' and len(stages) <= 3       # upper, the target, one halving
    assert stages[1:2] in ([], ['target'])
    assert '--set safety.max_friction_ratio=0.7' in report['command']
    (direction,) = report['directions']
    assert direction['robust_threshold_Ns'] == case['threshold_Ns']
    assert direction['target_met'] == (case['threshold_Ns'] >= 8.4)
    assert report['machine']['cpu_count'] >= 1 and report['command'].startswith('biped sweep')
    assert (out / 'push_envelope.png').stat().st_size > 1000
    assert 'robust threshold' in proc.stdout and 'trial' in proc.stderr


def test_the_sweep_pushes_both_swings_at_six_phases_and_can_walk_while_pushed():
    config = PushSweepConfig(directions=2, seeds=1, command_vx_mps=0.3)
    cases = config.cases()
    assert len(cases) == 2 * 2 * 6
    assert {c.swing for c in cases} == {'right', 'left'}
    assert sorted({c.phase for c in cases}) == pytest.approx([k / 6 for k in range(6)])
    reference = PushReference(0, 6.0, 0.2, 0.001, 'left')
    scenario = push_scenario(config, cases[0], reference, impulse_Ns=8.4)
    assert (scenario.command.vx_mps, scenario.command.start_time_s) == (0.3, 0.5)
    still = push_scenario(PushSweepConfig(), cases[0], reference, impulse_Ns=8.4)
    assert still.command.vx_mps == 0.0


@pytest.mark.parametrize('argv, named', [
    (['push', '--tolerance', '0'], '--tolerance'),
    (['push', '--tolerance', '50'], '--tolerance'),
    (['push', '--directions', '0'], '--directions'),
    (['push', '--max-impulse', '500'], '--max-impulse'),
    (['push', '--jobs', '0'], '--jobs'),
    (['push', '--vx', '0.9'], '--vx'),
    (['terrain', '--heights', '0.01', '0.5'], '--heights'),
    (['terrain', '--seeds', '0'], '--seeds'),
    (['terrain', '--duration', '-1'], '--duration'),
    (['margins', '--duration', '-1'], '--duration'),
    (['margins', '--duration', '10', '--push-time', '12'], '--push-time'),
    (['push', '--set', 'duration_s=3'], 'not scenario keys: duration_s'),
    (['terrain', '--set', 'safety.max_friction_ratio=99'], 'max_friction_ratio'),
    (['push', '--set', 'no.such_key=1'], "unknown key 'no.such_key'"),
])
def test_bad_arguments_exit_2_naming_the_argument(argv, named, tmp_path, capsys):
    assert main(['sweep', *argv, '--out', str(tmp_path / 'out')]) == 2
    err = capsys.readouterr().err
    assert 'biped sweep: error' in err and named in err
    assert not (tmp_path / 'out').exists()


def test_a_malformed_number_exits_2_naming_the_argument(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(['sweep', 'push', '--max-impulse', 'lots'])
    assert exit_info.value.code == 2 and '--max-impulse' in capsys.readouterr().err


def test_a_margins_sweep_runs_end_to_end_through_the_cli(tmp_path: Path):
    """Two families, short walks: the JSON has every case with its outcome, the table and
    the figure are written, the bar of finished trials is shown."""
    out = tmp_path / 'margins'
    proc = subprocess.run(
        [sys.executable, '-m', 'biped_cli.main', 'sweep', 'margins', '--duration', '3',
         '--push-time', '1.5', '--only', 'nominal', 'delay', '--jobs', '1', '--out', str(out)],
        capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / 'sweep_margins.json').read_text())
    labels = [t['case']['label'] for t in report['trials']]
    assert labels == ['nominal', 'delay 2 + 5 ms', 'delay 5 + 10 ms']
    nominal = report['trials'][0]
    assert nominal['walked'] and nominal['walked_s'] == 3.0 and nominal['fault'] is None
    assert report['trials'][2]['case']['goal'] and not report['trials'][1]['case']['goal']
    assert report['command'].startswith('biped sweep margins --duration 3.0')
    assert (out / 'margins.png').stat().st_size > 1000
    assert '| nominal | bar | walk + push |' in proc.stdout and 'trial' in proc.stderr
    assert '| delay 2 + 5 ms | bar | walk |' in proc.stdout


def test_margin_cases_cover_the_bars_and_goals():
    from biped_sim.sweeps.margins import default_cases
    cases = {c.label: c for c in default_cases()}
    assert {'mass x0.9', 'mass x1.1', 'torso CoM x +1 cm', 'friction x0.6', 'friction x1.2',
            'delay 2 + 5 ms'} <= {k for k, c in cases.items() if not c.goal}
    assert {'mass x0.8', 'mass x1.2', 'torso CoM y +2 cm', 'friction x0.4', 'friction x1.5',
            'delay 5 + 10 ms'} <= {k for k, c in cases.items() if c.goal}
    delay = cases['delay 2 + 5 ms']
    assert delay.overrides == {'delay.actuation_ms': 2.0, 'delay.sensing_ms': 5.0}
    assert not delay.push_required and cases['mass x1.1'].push_required


@pytest.mark.parametrize('fault, fell, cause', [
    ('t = 12.748 s: no torque within the effort limits keeps the stance foot pushing: normal '
     'force -93.3 N < 30.0 N', False,
     'no torque within the effort limits keeps the stance foot pushing'),
    ('t = 9.9 s: state estimate invalid: estimate diverging: the right foot slipped 2 times',
     False, 'estimate invalid (estimate diverging)'),
    ('t = 9.9 s: state estimate invalid: foot_contact/left.force reads 5546, beyond the sensor '
     'range 5000', False, 'estimate invalid (foot_contact/left.force reads 5546, beyond the '
     'sensor range 5000)'),
    (None, True, 'fell'),
])
def test_a_failed_terrain_trial_names_its_cause(fault, fell, cause):
    result = RunResult(ScenarioConfig(), 8.0, fell, 8.0 if fell else None, [], [], Trace(0),
                       fault)
    assert failure_cause(result, raised_at_s=6.0) == cause
    assert failure_cause(result, raised_at_s=None) == 'the box never rose'


def test_terrain_rates_count_causes_and_set_the_targets_per_bound():
    def trial(bound: float, seed: int, cause: str) -> TerrainTrial:
        return TerrainTrial(TerrainCase(bound, seed), Obstacle(bound, 0.06, -0.09, 6.0), 6.1,
                            bool(cause), None, None, 20.0, 10, 5, not cause, cause)
    rates = terrain_rates([trial(0.03, 0, ''), trial(0.03, 1, 'fell'),
                           *[trial(0.04, s, '') for s in range(4)], trial(0.04, 4, 'fell'),
                           trial(0.05, 0, 'fell'), trial(0.05, 1, 'fell'),
                           trial(0.05, 2, 'estimate invalid (x)')])
    three, four, five = rates
    assert three.target_met is False and three.causes == {'fell': 1}
    assert three.target_rate == 0.95 and four.target_rate == 0.8
    assert four.rate == 0.8 and four.target_met is True
    assert five.target_met is None and five.causes == {'fell': 2, 'estimate invalid (x)': 1}


def test_a_sweep_runs_on_the_robot_it_is_given(tmp_path: Path):
    """--robot: every trial simulates that robot with its stack (biped_cli.robots)."""
    out = tmp_path / 'sweep'
    proc = subprocess.run(
        [sys.executable, '-m', 'biped_cli.main', 'sweep', 'push', '--robot', 'bolt',
         '--directions', '1', '--phases', '1', '--seeds', '1', '--max-impulse', '3.0',
         '--tolerance', '1.0', '--checks', '0', '--swings', 'right', '--jobs', '1',
         '--out', str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / 'sweep_push.json').read_text())
    assert '--robot bolt' in report['command']
    (case,) = report['cases']
    # Bolt's threshold: the paper robot recovers 3 N s (its threshold is above 8 N s)
    assert 0.0 <= case['threshold_Ns'] < 3.0 and case['trials'][0]['stage'] == 'upper'
