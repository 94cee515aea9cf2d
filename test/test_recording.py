"""The recorder of a DDS walk: split files, a full disk (an event, not a crash: the robot
walks on), and the check before a run that its outputs fit."""
from __future__ import annotations

import itertools
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip('rclpy', reason='ROS 2 Python (rclpy) is not installed')

from biped_bag.metadata import read_metadata  # noqa: E402
from biped_bag.reader import Bag  # noqa: E402
from biped_bag.reindex import reindex  # noqa: E402
from biped_cli.run.space import BAG_BYTES_PER_S  # noqa: E402
from conftest import wait_for_progress  # noqa: E402

_domains = itertools.count(60 + os.getpid() % 15)   # 0-101: see docs/ros.md, Discovery


def walk(out: Path, duration: float, *extra: str, timeout: float = 300
         ) -> subprocess.CompletedProcess:
    env = {**os.environ, 'ROS_DOMAIN_ID': str(next(_domains)),
           'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    return subprocess.run([sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds',
                           '--duration', str(duration), '--out', str(out), '--no-figures',
                           '--no-progress', *extra], env=env, capture_output=True, text=True,
                          timeout=timeout)


def test_a_split_recording_is_one_bag_with_every_message(tmp_path):
    """``max_file_duration_s`` 20 s on a 60 s walk: several files, one metadata.yaml; rosbags
    and mcap_ros2 read them as one bag with every message the recorder counted, the report
    is made from it, and the bag's size is within a factor of two of what ``biped walk``
    estimates before a run."""
    out = tmp_path / 'w'
    proc = walk(out, 60.0, '--set', 'max_file_duration_s=20.0')
    assert proc.returncode == 0, proc.stdout + proc.stderr
    bag = out / 'bag'
    files = sorted(bag.glob('*.mcap'))
    assert len(files) >= 3, files
    meta = read_metadata(bag / 'metadata.yaml')
    assert sorted(meta.relative_file_paths) == sorted(f.name for f in files)
    assert sum(f.message_count for f in meta.files) == meta.message_count > 60 * 5000
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        assert sum(1 for _ in reader.messages()) == meta.message_count
    from mcap_ros2.reader import read_ros2_messages
    assert sum(1 for f in files for _ in read_ros2_messages(str(f))) == meta.message_count
    report = json.loads((out / 'report.json').read_text())
    assert not report['fell'] and report['sim_time_s'] == pytest.approx(60.0)
    assert report['bag'] == str(bag)
    size = sum(f.stat().st_size for f in files)
    estimate = BAG_BYTES_PER_S * 60.0
    assert 0.5 * estimate <= size <= 2.0 * estimate, (size, estimate)


def test_a_run_whose_outputs_cannot_fit_is_refused_before_it_starts(tmp_path):
    """The estimate and the recorder's reserve (here larger than any disk) against the free
    space: refused with both named, before anything starts."""
    proc = walk(tmp_path / 'w', 10.0, '--set', f'min_free_bytes={1 << 49}', timeout=60)
    assert proc.returncode == 2
    assert 'MB are free under' in proc.stderr and 'need about' in proc.stderr, proc.stderr
    assert '--no-space-check' in proc.stderr and 'Traceback' not in proc.stderr
    assert not (tmp_path / 'w' / 'bag').exists()


@pytest.fixture()
def small_disk(tmp_path, request):
    """A small tmpfs, 10 MB unless the test asks for another size (root only: CI is root
    here)."""
    if os.geteuid() != 0 or shutil.which('mount') is None:
        pytest.skip('mounting a tmpfs needs root; the full disk is also met by '
                    'test_bag_split.py (the reserve, and ENOSPC cut back to a record)')
    size = getattr(request, 'param', '10m')
    mnt = tmp_path / 'small'
    mnt.mkdir()
    subprocess.run(['mount', '-t', 'tmpfs', '-o', f'size={size}', 'tmpfs', str(mnt)],
                   check=True)
    try:
        yield mnt
    finally:
        subprocess.run(['umount', '-l', str(mnt)], check=False)


def test_a_full_disk_stops_the_recording_not_the_robot(small_disk):
    """A 20 s walk (a 13 MB bag) onto a 10 MB file system: the recorder stops at its
    reserve (what the run's trace and report need, 6 MB) and closes the bag, the walk goes
    on to its end, ``biped walk`` says so in one line and exits with 3, and what was
    recorded opens in rosbags."""
    out = small_disk / 'w'
    proc = walk(out, 20.0, '--no-space-check', '--set', 'min_free_bytes=0')
    assert proc.returncode == 3, proc.stdout + proc.stderr
    lines = [line for line in proc.stderr.splitlines() if 'recording failed' in line]
    assert len(lines) == 1 and str(out / 'bag') in lines[0] and 'bytes free' in lines[0]
    assert 'Traceback' not in proc.stderr
    report = json.loads((out / 'report.json').read_text())
    assert report['sim_time_s'] == pytest.approx(20.0) and not report['fell']
    assert report['recording']['failed']
    bag = out / 'bag'
    if not (bag / 'metadata.yaml').is_file():           # not even its index fitted
        reindex(bag)
    recorded = Bag(bag)
    assert 0 < sum(recorded.counts.values())
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        assert sum(1 for _ in reader.messages()) == sum(recorded.counts.values())


@pytest.mark.parametrize('small_disk', ['64m'], indirect=True)
def test_a_disk_another_process_fills_is_said_and_the_walk_goes_on(small_disk):
    """Another process fills the output file system a few seconds into a DDS walk (the
    estimate before the run passed): the recording stops, the node logs, the bridge's result
    files and the report cannot be written, and yet no traceback, the walk walks to its end,
    the summary line names what was lost, exit 3, and the bag recovers."""
    out = small_disk / 'w'
    env = {**os.environ, 'ROS_DOMAIN_ID': str(next(_domains)),
           'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    walk = subprocess.Popen([sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds',
                             '--duration', '20.0', '--out', str(out), '--no-figures',
                             '--no-progress', '--set', 'min_free_bytes=0'], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_progress(walk, out, 2.0)
    filler = subprocess.run(['dd', 'if=/dev/zero', f'of={small_disk / "filler"}', 'bs=1M'],
                            capture_output=True, text=True)
    assert 'No space left' in filler.stderr
    stdout, stderr = walk.communicate(timeout=300)
    assert walk.returncode == 3, stdout + stderr
    assert 'Traceback' not in stdout + stderr
    summary = next(line for line in stdout.splitlines() if ' -> ' in line)
    assert 'no fall' in summary and 'No space left on device' in summary, summary
    assert 'recording failed' in stderr and str(out / 'bag') in stderr
    bag = out / 'bag'
    if not (bag / 'metadata.yaml').is_file():
        (small_disk / 'filler').unlink()                 # room for the index, then recover
        reindex(bag)
    assert sum(Bag(bag).counts.values()) > 10_000


def test_the_recorder_takes_volatile_topics_best_effort_and_latched_ones_reliable():
    """``volatile_qos`` (docs/bags.md): best effort, the stack's default, leaves a reliable
    writer no acknowledgement state for the recorder; a latched topic stays reliable and
    transient local (a best-effort reader gets nothing published before it matched);
    'offered' adapts as rosbag2 does."""
    from rclpy.qos import DurabilityPolicy as D, QoSProfile, ReliabilityPolicy as R

    from biped_ros.node_config import RecorderConfig
    from biped_ros.recorder import subscription_qos
    reliable = QoSProfile(depth=10, reliability=R.RELIABLE, durability=D.VOLATILE)
    latched = QoSProfile(depth=1, reliability=R.RELIABLE, durability=D.TRANSIENT_LOCAL)
    best_effort = QoSProfile(depth=5, reliability=R.BEST_EFFORT, durability=D.VOLATILE)
    assert RecorderConfig().volatile_qos == 'best_effort'
    got = subscription_qos([reliable], 1000, 'best_effort')
    assert (got.reliability, got.durability, got.depth) == (R.BEST_EFFORT, D.VOLATILE, 1000)
    got = subscription_qos([latched], 1000, 'best_effort')
    assert (got.reliability, got.durability) == (R.RELIABLE, D.TRANSIENT_LOCAL)
    assert subscription_qos([reliable], 1000, 'offered').reliability == R.RELIABLE
    assert subscription_qos([reliable, best_effort], 1000, 'offered').reliability == \
        R.BEST_EFFORT


def child_pid(parent: int, module: str) -> int:
    """The pid of ``parent``'s child process running ``python -m module``."""
    for cmdline in Path('/proc').glob('[0-9]*/cmdline'):
        try:
            argv = cmdline.read_bytes().split(b'\0')
            ppid = int((cmdline.parent / 'stat').read_text().rsplit(')', 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        if ppid == parent and module.encode() in argv:
            return int(cmdline.parent.name)
    raise AssertionError(f'no child of {parent} runs {module}')


STALE = '''import os, sys, rclpy
for i in range(6):
    context = rclpy.Context()
    rclpy.init(context=context)
    rclpy.create_node(f'stale_{i}', context=context)
print('up', flush=True)
sys.stdin.read()
'''


def leave_stale_ports(env: dict[str, str]) -> None:
    """Six participants without the stack's profile (Fast DDS's default ports of 512
    descriptors) in ``env``'s domain, killed: their port files stay (biped_cli.run.shm_ports)."""
    plain = {k: v for k, v in env.items() if k != 'FASTRTPS_DEFAULT_PROFILES_FILE'}
    proc = subprocess.Popen([sys.executable, '-c', STALE], env=plain, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == 'up'
    proc.kill()
    proc.wait()


@pytest.mark.parametrize('lag_s', [0.2, 0.0], ids=['paced', 'not_paced'])
def test_a_lockstep_walk_waits_for_a_stalled_recorder_so_its_bag_loses_nothing(tmp_path, lag_s):
    """The recorder stopped (SIGSTOP) for 0.8 s of a lock-step walk, as a loaded computer
    stalls a process: the simulator waits for it (biped_ros.recorder_pace) and the bag is
    complete, also in a domain where a killed process left its ports (the run removes them:
    a recorder on such a port held 512 samples, not 4096, and lost some). Not paced
    (recorder_lag_s 0), the same stall loses thousands of samples, which the bag counts, the
    summary line says, and the exit code (3) agrees (run alone here; inside the whole suite
    the same stall has at times cost nothing, so that side checks only that the run says
    what its bag counted)."""
    out = tmp_path / 'w'
    env = {**os.environ, 'ROS_DOMAIN_ID': str(next(_domains)),
           'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    leave_stale_ports(env)
    # long enough that the stall falls well inside the run (lock-step runs several times
    # faster than real time here)
    walk = subprocess.Popen([sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds',
                             '--duration', '30.0', '--out', str(out), '--no-figures',
                             '--no-progress', '--set', f'recorder_lag_s={lag_s}'], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_progress(walk, out, 2.0)
    recorder = child_pid(walk.pid, 'biped_ros.recorder')
    os.kill(recorder, signal.SIGSTOP)
    time.sleep(0.8)              # under Fast DDS's 1 s health check of a port (docs/ros.md)
    os.kill(recorder, signal.SIGCONT)
    stdout, stderr = walk.communicate(timeout=300)
    report = json.loads((out / 'report.json').read_text())
    summary = next(line for line in stdout.splitlines() if ' -> ' in line)
    pace = json.loads((out / 'bridge_result.json').read_text())['recorder_pace']
    if lag_s:
        assert walk.returncode == 0, stdout + stderr
        assert report['recorder']['complete'] and report['recorder']['lost'] == 0, summary
        assert 'bag complete' in summary, summary
        assert pace['recorder_heard'] and not pace['gave_up'], pace
        # most of the 0.8 s stall waited for (0.43-0.44 s of it measured inside the whole
        # suite, where the walk runs lock-step at several times real time)
        assert pace['waits'] >= 1 and pace['waited_s'] >= 0.3, pace
    else:                  # nothing waits: what the stall cost is said, and the code agrees
        assert pace is None
        lost = report['recorder']['lost']
        if lost:               # here, alone: thousands; within the whole suite at times none
            assert walk.returncode == 3, stdout + stderr
            assert f'bag INCOMPLETE: {lost} messages lost (' in summary, summary
        else:
            assert walk.returncode == 0 and 'bag complete' in summary, summary
