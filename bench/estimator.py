"""Benchmark: the state estimator's cost per update and its error against the truth.

Cost: the sensor frames of a ``--duration`` s walk through StateEstimator.update with the
compiled predict/correct (biped_native) and the numpy reference, interleaved in ``--passes``
passes (median and p99 per update). Error: the same walk's estimate against the simulator's
truth after the settle time (height, horizontal velocity, tilt: RMS and max), on the
estimate and, for comparison, with the paper's sensor noise. The 300 s flat walk and the
paper's scenarios on the estimate are in bench/paper.py's results (``estimator`` of each
run). Writes ``bench/results/estimator.json``. Asserts nothing.

    .venv/bin/python bench/estimator.py [--duration 20] [--passes 5]
"""
from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from benchlib import save
from biped_cli.stack import load_stack_config
from biped_core.estimator import StateEstimator
from biped_core.model import RobotModel
from biped_core.params import build
from biped_core.resources import default_config, default_urdf
from biped_sim.report import estimator_errors
from biped_sim.runner import CoreLoop
from biped_sim.scenario import ScenarioConfig


def walk(duration_s: float, noise: bool) -> tuple[list, dict]:
    """The frames the estimator read in a closed-loop walk on the estimate, and its errors."""
    stack = load_stack_config(default_config())
    scenario = build(ScenarioConfig, {'duration_s': duration_s, 'noise.enabled': noise})
    loop = CoreLoop(default_urdf(), stack.sim, stack.walking, scenario,
                    estimator=stack.estimator)
    frames, sense = [], loop.sim.sense
    loop.sim.sense = lambda: frames.append(sense()) or frames[-1]
    result = loop.run()
    errors = estimator_errors(result.trace.arrays(), scenario.settle_time_s)
    return frames, {'fell': result.fell, 'fault': result.fault, **(errors or {})}


def cost(frames: list, passes: int) -> dict[str, dict[str, float]]:
    stack = load_stack_config(default_config())
    model = RobotModel(default_urdf())
    times: dict[str, list[float]] = {'compiled': [], 'numpy': []}
    for _ in range(passes):
        for backend in times:
            estimator = StateEstimator(model, dataclasses.replace(stack.estimator,
                                                                  kalman_backend=backend))
            for frame in frames:
                start = time.perf_counter()
                estimator.update(frame)
                times[backend].append(time.perf_counter() - start)
    return {b: {'median_us': float(np.median(t) * 1e6),
                'p99_us': float(np.percentile(t, 99) * 1e6)} for b, t in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=20.0)
    parser.add_argument('--passes', type=int, default=5)
    parser.add_argument('--out', type=Path, default=Path('bench/results/estimator.json'))
    args = parser.parse_args()
    frames, flat = walk(args.duration, noise=False)
    _, noisy = walk(args.duration, noise=True)
    update = cost(frames, args.passes)
    print(f"update: compiled {update['compiled']['median_us']:.1f} us, numpy "
          f"{update['numpy']['median_us']:.1f} us (median)")
    for name, errors in (('flat', flat), ('noise', noisy)):
        if errors.get('samples'):
            print(f"{name}: height RMS {errors['height_error_m']['rms'] * 1e3:.2f} mm, "
                  f"horizontal velocity RMS {errors['horizontal_velocity_error_mps']['rms']:.4f}"
                  f" m/s, tilt RMS {errors['tilt_error_deg']['rms']:.3f} deg")
    save(args.out, {'duration_s': args.duration, 'passes': args.passes,
                    'frames': len(frames), 'update_us': update,
                    'errors': {'flat': flat, 'noise': noisy}})
    print(f'-> {args.out}')


if __name__ == '__main__':
    main()
