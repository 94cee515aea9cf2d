"""Whole-body operational space (WBOS) control with a point contact, eqs. (1)-(5) and (11).

Constrained dynamics (eq. 1), S = [0 I] selecting the n = 6 actuated joints:
    A qdd + N_c^T (b + g) + J_c^T Lambda_c Jdot_c qd = (S N_c)^T tau
    Lambda_c = (J_c A^-1 J_c^T)^-1,  Jbar_c = A^-1 J_c^T Lambda_c,  N_c = I - Jbar_c J_c.

Task dynamics. From eq. (1), qdd = A^-1 N_c^T (S^T tau - h) - Jbar_c Jdot_c qd, so a task
with r_dd = J_t qdd + Jdot_t qd obeys r_dd = J_t A^-1 N_c^T S^T tau - J_t A^-1 N_c^T h
- J_t Jbar_c Jdot_c qd + Jdot_t qd. With Phi = (S N_c) A^-1 (S N_c)^T, the support-consistent
inverse SNbar = A^-1 (S N_c)^T Phi^+ and J* = J_t SNbar (eq. 3), J_t A^-1 N_c^T S^T = J* Phi,
and tau = J*^T F with F = Lambda* u + mu* + p* (eq. 2) gives r_dd = u when
    Lambda* = (J* Phi J*^T)^-1
    mu*     = Lambda* J_t A^-1 N_c^T b - Lambda* Jdot_t qd + Lambda* J_t Jbar_c Jdot_c qd
    p*      = Lambda* J_t A^-1 N_c^T g.
The printed eq. (3) writes J* Phi b (dimensionally 6x6 times 12) and drops the contact term
Lambda* J_t Jbar_c Jdot_c qd that eq. (1) contributes; the form above is the one derived
from eq. (1) and is checked by tests (task accelerations equal u to 1e-8).

Fast path. Here n_task = n = 6, so J* and Phi are square and invertible away from
singularities, and tau of eq. (5) is the unique torque with r_dd = u under eq. (1): tau =
G^-1 (u - Jdot_t qd + J_t Jbar_c Jdot_c qd + J_t A^-1 N_c^T h) with G = J_t A^-1 N_c^T S^T
(= J* Phi). The same tau, with the stance force and d tau / d u = G^-1, comes from one LU of
the 15 x 15 system of eq. (1)'s six unactuated rows, the stance constraint and the tasks,
in v_dot (12) and the stance force F_c (3):
    A_base v_dot + h_base = J_c,base^T F_c,   J_c v_dot = -Jdot_c qd,   J_t v_dot = u - Jdot_t qd
then tau = A_act v_dot + h_act - J_c,act^T F_c (the actuated rows). No A^-1 is formed. Both
forms are implemented; tests prove they agree (docs/wbos.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import eigenpy
import numpy as np

from .errors import ControlError

N_BASE = 6
_EYE_TASK = np.eye(6)                    # the unit task accelerations


@dataclass(slots=True)
class ContactProjection:
    """Support-consistent quantities of eq. (1) for one stance contact."""

    A_inv: np.ndarray        # (12, 12)
    Lambda_c: np.ndarray     # (3, 3)
    Jc_bar: np.ndarray       # (12, 3)
    A_inv_NcT: np.ndarray    # (12, 12)  A^-1 N_c^T  (= N_c A^-1)


@dataclass(slots=True)
class WbosSolution:
    tau: np.ndarray              # (6,) [N m], unsaturated
    condition_number: float      # 1-norm condition number (LAPACK-style estimate) of
    #                              G = J_t A^-1 N_c^T S^T (6x6)
    G_inv: np.ndarray            # (6, 6) d tau / d u
    grf: np.ndarray              # (3,) stance force at tau (eq. 11, force on the robot) [N]
    grf_per_task_acceleration: np.ndarray   # (3, 6) d F_c / d u [kg]
    lu_G_inv: eigenpy.PartialPivLU          # of G_inv, for d F_c / d tau = (d F_c / d u) G

    def torque_per_task_acceleration(self, task: int) -> np.ndarray:
        """(6,) d tau / d u[task], column ``task`` of G^-1."""
        return self.G_inv[:, task]

    def contact_force(self, tau: np.ndarray) -> np.ndarray:
        """Eq. (11) for torque ``tau``: the force is affine in tau, and tau = tau_0 + G^-1
        (u - u_0) covers every torque (G is invertible), so F_c(tau) = F_c(tau_0)
        + (d F_c / d u) G (tau - tau_0). Force of the ground on the robot [N]."""
        return self.grf + self.grf_per_task_acceleration @ self.lu_G_inv.solve(tau - self.tau)


@dataclass(frozen=True)
class WbosTerms:
    """The explicit operational-space terms of eqs. (2)-(3) (reference implementation)."""

    tau: np.ndarray        # (6,)
    Lambda: np.ndarray     # (6, 6) Lambda*
    mu: np.ndarray         # (6,) mu*
    p: np.ndarray          # (6,) p*
    J_star: np.ndarray     # (6, 6) J*
    Phi: np.ndarray        # (6, 6)


def _lu(M: np.ndarray, what: str) -> eigenpy.PartialPivLU:
    """LU factorisation (Eigen, via eigenpy: a fraction of numpy.linalg's call overhead)."""
    lu = eigenpy.PartialPivLU(M)
    det = lu.determinant()
    if det == 0.0 or not np.isfinite(det):
        raise ControlError(f'{what} matrix is singular or not finite (det = {det:.3g})')
    return lu


def inverse_spd_3x3(M: np.ndarray) -> np.ndarray:
    """Closed-form inverse of a symmetric positive definite 3x3 matrix (adjugate / det)."""
    (a, b, c), (_, e, f), (_, _, i) = M.tolist()
    c00, c01, c02 = e * i - f * f, c * f - b * i, b * f - c * e
    c11, c12, c22 = a * i - c * c, b * c - a * f, a * e - b * b
    det = a * c00 + b * c01 + c * c02
    if not det > 0.0 or not math.isfinite(det):
        raise ControlError(f'contact space inertia is not positive definite (det = {det:.3g})')
    return np.array([[c00, c01, c02], [c01, c11, c12], [c02, c12, c22]]) / det


def contact_projection(A_inv: np.ndarray, Jc: np.ndarray) -> ContactProjection:
    """Lambda_c, Jbar_c and A^-1 N_c^T of eq. (1), given A^-1."""
    Jc_A_inv = Jc @ A_inv                                     # (3, 12)
    Lambda_c = inverse_spd_3x3(Jc_A_inv @ Jc.T)               # (3, 3)
    Jc_bar = Jc_A_inv.T @ Lambda_c                            # (12, 3)
    A_inv_NcT = A_inv - Jc_bar @ Jc_A_inv                     # (12, 12)
    return ContactProjection(A_inv, Lambda_c, Jc_bar, A_inv_NcT)


def wbos_torque(A: np.ndarray, h: np.ndarray, Jc: np.ndarray, dJc_v: np.ndarray,
                Jt: np.ndarray, dJt_v: np.ndarray, u: np.ndarray,
                max_condition_number: float = 1e8) -> WbosSolution:
    """tau such that task accelerations equal u under the stance constraint (eqs. 1-5, 11).

    A (12,12) mass matrix, h = b + g (12,), Jc (3,12), dJc_v = Jdot_c v (3,), Jt (6,12),
    dJt_v (6,), u (6,) task accelerations. One LU of the 15 x 15 system of the module
    docstring, solved for u and for the six unit task accelerations at once (giving G^-1).
    Raises ControlError if the system is singular or G is ill-conditioned beyond
    ``max_condition_number``.
    """
    nv, nt, nc = A.shape[0], Jt.shape[0], Jc.shape[0]
    if nt != nv - N_BASE:
        raise ControlError(f'the fast path needs as many tasks as actuated joints '
                           f'({nv - N_BASE}), got {nt}')
    n = nv + nc                                               # 15: v_dot, F_c
    K = np.zeros((n, n))
    K[:N_BASE, :nv] = A[:N_BASE]
    K[:N_BASE, nv:] = -Jc[:, :N_BASE].T
    K[N_BASE:N_BASE + nt, :nv] = Jt
    K[N_BASE + nt:, :nv] = Jc
    rhs = np.zeros((n, 1 + nt))
    rhs[:N_BASE, 0] = -h[:N_BASE]
    rhs[N_BASE:N_BASE + nt, 0] = u - dJt_v
    rhs[N_BASE + nt:, 0] = -dJc_v
    rhs[N_BASE:N_BASE + nt, 1:] = _EYE_TASK
    x = _lu(K, 'stance and task').solve(rhs)                  # [v_dot; F_c] per column
    T = A[N_BASE:] @ x[:nv] - Jc[:, N_BASE:].T @ x[nv:]      # actuated rows of eq. (1)
    G_inv = T[:, 1:]
    lu_G_inv = _lu(G_inv, 'task space')
    rcond = lu_G_inv.rcond()                   # 1 / cond_1(G^-1) = 1 / cond_1(G), estimated
    cond = 1.0 / rcond if rcond > 0.0 else float('inf')
    if not np.isfinite(cond) or cond > max_condition_number:
        raise ControlError(f'task space is ill-conditioned: cond = {cond:.3g} > '
                           f'{max_condition_number:.3g} (near a kinematic singularity?)')
    return WbosSolution(tau=T[:, 0] + h[N_BASE:], condition_number=cond, G_inv=G_inv,
                        grf=x[nv:, 0], grf_per_task_acceleration=x[nv:, 1:],
                        lu_G_inv=lu_G_inv)


def contact_force_affine(proj: ContactProjection, h: np.ndarray,
                         dJc_v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (11), F_c = -(Jbar_c^T [S^T tau - h] + Lambda_c Jdot_c qd), as offset (3,) and
    d F_c / d tau (3, 6): the force of the ground on the robot is affine in tau."""
    return proj.Jc_bar.T @ h - proj.Lambda_c @ dJc_v, -proj.Jc_bar[N_BASE:].T


def contact_force(proj: ContactProjection, h: np.ndarray, dJc_v: np.ndarray,
                  tau: np.ndarray) -> np.ndarray:
    """Eq. (11) with a precomputed projection; force of the ground on the robot [N]."""
    offset, per_torque = contact_force_affine(proj, h, dJc_v)
    return offset + per_torque @ tau


def wbos_terms_reference(A: np.ndarray, b: np.ndarray, g: np.ndarray, Jc: np.ndarray,
                         dJc_v: np.ndarray, Jt: np.ndarray, dJt_v: np.ndarray,
                         u: np.ndarray) -> WbosTerms:
    """Eqs. (2)-(5) term by term, as in Sentis (2007). Slow; for tests and inspection."""
    n = A.shape[0]
    S = np.hstack([np.zeros((n - N_BASE, N_BASE)), np.eye(n - N_BASE)])   # (6, 12)
    A_inv = np.linalg.inv(A)
    Lambda_c = np.linalg.inv(Jc @ A_inv @ Jc.T)
    Jc_bar = A_inv @ Jc.T @ Lambda_c
    Nc = np.eye(n) - Jc_bar @ Jc
    SNc = S @ Nc                                                          # (6, 12)
    Phi = SNc @ A_inv @ SNc.T                                             # (6, 6)
    SNc_bar = A_inv @ SNc.T @ np.linalg.pinv(Phi)                         # (12, 6)
    J_star = Jt @ SNc_bar                                                 # (6, 6)
    Lambda = np.linalg.inv(J_star @ Phi @ J_star.T)
    Jt_AiNcT = Jt @ A_inv @ Nc.T
    mu = Lambda @ (Jt_AiNcT @ b) - Lambda @ dJt_v + Lambda @ (Jt @ Jc_bar @ dJc_v)
    p = Lambda @ (Jt_AiNcT @ g)
    tau = J_star.T @ (Lambda @ u + mu + p)                                # eq. (5)
    return WbosTerms(tau=tau, Lambda=Lambda, mu=mu, p=p, J_star=J_star, Phi=Phi)


def constrained_dynamics(A: np.ndarray, h: np.ndarray, Jc: np.ndarray, dJc_v: np.ndarray,
                         tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(v_dot, F_c) of A v_dot + h = S^T tau + J_c^T F_c with J_c v_dot + Jdot_c v = 0.

    Solved as one KKT system, independently of the projections above; F_c is the force of
    the ground on the robot, world frame [N].
    """
    n, k = A.shape[0], Jc.shape[0]
    kkt = np.block([[A, -Jc.T], [Jc, np.zeros((k, k))]])
    generalized = np.concatenate([np.zeros(N_BASE), tau]) - h
    sol = np.linalg.solve(kkt, np.concatenate([generalized, -dJc_v]))
    return sol[:n], sol[n:]


def ground_reaction_force(A: np.ndarray, h: np.ndarray, Jc: np.ndarray, dJc_v: np.ndarray,
                          tau: np.ndarray) -> np.ndarray:
    """Eq. (11): F_c = Jbar_c^T [S^T tau - b - g] + Lambda_c Jdot_c qd, sign-corrected.

    As printed, eq. (11) is the force the robot exerts on the ground; eq. (12) uses the force
    on the robot. This returns the force on the robot (world frame) = minus eq. (11).
    """
    return contact_force(contact_projection(np.linalg.inv(A), Jc), h, dJc_v, tau)
