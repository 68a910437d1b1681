# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Discrete dynamics in maximal coordinates and their exact derivatives.

Jackson, "Trajectory Optimization in Maximal Coordinates", sections II-III and
the Appendix, read with docs/method.md §6-§13: the discrete Lagrangian, the
actuation and the DEL residual; the joints' constraint and reaction wrenches
(eq. (22), §5, §12) are in :mod:`~mctraj_planner.core.joints`. Every body has a pose
``x = [r; q]`` (centre of mass in the world, attitude scalar-first). All
functions are batched: poses are ``(..., nb, 7)``, joint quantities
``(..., nj, k)``, and the leading axes are knots or intervals.

Derivatives treat q as a free 4-vector (docs/method.md §4). Jacobians are returned as
dense blocks, Hessians as the blocks of ``d2(mu . c)`` for given multipliers
mu; a block that is structurally zero is not returned (the docstrings say
which). The translational parts of the discrete Lagrangian are linear, so
their Hessians vanish; only attitude blocks appear.

Conventions (the model's fields, see ``mechanism.MechanismModel``): joint j
connects parent body ``joint_parent[j]`` (-1 = the fixed world) to child
``joint_child[j]``; ``q_child = q_parent (x) q0 (x) axis_angle(axis, theta)``.
"""

from typing import Optional, Tuple, TYPE_CHECKING

from mctraj_planner.core import joints
from mctraj_planner.core import quaternion as quat
from mctraj_planner.core.quaternion import T
import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel


def _mv(m, v):
    return np.einsum('...ij,...j->...i', m, v)


def _mt(m):
    return np.swapaxes(m, -1, -2)


# --------------------------------------------------------------------------
# Discrete Lagrangian, eqs. (26), (27), (35b) with docs/method.md §7-§11.
# --------------------------------------------------------------------------

def relative_attitude(q1: ArrayLike, q2: ArrayLike) -> np.ndarray:
    """
    ``psi = q1* (x) q2``; the midpoint angular velocity is ``(2/h) vec(psi)``.

    Eq. (37) with docs/method.md §9; shapes (..., 4).
    """
    return quat.mul(quat.conj(q1), q2)


def discrete_lagrangian(model: 'MechanismModel', x1: np.ndarray, x2: np.ndarray,
                        h: float) -> np.ndarray:
    """
    Midpoint discrete Lagrangian, eq. (35b) with docs/method.md §7-§10; (..., nb).

    ``h [1/2 m |(r2 - r1)/h|^2 + 1/2 w^T J w + m g . (r1 + r2)/2]`` with
    ``w = (2/h) vec(q1* (x) q2)`` and g the gravity vector (so the potential
    ``-m g . r`` is ``m 9.81 z`` for g along -z).
    """
    v = (x2[..., :3] - x1[..., :3]) / h
    w = (2.0 / h) * relative_attitude(x1[..., 3:], x2[..., 3:])[..., 1:]
    kin = 0.5 * model.mass * np.sum(v * v, axis=-1) + 0.5 * np.einsum(
        '...i,...ij,...j->...', w, model.inertia, w)
    pot = -model.mass * np.sum(model.gravity * 0.5 * (x1[..., :3] + x2[..., :3]), axis=-1)
    return h * (kin - pot)


def dlt1(model: 'MechanismModel', x1: np.ndarray, x2: np.ndarray, h: float) -> np.ndarray:
    """
    ``D1 L_d(x1, x2)`` mapped by ``G(x1)^T``, eq. (26) with docs/method.md §7-§11.

    ``L_d = h [1/2 m |v|^2 + 1/2 w^T J w + m g . (r1 + r2)/2]`` with
    ``v = (r2 - r1)/h`` and ``w = (2/h) vec(q1* (x) q2)``. With
    ``psi = q1* (x) q2 = [s; u]`` the attitude part reduces to
    ``-(2/h) (s J u + u x J u)``.

    Parameters
    ----------
    model : MechanismModel
        Masses, inertias, joint graph and gravity.
    x1 : ndarray, shape (..., nb, 7)
        Poses at the start of the interval.
    x2 : ndarray, shape (..., nb, 7)
        Poses at its end.
    h : float
        Time step, s.

    Returns
    -------
    ndarray, shape (..., nb, 6)
        Force (world frame) then torque (body frame).

    """
    return _dlt(model, x1, x2, h, -1.0)


def dlt2(model: 'MechanismModel', x1: np.ndarray, x2: np.ndarray, h: float) -> np.ndarray:
    """``D2 L_d(x1, x2)`` mapped by ``G(x2)^T``, eq. (27); ``(2/h)(s J u - u x J u)``."""
    return _dlt(model, x1, x2, h, 1.0)


def _dlt(model, x1, x2, h, sign):
    m = model.mass[:, None]
    lin = sign * m * (x2[..., :3] - x1[..., :3]) / h + 0.5 * h * m * model.gravity
    psi = relative_attitude(x1[..., 3:], x2[..., 3:])
    s = psi[..., :1]
    u = psi[..., 1:]
    ju = _mv(model.inertia, u)
    rot = (2.0 / h) * (sign * s * ju - quat.cross(u, ju))
    return np.concatenate([lin, rot], axis=-1)


def _dlt_rot_dpsi(model, psi, h, sign):
    """Jacobian of the attitude part of dlt1 (sign -1) or dlt2 (+1) in psi; (..., 3, 4)."""
    s = psi[..., 0]
    u = psi[..., 1:]
    j = model.inertia
    ju = _mv(j, u)
    out = np.empty(psi.shape[:-1] + (3, 4))
    out[..., :, 0] = sign * ju
    out[..., :, 1:] = (sign * s[..., None, None] * j - quat.skew(u) @ j
                       + quat.skew(ju))
    return (2.0 / h) * out


def psi_chain(q1: np.ndarray,
              q2: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    ``psi = q1* (x) q2`` (:func:`relative_attitude`) and its Jacobians.

    Returns
    -------
    psi : ndarray, shape (..., 4)
    dpsi_dq1, dpsi_dq2 : ndarray, shape (..., 4, 4)
        ``R(q2) T`` and ``L(q1)^T``; shared by :func:`dlt_jacobians` and
        :func:`dlt_hessian` at one point.

    """
    return relative_attitude(q1, q2), quat.rmat(q2) @ T, _mt(quat.lmat(q1))


def dlt_jacobians(model: 'MechanismModel', x1: np.ndarray, x2: np.ndarray, h: float,
                  chain: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None
                  ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """
    Jacobians of dlt1 and dlt2 in x1 and x2 (raw 7-vectors).

    ``chain``: :func:`psi_chain` of the attitudes of ``x1, x2``, if already computed.

    Returns
    -------
    d1_dx1, d1_dx2, d2_dx1, d2_dx2 : ndarray, shape (..., nb, 6, 7)
        ``dpsi/dq1 = R(q2) T`` and ``dpsi/dq2 = L(q1)^T``.

    """
    psi, dpsi_dq1, dpsi_dq2 = psi_chain(x1[..., 3:], x2[..., 3:]) if chain is None else chain
    eye = np.eye(3) * (model.mass[:, None, None] / h)
    blocks = []
    for sign in (-1.0, 1.0):
        d_dpsi = _dlt_rot_dpsi(model, psi, h, sign)
        for dq, lin_sign in ((dpsi_dq1, -sign), (dpsi_dq2, sign)):
            b = np.zeros(psi.shape[:-1] + (6, 7))
            b[..., :3, :3] = lin_sign * eye
            b[..., 3:, 3:] = d_dpsi @ dq
            blocks.append(b)
    return tuple(blocks)


def psi_chain_hessian(q1: ArrayLike, q2: ArrayLike, grad_psi: ArrayLike,
                      hess_psi: ArrayLike,
                      chain: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None
                      ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Hessian in (q1, q2) of ``g(psi(q1, q2))`` from g's psi-derivatives.

    ``psi = q1* (x) q2`` is bilinear, so besides the Gauss-Newton terms the
    mixed block gains ``T L(grad) T`` (from ``w^T (a (x) b) = a^T L(w) T b``).
    ``chain``: :func:`psi_chain` of ``q1, q2``, if already computed.

    Returns
    -------
    h11, h12, h22 : ndarray, shape (..., 4, 4)
        ``d2g/dq1^2``, ``d2g/dq1 dq2^T``, ``d2g/dq2^2``.

    """
    if chain is None:
        a1 = quat.rmat(q2) @ T
        a2 = _mt(quat.lmat(q1))
    else:
        a1, a2 = chain[1:]
    h11 = _mt(a1) @ hess_psi @ a1
    h12 = _mt(a1) @ hess_psi @ a2 + T @ quat.lmat(grad_psi) @ T
    h22 = _mt(a2) @ hess_psi @ a2
    return h11, h12, h22


def dlt_hessian(model: 'MechanismModel', x1: np.ndarray, x2: np.ndarray, h: float,
                mu1: np.ndarray, mu2: np.ndarray,
                chain: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None
                ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Hessian of ``mu1 . dlt1(x1, x2) + mu2 . dlt2(x1, x2)`` in the attitudes.

    Parameters
    ----------
    model : MechanismModel
        Masses, inertias, joint graph and gravity.
    x1 : ndarray, shape (..., nb, 7)
        Poses at the start of the interval.
    x2 : ndarray, shape (..., nb, 7)
        Poses at its end.
    h : float
        Time step, s.
    mu1 : ndarray, shape (..., nb, 6)
        Multipliers of dlt1.
    mu2 : ndarray, shape (..., nb, 6)
        Multipliers of dlt2.
    chain : tuple, optional
        :func:`psi_chain` of the attitudes of ``x1, x2``, if already computed.

    Returns
    -------
    h11, h12, h22 : ndarray, shape (..., nb, 4, 4)
        Blocks (q1, q1), (q1, q2), (q2, q2); all position blocks are zero.

    """
    psi = relative_attitude(x1[..., 3:], x2[..., 3:]) if chain is None else chain[0]
    s = psi[..., 0]
    u = psi[..., 1:]
    j = model.inertia
    ju = _mv(j, u)
    grad = np.zeros(psi.shape)
    hess = np.zeros(psi.shape + (4,))
    for sign, mu in ((-1.0, mu1[..., 3:]), (1.0, mu2[..., 3:])):
        jmu = _mv(j, mu)
        smu = quat.skew(mu)
        msym = j @ smu - smu @ j
        grad[..., 0] += sign * np.sum(mu * ju, axis=-1)
        grad[..., 1:] += sign * s[..., None] * jmu - _mv(msym, u)
        hess[..., 0, 1:] += sign * jmu
        hess[..., 1:, 0] += sign * jmu
        hess[..., 1:, 1:] -= msym
    grad *= 2.0 / h
    hess *= 2.0 / h
    return psi_chain_hessian(x1[..., 3:], x2[..., 3:], grad, hess, chain)


# --------------------------------------------------------------------------
# Actuation, eqs. (23)-(24) with docs/method.md §6, and the DEL residual, eq. (25)/(41).
# --------------------------------------------------------------------------

def actuation_matrix(model: 'MechanismModel') -> np.ndarray:
    """
    Map of actuated joint torques to body wrenches; shape (nb, 6, nu).

    The torque u of joint j acts on its child as ``a u`` (axis in the child
    frame) and on its parent as ``-A(q0) a u`` (axis in the parent frame); the
    world's share is dropped. This is docs/method.md §6's ``A(q_c* (x) q_p) a u``
    evaluated on the joint manifold, where the relative rotation is about
    the axis and leaves it unchanged: the wrench is then exact at every
    feasible point and linear in u.
    """
    # Computed in the constraint callback: no loop over joints.
    act = np.asarray(model.actuated)
    axis = model.joint_axis[act]
    sp, sc = incidence(model)
    child = sc[:, act][:, None, :] * axis.T[None]
    parent = sp[:, act][:, None, :] * quat.rotate(model.joint_q0[act], axis).T[None]
    b = np.zeros((model.nb, 6, model.nu))
    b[:, 3:, :] = child - parent
    return b


def incidence(model: 'MechanismModel') -> Tuple[np.ndarray, np.ndarray]:
    """Body-joint incidence ``(S_parent, S_child)``, each (nb, nj) of 0/1 (world dropped)."""
    bodies = np.arange(model.nb)[:, None]
    return ((bodies == model.joint_parent).astype(float),
            (bodies == model.joint_child).astype(float))


def body_wrench(model: 'MechanismModel', wp: ArrayLike, wc: ArrayLike) -> np.ndarray:
    """Sum joint wrenches (..., nj, 6) onto bodies; (..., nb, 6)."""
    sp, sc = incidence(model)
    return np.einsum('bj,...jk->...bk', sp, wp) + np.einsum('bj,...jk->...bk', sc, wc)


def del_residual(model: 'MechanismModel', x: np.ndarray, u: np.ndarray, lam: np.ndarray,
                 h: float, act: Optional[np.ndarray] = None,
                 terms: Optional['joints.WrenchTerms'] = None) -> np.ndarray:
    """
    Discrete Euler-Lagrange residual, eq. (25)/(41) with docs/method.md §12-§13.

    ``DLT2(x_{k-1}, x_k) + DLT1(x_k, x_{k+1}) + h/2 B (u_{k-1} + u_k)
    + h G(x_k)^T Dc(x_k)^T lambda_k`` for every interior knot.

    Parameters
    ----------
    model : MechanismModel
        Masses, inertias, joint graph and gravity.
    x : ndarray, shape (N, nb, 7)
        Poses at every knot.
    u : ndarray, shape (N-1, nu)
        Torques held on [t_k, t_{k+1}].
    lam : ndarray, shape (N-2, nj, 5)
        Joint forces at the interior knots.
    h : float
        Time step, s.
    act : ndarray, shape (nb, 6, nu), optional
        :func:`actuation_matrix` of the model, if already computed.
    terms : tuple, optional
        :func:`joints.wrench_terms` at the interior knots, if already computed.

    Returns
    -------
    ndarray, shape (N-2, nb, 6)

    """
    d2 = dlt2(model, x[:-2], x[1:-1], h)
    d1 = dlt1(model, x[1:-1], x[2:], h)
    bu = np.einsum('bkn,tn->tbk', actuation_matrix(model) if act is None else act,
                   u[:-1] + u[1:])
    xp, xc = joints.parent_child_poses(model, x[1:-1])
    wp, wc = joints.joint_wrench(model, xp, xc, lam, terms)
    return d2 + d1 + 0.5 * h * bu + h * body_wrench(model, wp, wc)


def unit_norm(q: np.ndarray) -> np.ndarray:
    """Unit-norm constraint ``q^T q - 1``; (...,)."""
    return np.sum(q * q, axis=-1) - 1.0
