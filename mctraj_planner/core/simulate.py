# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Forward simulation by the variational integrator, and multiplier guesses.

Given ``x_{k-1}``, ``x_k`` and the torques, each step solves the DEL residual
(eq. 25/41, docs/method.md §12-§13) together with the joint constraints at ``x_{k+1}``
for ``x_{k+1}`` and ``lambda_k`` by Newton's method on the error state: the
attitude update is ``q (x) cayley(dphi)``, so quaternions stay unit without
projection.
"""

from typing import Callable, Optional, Tuple, TYPE_CHECKING

from mctraj_planner.core import dynamics
from mctraj_planner.core import joints
from mctraj_planner.core import pose
from mctraj_planner.core.deadline import CHECK_EVERY
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel

NEWTON_TOL = 1e-12
NEWTON_MAX_ITER = 25


def _scatter_rows(model, blocks_p, blocks_c):
    """Stack per-joint parent/child row blocks (nj, 6, k) into (6 nb, nj k)."""
    nb, nj = model.nb, model.nj
    k = blocks_p.shape[-1]
    out = np.zeros((nb, 6, nj, k))
    for j in range(nj):
        if model.joint_parent[j] >= 0:
            out[model.joint_parent[j], :, j] += blocks_p[j]
        out[model.joint_child[j], :, j] += blocks_c[j]
    return out.reshape(6 * nb, nj * k)


def step(model: 'MechanismModel', x0: np.ndarray, x1: np.ndarray, u0: np.ndarray,
         u1: np.ndarray, h: float, lam_guess: Optional[np.ndarray] = None,
         x2_guess: Optional[np.ndarray] = None) -> Tuple[np.ndarray, np.ndarray]:
    """
    One variational-integrator step.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    x0 : ndarray, shape (nb, 7)
        Poses at knot k-1.
    x1 : ndarray, shape (nb, 7)
        Poses at knot k.
    u0 : ndarray, shape (nu,)
        Torques held on [t_{k-1}, t_k].
    u1 : ndarray, shape (nu,)
        Torques held on [t_k, t_{k+1}].
    h : float
        Time step, s.
    lam_guess : ndarray, shape (nj, 5), optional
        Newton's start for the joint forces (default zero).
    x2_guess : ndarray, shape (nb, 7), optional
        Newton's start for the next poses (default constant velocity).

    Returns
    -------
    x2 : ndarray, shape (nb, 7)
        Poses at knot k+1.
    lam : ndarray, shape (nj, 5)
        Joint forces at knot k.

    """
    nb, nj = model.nb, model.nj
    _check_step_inputs(h, x0, x1, u0, u1)
    x2 = pose.integrate(x1, pose.difference(x0, x1)) if x2_guess is None else x2_guess.copy()
    lam = np.zeros((nj, 5)) if lam_guess is None else lam_guess.copy()
    fixed = (dynamics.dlt2(model, x0, x1, h)
             + 0.5 * h * (dynamics.actuation_matrix(model) @ (u0 + u1)))
    xp1, xc1 = joints.parent_child_poses(model, x1)
    jac_w = joints.joint_wrench_jacobians(model, xp1, xc1, lam)
    d_dlam = h * _scatter_rows(model, jac_w[4], jac_w[5])
    # Round-off in the momentum rows grows like eps m |r| / h: scale those rows.
    scale = np.concatenate([
        np.full(6 * nb, max(1.0, float(model.mass.max() * np.abs(x1[:, :3]).max()) / h)),
        np.ones(5 * nj)])
    for _ in range(NEWTON_MAX_ITER):
        wp, wc = joints.joint_wrench(model, xp1, xc1, lam)
        r_del = fixed + dynamics.dlt1(model, x1, x2, h) + h * dynamics.body_wrench(model, wp, wc)
        xp2, xc2 = joints.parent_child_poses(model, x2)
        r_joint = joints.joint_constraint(model, xp2, xc2)
        res = np.concatenate([r_del.ravel(), r_joint.ravel()])
        if np.max(np.abs(res) / scale) < NEWTON_TOL:
            return x2, lam
        g2 = pose.error_jacobian(x2)
        d1 = dynamics.dlt_jacobians(model, x1, x2, h)[1] @ g2
        jac = np.zeros((6 * nb + 5 * nj, 6 * nb + 5 * nj))
        for b in range(nb):
            jac[6 * b:6 * b + 6, 6 * b:6 * b + 6] = d1[b]
        jac[:6 * nb, 6 * nb:] = d_dlam
        dp, dc = joints.joint_constraint_jacobians(model, xp2, xc2)
        for j in range(nj):
            rows = slice(6 * nb + 5 * j, 6 * nb + 5 * j + 5)
            c = model.joint_child[j]
            jac[rows, 6 * c:6 * c + 6] += dc[j] @ g2[c]
            p = model.joint_parent[j]
            if p >= 0:
                jac[rows, 6 * p:6 * p + 6] += dp[j] @ g2[p]
        delta = np.linalg.solve(jac, -res)
        x2 = pose.integrate(x2, delta[:6 * nb].reshape(nb, 6))
        lam = lam + delta[6 * nb:].reshape(nj, 5)
    raise MctrajError(ErrorCode.SOLVER_FAILED,
                      f'variational integrator step did not converge in {NEWTON_MAX_ITER} '
                      f'Newton iterations (residual {np.max(np.abs(res)):.2e})')


def _check_step_inputs(h, *arrays):
    if not (np.isfinite(h) and h > 0.0):
        raise MctrajError(ErrorCode.INVALID_REQUEST, f'time step must be finite and positive, '
                          f'got {h}', field='h', value=h)
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise MctrajError(ErrorCode.INVALID_REQUEST, 'simulation inputs must be finite')


def simulate(model: 'MechanismModel', x0: ArrayLike, x1: ArrayLike, u: ArrayLike, h: float,
             check: Optional[Callable[[], None]] = None) -> Tuple[np.ndarray, np.ndarray]:
    """
    Roll the variational integrator forward.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    x0 : array_like, shape (nb, 7)
        The first knot.
    x1 : array_like, shape (nb, 7)
        The second knot (equal to x0: at rest at t = h/2).
    u : array_like, shape (N-1, nu)
        Torques; u[k] is held on [t_k, t_{k+1}].
    h : float
        Time step, s.
    check : callable, optional
        Called every :data:`.deadline.CHECK_EVERY` steps (e.g. a request's
        deadline check, which raises to stop the simulation).

    Returns
    -------
    x : ndarray, shape (N, nb, 7)
    lam : ndarray, shape (N-2, nj, 5)
        Joint forces at the interior knots.

    """
    u = np.asarray(u, dtype=float)
    n = u.shape[0] + 1
    x = np.empty((n, model.nb, 7))
    lam = np.empty((n - 2, model.nj, 5))
    x[0] = x0
    x[1] = x1
    guess = None
    for k in range(1, n - 1):
        if check is not None and k % CHECK_EVERY == 1:
            check()
        x[k + 1], lam[k - 1] = step(model, x[k - 1], x[k], u[k - 1], u[k], h, guess)
        guess = lam[k - 1]
    return x, lam


def _reaction_matrix(model, x):
    """
    Columns of the DEL residual per unit of ``(u, lambda)`` at poses x; (..., 6 nb, nu + 5 nj).

    The actuation ``B`` (constant) beside the joint-force block ``G^T Dc^T``
    (eq. 25; the wrench is linear in lambda), so that ``A [u; lambda]`` is
    the wrench sum ``B u + W(x, lambda)`` of every body.
    """
    x = np.asarray(x, dtype=float)
    batch = x.shape[:-2]
    xp, xc = joints.parent_child_poses(model, x)
    jac_w = joints.joint_wrench_jacobians(model, xp, xc, np.zeros(batch + (model.nj, 5)))
    sp, sc = dynamics.incidence(model)
    w = (np.einsum('bj,...jrc->...brjc', sp, jac_w[4])
         + np.einsum('bj,...jrc->...brjc', sc, jac_w[5]))
    b = np.broadcast_to(dynamics.actuation_matrix(model).reshape(6 * model.nb, model.nu),
                        batch + (6 * model.nb, model.nu))
    return np.concatenate([b, w.reshape(batch + (6 * model.nb, 5 * model.nj))], axis=-1)


def gravity_compensation(model: 'MechanismModel', x: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
    """
    Torques and joint forces that hold the poses x at rest; least squares.

    At rest the DEL residual reduces to ``h m g + h B u + h W(x, lambda)``
    (the midpoint terms of DLT1 and DLT2 add up to ``h m g``), which is
    linear in (u, lambda). For an under-actuated robot away from an
    equilibrium no exact solution exists; the least-squares one is returned.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    x : array_like, shape (nb, 7)
        The poses to hold.

    Returns
    -------
    u : ndarray, shape (nu,)
    lam : ndarray, shape (nj, 5)

    """
    b = np.zeros((model.nb, 6))
    b[:, :3] = -model.mass[:, None] * model.gravity
    sol = np.linalg.lstsq(_reaction_matrix(model, x), b.ravel(), rcond=None)[0]
    return sol[:model.nu], sol[model.nu:].reshape(model.nj, 5)


def inverse_dynamics(model: 'MechanismModel', x: ArrayLike,
                     h: float) -> Tuple[np.ndarray, np.ndarray]:
    """
    Torques and joint forces under which the poses x satisfy the DEL; least squares.

    The discrete counterpart of inverse dynamics (RNEA) for a whole path, so
    that an initial guess starts with a small DEL residual (eq. 25/41,
    docs/method.md §12-§13). The residual at interior knot k is linear in the
    knot torque ``v_k = (u_{k-1} + u_k) / 2`` and ``lambda_k``: ``v_k`` comes
    from the least-squares solution of ``h A(x_k) [v_k; lambda_k] =
    -(DLT2 + DLT1)`` at every knot at once; the interval torques average the
    neighbouring knot torques (``u_0 = v_1``, ``u_{N-2} = v_{N-2}``, which
    leaves an O(h^2) difference), and ``lambda_k`` is solved again with those
    torques fixed, so the joint forces take up what they can of it.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    x : array_like, shape (N, nb, 7)
        Poses at every knot (N >= 3).
    h : float
        Time step, s.

    Returns
    -------
    u : ndarray, shape (N-1, nu)
        Torques held on each interval.
    lam : ndarray, shape (N-2, nj, 5)
        Joint forces at the interior knots.

    """
    x = np.asarray(x, dtype=float)
    nu = model.nu
    momentum = (dynamics.dlt2(model, x[:-2], x[1:-1], h)
                + dynamics.dlt1(model, x[1:-1], x[2:], h)).reshape(x.shape[0] - 2, -1)
    a = h * _reaction_matrix(model, x[1:-1])
    v = _least_squares(a, -momentum)[:, :nu]
    u = np.concatenate([v[:1], 0.5 * (v[:-1] + v[1:]), v[-1:]])
    rhs = -momentum - np.einsum('kij,kj->ki', a[..., :nu], 0.5 * (u[:-1] + u[1:]))
    lam = _least_squares(a[..., nu:], rhs)
    return u, lam.reshape(x.shape[0] - 2, model.nj, 5)


def _least_squares(a, b):
    """
    Batched least squares ``argmin |a x - b|`` by the normal equations; (K, n).

    ``a`` (K, m, n) has full column rank here (the actuation and joint-force
    columns of a revolute chain span each body's six directions once).
    """
    at = np.swapaxes(a, -1, -2)
    return np.linalg.solve(at @ a, np.einsum('kij,kj->ki', at, b)[..., None])[..., 0]
