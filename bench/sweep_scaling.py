"""Benchmark: sweep throughput, trials per minute, by executor and number of workers.

One fixed small push sweep (``--directions`` x ``--phases`` x 1 seed, right swing, coarse
bisection) run by ``biped sweep push`` as a user runs it, with ``--executor local`` and
``--executor ray`` (a local Ray instance), on 1 and 2 workers, in the order local-1, ray-1,
ray-2, local-2 (a drift of this VM's speed cancels). The
figure is finished trials per minute of the sweep's wall time (start-up of the workers or
of Ray included). From it, the expected throughput on N CPUs is N x the 1-worker rate x the
measured 2-worker efficiency, up to the number of cases a bisection round keeps in flight
(one trial per unfinished case: 192 for the default push sweep). Writes
``bench/results/sweep_scaling.json``. Asserts nothing.

    .venv/bin/python bench/sweep_scaling.py [--directions 4] [--phases 2]
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from benchlib import machine, save

from biped_sim.sweeps.push import PushSweepConfig

DEFAULT_SWEEP_CASES = len(PushSweepConfig().cases())


def sweep(out: Path, executor: str, jobs: int, directions: int, phases: int) -> dict:
    cmd = [sys.executable, '-m', 'biped_cli.main', 'sweep', 'push', '--directions',
           str(directions), '--phases', str(phases), '--seeds', '1', '--swings', 'right',
           '--max-impulse', '20', '--tolerance', '5', '--checks', '0', '--no-progress',
           '--jobs', str(jobs), '--executor', executor, '--out', str(out)]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    report = json.loads((out / 'sweep_push.json').read_text())
    trials = report['trials'] + 1                    # and the reference run
    return {'executor': executor, 'jobs': jobs, 'trials': trials,
            'wall_time_s': report['wall_time_s'],
            'trials_per_minute': 60.0 * trials / report['wall_time_s'],
            'failed_trials': report['failed_trials'], 'cases': report['cases']}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--directions', type=int, default=4)
    parser.add_argument('--phases', type=int, default=2)
    parser.add_argument('--out', type=Path, default=Path('bench/results/sweep_scaling.json'))
    args = parser.parse_args()
    arms = [('local', 1), ('ray', 1), ('ray', 2), ('local', 2)]     # ABBA: drift cancels
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for executor, jobs in arms:
            runs.append(sweep(Path(tmp) / f'{executor}_{jobs}', executor, jobs,
                              args.directions, args.phases))
            print({k: v for k, v in runs[-1].items() if k != 'cases'}, flush=True)
    rate = {f"{r['executor']}_{r['jobs']}": r['trials_per_minute'] for r in runs}
    efficiency = {ex: rate[f'{ex}_2'] / (2.0 * rate[f'{ex}_1']) for ex in ('local', 'ray')}
    identical = all(r['cases'] == runs[0]['cases'] for r in runs)
    expected = {ex: {str(n): n * rate[f'{ex}_1'] * efficiency[ex] for n in (8, 32, 128)}
                for ex in ('local', 'ray')}
    save(args.out, {'directions': args.directions, 'phases': args.phases,
                    'runs': [{k: v for k, v in r.items() if k != 'cases'} for r in runs],
                    'trials_per_minute': rate, 'two_worker_efficiency': efficiency,
                    'identical_trials': identical, 'default_sweep_cases': DEFAULT_SWEEP_CASES,
                    'expected_trials_per_minute': expected, 'cpu_count': machine()['cores']})
    print(f'trials per minute: {rate}; 2-worker efficiency: {efficiency}; identical trials '
          f'on every executor: {identical}')


if __name__ == '__main__':
    main()
