"""The nodes of the stack as separate processes (or composed) over DDS.

Each test uses its own ROS_DOMAIN_ID and keeps discovery on this host. launch_testing is not
available from PyPI, so these are plain pytest tests driving real processes.
"""
from __future__ import annotations

import itertools
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip('rclpy', reason='ROS 2 Python (rclpy) is not installed')

from biped_bag.reader import Bag  # noqa: E402
from biped_core.resources import default_config  # noqa: E402
from conftest import core_run, core_walk, spec_deviations, wait_for_progress  # noqa: E402

_domains = itertools.count(10 + os.getpid() % 20)   # 0-101: see docs/ros.md, Discovery
CONTRACT = ('/clock', '/joint_states', '/imu', '/odom', '/sim/odom', '/foot_contact/left',
            '/foot_contact/right', '/joint_commands', '/planner/swing_reference',
            '/planner/foot_target', '/planner/touchdown', '/wbos/task_reference',
            '/wbos/task_state', '/wbos/com', '/wbos/grf', '/wbos/status', '/diagnostics',
            '/sim/com', '/sim/push', '/sim/scenario', '/robot_description')


def env(domain: int) -> dict[str, str]:
    return {**os.environ, 'ROS_DOMAIN_ID': str(domain),
            'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}


def biped(*args: str, domain: int, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'biped_cli.main', *args], env=env(domain),
                          capture_output=True, text=True, timeout=timeout)


def dds_walk(out: Path, duration: float, *extra: str) -> dict:
    proc = biped('walk', '--mode', 'dds', '--duration', str(duration), '--out', str(out),
                 '--no-figures', *extra, domain=next(_domains))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads((out / 'report.json').read_text())


def test_separate_processes_walk_20_s_on_the_estimate_in_lockstep_as_the_core_runner(tmp_path):
    """The estimator is a node of its own: the controller and planner read its /odom, and
    the run equals the core runner's (which runs the same filter in-process)."""
    report = dds_walk(tmp_path / 'dds', 20.0, '--compose', 'none')
    assert report['timing']['processes'] == ['recorder', 'robot_tf', 'state_estimator',
                                             'wbos_controller', 'foot_placement_planner',
                                             'sim_bridge']
    assert not report['fell'] and report['fault'] is None and report['steps'] >= 80
    assert report['timing']['ticks'] == 20_000
    nodes = report['timing']['nodes']
    for name in ('wbos_controller', 'foot_placement_planner', 'state_estimator'):
        read = nodes[name]['subscriptions']
        assert '/joint_states' in read and not [t for t in read if t.startswith('/sim/')], read
    assert '/imu' in nodes['state_estimator']['subscriptions']
    assert '/odom' in nodes['wbos_controller']['subscriptions']
    # each node's topics and QoS, as run, are its node specification's (biped_ros.node_specs)
    for name in ('sim_bridge', 'state_estimator', 'wbos_controller', 'foot_placement_planner'):
        assert not spec_deviations(name, nodes[name], {'estimate', 'paced'}, 'lockstep'), \
            spec_deviations(name, nodes[name], {'estimate', 'paced'}, 'lockstep')
    dds = np.load(tmp_path / 'dds' / 'bridge_result.npz')
    core_result = core_run(20.0)
    core = core_result.trace.arrays()
    first_2_s = dds['time_s'] < 2.0
    assert first_2_s.sum() == 2000
    np.testing.assert_allclose(dds['torque_nm'][first_2_s], core['torque_nm'][first_2_s],
                               atol=1e-9, rtol=0)
    np.testing.assert_allclose(dds['com_world'], core['com_world'], atol=1e-9, rtol=0)
    # the estimate (bag /odom) against the truth (bag /sim/odom, every truth_every = 10
    # ticks: off the control path)
    est = report['estimator']
    assert est['samples'] >= 1_400
    assert est['horizontal_velocity_error_mps']['rms'] <= 0.05
    assert est['height_error_m']['rms'] <= 0.01 and est['tilt_error_deg']['rms'] <= 0.5
    assert report['real_time_factor'] > 0
    # the recorder got every message of every single-publisher topic, from the first one
    recorder = report['recorder']
    assert recorder['complete'] and recorder['lost'] == 0, recorder
    assert {'/joint_states', '/joint_commands', '/odom', '/sim/odom', '/wbos/com',
            '/sim/com'} <= set(recorder['checked_topics'])
    # the outcome is the bridge's own (every tick), whatever the bag kept; the steps are the
    # planner's touchdowns in the bag: the core runner's, in lock-step
    bridge = json.loads((tmp_path / 'dds' / 'bridge_result.json').read_text())
    for key in ('com_height_m', 'fell', 'sim_time_s', 'pushes'):
        assert report[key] == bridge[key], key
    assert bridge['steps'] is None and bridge['swing_time_s'] is None
    from biped_sim.report import summarize
    steps = summarize(core_result)
    assert report['steps'] == steps['steps'] and report['strides'] == steps['strides']
    assert report['swing_time_s'] == pytest.approx(steps['swing_time_s'], abs=1e-9)
    from biped_bag.reader import Bag
    bag = Bag(Path(report['bag']))
    assert bag.counts['/joint_states'] == 20_000 and bag.counts['/joint_commands'] == 20_000
    assert bag.counts['/odom'] == 20_000 and bag.counts['/sim/odom'] == 2_000
    # a report rebuilt from the bag alone (100 Hz truth) agrees with the driver's
    from biped_cli.report.bag_run import load_bag_run
    alone = summarize(load_bag_run(bag).result)
    assert alone['fell'] is False and alone['steps'] == report['steps']
    assert alone['sim_time_s'] == pytest.approx(bridge['sim_time_s'])
    # its band from 100 Hz samples of the truth: never wider than the driver's (every tick),
    # and short of it by at most what sampling a step-rate oscillation 10 ms apart can miss at
    # each extreme (1 - cos(pi 5 Hz 10 ms), about 1.2 %, twice)
    band, sampled = bridge['com_height_m']['band'], alone['com_height_m']['band']
    assert 0.97 * band <= sampled <= band + 1e-12, (sampled, band)


def test_ground_truth_run_relays_sim_odom_and_equals_the_core_runners_comparison(tmp_path):
    """``sensing.ground_truth``: the estimator node relays /sim/odom to /odom, and the run
    is the core runner's run on the true base."""
    report = dds_walk(tmp_path / 'dds', 2.0, '--set', 'sensing.ground_truth=true')
    dds = np.load(tmp_path / 'dds' / 'bridge_result.npz')
    np.testing.assert_allclose(dds['torque_nm'], core_walk(2.0, ground_truth=True)['torque_nm'],
                               atol=1e-9, rtol=0)
    assert 'relays the simulator' in (tmp_path / 'dds' / 'container.log').read_text()
    from biped_bag.reader import Bag
    bag = Bag(Path(report['bag']))
    relayed = [m.data for m in bag.messages(['/odom'])]
    assert len(relayed) == 2000 and relayed == [m.data for m in bag.messages(['/sim/odom'])]


@pytest.mark.parametrize('compose, path', [('all', 'compiled'), ('control', 'compiled'),
                                           ('all', 'python')])
def test_composed_nodes_walk_in_lockstep_and_equal_the_core_runner(tmp_path, compose, path):
    """The same nodes in one container process (Fast DDS delivers between them in-process):
    the same run, bit for bit, with the compiled message paths and with the reference."""
    report = dds_walk(tmp_path / 'dds', 2.0, '--compose', compose, '--set',
                      f'message_path={path}')
    assert report['timing']['processes'][-1] == 'container' and report['composed'] == compose
    dds = np.load(tmp_path / 'dds' / 'bridge_result.npz')
    core = core_walk(2.0)
    np.testing.assert_allclose(dds['torque_nm'], core['torque_nm'], atol=1e-9, rtol=0)
    assert report['recorder']['complete'] and report['recorder']['lost'] == 0


def test_the_bridges_compiled_ticks_are_its_python_ticks_to_the_bit(tmp_path):
    """The bridge's ordinary ticks compiled (biped_ros.sim_compiled) or all in Python
    (message_path: python): the same lock-step run, every /joint_states payload the same,
    with the paper's joint noise, a push and the box rising (ticks of Python's in between),
    the trace the same."""
    scenario = ('--set', 'push.enabled=true', '--set', 'push.time_s=1.2', '--set',
                'push.impulse_Ns=3.0', '--set', 'terrain.enabled=true', '--set',
                'terrain.time_s=0.8', '--set', 'terrain.obstacle_height_m=0.01', '--set',
                'noise.enabled=true')
    compiled = dds_walk(tmp_path / 'compiled', 3.0, *scenario)
    python = dds_walk(tmp_path / 'python', 3.0, *scenario, '--set', 'message_path=python')
    assert compiled['ordinary_ticks'] == 'compiled'
    assert python['ordinary_ticks'] == 'python (message_path: python)'
    assert compiled['joint_states_sha256'] == python['joint_states_sha256']
    assert compiled['pushes'] == python['pushes'] and compiled['pushes'][0]['impulse_Ns'] > 2.9
    assert compiled['timing']['command_latency_s']['count'] == 3000
    a, b = (np.load(tmp_path / d / 'bridge_result.npz') for d in ('compiled', 'python'))
    for name in ('torque_nm', 'com_world', 'base_position_world', 'base_quat_xyzw'):
        assert a[name].tolist() == b[name].tolist(), name
    bags = [Bag(Path(r['bag'])) for r in (compiled, python)]
    for topic in ('/sim/com', '/sim/odom', '/sim/push', '/clock'):
        assert [m.data for m in bags[0].messages([topic])] == \
            [m.data for m in bags[1].messages([topic])], topic


def test_lockstep_runs_publish_identical_joint_states(tmp_path):
    digests = [dds_walk(tmp_path / f'run{i}', 2.0, '--set', 'noise.enabled=true',
                        '--set', 'seed=5')['joint_states_sha256'] for i in range(2)]
    assert digests[0] == digests[1]


BAD_PARAMS = [
    ('wbos_controller', 'wbos_controller:\n  ros__parameters:\n    gains:\n'
     '      kp: [1.0, 2.0]\n', "'gains.kp'", 'list of 6'),
    ('foot_placement_planner', 'foot_placement_planner:\n  ros__parameters:\n    swing:\n'
     '      alpha_m: 0.9\n', "'swing.alpha_m'", '[0.0, 0.5]'),
    ('sim_bridge', 'sim_bridge:\n  ros__parameters:\n    contact:\n      friction: 1\n',
     "'contact.friction'", 'decimal point'),
    ('wbos_controller', '/**:\n  ros__parameters:\n    timing_mode: fast\n',
     "'timing_mode'", "'lockstep', 'realtime'"),
]


@pytest.mark.parametrize('node,text,name,allowed', BAD_PARAMS)
def test_node_with_an_invalid_parameter_file_exits_non_zero_naming_it(tmp_path, node, text,
                                                                      name, allowed):
    params = tmp_path / 'bad.yaml'
    params.write_text(text)
    proc = subprocess.run([sys.executable, '-m', f'biped_ros.{node}', '--ros-args',
                           '--params-file', str(params)], env=env(next(_domains)),
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert name in proc.stderr and allowed in proc.stderr, proc.stderr


def test_realtime_walk_follows_the_wall_clock(tmp_path):
    """The real-time loop is not broken: after the lock-step warm-up the physics follows the
    wall clock, every tick is commanded, deadlines and latency are measured, and the exit
    code says what the run showed. Whether it walks 10 s without a fall, and the
    missed-deadline rate, are make bench's figures (5 runs, docs/benchmarks.md): they depend
    on this computer's speed, so they are reported here, not asserted."""
    out = tmp_path / 'rt'
    proc = biped('walk', '--mode', 'dds', '--timing', 'realtime', '--duration', '11.0',
                 '--out', str(out), '--no-figures', '--keep-going', domain=next(_domains))
    assert proc.returncode in (0, 1, 4), proc.stdout + proc.stderr      # 1 fell, 4 late
    report = json.loads((out / 'report.json').read_text())
    timing = report['timing']
    print(f"realtime: fell {report['fell']} at {report['fall_time_s']}, missed "
          f"{timing['missed_deadline_rate'] * 100:.2f} %, latency p99 "
          f"{timing['command_latency_s']['p99'] * 1e3:.2f} ms; {timing['headroom']['text']}")
    assert timing['mode'] == 'realtime' and report['composed'] == 'all'
    # --keep-going: the loop runs the whole scenario, a fall or not; the outcome is the
    # driver's own (every tick), whatever the best-effort recording kept
    assert timing['ticks'] == 11_000 and report['sim_time_s'] == pytest.approx(11.0)
    assert timing['command_latency_s']['count'] > 0.5 * 11_000
    phase = timing['wall_clock_phase']
    assert phase['sim_s'] == pytest.approx(phase['wall_s'], rel=0.02, abs=0.05)
    expected = 1 if report['fell'] else (0 if timing['kept_clock'] else 4)
    assert proc.returncode == expected and timing['headroom']['ticks'] == 500
    assert ('real time kept' if timing['kept_clock'] else 'real time NOT kept') in proc.stdout


def test_a_slow_controller_misses_deadlines_on_the_wall_clock_and_the_run_says_so(tmp_path):
    """Real time does not wait for its controller: one made slow on purpose (3 ms a tick,
    ``added_delay_s``) misses deadlines while the plant follows the wall clock (simulated
    time = wall time, not a slow-motion run), the warm-up says there is no headroom before
    the robot moves, and the run ends non-zero saying it did not keep real time."""
    out = tmp_path / 'slow'
    proc = biped('walk', '--mode', 'dds', '--timing', 'realtime', '--duration', '3.0',
                 '--out', str(out), '--no-figures', '--no-progress', '--keep-going',
                 '--set', 'added_delay_s=0.003', domain=next(_domains))
    report = json.loads((out / 'report.json').read_text())
    timing = report['timing']
    assert proc.returncode == (1 if report['fell'] else 4), proc.stdout + proc.stderr
    assert 'real time NOT kept' in proc.stdout and 'NO headroom' in proc.stderr
    assert timing['kept_clock'] is False and timing['missed_deadline_rate'] > 0.5
    phase = timing['wall_clock_phase']
    assert phase['sim_s'] == pytest.approx(2.0) and \
        phase['wall_s'] == pytest.approx(phase['sim_s'], rel=0.05)
    assert report['sim_time_s'] == pytest.approx(3.0)


def test_a_run_without_the_realtime_privilege_still_walks(tmp_path):
    """Without CAP_SYS_NICE the nodes say so once and run with normal scheduling."""
    import shutil
    if shutil.which('setpriv') is None:
        pytest.skip('setpriv (util-linux) is not installed: the privilege cannot be dropped '
                    'here (test_realtime.py::test_a_refused_scheduler_warns_and_leaves_normal_'
                    'scheduling covers the warning path of realtime.apply)')
    out = tmp_path / 'noprivilege'
    proc = subprocess.run(['setpriv', '--bounding-set', '-sys_nice', '--inh-caps', '-sys_nice',
                           sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds',
                           '--timing', 'realtime', '--duration', '3.0', '--out', str(out),
                           '--no-figures'],
                          env=env(next(_domains)), capture_output=True, text=True, timeout=300)
    assert proc.returncode in (0, 1, 4), proc.stdout + proc.stderr   # 1 fell, 4 clock missed
    log = (out / 'container.log').read_text()
    assert 'real-time scheduling not permitted' in log and 'SCHED_OTHER' in log
    report = json.loads((out / 'report.json').read_text())
    assert report['sim_time_s'] > 1.5 and report['timing']['mode'] == 'realtime'


def test_topic_list_and_echo_see_a_running_walk(tmp_path):
    """One `biped topic list` during a walk lists the whole graph (it waits for discovery
    to settle), and `topic echo` prints a message."""
    domain = next(_domains)
    walk = subprocess.Popen([sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds',
                             '--duration', '300', '--out', str(tmp_path), '--no-figures',
                             '--no-progress'], env=env(domain), stdout=subprocess.DEVNULL,
                            stderr=open(tmp_path / 'walk.err', 'w'))
    try:
        wait_for_progress(walk, tmp_path, 1.0, timeout_s=90)
        listing = biped('topic', 'list', domain=domain, timeout=60)
        assert listing.returncode == 0, listing.stderr
        for topic in CONTRACT:
            assert topic in listing.stdout, (topic, listing.stdout, listing.stderr)
        assert '/joint_states [sensor_msgs/msg/JointState]' in listing.stdout
        echo = biped('topic', 'echo', '/joint_states', '--once', domain=domain, timeout=60)
        assert echo.returncode == 0, echo.stderr
        assert 'l_hip_roll' in echo.stdout and 'position:' in echo.stdout
    finally:
        walk.send_signal(2)
        try:
            walk.wait(timeout=60)
        except subprocess.TimeoutExpired:
            walk.send_signal(signal.SIGUSR1)      # biped's faulthandler: where it hangs
            time.sleep(1.0)
            walk.kill()
            raise AssertionError('biped walk did not stop within 60 s of SIGINT:\n'
                                 + (tmp_path / 'walk.err').read_text()[-4000:])


def test_report_of_a_bag_writes_figures_snapshots_video_and_html(tmp_path):
    """`biped report BAG` works from the bag alone (the walk's own outputs deleted)."""
    report = dds_walk(tmp_path / 'run', 3.0)
    bag = Path(report['bag'])
    out = tmp_path / 'report'
    proc = biped('report', str(bag), '--out', str(out), domain=next(_domains))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    again = json.loads((out / 'report.json').read_text())
    for key in ('steps', 'swing_time_s', 'com_height_m', 'fell'):
        assert again[key] == report[key], key
    assert again['recorder']['complete']
    names = {'com_phase.png', 'swing_time.png', 'com_z.png', 'snapshots.png', 'walk.mp4',
             'report.html'}
    assert names <= {p.name for p in out.iterdir()}
    html = (out / 'report.html').read_text()
    assert 'snapshots.png' in html and '<video' in html and 'flat' in html


def test_a_walk_refuses_a_domain_that_already_has_a_stack(tmp_path):
    """Another stack's node in the asked ROS_DOMAIN_ID (one a lock cannot keep out: started
    by hand): the run is refused, naming the domain and the node, before the robot moves."""
    import rclpy
    from rclpy.context import Context
    domain = next(_domains)
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    other = rclpy.create_node('wbos_controller', context=context)
    time.sleep(1.0)                    # announced before the walk looks
    try:
        proc = biped('walk', '--mode', 'dds', '--duration', '2', '--out', str(tmp_path / 'w'),
                     '--no-figures', domain=domain, timeout=120)
    finally:
        other.destroy_node()
        rclpy.shutdown(context=context)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert f'ROS_DOMAIN_ID={domain} already has a biped stack running' in proc.stderr
    assert 'wbos_controller' in proc.stderr
    assert not (tmp_path / 'w' / 'bridge_result.json').exists()      # it never walked


def test_the_domain_probe_listens_until_it_has_seen_the_runs_own_nodes():
    """A stack's node that appears only after the probe's minimum listening time (as on a
    loaded machine, where discovery is slow) is still found, because the probe listens until
    one of the run's own nodes (its enclave) is seen; a process of the run that exits stops
    it without a verdict."""
    import rclpy
    from rclpy.context import Context
    from biped_cli.run.domain import LISTEN_S, Probe
    domain = next(_domains)
    enclave = '/biped_probe_test'
    probe = Probe(domain, enclave)
    contexts = []

    def node(name: str, *ros_args: str) -> None:
        context = Context()
        rclpy.init(args=['n', '--ros-args', *ros_args], context=context, domain_id=domain)
        contexts.append((context, rclpy.create_node(name, context=context)))
    try:
        time.sleep(LISTEN_S + 1.0)
        node('wbos_controller')                          # another stack's, late
        observer = contexts[0][1]
        end = time.monotonic() + 30.0                    # announced: others can see it
        while time.monotonic() < end and 'biped_walk_domain_probe' not in \
                observer.get_node_names():
            time.sleep(0.05)
        node('sim_bridge', '--enclave', enclave)          # the run's own, after it
        assert probe.result() == ['wbos_controller']
    finally:
        for context, n in contexts:
            n.destroy_node()
            rclpy.shutdown(context=context)
    quitting = Probe(next(_domains), enclave)
    started = time.monotonic()
    assert quitting.result(given_up=lambda: time.monotonic() - started > 0.5) is None
    assert time.monotonic() - started < LISTEN_S


def start_walk(out: Path, domain: int | None, duration: float) -> subprocess.Popen:
    environment = env(domain if domain is not None else 0)
    if domain is None:
        del environment['ROS_DOMAIN_ID']
    return subprocess.Popen([sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds',
                             '--duration', str(duration), '--out', str(out), '--no-figures',
                             '--no-progress', '--no-bag'], env=environment,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_a_second_walk_in_a_claimed_domain_is_refused_and_the_first_walks_on(tmp_path):
    """Two `biped walk` one second apart in one ROS_DOMAIN_ID: the domain is claimed
    atomically on this computer before anything starts, so the second is refused naming the
    domain and the first run (its pid and command), and the first walks its 10 s."""
    domain = next(_domains)
    first = start_walk(tmp_path / 'first', domain, 10.0)
    time.sleep(1.0)
    second = start_walk(tmp_path / 'second', domain, 10.0)
    _, err = second.communicate(timeout=120)
    out, first_err = first.communicate(timeout=300)
    assert second.returncode == 2, err
    assert f'ROS_DOMAIN_ID={domain} is claimed by another biped run on this computer' in err
    assert f'pid {first.pid}' in err and 'biped walk' in err
    assert first.returncode == 0, out + first_err
    report = json.loads((tmp_path / 'first' / 'report.json').read_text())
    assert not report['fell'] and report['sim_time_s'] == pytest.approx(10.0)


def test_ten_walks_at_once_one_domain_each_or_refused(tmp_path):
    """Ten `biped walk` at once: in one asked domain exactly one runs and nine are refused;
    with no domain asked, each takes a domain of its own and says which."""
    domain = next(_domains)
    asked = [start_walk(tmp_path / f'asked_{i}', domain, 2.0) for i in range(10)]
    codes = [(p.wait(timeout=300), p.stderr.read()) for p in asked]
    assert sorted(code for code, _ in codes) == [0] + [2] * 9, codes
    assert all('is claimed by another biped run' in err for code, err in codes if code == 2)
    free = [start_walk(tmp_path / f'free_{i}', None, 1.0) for i in range(4)]
    done = [(p.wait(timeout=300), p.stderr.read()) for p in free]
    assert [code for code, _ in done] == [0] * 4, done
    taken = [re.search(r'this run uses ROS_DOMAIN_ID=(\d+)', err) for _, err in done]
    domains = [m.group(1) for m in taken if m]
    assert len(domains) >= 3 and len(set(domains)) == len(domains)    # one took domain 0


def test_the_planner_follows_cmd_vel_over_dds_and_reports_a_clipped_command(tmp_path):
    """The scenario's operator (the bridge) publishes /cmd_vel; the planner node follows it
    (limited, ramped), says when it clips it, and the bag and the report carry it."""
    out = tmp_path / 'dds'
    report = dds_walk(out, 8.0, '--set', 'command.profile_time_s=[1.0, 5.0]',
                      '--set', 'command.profile_vx_mps=[0.3, 0.9]',
                      '--set', 'command.profile_vy_mps=[0.0, 0.0]',
                      '--set', 'command.settle_s=2.5')
    assert not report['fell'] and report['fault'] is None
    dds = np.load(out / 'bridge_result.npz')
    assert dds['com_world'][-1, 0] - dds['com_world'][0, 0] > 1.0         # it went forward
    first = report['velocity_tracking']['steps'][0]
    assert first['command_mps'] == [0.3, 0.0] and first['settled_ticks'] == 1500
    assert abs(first['mean_velocity_mps'][0] - 0.3) < 0.1, first
    log = (out / 'container.log').read_text()
    assert 'cmd_vel clipped: linear.x +0.900 -> +0.600 m/s' in log
    from biped_bag.reader import Bag
    bag = Bag(Path(report['bag']))
    assert 350 <= bag.counts['/cmd_vel'] <= 450                          # 50 Hz for 8 s
    clipped = [m for m in bag.messages(['/diagnostics']) if b'cmd_vel clipped' in m.data]
    assert clipped, 'no WARN diagnostic of the clipped command'


def test_a_node_prints_its_stacks_on_sigusr1_and_keeps_running(tmp_path):
    """What `biped walk` asks of a node that does not answer (dds.stack_dumps): every
    thread's Python stack in the node's log, and the node goes on."""
    log = open(tmp_path / 'planner.log', 'w')
    node = subprocess.Popen([sys.executable, '-m', 'biped_ros.foot_placement_planner',
                             '--ros-args', '--params-file', str(default_config())],
                            env=env(next(_domains)), stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 60
        while 'memory locked' not in (tmp_path / 'planner.log').read_text():   # started
            assert node.poll() is None and time.monotonic() < deadline, 'the node did not start'
            time.sleep(0.2)
        node.send_signal(signal.SIGUSR1)
        time.sleep(1.5)
        text = (tmp_path / 'planner.log').read_text()
        assert re.search(r'[Tt]hread 0x[0-9a-f]+ \(most recent call first\)', text), text[-2000:]
        assert 'File "' in text and node.poll() is None, text[-2000:]
    finally:
        node.send_signal(signal.SIGINT)
        try:
            node.wait(timeout=20)
        except subprocess.TimeoutExpired:
            node.kill()
        log.close()
