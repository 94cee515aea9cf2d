"""Benchmark: `make walk` as a newcomer types it, timed end to end (the README's first
command: the 20 s walk over DDS with the recorder, then its report: figures, snapshots,
the video, the html page), with where the time went: start-up (processes, discovery,
lifecycle), the walk, the report. Writes ``bench/results/make_walk.json``. Asserts nothing.

    .venv/bin/python bench/make_walk.py [--repeats 2] [--duration 20]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from benchlib import machine, save

ROOT = Path(__file__).resolve().parents[1]


def one_walk(duration: float, out: Path, domain: int) -> dict:
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    start = time.perf_counter()
    proc = subprocess.run(['make', 'walk', f'OUT={out}', f'DURATION={duration:g}'], cwd=ROOT,
                          env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    report = json.loads((out / 'report.json').read_text()) if (out / 'report.json').is_file() \
        else {}
    walk = report.get('wall_time_s')
    orchestration = report.get('orchestration_wall_time_s')
    summary = next((line for line in proc.stdout.splitlines() if ' -> ' in line), '')
    return {'wall_s': wall, 'exit_code': proc.returncode, 'summary': summary,
            'walk_s': walk,
            'startup_s': None if walk is None or orchestration is None else orchestration - walk,
            'report_s': None if orchestration is None else wall - orchestration,
            'fell': report.get('fell'), 'real_time_factor': report.get('real_time_factor')}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeats', type=int, default=2)
    parser.add_argument('--duration', type=float, default=20.0)
    parser.add_argument('--domain', type=int, default=74)
    parser.add_argument('--out', type=Path, default=Path('bench/results/make_walk.json'))
    args = parser.parse_args()
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            runs.append(one_walk(args.duration, Path(tmp) / f'walk_{i}', args.domain))
            r = runs[-1]
            print(f"make walk {i + 1}: {r['wall_s']:.1f} s (start-up {r['startup_s']:.1f}, walk "
                  f"{r['walk_s']:.1f}, report {r['report_s']:.1f}), exit {r['exit_code']}",
                  flush=True)
    result = {'machine': machine(), 'duration_s': args.duration, 'runs': runs,
              'median_wall_s': statistics.median(r['wall_s'] for r in runs)}
    save(args.out, result)
    print(f"make walk ({args.duration:g} s): median {result['median_wall_s']:.1f} s of wall "
          f"clock -> {args.out}")


if __name__ == '__main__':
    main()
