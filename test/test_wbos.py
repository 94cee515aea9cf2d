"""WBOS identities (eqs. 1-5, 11): the torque realises the task accelerations exactly."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from biped_core.dynamics import compute_terms, gravity_vector
from biped_core.errors import ControlError
from biped_core.side import Side
from biped_core.tasks import walking_task_space
from biped_core.wbos import (constrained_dynamics, contact_force, contact_projection,
                             ground_reaction_force, wbos_terms_reference, wbos_torque)

from conftest import mirror_joints, mirror_q, mirror_v, random_configuration

seeds = st.integers(min_value=0, max_value=2 ** 32 - 1)
sides = st.sampled_from(list(Side))


def problem(robot, seed: int, stance: Side):
    rng = np.random.default_rng(seed)
    q = random_configuration(robot, rng)
    v = rng.normal(0.0, 1.0, robot.nv)
    u = rng.normal(0.0, 5.0, 6)
    terms = compute_terms(robot, q, v)
    ts = walking_task_space(terms, stance.other)
    return q, v, u, terms, ts, terms.feet[stance]


def solve(terms, ts, contact, u, max_condition_number=1e12):
    """The fast WBOS torque for a stance contact and task space."""
    return wbos_torque(terms.A, terms.h, contact.jacobian, contact.drift, ts.jacobian,
                       ts.drift, u, max_condition_number=max_condition_number)


@settings(max_examples=150, deadline=None)
@given(seed=seeds, stance=sides)
def test_torque_gives_task_accelerations_u_and_zero_stance_acceleration(robot, seed, stance):
    _, _, u, terms, ts, contact = problem(robot, seed, stance)
    sol = solve(terms, ts, contact, u)
    v_dot, _ = constrained_dynamics(terms.A, terms.h, contact.jacobian, contact.drift, sol.tau)
    np.testing.assert_allclose(ts.jacobian @ v_dot + ts.drift, u, atol=1e-8)
    np.testing.assert_allclose(contact.jacobian @ v_dot + contact.drift, 0.0, atol=1e-8)


@settings(max_examples=60, deadline=None)
@given(seed=seeds, stance=sides)
def test_fast_path_equals_the_term_by_term_eqs_2_to_5(robot, seed, stance):
    q, _, u, terms, ts, contact = problem(robot, seed, stance)
    g = gravity_vector(robot, q)
    ref = wbos_terms_reference(terms.A, terms.h - g, g, contact.jacobian, contact.drift,
                               ts.jacobian, ts.drift, u)
    sol = solve(terms, ts, contact, u)
    scale = max(1.0, np.abs(ref.tau).max())
    np.testing.assert_allclose(sol.tau, ref.tau, atol=1e-8 * scale)
    np.testing.assert_allclose(ref.Lambda, ref.Lambda.T, atol=1e-8 * np.abs(ref.Lambda).max())
    assert np.all(np.linalg.eigvalsh(0.5 * (ref.Lambda + ref.Lambda.T)) > 0.0)


@settings(max_examples=60, deadline=None)
@given(seed=seeds, stance=sides)
def test_eq_11_grf_equals_constraint_force_of_the_same_solution(robot, seed, stance):
    _, _, u, terms, ts, contact = problem(robot, seed, stance)
    sol = solve(terms, ts, contact, u)
    _, force = constrained_dynamics(terms.A, terms.h, contact.jacobian, contact.drift, sol.tau)
    np.testing.assert_allclose(ground_reaction_force(terms.A, terms.h, contact.jacobian,
                                                     contact.drift, sol.tau), force, atol=1e-8)
    np.testing.assert_allclose(contact_force(contact_projection(terms.A_inv, contact.jacobian),
                                             terms.h, contact.drift, sol.tau),
                               force, atol=1e-8)
    np.testing.assert_allclose(sol.grf, force, atol=1e-8)        # the solver's own F_c


def test_static_grf_carries_the_robot_weight(robot):
    """At rest with zero task acceleration the stance force balances gravity (eq. 12)."""
    rng = np.random.default_rng(3)
    q = random_configuration(robot, rng, tilt=0.0)
    v = np.zeros(robot.nv)
    terms = compute_terms(robot, q, v)
    ts = walking_task_space(terms, Side.LEFT)
    c = terms.feet[Side.RIGHT]
    u = np.zeros(6)
    sol = solve(terms, ts, c, u)
    force = sol.grf
    # CoM z acceleration is zero, so F_z = m g exactly (eq. 12 with z_dd = 0).
    assert force[2] == pytest.approx(robot.total_mass_kg * 9.81, rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(seed=seeds)
def test_left_stance_solution_mirrors_right_stance_solution(robot, seed):
    rng = np.random.default_rng(seed)
    q = random_configuration(robot, rng)
    v = rng.normal(0.0, 1.0, robot.nv)
    u = rng.normal(0.0, 5.0, 6)
    mirror_u = u * np.array([1, 1, -1, 1, -1, 1])   # [z, pitch, roll, x, y, z]: roll, y flip
    taus = []
    for qq, vv, uu, stance in ((q, v, u, Side.LEFT),
                               (mirror_q(robot, q), mirror_v(robot, v), mirror_u, Side.RIGHT)):
        terms = compute_terms(robot, qq, vv)
        ts = walking_task_space(terms, stance.other)
        c = terms.feet[stance]
        taus.append(solve(terms, ts, c, uu).tau)
    scale = max(1.0, np.abs(taus[0]).max())
    np.testing.assert_allclose(taus[1], mirror_joints(robot, taus[0]), atol=1e-9 * scale)


def test_ill_conditioned_task_space_is_refused_with_its_condition_number(robot):
    q, _, u, terms, ts, contact = problem(robot, 11, Side.LEFT)
    with pytest.raises(ControlError, match=r'ill-conditioned: cond = .* > 10'):
        wbos_torque(terms.A, terms.h, contact.jacobian, contact.drift, ts.jacobian,
                    ts.drift, u, max_condition_number=10.0)
    singular = ts.jacobian.copy()
    singular[5] = singular[4]
    with pytest.raises(ControlError):
        wbos_torque(terms.A, terms.h, contact.jacobian, contact.drift, singular,
                    ts.drift, u)


def test_condition_number_is_the_one_norm_condition_of_the_task_matrix(robot):
    _, _, u, terms, ts, contact = problem(robot, 5, Side.RIGHT)
    sol = solve(terms, ts, contact, u)
    # G = J_t A^-1 N_c^T S^T from the explicit projection, independently of the solver
    G = (ts.jacobian @ contact_projection(terms.A_inv, contact.jacobian).A_inv_NcT)[:, 6:]
    np.testing.assert_allclose(sol.G_inv @ G, np.eye(6), atol=1e-9)
    assert sol.condition_number == pytest.approx(np.linalg.cond(G, 1), rel=1e-9)


@settings(max_examples=30, deadline=None)
@given(seed=seeds, stance=sides)
def test_solution_grf_is_eq_11_for_any_torque(robot, seed, stance):
    """The affine form the controller uses equals eq. (11) for any torque, not only tau."""
    _, _, u, terms, ts, contact = problem(robot, seed, stance)
    sol = solve(terms, ts, contact, u)
    tau = np.random.default_rng(seed).normal(0.0, 30.0, 6)
    np.testing.assert_allclose(sol.contact_force(tau),
                               contact_force(contact_projection(terms.A_inv, contact.jacobian),
                                             terms.h, contact.drift, tau),
                               atol=1e-8)
