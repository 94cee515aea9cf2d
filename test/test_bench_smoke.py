"""The benchmark still runs: every step of bench/all.py, seconds long. Nothing is
asserted about speed (benchmarks report figures; tests assert behaviour)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip('rclpy', reason='the DDS steps need ROS 2 Python (rclpy)')

ROOT = Path(__file__).resolve().parents[1]


def test_the_whole_benchmark_runs_and_writes_its_table(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / 'bench' / 'all.py'), '--smoke',
                           '--results', str(tmp_path)], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    summary = json.loads((tmp_path / 'all.json').read_text())
    figures = {row['figure'] for row in summary['rows']}
    assert {'WBOS tick median (state in, torque out) / Pinocchio floor',
            'CPU per 1 ms tick, all nodes (lock-step, recorded)',
            'recorder: messages lost'} <= figures
    assert all('goal' in row and 'why' in row for row in summary['rows'])
    assert summary['machine']['cores'] >= 1 and '| figure' in proc.stdout


def ab_core(*ref: str) -> str:
    proc = subprocess.run([sys.executable, str(ROOT / 'bench' / 'ab_core.py'), *ref,
                           '--duration', '0.2', '--repeats', '2'], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert proc.stdout.count('pair ') == 2 and 'B/A real-time factor, median over 2' in proc.stdout
    return proc.stdout


def test_the_core_ab_benchmark_compares_a_source_directory_with_the_working_tree():
    ab_core('--ref-dir', str(ROOT / 'src'))


def test_the_core_ab_benchmark_takes_its_a_side_from_a_git_revision():
    if not (ROOT / '.git').exists():
        pytest.skip('not a git checkout: --ref extracts its A side with git archive (the '
                    'comparison itself is tested with --ref-dir by the test above)')
    assert 'A (HEAD)' in ab_core('--ref', 'HEAD')


def test_the_benchmark_page_and_the_readme_table_are_written_from_the_results():
    """docs/benchmarks.md and the README's paper-vs-ours table are bench/report.py's output
    of bench/results/*.json: a hand edit, or results without the page regenerated, fail."""
    proc = subprocess.run([sys.executable, str(ROOT / 'bench' / 'report.py'), '--check'],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
