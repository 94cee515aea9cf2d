"""``biped walk``: report.json fields, ``--set`` overrides, clear errors on bad input."""
from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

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


def test_sigint_stops_a_walk_started_ignoring_it(tmp_path: Path):
    """A shell's background job (`biped walk ... &`) starts with SIGINT ignored: `kill -INT`
    still stops the run (exit 130, "interrupted"), it does not walk on to the end."""
    walk = subprocess.Popen(
        [sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'core', '--duration', '1000',
         '--out', str(tmp_path), '--no-figures'], stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        deadline, seen = time.monotonic() + 60, ''
        # the progress bar past 0 s simulated: the walk runs (tqdm redraws at most every 0.1 s
        # of wall clock, so at 20x real time it may skip 1/1000 and show 2/1000 first)
        while not re.search(r' [1-9][0-9]*/1000 ', seen):
            seen = seen[-20:] + walk.stderr.read(1)
            assert time.monotonic() < deadline and walk.poll() is None, seen
        walk.send_signal(signal.SIGINT)
        code = walk.wait(timeout=20)
    finally:
        walk.kill()
    assert code == 130 and 'biped walk: interrupted' in walk.stderr.read()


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


class FakeGraph:
    """A node whose graph grows as discovery proceeds: topics appear at given times."""

    def __init__(self, appear: dict[str, float], clock: list[float],
                 others_from_s: float = 0.0) -> None:
        self._appear, self._clock, self._others_from = appear, clock, others_from_s

    def get_name(self) -> str:
        return 'cli'

    def get_node_names(self) -> list[str]:
        return ['cli'] + (['walker'] if self._clock[0] >= self._others_from else [])

    def get_topic_names_and_types(self):
        return [(name, ['std_msgs/msg/String']) for name, at in self._appear.items()
                if at <= self._clock[0]]


def test_topic_list_waits_until_discovery_settles_then_lists_everything():
    from biped_cli.topic import settled_topics
    clock = [0.0]
    graph = FakeGraph({'/a': 0.0, '/b': 0.4, '/c': 1.7}, clock)     # bursts, gaps < 1.5 s

    def spin(timeout_s: float) -> None:
        clock[0] += timeout_s
    topics, settled = settled_topics(graph, spin, settle_s=1.5, wait_s=15.0,
                                     clock=lambda: clock[0])
    assert settled and [name for name, _ in topics] == ['/a', '/b', '/c']
    assert 3.2 <= clock[0] < 3.4                          # 1.5 s of quiet after /c


def test_topic_list_waits_for_another_node_before_it_calls_the_graph_quiet():
    """A fresh participant sees only its own topics at first: quiet, but not settled."""
    from biped_cli.topic import settled_topics
    clock = [0.0]
    graph = FakeGraph({'/rosout': 0.0, '/joint_states': 4.0}, clock, others_from_s=4.0)
    topics, settled = settled_topics(graph, lambda t: clock.__setitem__(0, clock[0] + t),
                                     settle_s=1.5, wait_s=15.0, clock=lambda: clock[0])
    assert settled and [name for name, _ in topics] == ['/joint_states', '/rosout']
    assert 5.5 <= clock[0] < 5.7


def test_topic_list_gives_up_after_its_bound_and_says_so():
    from biped_cli.topic import settled_topics
    clock = [0.0]
    graph = FakeGraph({f'/t{i}': 0.5 * i for i in range(100)}, clock)   # never quiet
    topics, settled = settled_topics(graph, lambda t: clock.__setitem__(0, clock[0] + t),
                                     settle_s=1.5, wait_s=5.0, clock=lambda: clock[0])
    assert not settled and 9 <= len(topics) <= 12 and clock[0] == pytest.approx(5.0, abs=0.2)
