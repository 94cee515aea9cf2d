"""What a run showed, said once (biped_cli.run.outcome): the exit code and the summary line come
from the driver's own result, and a fall, a missed clock or an incomplete bag is said."""
from __future__ import annotations

from pathlib import Path

import pytest

from biped_cli.run.outcome import (CLOCK_MISSED, FELL, RECORDING_INCOMPLETE, WALKED,
                                   driver_outcome, exit_code, summary_line)

GOLDEN = Path(__file__).resolve().parent / 'golden' / 'flat_2s'


def report(**fields) -> dict:
    base = {'scenario': 'flat', 'fell': False, 'fall_time_s': None, 'fault': None,
            'sim_time_s': 60.0, 'wall_time_s': 60.2, 'real_time_factor': 0.997, 'steps': 300,
            'swing_time_s': {'mean': 0.2}, 'com_height_m': {'band': 0.0013},
            'timing': {'kept_clock': True, 'missed_deadline_rate': 0.001,
                       'missed_limit': 0.01, 'command_latency_s': {'p99': 0.0006}},
            'recorder': {'complete': True, 'received': 600_000, 'lost': 0,
                         'missed_before_start': 0}}
    base.update(fields)
    return base


def test_a_walk_that_kept_its_clock_and_recorded_everything_exits_0_and_says_so():
    r = report()
    line = summary_line(r, Path('out/report.json'))
    assert exit_code(r) == WALKED
    assert 'no fall' in line and 'real time kept (0.10 % missed' in line
    assert 'bag complete (600000 messages)' in line and line.endswith('-> out/report.json')


def test_a_walk_too_short_for_its_statistics_says_so_instead_of_printing_none():
    r = report(sim_time_s=4.0, settle_time_s=5.0, swing_time_s={'mean': None},
               com_height_m={'band': None})
    line = summary_line(r, Path('r.json'))
    assert 'None' not in line and 'no swing or CoM statistics (they start at 5 s)' in line
    assert 'mean swing 0.2 s, CoM band 1.3 mm' in summary_line(report(), Path('r.json'))


def test_a_run_without_a_bag_says_its_steps_were_not_counted():
    r = report(steps=None, swing_time_s=None, recorder=None)
    line = summary_line(r, Path('r.json'))
    assert 'None' not in line and exit_code(r) == WALKED
    assert 'steps not counted (no bag, no planner statistics)' in line
    assert 'CoM band 1.3 mm' in line and 'swing' not in line


def test_a_run_without_a_bag_takes_its_steps_from_the_planners_count():
    from biped_cli.run.walk import planner_steps
    assert planner_steps({'foot_placement_planner': {'touchdowns': 81}}, 20.0) == {
        'steps': 81, 'strides': 40, 'cadence_steps_per_s': 4.05}
    assert planner_steps({'wbos_controller': {}}, 20.0) == {}


def test_a_fall_exits_1_whatever_else_went_wrong():
    r = report(fell=True, fall_time_s=3.343,
               timing={'kept_clock': False, 'missed_deadline_rate': 0.98, 'missed_limit': 0.01})
    assert exit_code(r) == FELL and 'FELL at 3.343 s' in summary_line(r, Path('r.json'))


def test_a_missed_clock_exits_4_naming_the_rate_and_the_limit():
    r = report(timing={'kept_clock': False, 'missed_deadline_rate': 0.983,
                       'missed_limit': 0.01, 'command_latency_s': {'p99': 0.00271}})
    line = summary_line(r, Path('r.json'))
    assert exit_code(r) == CLOCK_MISSED
    assert 'real time NOT kept: 98.3 % of deadlines missed (limit 1 %)' in line
    assert 'latency p99 2.71 ms' in line


def test_an_incomplete_bag_exits_3_and_counts_what_it_lost():
    r = report(recorder={'complete': False, 'received': 13_231, 'lost': 15_227,
                         'missed_before_start': 0})
    assert exit_code(r) == RECORDING_INCOMPLETE
    assert 'bag INCOMPLETE: 15227 messages lost' in summary_line(r, Path('r.json'))
    r['recorder']['lost_by_topic'] = {'/imu': 15_000, '/odom': 227}
    assert ('bag INCOMPLETE: 15227 messages lost (/imu 15000, /odom 227), 0 before it '
            'started') in summary_line(r, Path('r.json'))
    full = report(recorder=None, recording={'failed': True, 'cause': 'disk full'})
    assert exit_code(full) == RECORDING_INCOMPLETE
    assert 'the recording stopped (disk full)' in summary_line(full, Path('r.json'))


def test_lock_step_runs_and_runs_without_a_bag_say_nothing_of_a_clock_or_a_bag():
    r = report(timing={'kept_clock': None}, recorder=None)
    line = summary_line(r, Path('r.json'))
    assert exit_code(r) == WALKED and 'real time' not in line and 'bag' not in line


def test_the_bag_report_takes_the_drivers_outcome_over_what_the_bag_kept(tmp_path):
    """A lossy recording must not decide whether the robot fell: the driver's fields win."""
    pytest.importorskip('rclpy', reason='the bag report reads CDR with biped_ros')
    from biped_cli.report.report_cmd import write_bag_report
    driver = {'fell': True, 'fall_time_s': 1.5, 'sim_time_s': 1.5, 'steps': 7,
              'velocity': 'not an outcome field'}
    out = write_bag_report(GOLDEN, tmp_path, {'mode': 'dds'}, render_media=False,
                           figures=False, driver=driver_outcome(driver))
    assert out['fell'] is True and out['fall_time_s'] == 1.5 and out['sim_time_s'] == 1.5
    assert 'velocity' not in out
    plain = write_bag_report(GOLDEN, tmp_path / 'plain', {'mode': 'dds'}, render_media=False,
                             figures=False)
    assert plain['fell'] is False and plain['sim_time_s'] == pytest.approx(2.0, abs=0.01)
    # the steps are the planner's touchdowns: the bag's, never a driver's
    assert plain['steps'] is not None and out['steps'] == plain['steps']


def test_a_missed_clock_says_what_of_it_the_computers_stalls_were():
    r = report(timing={'kept_clock': False, 'missed_deadline_rate': 0.012,
                       'missed_limit': 0.01, 'missed_deadlines': 720,
                       'command_latency_s': {'p99': 0.0006},
                       'late': {'late_loops': 300, 'stalls': 9, 'stall_ticks_missed': 180,
                                'longest_ms': 101.0, 'steal_s': {'1': 0.31}}})
    line = summary_line(r, Path('r.json'))
    assert exit_code(r) == CLOCK_MISSED
    assert '9 stalls (longest 101 ms) missed 25 % of them, the VM\'s steal time 0.31 s' in line
