"""ODRI's Bolt (config/robots/bolt.yaml, its published URDF from example-robot-data): the same
stack walks it, with its robot file, on the estimate with the paper's sensor noise, in the
core runner and over DDS, and recovers the paper's push scaled to its mass."""
from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import pytest

from biped_cli.robots import load_robot, robot_scenario, robot_stack_config
from biped_core.resources import default_config
from biped_sim.runner import CoreLoop
from biped_sim.scenario import scenario_path

# the paper's 4.2 N s on 29.1 kg is 0.144 m/s; on Bolt's 1.254 kg about 0.19 N s
PUSH_NS = 0.19


def bolt_run(scenario: str, **overrides):
    bolt = load_robot('bolt')
    scen = robot_scenario(bolt, scenario_path(scenario), overrides)
    stack = robot_stack_config(bolt, default_config(), scen.parameter_overrides, {})
    return CoreLoop(bolt.urdf, stack.sim, stack.walking, scen.scenario,
                    estimator=stack.estimator_in_loop, robot=bolt.config).run(), bolt


@pytest.mark.walk
def test_bolt_walks_on_the_estimate_with_the_papers_noise_as_a_smaller_paper_robot():
    """Dynamically similar: its swing lasts the paper robot's 0.2 s times sqrt(L)."""
    result, bolt = bolt_run('noise', duration_s=10.0)
    assert result.fault is None and not result.fell, result.fault
    swing = [t.swing_duration_s for t in result.touchdowns[5:]]
    expected = 0.2 * math.sqrt(bolt.similarity.length)
    assert len(result.touchdowns) > 70
    assert sum(swing) / len(swing) == pytest.approx(expected, rel=0.1)


@pytest.mark.walk
@pytest.mark.parametrize('direction_deg', [90.0, 0.0])
def test_bolt_recovers_the_papers_push_scaled_to_its_mass(direction_deg):
    result, _ = bolt_run('push', duration_s=12.0, **{
        'push.time_s': 8.0, 'push.impulse_Ns': PUSH_NS, 'push.direction_deg': direction_deg,
        'noise.enabled': True})
    assert result.fault is None and not result.fell, result.fault
    assert [round(p.impulse_Ns, 3) for p in result.pushes] == [PUSH_NS]


@pytest.mark.dds
def test_bolt_over_dds_in_lockstep_walks_as_in_the_core_runner(tmp_path):
    walk = [sys.executable, '-m', 'biped_cli.main', 'walk', '--robot', 'bolt', '--scenario',
            'noise', '--duration', '4', '--no-progress']
    steps = {}
    for mode in ('core', 'dds'):
        proc = subprocess.run([*walk, '--mode', mode, '--out', str(tmp_path / mode),
                               *(['--no-figures'] if mode == 'core' else [])],
                              capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert 'noise: no fall, 4.0 s sim' in proc.stdout, proc.stdout
        steps[mode] = int(re.search(r'(\d+) steps', proc.stdout).group(1))
    assert steps['dds'] == steps['core'] > 20
    report = json.loads((tmp_path / 'dds' / 'report.json').read_text())
    assert report['video'] and (tmp_path / 'dds' / 'snapshots.png').is_file()
    # a report of the bag is the run's robot's: the paper robot's is refused, saying why
    proc = subprocess.run([sys.executable, '-m', 'biped_cli.main', 'report',
                           str(tmp_path / 'dds' / 'bag'), '--out', str(tmp_path / 'again'),
                           '--no-render'], capture_output=True, text=True, timeout=300)
    assert proc.returncode != 0 and 'is not the URDF of the robot passive_foot_biped' in \
        proc.stderr and '--robot' in proc.stderr, proc.stderr
