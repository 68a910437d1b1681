# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Discrete dynamics in maximal coordinates and their exact derivatives.

Jackson, "Trajectory Optimization in Maximal Coordinates", sections II-III and
the Appendix, read with docs/method.md §5-§13. Every body has a pose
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

from typing import Tuple, TYPE_CHECKING

from mctraj_planner.core import quaternion as quat
from mctraj_planner.core.quaternion import H, T
import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel

WORLD_POSE = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
WORLD_POSE.setflags(write=False)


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


def discrete_lagrangian(model: 'MechanismModel', x1: ArrayLike, x2: ArrayLike,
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


def dlt1(model: 'MechanismModel', x1: ArrayLike, x2: ArrayLike, h: float) -> np.ndarray:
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


def dlt2(model: 'MechanismModel', x1: ArrayLike, x2: ArrayLike, h: float) -> np.ndarray:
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


def dlt_jacobians(model: 'MechanismModel', x1: ArrayLike, x2: ArrayLike,
                  h: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """
    Jacobians of dlt1 and dlt2 in x1 and x2 (raw 7-vectors).

    Returns
    -------
    d1_dx1, d1_dx2, d2_dx1, d2_dx2 : ndarray, shape (..., nb, 6, 7)
        ``dpsi/dq1 = R(q2) T`` and ``dpsi/dq2 = L(q1)^T``.

    """
    q1 = x1[..., 3:]
    q2 = x2[..., 3:]
    psi = relative_attitude(q1, q2)
    dpsi_dq1 = quat.rmat(q2) @ T
    dpsi_dq2 = _mt(quat.lmat(q1))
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
                      hess_psi: ArrayLike) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Hessian in (q1, q2) of ``g(psi(q1, q2))`` from g's psi-derivatives.

    ``psi = q1* (x) q2`` is bilinear, so besides the Gauss-Newton terms the
    mixed block gains ``T L(grad) T`` (from ``w^T (a (x) b) = a^T L(w) T b``).

    Returns
    -------
    h11, h12, h22 : ndarray, shape (..., 4, 4)
        ``d2g/dq1^2``, ``d2g/dq1 dq2^T``, ``d2g/dq2^2``.

    """
    a1 = quat.rmat(q2) @ T
    a2 = _mt(quat.lmat(q1))
    h11 = _mt(a1) @ hess_psi @ a1
    h12 = _mt(a1) @ hess_psi @ a2 + T @ quat.lmat(grad_psi) @ T
    h22 = _mt(a2) @ hess_psi @ a2
    return h11, h12, h22


def dlt_hessian(model: 'MechanismModel', x1: ArrayLike, x2: ArrayLike, h: float, mu1: ArrayLike,
                mu2: ArrayLike) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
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

    Returns
    -------
    h11, h12, h22 : ndarray, shape (..., nb, 4, 4)
        Blocks (q1, q1), (q1, q2), (q2, q2); all position blocks are zero.

    """
    psi = relative_attitude(x1[..., 3:], x2[..., 3:])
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
    return psi_chain_hessian(x1[..., 3:], x2[..., 3:], grad, hess)


# --------------------------------------------------------------------------
# Revolute joints, eq. (22) with docs/method.md §5 and the joint-frame offset q0.
# --------------------------------------------------------------------------

def parent_child_poses(model: 'MechanismModel', x: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
    """
    Gather parent and child poses per joint; the world is the identity pose.

    Parameters
    ----------
    model : MechanismModel
        Masses, inertias, joint graph and gravity.
    x : ndarray, shape (..., nb, 7)
        Body poses.

    Returns
    -------
    xp, xc : ndarray, shape (..., nj, 7)
        Parent and child pose of every joint.

    """
    padded = np.concatenate(
        [x, np.broadcast_to(WORLD_POSE, x.shape[:-2] + (1, 7))], axis=-2)
    return padded[..., model.joint_parent, :], x[..., model.joint_child, :]


def _joint_psi(model, qp, qc):
    psi = relative_attitude(qp, qc)
    return psi, quat.mul(quat.conj(model.joint_q0), psi)


def _wrench_terms(model, xp, xc, lam):
    """
    Return what :func:`joint_wrench` and its Jacobians share: ``(qp, qc, lp, ell, psi, psi_j)``.

    The attitudes of parent and child, the force ``lp = lam[:3]``, the pure
    quaternion of the torque multipliers on the joint's perpendicular axes
    ``ell = H P^T lambda_rot`` and the joint's relative attitudes (:func:`_joint_psi`;
    docs/method.md §12).
    """
    qp = xp[..., 3:]
    qc = xc[..., 3:]
    lp = lam[..., :3]
    ell = quat.pure(_mv(_mt(model.joint_perp), lam[..., 3:]))
    psi, psi_j = _joint_psi(model, qp, qc)
    return qp, qc, lp, ell, psi, psi_j


def joint_constraint(model: 'MechanismModel', xp: ArrayLike, xc: ArrayLike) -> np.ndarray:
    """
    Revolute joint constraint, eq. (22) with docs/method.md §5; (..., nj, 5).

    Rows 0-2: ``r_p + A(q_p) p1 - r_c - A(q_c) p2`` (world frame).
    Rows 3-4: ``P vec(q0* (x) q_p* (x) q_c)`` with P the two axis normals:
    the relative rotation must be about the joint axis.
    """
    pos = (xp[..., :3] + quat.rotate(xp[..., 3:], model.joint_p1)
           - xc[..., :3] - quat.rotate(xc[..., 3:], model.joint_p2))
    _, psi_j = _joint_psi(model, xp[..., 3:], xc[..., 3:])
    rot = _mv(model.joint_perp, psi_j[..., 1:])
    return np.concatenate([pos, rot], axis=-1)


def joint_constraint_jacobians(model: 'MechanismModel', xp: ArrayLike,
                               xc: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
    """
    Jacobians of :func:`joint_constraint`; each (..., nj, 5, 7).

    ``d psi_j/dq_p = L(q0)^T R(q_c) T``, ``d psi_j/dq_c = L(q0)^T L(q_p)^T``.
    """
    qp = xp[..., 3:]
    qc = xc[..., 3:]
    ph = model.joint_perp @ H.T @ _mt(quat.lmat(model.joint_q0))
    shape = qp.shape[:-1] + (5, 7)
    dp = np.zeros(shape)
    dc = np.zeros(shape)
    dp[..., :3, :3] = np.eye(3)
    dc[..., :3, :3] = -np.eye(3)
    dp[..., :3, 3:] = quat.drotate_dq(qp, model.joint_p1)
    dc[..., :3, 3:] = -quat.drotate_dq(qc, model.joint_p2)
    dp[..., 3:, 3:] = ph @ quat.rmat(qc) @ T
    dc[..., 3:, 3:] = ph @ _mt(quat.lmat(qp))
    return dp, dc


def joint_constraint_hessian(model: 'MechanismModel', xp: ArrayLike, xc: ArrayLike,
                             mu: ArrayLike) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Hessian of ``mu . joint_constraint`` in the attitudes.

    Parameters
    ----------
    model : MechanismModel
        Masses, inertias, joint graph and gravity.
    xp : ndarray, shape (..., nj, 7)
        Parent pose of every joint (the world is the identity).
    xc : ndarray, shape (..., nj, 7)
        Child pose of every joint.
    mu : ndarray, shape (..., nj, 5)
        Multipliers of the joint rows.

    Returns
    -------
    hpp, hpc, hcc : ndarray, shape (..., nj, 4, 4)
        Blocks (q_p, q_p), (q_p, q_c), (q_c, q_c).

    """
    hpp = quat.rotate_hess(model.joint_p1, mu[..., :3])
    hcc = -quat.rotate_hess(model.joint_p2, mu[..., :3])
    w = _mv(quat.lmat(model.joint_q0) @ H @ _mt(model.joint_perp), mu[..., 3:])
    hpc = T @ quat.lmat(w) @ T
    return hpp, np.broadcast_to(hpc, hpp.shape), hcc


def joint_wrench(model: 'MechanismModel', xp: ArrayLike, xc: ArrayLike,
                 lam: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
    """
    Reaction wrenches ``G(x)^T Dc(x)^T lambda`` on parent and child (docs/method.md §12).

    Closed forms: with ``l = H P^T lambda_rot`` and ``psi = q_p* (x) q_c``,
    parent ``[lambda_pos; p1 x A(q_p)^T lambda_pos - 1/2 vec(q0 (x) l (x) psi*)]``,
    child ``[-lambda_pos; -p2 x A(q_c)^T lambda_pos + 1/2 vec(psi_j* (x) l)]``.

    Parameters
    ----------
    model : MechanismModel
        Masses, inertias, joint graph and gravity.
    xp : ndarray, shape (..., nj, 7)
        Parent pose of every joint (the world is the identity).
    xc : ndarray, shape (..., nj, 7)
        Child pose of every joint.
    lam : ndarray, shape (..., nj, 5)
        Joint forces: three position rows, two rotation rows.

    Returns
    -------
    wp, wc : ndarray, shape (..., nj, 6)
        Force in the world frame, torque in the body frame.

    """
    qp, qc, lp, ell, psi, psi_j = _wrench_terms(model, xp, xc, lam)
    tp = (quat.cross(model.joint_p1, quat.rotate(quat.conj(qp), lp))
          - 0.5 * quat.mul(quat.mul(model.joint_q0, ell), quat.conj(psi))[..., 1:])
    tc = (-quat.cross(model.joint_p2, quat.rotate(quat.conj(qc), lp))
          + 0.5 * quat.mul(quat.conj(psi_j), ell)[..., 1:])
    return (np.concatenate([lp, tp], axis=-1),
            np.concatenate([-lp, tc], axis=-1))


def joint_wrench_jacobians(model: 'MechanismModel', xp: ArrayLike, xc: ArrayLike,
                           lam: ArrayLike) -> Tuple[np.ndarray, ...]:
    """
    Jacobians of :func:`joint_wrench` in q_p, q_c (as 7-columns) and lambda.

    Returns
    -------
    wp_dxp, wp_dxc, wc_dxp, wc_dxc : ndarray, shape (..., nj, 6, 7)
        Position columns are zero.
    wp_dlam, wc_dlam : ndarray, shape (..., nj, 6, 5)

    """
    qp, qc, lp, ell, psi, psi_j = _wrench_terms(model, xp, xc, lam)
    lq0t = _mt(quat.lmat(model.joint_q0))
    dpsi_dqp = quat.rmat(qc) @ T
    dpsi_dqc = _mt(quat.lmat(qp))
    sp1 = quat.skew(model.joint_p1)
    sp2 = quat.skew(model.joint_p2)
    hpt = H @ _mt(model.joint_perp)
    shape = qp.shape[:-1]
    wp_dxp = np.zeros(shape + (6, 7))
    wp_dxc = np.zeros(shape + (6, 7))
    wc_dxp = np.zeros(shape + (6, 7))
    wc_dxc = np.zeros(shape + (6, 7))
    # Parent torque: p1 x A(q_p*) lambda_pos - 1/2 H^T L(q0 (x) l) T psi.
    m_p = -0.5 * (quat.lmat(quat.mul(model.joint_q0, ell)) @ T)[..., 1:, :]
    wp_dxp[..., 3:, 3:] = (sp1 @ quat.drotate_dq(quat.conj(qp), lp) @ T
                           + m_p @ dpsi_dqp)
    wp_dxc[..., 3:, 3:] = m_p @ dpsi_dqc
    # Child torque: -p2 x A(q_c*) lambda_pos + 1/2 H^T R(l) T psi_j.
    m_c = 0.5 * (quat.rmat(ell) @ T)[..., 1:, :] @ lq0t
    wc_dxp[..., 3:, 3:] = m_c @ dpsi_dqp
    wc_dxc[..., 3:, 3:] = (-sp2 @ quat.drotate_dq(quat.conj(qc), lp) @ T
                           + m_c @ dpsi_dqc)
    wp_dlam = np.zeros(shape + (6, 5))
    wc_dlam = np.zeros(shape + (6, 5))
    wp_dlam[..., :3, :3] = np.eye(3)
    wc_dlam[..., :3, :3] = -np.eye(3)
    wp_dlam[..., 3:, :3] = sp1 @ quat.rotmat(quat.conj(qp))
    wc_dlam[..., 3:, :3] = -sp2 @ quat.rotmat(quat.conj(qc))
    wp_dlam[..., 3:, 3:] = (-0.5 * _mt(quat.rmat(psi)) @ quat.lmat(model.joint_q0)
                            @ hpt)[..., 1:, :]
    wc_dlam[..., 3:, 3:] = (0.5 * _mt(quat.lmat(psi_j)) @ hpt)[..., 1:, :]
    return wp_dxp, wp_dxc, wc_dxp, wc_dxc, wp_dlam, wc_dlam


def joint_wrench_hessian(model: 'MechanismModel', xp: ArrayLike, xc: ArrayLike, lam: ArrayLike,
                         mu_p: ArrayLike,
                         mu_c: ArrayLike) -> Tuple[np.ndarray, ...]:
    """
    Hessian of ``mu_p . wp + mu_c . wc`` (see :func:`joint_wrench`).

    Parameters
    ----------
    model : MechanismModel
        Masses, inertias, joint graph and gravity.
    xp : ndarray, shape (..., nj, 7)
        Parent pose of every joint (the world is the identity).
    xc : ndarray, shape (..., nj, 7)
        Child pose of every joint.
    lam : ndarray, shape (..., nj, 5)
        Joint forces: three position rows, two rotation rows.
    mu_p : ndarray, shape (..., nj, 6)
        Multipliers of the parent's DEL rows (zero for the world).
    mu_c : ndarray, shape (..., nj, 6)
        Multipliers of the child's DEL rows.

    Returns
    -------
    hpp, hpc, hcc : ndarray, shape (..., nj, 4, 4)
        Attitude blocks (q_p, q_p), (q_p, q_c), (q_c, q_c).
    hlp, hlc : ndarray, shape (..., nj, 5, 4)
        Mixed blocks (lambda, q_p) and (lambda, q_c); (lambda, lambda) is zero.

    """
    qp = xp[..., 3:]
    qc = xc[..., 3:]
    lp = lam[..., :3]
    ell = quat.pure(_mv(_mt(model.joint_perp), lam[..., 3:]))
    # Position part: lambda^T A(q_p) w_p - lambda^T A(q_c) w_c.
    w_p = quat.cross(mu_p[..., 3:], model.joint_p1)
    w_c = quat.cross(mu_c[..., 3:], model.joint_p2)
    hpp = quat.rotate_hess(w_p, lp)
    hcc = -quat.rotate_hess(w_c, lp)
    # Attitude part: linear in psi = q_p* (x) q_c, which is bilinear.
    mup_h = quat.pure(mu_p[..., 3:])
    muc_h = quat.pure(mu_c[..., 3:])
    lq0 = quat.lmat(model.joint_q0)
    om = (-0.5 * _mv(T @ _mt(quat.lmat(quat.mul(model.joint_q0, ell))), mup_h)
          + 0.5 * _mv(lq0 @ T @ _mt(quat.rmat(ell)), muc_h))
    hpc = T @ quat.lmat(om) @ T
    hlp = np.zeros(qp.shape[:-1] + (5, 4))
    hlc = np.zeros(qp.shape[:-1] + (5, 4))
    hlp[..., :3, :] = quat.drotate_dq(qp, w_p)
    hlc[..., :3, :] = -quat.drotate_dq(qc, w_c)
    m = 0.5 * (model.joint_perp @ H.T
               @ (quat.rmat(muc_h) @ _mt(lq0) - _mt(lq0) @ quat.lmat(mup_h)))
    hlp[..., 3:, :] = m @ quat.rmat(qc) @ T
    hlc[..., 3:, :] = m @ _mt(quat.lmat(qp))
    return hpp, hpc, hcc, hlp, hlc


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


def del_residual(model: 'MechanismModel', x: ArrayLike, u: ArrayLike, lam: ArrayLike,
                 h: float) -> np.ndarray:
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

    Returns
    -------
    ndarray, shape (N-2, nb, 6)

    """
    d2 = dlt2(model, x[:-2], x[1:-1], h)
    d1 = dlt1(model, x[1:-1], x[2:], h)
    bu = np.einsum('bkn,tn->tbk', actuation_matrix(model), u[:-1] + u[1:])
    xp, xc = parent_child_poses(model, x[1:-1])
    wp, wc = joint_wrench(model, xp, xc, lam)
    return d2 + d1 + 0.5 * h * bu + h * body_wrench(model, wp, wc)


def unit_norm(q: ArrayLike) -> np.ndarray:
    """Unit-norm constraint ``q^T q - 1``; (...,)."""
    return np.sum(q * q, axis=-1) - 1.0
