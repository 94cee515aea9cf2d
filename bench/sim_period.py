"""Benchmark: the simulator's physics period compiled (ScenarioSim.act: biped_native._sim's
PlantPeriod) against its Python reference (ScenarioSim.act_reference), in core-runner
walks of the flat scenario, alternating, ``--repeats`` pairs: the median time of one call
each, and of the MuJoCo step inside it. Asserts nothing (test_sim.py holds the two equal
to the bit).

    .venv/bin/python bench/sim_period.py [--duration 3] [--repeats 3] [--out FILE]
"""
from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from benchlib import machine, save
from biped_cli.stack import load_stack_config
from biped_core.params import build
from biped_core.resources import default_config, default_urdf
from biped_sim.runner import CoreLoop
from biped_sim.scenario import ScenarioConfig


def act_median_us(reference: bool, duration_s: float) -> tuple[float, float]:
    """(median us of one act, of its MuJoCo steps) over a walk of ``duration_s``."""
    stack = load_stack_config(default_config())
    loop = CoreLoop(default_urdf(), stack.sim, stack.walking,
                    build(ScenarioConfig, {'duration_s': duration_s}))
    sim, calls, steps = loop.sim, [], []
    act = sim.act_reference if reference else sim.act
    clock = time.perf_counter

    def timed(torque_nm):
        start = clock()
        out = act(torque_nm)
        calls.append(clock() - start)
        if not reference:
            steps.append(sim.plant.step_seconds)
        return out
    sim.act = timed
    loop.run()
    return statistics.median(calls) * 1e6, statistics.median(steps) * 1e6 if steps else 0.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=3.0, help='simulated s per walk')
    parser.add_argument('--repeats', type=int, default=3, help='pairs')
    parser.add_argument('--out', type=Path, default=None)
    args = parser.parse_args()
    compiled, reference, mujoco = [], [], []
    for _ in range(args.repeats):
        act_us, step_us = act_median_us(False, args.duration)
        compiled.append(act_us)
        mujoco.append(step_us)
        reference.append(act_median_us(True, args.duration)[0])
    m = machine()
    out = {'compiled_act_us': compiled, 'reference_act_us': reference,
           'mujoco_step_us': mujoco, 'duration_s': args.duration}
    print(f'{m["cpu"]}, {m["cores"]} cores: one physics period (ScenarioSim.act), medians '
          f'of {args.repeats} walks: compiled {statistics.median(compiled):.1f} us (its MuJoCo '
          f'steps {statistics.median(mujoco):.1f}), Python reference '
          f'{statistics.median(reference):.1f} us')
    if args.out is not None:
        save(args.out, out)


if __name__ == '__main__':
    main()
