"""The unilateral-contact guard (controller.py): the stance foot may only push. It corrects
the CoM-height command exactly, refuses (an error, not a silent pull) when it cannot, and
holds again after torque clipping."""
from __future__ import annotations

import dataclasses

import eigenpy
import numpy as np
import pytest

from biped_core.config import ControllerConfig
from biped_core.controller import WbosController
from biped_core.errors import ControlError
from biped_core.params import build
from biped_core.planner import SwingReference
from biped_core.side import Side
from biped_core.wbos import WbosSolution, constrained_dynamics
from biped_core.dynamics import compute_terms
from biped_sim.plant import MujocoSim

F_MIN = 30.0


def controller(robot, **overrides) -> WbosController:
    return WbosController(robot, build(ControllerConfig, {'safety.min_normal_force_n': F_MIN,
                                                          **overrides}))


def solution(tau, grf, dgrf_du, g_inv=None) -> WbosSolution:
    """A WBOS solution with d tau / d u = g_inv (default I): F_c(tau) is then affine in tau
    with slope dgrf_du @ g_inv^-1."""
    g_inv = np.eye(6) if g_inv is None else g_inv
    return WbosSolution(tau=np.array(tau, float), condition_number=1.0, G_inv=g_inv,
                        grf=np.array(grf, float), grf_per_task_acceleration=np.array(dgrf_du),
                        lu_G_inv=eigenpy.PartialPivLU(g_inv))


def test_a_pushing_foot_is_left_alone(robot):
    sol = solution(np.ones(6), [0.0, 0.0, 200.0], np.zeros((3, 6)))
    tau, u, grf, corrected = controller(robot)._keep_contact_unilateral(sol, np.zeros(6))
    assert not corrected and tau is sol.tau and grf[2] == 200.0


def test_a_pull_is_corrected_exactly_through_the_com_height_command_alone(robot):
    dgrf = np.zeros((3, 6))
    dgrf[2] = [29.1, 3.0, -2.0, 1.0, 0.5, -0.5]                 # [kg]: d F_z / d u
    sol = solution(np.zeros(6), [1.0, 2.0, -40.0], dgrf)
    u = np.arange(6.0)
    tau, u_new, grf, corrected = controller(robot)._keep_contact_unilateral(sol, u)
    assert corrected and grf[2] == pytest.approx(F_MIN)
    assert u_new[0] == pytest.approx(u[0] + 70.0 / 29.1) and (u_new[1:] == u[1:]).all()
    np.testing.assert_allclose(sol.contact_force(tau), grf)     # eq. (11) at the new torque


def test_no_correction_possible_is_an_error_not_a_silent_pull(robot):
    dgrf = np.zeros((3, 6))
    dgrf[2, 0] = -5.0                                          # raising u_z pulls harder
    sol = solution(np.zeros(6), [0.0, 0.0, -40.0], dgrf)
    with pytest.raises(ControlError, match=r'stance foot would be pulled.*-40.0 N.*must be > 0'):
        controller(robot)._keep_contact_unilateral(sol, np.zeros(6))


def test_after_clipping_the_free_joints_restore_the_normal_force(robot):
    limit = robot.limits.effort_nm
    dgrf = np.zeros((3, 6))
    dgrf[2] = [1.0, -1.0, 0.0, 2.0, 0.0, 0.0]                  # F_z per N m of each joint
    tau_clipped = limit.copy()                                  # all at +limit
    tau_clipped[1] = -limit[1]                                  # joint 1 at -limit
    tau_clipped[3] = 0.0                                        # joint 3 free
    sol = solution(tau_clipped, [0.0, 0.0, F_MIN - 20.0], dgrf)
    tau, grf, changed = controller(robot)._keep_clipped_contact_unilateral(sol, tau_clipped)
    assert changed and grf[2] == pytest.approx(F_MIN)
    assert np.all(np.abs(tau) <= limit)
    # joints 0 and 1 are at the limit the correction would push them past: untouched
    assert tau[0] == tau_clipped[0] and tau[1] == tau_clipped[1] and tau[3] == pytest.approx(10.0)


def test_after_clipping_no_free_joint_is_an_error(robot):
    limit = robot.limits.effort_nm
    dgrf = np.zeros((3, 6))
    dgrf[2] = 1.0                                               # every joint would raise F_z
    sol = solution(limit, [0.0, 0.0, 0.0], dgrf)                # ... but all are at +limit
    with pytest.raises(ControlError, match='no torque within the effort limits'):
        controller(robot)._keep_clipped_contact_unilateral(sol, limit.copy())


@pytest.mark.parametrize('backend', ['compiled', 'numpy'])
def test_on_a_real_state_the_guard_acts_flags_it_and_the_dynamics_agree(robot, urdf_path,
                                                                        stack_config, backend):
    """A CoM-height command that pulls hard (target 0.5 m, stiff gain) on the standing
    robot: the torque sent keeps F_z >= f_min in eq. (1) solved independently (KKT), and
    /wbos/status's contact_corrected is set."""
    state = MujocoSim(urdf_path, stack_config.sim).observe()
    ctrl = controller(robot, **{'backend': backend, 'task.com_height_m': 0.5,
                                'gains.kp': [2.0e4, 400.0, 400.0, 900.0, 900.0, 900.0]})
    ankle = compute_terms(robot, *robot.configuration(state)).feet[Side.RIGHT].position_world
    reference = SwingReference(state.stamp_ns, Side.LEFT, ankle.copy(), np.zeros(3))
    out = ctrl.compute(state, reference)
    assert out.contact_corrected
    terms = compute_terms(robot, *robot.configuration(state))
    contact = terms.feet[Side.LEFT]
    _, force = constrained_dynamics(terms.A, terms.h, contact.jacobian, contact.drift,
                                    out.torque_nm)
    assert force[2] >= F_MIN - 1e-6
    np.testing.assert_allclose(force, out.predicted_grf_world, atol=1e-6)
    here = float(terms.com.position_world[2])                  # the CoM where it stands
    ctrl.reconfigure(dataclasses.replace(ctrl.config, task=dataclasses.replace(
        ctrl.config.task, com_height_m=here)))
    assert not ctrl.compute(state, reference).contact_corrected


def test_a_correction_that_lands_on_f_min_to_round_off_is_accepted(robot):
    """After clipping, the least-norm correction lands on f_min up to round-off; a force a
    hair below f_min must not be reported as impossible."""
    limit = robot.limits.effort_nm
    dgrf = np.zeros((3, 6))
    dgrf[2] = [1.0 / 3.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    tau = limit.copy()
    tau[0] = 0.1
    sol = solution(tau, [0.0, 0.0, F_MIN - 1e-9], dgrf)
    out, grf, _ = controller(robot)._keep_clipped_contact_unilateral(sol, tau)
    assert grf[2] >= F_MIN - 1e-6


MU = 0.7


def test_a_force_inside_the_friction_cone_is_left_alone(robot):
    ctrl = controller(robot, **{'safety.max_friction_ratio': MU})
    assert not ctrl._friction_exceeded(np.array([0.69 * 100.0, 0.0, 100.0]))
    assert not ctrl._friction_exceeded(np.array([-40.0, 45.0, 100.0]))     # |F_t| 60.2 N
    assert ctrl._friction_exceeded(np.array([50.0, -50.0, 100.0]))         # |F_t| 70.7 N


def test_a_sliding_force_is_put_on_the_cone_by_the_least_change_of_posture_and_swing(robot):
    """|F_t| > mu F_z: the posture and swing accelerations (not z_CoM) change by the least
    norm that puts the force on the cone's edge in the direction it had."""
    rng = np.random.default_rng(3)
    dgrf = rng.normal(0.0, 10.0, (3, 6))                        # [kg]: d F_c / d u
    g_inv = np.eye(6) + 0.1 * rng.normal(size=(6, 6))
    sol = solution(rng.normal(size=6), [-300.0, 120.0, 150.0], dgrf, g_inv)
    u = np.arange(6.0)
    ctrl = controller(robot, **{'safety.max_friction_ratio': MU})
    tau, u_new, grf = ctrl._keep_contact_in_friction_cone(sol, u, sol.tau, sol.grf)
    assert np.hypot(grf[0], grf[1]) == pytest.approx(MU * grf[2])
    direction = sol.grf[:2] / np.hypot(*sol.grf[:2])
    np.testing.assert_allclose(grf[:2] / np.hypot(*grf[:2]), direction, atol=1e-12)
    assert u_new[0] == u[0]                                     # z_CoM is not touched
    np.testing.assert_allclose(sol.contact_force(tau), grf, atol=1e-9)   # eq. (11) agrees
    np.testing.assert_allclose(tau, sol.tau + g_inv @ (u_new - u), atol=1e-12)
    # least norm: every other solution of the same two equations is longer
    M = dgrf[:2, 1:] - MU * np.outer(direction, dgrf[2, 1:])
    target = MU * sol.grf[2] * direction - sol.grf[:2]
    null = np.linalg.svd(M)[2][2:]                              # (3, 5) null space of M
    for k in range(3):
        other = (u_new - u)[1:] + null[k]
        np.testing.assert_allclose(M @ other, target, atol=1e-9)
        assert np.linalg.norm(other) > np.linalg.norm((u_new - u)[1:])


@pytest.mark.parametrize('backend', ['compiled', 'numpy'])
def test_on_a_real_state_the_friction_guard_keeps_the_foot_from_sliding(robot, urdf_path,
                                                                        stack_config, backend):
    """A swing target to the side asks for a sideways stance force of 0.64 F_z on the
    standing robot: with mu = 0.3 the torque sent puts it on the cone's edge in eq. (1)
    solved independently (KKT), and the correction is flagged; without the guard (mu = 10)
    the force is left as the tasks ask (no torque saturates in either)."""
    state = MujocoSim(urdf_path, stack_config.sim).observe()
    terms = compute_terms(robot, *robot.configuration(state))
    ankle = terms.feet[Side.RIGHT].position_world
    reference = SwingReference(state.stamp_ns, Side.LEFT, ankle + [0.0, -0.1, 0.05],
                               np.zeros(3))
    contact = terms.feet[Side.LEFT]

    def tangential_over_normal(mu: float) -> tuple[float, bool]:
        out = controller(robot, **{'backend': backend,
                                   'safety.max_friction_ratio': mu}).compute(state, reference)
        _, force = constrained_dynamics(terms.A, terms.h, contact.jacobian, contact.drift,
                                        out.torque_nm)
        np.testing.assert_allclose(force, out.predicted_grf_world, atol=1e-6)
        assert not out.saturated
        return float(np.hypot(force[0], force[1]) / force[2]), out.contact_corrected

    free, flagged_free = tangential_over_normal(10.0)
    assert free > 0.6 and not flagged_free
    guarded, flagged = tangential_over_normal(0.3)
    assert guarded == pytest.approx(0.3, abs=1e-6) and flagged


def test_a_sliding_force_the_tasks_cannot_move_is_an_error_not_a_slide(robot):
    dgrf = np.zeros((3, 6))
    dgrf[2, 0] = 29.1                           # only z_CoM moves the force, and only F_z
    sol = solution(np.zeros(6), [200.0, 0.0, 100.0], dgrf)
    ctrl = controller(robot, **{'safety.max_friction_ratio': MU})
    with pytest.raises(ControlError, match=r'outside the friction cone \(mu = 0.7\).*cannot'):
        ctrl._keep_contact_in_friction_cone(sol, np.zeros(6), sol.tau, sol.grf)
