"""Benchmark: the core closed loop of a git revision (A) against the working tree (B).

This VM's speed drifts by up to 2.5x within minutes, so two separate benchmark runs cannot
tell a 10 % change. This runs A and B back to back, ``--repeats`` times, alternating which
goes first, each for ``--duration`` simulated seconds of the flat scenario, and reports the
median of the per-pair ratios B/A (> 1: the working tree is faster). A is
``src/biped_core`` of ``--ref`` extracted with ``git archive`` and imported under another
name; both use the working tree's URDF and config (so the comparison is of code only).
Asserts nothing.

    .venv/bin/python bench/ab_core.py [--ref HEAD | --ref-dir DIR] [--duration 3] [--repeats 8]
"""
from __future__ import annotations

import argparse
import gc
import importlib
import io
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

from biped_core.resources import default_config, default_urdf

OLD_NAME = 'biped_core_ref'


def import_ref(ref: str | None, ref_dir: Path | None, into: Path):
    """``src/biped_core/biped_core`` at git revision ``ref`` (or the package directory
    ``ref_dir``) as the package ``biped_core_ref``."""
    if ref_dir is not None:
        shutil.copytree(ref_dir, into / OLD_NAME)
    else:
        root = Path(__file__).resolve().parents[1]
        blob = subprocess.run(['git', 'archive', ref, 'src/biped_core/biped_core'], cwd=root,
                              check=True, capture_output=True).stdout
        with tarfile.open(fileobj=io.BytesIO(blob)) as tar:
            tar.extractall(into, filter='data')
        (into / 'src' / 'biped_core' / 'biped_core').rename(into / OLD_NAME)
    sys.path.insert(0, str(into))
    return importlib.import_module(OLD_NAME)


def core_loop(package: str, duration_s: float):
    config = importlib.import_module(f'{package}.config')
    params = importlib.import_module(f'{package}.params')
    runner = importlib.import_module(f'{package}.runner')
    scenario = importlib.import_module(f'{package}.scenario')
    return runner.CoreLoop(default_urdf(), config.load_stack_config(default_config()),
                           params.build(scenario.ScenarioConfig, {'duration_s': duration_s}))


def real_time_factor(loop) -> float:
    gc.collect()
    gc.freeze()                           # as `biped walk --mode core` does
    start = time.perf_counter()
    result = loop.run()
    wall = time.perf_counter() - start
    if result.fell:
        raise SystemExit('the robot fell: not a speed comparison')
    return result.sim_time_s / wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--ref', default='HEAD', help='git revision of A (default HEAD)')
    parser.add_argument('--ref-dir', type=Path, default=None,
                        help='instead of --ref: a biped_core package directory as A')
    parser.add_argument('--duration', type=float, default=3.0)
    parser.add_argument('--repeats', type=int, default=8)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        import_ref(args.ref, args.ref_dir, Path(tmp))
        ratios, a_rtf, b_rtf = [], [], []
        for i in range(args.repeats):
            loops = {'A': core_loop(OLD_NAME, args.duration),
                     'B': core_loop('biped_core', args.duration)}
            rtf = {}
            for name in ('AB' if i % 2 == 0 else 'BA'):
                rtf[name] = real_time_factor(loops[name])
            a_rtf.append(rtf['A'])
            b_rtf.append(rtf['B'])
            ratios.append(rtf['B'] / rtf['A'])
            print(f"pair {i + 1}: A ({args.ref_dir or args.ref}) {rtf['A']:.2f}x, B (working tree) "
                  f"{rtf['B']:.2f}x, B/A {ratios[-1]:.3f}", flush=True)
    print(f'B/A real-time factor, median over {len(ratios)} pairs: '
          f'{statistics.median(ratios):.3f} (best A {max(a_rtf):.2f}x, best B '
          f'{max(b_rtf):.2f}x)')


if __name__ == '__main__':
    main()
