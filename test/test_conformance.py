"""The conformance kit (`biped conformance`, docs/driver.md) against real drivers over DDS:
the simulator bridge in both timings, the driver template and the ros2_control adapter pass
every clause; each deliberately broken stand-in fails with its clause named."""
from __future__ import annotations

import itertools
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip('rclpy', reason='ROS 2 Python (rclpy) is not installed')

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config' / 'biped.yaml'
BROKEN = ROOT / 'test' / 'fixtures' / 'broken_driver.py'
_domains = itertools.count(60 + os.getpid() % 15)   # 0-101: see docs/ros.md, Discovery
# the contract's timing bars (95 % of the rate, damping within 2 periods of the watchdog)
# are for the robot computer; this machine runs the kit, the driver and other tests at once
LOADED = ('--min-rate', '0.8', '--slack-ms', '15')


def env(domain: int) -> dict[str, str]:
    return {**os.environ, 'ROS_DOMAIN_ID': str(domain),
            'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'PYTHONUNBUFFERED': '1'}


def kit(domain: int, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, '-m', 'biped_cli.main', 'conformance', *args],
                            env=env(domain), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


def driver(domain: int, command: list[str], tmp: Path) -> subprocess.Popen:
    return subprocess.Popen(command, env=env(domain), stdout=open(tmp / 'driver.log', 'w'),
                            stderr=subprocess.STDOUT)


def probe(tmp: Path, command: list[str], *kit_args: str, kit_first: bool = False,
          domain: int | None = None) -> tuple:
    """Run the driver and the kit; (kit exit code, kit output)."""
    domain = next(_domains) if domain is None else domain
    procs = []
    try:
        if kit_first:
            procs.append(kit(domain, *kit_args))
            time.sleep(1.0)
            procs.append(driver(domain, command, tmp))
        else:
            procs.append(driver(domain, command, tmp))
            procs.append(kit(domain, *kit_args))
        checker = procs[0] if kit_first else procs[1]
        out, _ = checker.communicate(timeout=180)
        return checker.returncode, out
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(2)
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()


def bridge(timing: str) -> list[str]:
    return [sys.executable, '-m', 'biped_ros.sim_bridge', '--ros-args', '--params-file',
            str(CONFIG), '-p', f'timing_mode:={timing}', '-p', 'start_after:=[]',
            '-p', 'stop_on_fall:=false', '-p', 'scenario.duration_s:=60.0']


def verdicts(out: str) -> dict[str, str]:
    return {line.split()[0]: line.split()[1] for line in out.splitlines()
            if line[:2] in ('J1', 'I1', 'F1', 'S1', 'S2', 'S3', 'S4', 'K2', 'K3', 'K4', 'W1')}


@pytest.mark.parametrize('timing', ['realtime', 'lockstep'])
def test_the_simulator_bridge_meets_the_contract(tmp_path, timing):
    code, out = probe(tmp_path, bridge(timing), '--timing', timing, '--duration', '3', *LOADED,
                      kit_first=timing == 'lockstep')
    assert code == 0, out + (tmp_path / 'driver.log').read_text()[-3000:]
    results = verdicts(out)
    assert len(results) == 11 and set(results.values()) == {'PASS'}, out


def test_the_driver_template_meets_the_contract(tmp_path):
    code, out = probe(tmp_path, [sys.executable, '-m', 'biped_ros.driver_template',
                                 '--ros-args', '--params-file', str(CONFIG)],
                      '--duration', '3', *LOADED)
    assert code == 0, out + (tmp_path / 'driver.log').read_text()[-3000:]
    assert set(verdicts(out).values()) == {'PASS'}, out


@pytest.mark.parametrize('fault,clause', [
    ('wrong_names', 'J1'), ('missing_imu', 'I1'), ('low_rate', 'S3'),
    ('non_monotonic', 'S2'), ('nan', 'S4'), ('no_safe_command', 'W1'), ('half_torque', 'K2')])
def test_a_broken_driver_fails_the_clause_it_breaks(tmp_path, fault, clause):
    code, out = probe(tmp_path, [sys.executable, str(BROKEN), fault, '--ros-args',
                                 '--params-file', str(CONFIG)], '--duration', '2', *LOADED)
    assert code == 1, out
    results = verdicts(out)
    assert results[clause] == 'FAIL', out
    assert 'FAILED: ' in out and clause in out.splitlines()[-1]


def test_the_ros2_control_adapter_meets_the_contract(tmp_path):
    """The adapter in front of a robot behind ros2_control's topics (the MuJoCo stand-in of
    test_ros2_control.py, whose effort controller keeps its last command: the watchdog is
    the adapter's), in one process as on a robot beside its controller manager: the kit
    sees the stand-in's /joint_states and the adapter's relays, and commands the adapter."""
    import yaml
    standin = ROOT / 'test' / 'fixtures' / 'ros2_control_standin.py'
    own = tmp_path / 'nodes.yaml'          # each node its own (a -p would set both)
    own.write_text(yaml.safe_dump({'sim_bridge': {'ros__parameters': {
        'command_watchdog_s': 10.0, 'start_after': [], 'stop_on_fall': False,
        'scenario.duration_s': 60.0,
        # a robot's loop is on the wall clock from its first tick: no lock-step warm-up (in
        # one, the stand-in waits for a command while the adapter's watchdog, woken by
        # /joint_states, waits for a state: 2 s lost whenever the kit sends none)
        'realtime_warmup_s': 0.0}}}))
    code, out = probe(tmp_path, [sys.executable, str(standin), '--with-adapter', '--ros-args',
                                 '--params-file', str(CONFIG), '--params-file', str(own),
                                 '-p', 'timing_mode:=realtime'], '--duration', '3', *LOADED)
    assert code == 0, out + (tmp_path / 'driver.log').read_text()[-3000:]
    results = verdicts(out)
    assert set(results.values()) <= {'PASS', 'N/A'} and results.get('K2') == 'PASS' and \
        results.get('W1') == 'PASS', out


@pytest.mark.parametrize('argv,message', [
    (['--priority', '100'], '--priority must be in 0..99 (0: normal scheduling), got 100'),
    (['--min-rate', '0'], '--min-rate must be >= 0.01, got 0'),
])
def test_the_kit_names_a_bad_argument_and_what_is_allowed(argv, message):
    import argparse
    from biped_cli import conformance_cmd
    from biped_core.errors import ConfigError
    parser = argparse.ArgumentParser()
    conformance_cmd.add_arguments(parser)
    with pytest.raises(ConfigError, match=message.replace('(', r'\(').replace(')', r'\)')):
        conformance_cmd.run(parser.parse_args(argv))


def test_the_simulator_bridge_driving_bolt_meets_the_contract(tmp_path):
    """ODRI's Bolt (config/robots/bolt.yaml): the bridge with the robot's section, as biped
    walk writes it, and the kit with --robot bolt (its joints, feet and effort limits)."""
    import yaml
    from biped_cli.robots import load_robot, robot_scenario, robot_stack_config
    from biped_cli.run.dds import params_tree
    from biped_sim.scenario import scenario_path
    bolt = load_robot('bolt')
    scen = robot_scenario(bolt, scenario_path('flat'), {'duration_s': 60.0})
    stack = robot_stack_config(bolt, CONFIG, scen.parameter_overrides, {})
    tree = params_tree(stack, scen.scenario, 'realtime', tmp_path / 'r.json', None,
                       realtime=False, robot=bolt)
    # (a node's own section beats -p: the kit is its only peer and commander, without a
    # run's token; the robot may fall)
    tree['sim_bridge']['ros__parameters'].update(start_after=[], stop_on_fall=False,
                                                 command_token='')
    params = tmp_path / 'bolt.yaml'
    params.write_text(yaml.safe_dump({'/**': tree['/**'], 'sim_bridge': tree['sim_bridge']}))
    command = [sys.executable, '-m', 'biped_ros.sim_bridge', '--ros-args', '--params-file',
               str(params)]
    code, out = probe(tmp_path, command, '--robot', 'bolt', '--timing', 'realtime',
                      '--duration', '3', *LOADED)
    assert code == 0, out + (tmp_path / 'driver.log').read_text()[-3000:]
    results = verdicts(out)
    assert len(results) == 11 and set(results.values()) == {'PASS'}, out
