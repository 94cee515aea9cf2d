"""``biped walk``: report.json fields, ``--set`` overrides, clear errors on bad input."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REQUIRED = {'scenario', 'mode', 'seed', 'sim_time_s', 'wall_time_s', 'real_time_factor',
            'fell', 'fall_time_s', 'steps', 'swing_time_s', 'com_height_m', 'pushes', 'bag'}


def biped(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'biped_cli.main', *args],
                          capture_output=True, text=True, timeout=300)


def test_walk_writes_the_report_with_every_required_field(tmp_path: Path):
    out = tmp_path / 'run'
    proc = biped('walk', '--mode', 'core', '--scenario', 'flat', '--duration', '1.0',
                 '--out', str(out), '--set', 'swing.alpha_m=0.25', '--set', 'seed=4')
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / 'report.json').read_text())
    assert REQUIRED <= set(report)
    assert report['mode'] == 'core' and report['scenario'] == 'flat' and report['seed'] == 4
    assert report['sim_time_s'] == 1.0 or abs(report['sim_time_s'] - 1.0) < 1e-6
    assert set(report['swing_time_s']) >= {'mean', 'min', 'max'}
    assert set(report['com_height_m']) >= {'mean', 'min', 'max'}
    assert report['parameters']['foot_placement_planner']['swing.alpha_m'] == 0.25
    assert not report['fell'] and report['fall_time_s'] is None
    for figure in report['figures']:
        assert Path(figure).stat().st_size > 1000
    assert 'sim s' in proc.stderr           # progress bar
    assert str(out / 'report.json') in proc.stdout


def test_unknown_set_key_exits_non_zero_naming_it(tmp_path: Path):
    proc = biped('walk', '--duration', '0.1', '--out', str(tmp_path), '--set', 'swing.alfa=1')
    assert proc.returncode == 2
    assert "unknown key 'swing.alfa'" in proc.stderr and 'swing.alpha_m' in proc.stderr


def test_out_of_range_value_exits_non_zero_naming_key_and_range(tmp_path: Path):
    proc = biped('walk', '--duration', '0.1', '--out', str(tmp_path),
                 '--set', 'swing.alpha_m=2.0')
    assert proc.returncode == 2
    assert "'swing.alpha_m'" in proc.stderr and '[0.0, 0.5]' in proc.stderr


def test_malformed_set_and_unknown_scenario_are_rejected(tmp_path: Path):
    proc = biped('walk', '--out', str(tmp_path), '--set', 'swing.alpha_m')
    assert proc.returncode == 2 and 'KEY=VALUE' in proc.stderr
    proc = biped('walk', '--out', str(tmp_path), '--scenario', 'moon')
    assert proc.returncode == 2 and "unknown scenario 'moon'" in proc.stderr
