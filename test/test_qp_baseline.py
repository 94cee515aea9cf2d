"""The QP baseline (TSID formulation) equals WBOS when no inequality is active, and keeps its
bounds when one is (docs/qp_baseline.md)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from biped_cli.stack import StackConfig
from biped_core.config import ControllerConfig
from biped_core.controller import ControlOutput
from biped_core.dynamics import compute_terms
from biped_core.errors import ControlError
from biped_core.model import RobotModel
from biped_core.params import build
from biped_core.planner import SwingReference
from biped_sim.qp_baseline import FZ_ROW, QpConfig, QpController
from biped_sim.runner import CoreLoop
from biped_sim.scenario import ScenarioConfig
from biped_core.side import Side
from biped_core.state import RobotState
from biped_core.tasks import walking_task_space
from biped_core.wbos import constrained_dynamics

WALK_S = 2.0
AGREEMENT = 1e-6         # max |tau_QP - tau_WBOS| / max |tau_WBOS|


@dataclass(frozen=True)
class Tick:
    state: RobotState
    reference: SwingReference   # what the closed-loop controller was given
    wbos: ControlOutput


@pytest.fixture(scope='module')
def walk(urdf_path, stack_config: StackConfig) -> list[Tick]:
    """Closed-loop flat walk under the WBOS controller, through the core runner's cycle."""
    loop = CoreLoop(urdf_path, stack_config.sim, stack_config.walking,
                    build(ScenarioConfig, {'duration_s': WALK_S}), message_path='python')
    ticks: list[Tick] = []
    loop.run(on_cycle=lambda state, cycle: ticks.append(
        Tick(state, cycle.reference, cycle.command.control)))
    assert {t.reference.stance_side for t in ticks} == set(Side), 'the walk must take steps'
    return ticks


def relative_difference(tau: np.ndarray, tau_ref: np.ndarray) -> float:
    return float(np.abs(tau - tau_ref).max() / np.abs(tau_ref).max())


def run_qp(urdf_path, config: ControllerConfig, ticks: list[Tick],
           qp_config: QpConfig = QpConfig()) -> list:
    """One QP controller (own model, warm-started) over the ticks in time order."""
    qp = QpController(RobotModel(urdf_path), config, qp_config)
    return [qp.compute(t.state, t.reference) for t in ticks]


def test_qp_torque_equals_wbos_torque_when_no_inequality_is_active(urdf_path, stack_config,
                                                                   walk):
    outputs = run_qp(urdf_path, stack_config.controller, walk)
    free = [(t, out) for t, out in zip(walk, outputs) if not out.inequality_active]
    assert len(free) > 0.9 * len(walk)
    worst = max(relative_difference(out.torque_nm, t.wbos.torque_unsaturated_nm)
                for t, out in free)
    assert worst < AGREEMENT
    for t, out in free:
        np.testing.assert_allclose(out.task_acceleration, t.wbos.task_acceleration, atol=1e-5)
        np.testing.assert_allclose(out.contact_force_world, t.wbos.predicted_grf_world,
                                   atol=1e-4)


def test_regularisation_moves_the_torque_far_less_than_the_agreement_tolerance(
        urdf_path, stack_config, walk):
    ticks = walk[::10]
    plain = run_qp(urdf_path, stack_config.controller, ticks,
                   build(QpConfig, {'regularization': 0.0}))
    regularised = run_qp(urdf_path, stack_config.controller, ticks)
    shift = max(relative_difference(r.torque_nm, p.torque_nm)
                for p, r in zip(plain, regularised))
    assert shift < 0.1 * AGREEMENT


def test_torque_bounds_hold_and_tracking_beats_saturated_wbos_when_they_bind(
        urdf_path, stack_config, walk):
    robot = RobotModel(urdf_path)
    ticks = walk[::5]
    peak = max(float(np.max(np.abs(t.wbos.torque_unsaturated_nm) / robot.limits.effort_nm))
               for t in ticks)
    scale = 0.6 * peak                    # the bounds bind on the largest torques
    tau_max = scale * robot.limits.effort_nm
    outputs = run_qp(urdf_path, stack_config.controller, ticks,
                     build(QpConfig, {'torque_limit_scale': scale}))
    bound = [(t, out) for t, out in zip(ticks, outputs) if out.active[FZ_ROW + 1:].any()]
    assert len(bound) > 10
    compared = 0
    for t, out in bound:
        assert np.all(np.abs(out.torque_nm) <= tau_max + 1e-6)
        cost_qp = np.sum((out.task_acceleration - out.task_acceleration_command) ** 2)
        clipped = np.clip(t.wbos.torque_unsaturated_nm, -tau_max, tau_max)
        task_acc, force = task_acceleration_under(robot, t, clipped)
        if force[2] < stack_config.controller.safety.min_normal_force_n:
            continue                      # the clipped torque is not a feasible QP point
        cost_clipped = np.sum((task_acc - out.task_acceleration_command) ** 2)
        assert cost_qp <= cost_clipped * (1.0 + 1e-6) + 1e-9
        compared += 1
    assert compared > 10


def task_acceleration_under(robot: RobotModel, tick: Tick,
                            tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Task accelerations and stance force that torque ``tau`` produces (eq. 1, KKT solve)."""
    terms = compute_terms(robot, *robot.configuration(tick.state))
    stance = tick.reference.stance_side
    ts = walking_task_space(terms, stance.other)
    contact = terms.feet[stance]
    v_dot, force = constrained_dynamics(terms.A, terms.h, contact.jacobian, contact.drift, tau)
    return ts.jacobian @ v_dot + ts.drift, force


def test_contact_force_stays_in_the_friction_pyramid_and_above_f_min(urdf_path,
                                                                     stack_config, walk):
    qp_config = QpConfig()
    outputs = run_qp(urdf_path, stack_config.controller, walk[::10], qp_config)
    mu = qp_config.friction_coefficient / np.sqrt(2.0)
    f_min = stack_config.controller.safety.min_normal_force_n
    for out in outputs:
        fx, fy, fz = out.contact_force_world
        assert fz >= f_min - 1e-6
        assert max(abs(fx), abs(fy)) <= mu * fz + 1e-6


def test_infeasible_bounds_raise_control_error_naming_the_solver_status(urdf_path,
                                                                        stack_config, walk):
    config = build(ControllerConfig, {'safety.min_normal_force_n': 300.0})   # > m g
    qp = QpController(RobotModel(urdf_path), config,
                      build(QpConfig, {'torque_limit_scale': 1e-3}))
    tick = walk[len(walk) // 2]
    with pytest.raises(ControlError, match=r'QP not solved: PROXQP_\w+ after \d+ outer'):
        qp.compute(tick.state, tick.reference)
