"""Benchmark: WBOS controller tick vs a QP whole-body controller (TSID formulation) on
identical closed-loop states, with the Pinocchio floor and the planner tick for scale.

Records ``--duration`` simulated seconds of the flat walk under the WBOS controller (the
core loop, stepped as CoreLoop.run does), then times on every recorded state, interleaved
(per state, in an order rotated state by state) and after a warm-up pass:
  wbos     WbosController.compute (state -> saturated torque, everything included)
  floor    the Pinocchio calls compute_terms makes, on precomputed (q, v)
  qp       QpController.compute (same compute_terms, tasks, eq. 6; ProxQP dense, warm start)
  planner  FootPlacementPlanner.update (a fresh planner per pass, states in time order)
Each method has its own RobotModel, so each pays the state -> (q, v) conversion (the floor
excepted) and no method reads another's Pinocchio data. Reports median and p99 [us], the
p99/median spread, the ratios WBOS/floor and QP/WBOS, and the agreement of the QP torque
with the WBOS unsaturated torque on states where no QP inequality is active and no WBOS
contact guard acted (its friction cone is not the QP's pyramid, docs/qp_baseline.md). Writes
``bench/results/qp_vs_wbos.json``. Not a test: it asserts nothing.

    .venv/bin/python bench/qp_vs_wbos.py [--duration 12] [--passes 3]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Callable

import numpy as np
import pinocchio as pin

from biped_cli.stack import StackConfig, load_stack_config
from biped_core.controller import WbosController
from biped_core.model import RobotModel
from biped_core.params import build
from biped_core.planner import FootPlacementPlanner, SwingReference
from biped_core.resources import default_config, default_urdf
from biped_core.side import Side
from biped_core.state import RobotState
from biped_sim.qp_baseline import FZ_ROW, N_FRICTION, QpConfig, QpController
from biped_sim.runner import CoreLoop
from biped_sim.scenario import ScenarioConfig

from benchlib import machine, save

METHODS = ('wbos', 'floor', 'qp', 'planner')
WARMUP_STATES = 1000


def record(stack: StackConfig, duration_s: float) -> list[tuple[RobotState, SwingReference]]:
    """(state, reference given to the controller) of every tick of a flat walk."""
    loop = CoreLoop(default_urdf(), stack.sim, stack.walking,
                    build(ScenarioConfig, {'duration_s': duration_s}), message_path='python')
    pairs: list[tuple[RobotState, SwingReference]] = []
    loop.run(on_cycle=lambda state, cycle: pairs.append((state, cycle.reference)))
    return pairs


def pinocchio_floor(model: RobotModel) -> Callable[[np.ndarray, np.ndarray], None]:
    """The Pinocchio calls of dynamics.compute_terms, and nothing else."""
    m, d = model.model, model.data
    frames = tuple(model.contact_frame_id[side] for side in Side)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def run(q: np.ndarray, v: np.ndarray) -> None:
        pin.computeAllTerms(m, d, q, v)
        pin.centerOfMass(m, d, pin.KinematicLevel.ACCELERATION, False)
        for frame in frames:
            pin.getFrameJacobian(m, d, frame, lwa)
            pin.updateFramePlacement(m, d, frame)
            pin.getFrameClassicalAcceleration(m, d, frame, lwa)
    return run


class Bench:
    """The four methods, each on its own model; ``tick`` times them on one state."""

    def __init__(self, stack: StackConfig, pairs: list[tuple[RobotState, SwingReference]],
                 qp_config: QpConfig) -> None:
        self._stack = stack
        self._pairs = pairs
        self._qv = [RobotModel(default_urdf()).configuration(s) for s, _ in pairs]
        self.wbos = WbosController(RobotModel(default_urdf()), stack.controller)
        self.qp_model = RobotModel(default_urdf())
        self.qp = QpController(self.qp_model, stack.controller, qp_config)
        self._floor = pinocchio_floor(RobotModel(default_urdf()))
        self._planner_model = RobotModel(default_urdf())
        self.planner = self.new_planner()

    def new_planner(self) -> FootPlacementPlanner:
        return FootPlacementPlanner(self._planner_model, self._stack.planner)

    def tick(self, k: int, first: int) -> tuple[np.ndarray, object, object]:
        """Times [us] of METHODS on state k, run in an order starting at METHODS[first]."""
        state, reference = self._pairs[k]
        q, v = self._qv[k]
        calls = (lambda: self.wbos.compute(state, reference),
                 lambda: self._floor(q, v),
                 lambda: self.qp.compute(state, reference),
                 lambda: self.planner.update(state))
        times = np.empty(len(METHODS))
        results: list[object] = [None] * len(METHODS)
        clock = time.perf_counter_ns
        for i in range(len(METHODS)):
            j = (first + i) % len(METHODS)
            t0 = clock()
            results[j] = calls[j]()
            times[j] = (clock() - t0) * 1e-3
        return times, results[0], results[2]


def run(stack: StackConfig, duration_s: float, passes: int) -> dict[str, object]:
    pairs = record(stack, duration_s)
    qp_config = QpConfig()
    bench = Bench(stack, pairs, qp_config)
    for k in range(min(WARMUP_STATES, len(pairs))):
        bench.tick(k, k % len(METHODS))
    n = len(pairs)
    times = np.empty((passes, n, len(METHODS)))
    rel_diff = np.full(n, np.nan)
    tau_wbos = np.zeros((n, 6))
    active = np.zeros((n, N_FRICTION + 1 + 6), dtype=bool)
    iterations = np.zeros(n, dtype=int)
    wbos_saturated = np.zeros(n, dtype=bool)
    wbos_corrected = np.zeros(n, dtype=bool)
    margins = np.zeros((n, 3))        # friction ratio / (mu/sqrt 2), f_z, max |tau| / tau_max
    mu = qp_config.friction_coefficient / np.sqrt(2.0)
    effort = qp_config.torque_limit_scale * bench.qp_model.limits.effort_nm
    for p in range(passes):
        bench.planner = bench.new_planner()
        for k in range(n):
            times[p, k], wbos, qp = bench.tick(k, (k + p) % len(METHODS))
            if p:
                continue
            active[k], iterations[k] = qp.active, qp.iterations
            wbos_saturated[k] = wbos.saturated
            wbos_corrected[k] = wbos.contact_corrected
            tau_wbos[k] = wbos.torque_unsaturated_nm
            rel_diff[k] = relative_difference(qp.torque_nm, tau_wbos[k])
            fx, fy, fz = qp.contact_force_world
            margins[k] = (max(abs(fx), abs(fy)) / (mu * fz), fz,
                          np.max(np.abs(qp.torque_nm) / effort))
    unregularised = QpController(RobotModel(default_urdf()), stack.controller,
                                 build(QpConfig, {'regularization': 0.0}))
    rel_diff_plain = np.array([relative_difference(unregularised.compute(s, r).torque_nm, tau)
                               for (s, r), tau in zip(pairs, tau_wbos)])
    return summarise(stack, qp_config, duration_s, passes, times, rel_diff, rel_diff_plain,
                     active, iterations, wbos_saturated, wbos_corrected, margins)


def relative_difference(tau: np.ndarray, tau_ref: np.ndarray) -> float:
    """max |tau - tau_ref| / max |tau_ref|."""
    return float(np.abs(tau - tau_ref).max() / np.abs(tau_ref).max())


def summarise(stack: StackConfig, qp_config: QpConfig, duration_s: float, passes: int,
              times: np.ndarray, rel_diff: np.ndarray, rel_diff_plain: np.ndarray,
              active: np.ndarray,
              iterations: np.ndarray, wbos_saturated: np.ndarray,
              wbos_corrected: np.ndarray, margins: np.ndarray) -> dict[str, object]:
    flat = times.reshape(-1, len(METHODS))
    med = dict(zip(METHODS, np.median(flat, axis=0).tolist()))
    p99 = dict(zip(METHODS, np.percentile(flat, 99, axis=0).tolist()))
    any_active = active.any(axis=1)
    free = ~any_active & ~wbos_corrected
    return {
        'machine': machine(),
        'duration_s': duration_s, 'states': int(times.shape[1]), 'passes': passes,
        'timing_us': {m: {'median': med[m], 'p99': p99[m], 'p99_over_median': p99[m] / med[m]}
                      for m in METHODS},
        'ratios': {'wbos_over_floor_median': med['wbos'] / med['floor'],
                   'wbos_over_floor_p99': p99['wbos'] / p99['floor'],
                   'qp_over_wbos_median': med['qp'] / med['wbos'],
                   'qp_over_wbos_p99': p99['qp'] / p99['wbos']},
        'agreement': {
            'max_relative_torque_difference': float(np.max(rel_diff[free])) if free.any()
            else None,
            'median_relative_torque_difference': float(np.median(rel_diff[free]))
            if free.any() else None,
            'max_relative_torque_difference_without_regularisation':
            float(np.max(rel_diff_plain[free])) if free.any() else None,
            'states_compared': int(free.sum()),
            'states_with_active_inequality': int(any_active.sum()),
            'active_friction': int(active[:, :N_FRICTION].any(axis=1).sum()),
            'active_min_normal_force': int(active[:, FZ_ROW].sum()),
            'active_torque_bound': int(active[:, FZ_ROW + 1:].any(axis=1).sum()),
            'wbos_saturated': int(wbos_saturated.sum()),
            'wbos_guard_acted': int(wbos_corrected.sum()),
        },
        'closest_to_bounds': {
            'max_tangential_over_pyramid': float(margins[:, 0].max()),
            'min_normal_force_n': float(margins[:, 1].min()),
            'min_normal_force_bound_n': stack.controller.safety.min_normal_force_n,
            'max_torque_over_limit': float(margins[:, 2].max()),
        },
        'solver': {'name': 'proxsuite.proxqp.dense', 'eps_abs': qp_config.eps_abs,
                   'eps_rel': 0.0, 'regularization': qp_config.regularization,
                   'friction_coefficient': qp_config.friction_coefficient,
                   'initial_guess': 'WARM_START_WITH_PREVIOUS_RESULT',
                   'iterations_median': float(np.median(iterations)),
                   'iterations_max': int(iterations.max())},
    }


def report(result: dict[str, object], out: Path) -> None:
    m = result['machine']
    print(f"machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}")
    print(f"{result['states']} closed-loop states ({result['duration_s']:.0f} s flat walk), "
          f"{result['passes']} interleaved passes")
    print(f"  {'method':8s} {'median us':>10s} {'p99 us':>10s} {'p99/median':>11s}")
    for name, t in result['timing_us'].items():
        print(f"  {name:8s} {t['median']:10.1f} {t['p99']:10.1f} {t['p99_over_median']:11.2f}")
    r = result['ratios']
    print(f"  WBOS/floor {r['wbos_over_floor_median']:.2f} (median), "
          f"{r['wbos_over_floor_p99']:.2f} (p99);  QP/WBOS {r['qp_over_wbos_median']:.2f} "
          f"(median), {r['qp_over_wbos_p99']:.2f} (p99)")
    a, s = result['agreement'], result['solver']
    diff = a['max_relative_torque_difference']
    print(f"  QP vs WBOS torque, max |dtau| / max |tau| = "
          f"{'n/a' if diff is None else f'{diff:.2e}'} on {a['states_compared']} states; "
          f"{a['states_with_active_inequality']} states had an active inequality")
    plain = a['max_relative_torque_difference_without_regularisation']
    if plain is not None:
        print(f"  same without the regularisation (solver error alone): {plain:.2e}")
    print(f"  ProxQP iterations median {s['iterations_median']:.0f}, max "
          f"{s['iterations_max']}; regularisation {s['regularization']:g}")
    print(f'-> {out}')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=12.0,
                        help='simulated seconds recorded (1000 states per second)')
    parser.add_argument('--passes', type=int, default=3)
    parser.add_argument('--out', type=Path, default=Path('bench/results/qp_vs_wbos.json'))
    args = parser.parse_args()
    result = run(load_stack_config(default_config()), args.duration, args.passes)
    save(args.out, result)
    report(result, args.out)


if __name__ == '__main__':
    main()
