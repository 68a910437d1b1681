# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Revolute joints in maximal coordinates: the constraint and the reaction wrenches.

Jackson, "Trajectory Optimization in Maximal Coordinates", eq. (22) and the
Appendix, read with docs/method.md §5 and §12, and the joint-frame offset q0.
Batched like :mod:`~mctraj_planner.core.dynamics`, whose DEL residual adds
these wrenches: joint quantities are ``(..., nj, k)``.

Derivatives treat q as a free 4-vector (docs/method.md §4). Jacobians are
dense blocks, Hessians the blocks of ``d2(mu . c)`` for given multipliers mu.

Conventions (the model's fields, see ``mechanism.MechanismModel``): joint j
connects parent body ``joint_parent[j]`` (-1 = the fixed world) to child
``joint_child[j]``; ``q_child = q_parent (x) q0 (x) axis_angle(axis, theta)``.
"""

from typing import Optional, Tuple, TYPE_CHECKING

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


def parent_child_poses(model: 'MechanismModel', x: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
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
    """Return ``psi = q_p* (x) q_c`` and the joint's ``psi_j = q0* (x) psi``."""
    psi = quat.mul(quat.conj(qp), qc)
    return psi, quat.mul(quat.conj(model.joint_q0), psi)


#: What the joint wrench, its Jacobians and its Hessian share at one point (:func:`wrench_terms`).
WrenchTerms = Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def wrench_terms(model: 'MechanismModel', xp: np.ndarray, xc: np.ndarray,
                 lam: np.ndarray) -> WrenchTerms:
    """
    Return what :func:`joint_wrench` and its derivatives share: ``(qp, qc, lp, ell, psi, psi_j)``.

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


def joint_constraint(model: 'MechanismModel', xp: np.ndarray, xc: np.ndarray,
                     psi_j: Optional[np.ndarray] = None) -> np.ndarray:
    """
    Revolute joint constraint, eq. (22) with docs/method.md §5; (..., nj, 5).

    Rows 0-2: ``r_p + A(q_p) p1 - r_c - A(q_c) p2`` (world frame).
    Rows 3-4: ``P vec(q0* (x) q_p* (x) q_c)`` with P the two axis normals:
    the relative rotation must be about the joint axis. ``psi_j``: that
    ``q0* (x) q_p* (x) q_c``, (..., nj, 4), if already computed.
    """
    pos = (xp[..., :3] + quat.rotate(xp[..., 3:], model.joint_p1)
           - xc[..., :3] - quat.rotate(xc[..., 3:], model.joint_p2))
    if psi_j is None:
        _, psi_j = _joint_psi(model, xp[..., 3:], xc[..., 3:])
    rot = _mv(model.joint_perp, psi_j[..., 1:])
    return np.concatenate([pos, rot], axis=-1)


def joint_constraint_jacobians(model: 'MechanismModel', xp: np.ndarray,
                               xc: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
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
                             mu: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Hessian of ``mu . joint_constraint`` in the attitudes.

    Parameters
    ----------
    model : MechanismModel
        Masses, inertias, joint graph and gravity.
    xp : array_like, shape (..., nj, 7)
        Parent pose of every joint (the world is the identity).
    xc : array_like, shape (..., nj, 7)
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


def joint_wrench(model: 'MechanismModel', xp: np.ndarray, xc: np.ndarray,
                 lam: np.ndarray,
                 terms: Optional[WrenchTerms] = None) -> Tuple[np.ndarray, np.ndarray]:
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
    terms : tuple, optional
        :func:`wrench_terms` of the same arguments, if already computed.

    Returns
    -------
    wp, wc : ndarray, shape (..., nj, 6)
        Force in the world frame, torque in the body frame.

    """
    qp, qc, lp, ell, psi, psi_j = wrench_terms(model, xp, xc, lam) if terms is None else terms
    tp = (quat.cross(model.joint_p1, quat.rotate(quat.conj(qp), lp))
          - 0.5 * quat.mul(quat.mul(model.joint_q0, ell), quat.conj(psi))[..., 1:])
    tc = (-quat.cross(model.joint_p2, quat.rotate(quat.conj(qc), lp))
          + 0.5 * quat.mul(quat.conj(psi_j), ell)[..., 1:])
    return (np.concatenate([lp, tp], axis=-1),
            np.concatenate([-lp, tc], axis=-1))


def joint_wrench_jacobians(model: 'MechanismModel', xp: np.ndarray, xc: np.ndarray,
                           lam: np.ndarray, terms: Optional[WrenchTerms] = None
                           ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                      np.ndarray, np.ndarray]:
    """
    Jacobians of :func:`joint_wrench` in q_p, q_c (as 7-columns) and lambda.

    ``terms``: :func:`wrench_terms` of the same arguments, if already computed.

    Returns
    -------
    wp_dxp, wp_dxc, wc_dxp, wc_dxc : ndarray, shape (..., nj, 6, 7)
        Position columns are zero.
    wp_dlam, wc_dlam : ndarray, shape (..., nj, 6, 5)

    """
    qp, qc, lp, ell, psi, psi_j = wrench_terms(model, xp, xc, lam) if terms is None else terms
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


def joint_wrench_hessian(model: 'MechanismModel', xp: np.ndarray, xc: np.ndarray,
                         lam: np.ndarray, mu_p: np.ndarray, mu_c: np.ndarray,
                         terms: Optional[WrenchTerms] = None
                         ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                    np.ndarray]:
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
    terms : tuple, optional
        :func:`wrench_terms` of ``xp, xc, lam``, if already computed.

    Returns
    -------
    hpp, hpc, hcc : ndarray, shape (..., nj, 4, 4)
        Attitude blocks (q_p, q_p), (q_p, q_c), (q_c, q_c).
    hlp, hlc : ndarray, shape (..., nj, 5, 4)
        Mixed blocks (lambda, q_p) and (lambda, q_c); (lambda, lambda) is zero.

    """
    qp, qc, lp, ell = (wrench_terms(model, xp, xc, lam) if terms is None else terms)[:4]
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
