# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Scalar-first Hamilton quaternion algebra, batched over leading axes.

The only copy of the rotation algebra in the project. Notation follows
Jackson, "Trajectory Optimization in Maximal Coordinates", eqs. (1)-(16):
``q = [s; v]``, ``L(q) p = R(p) q = q (x) p``, ``H = [0; I3]``,
``T = diag(1, -1, -1, -1)`` (so ``q* = T q``) and ``A(q) = H^T L(q) R(q)^T H``
(eq. 5 with docs/method.md §1: R carries the minus sign on the skew part).
Every function accepts arrays shaped ``(..., 4)`` (quaternions) or
``(..., 3)`` (vectors) and broadcasts over the leading axes.

Derivatives with respect to a quaternion treat it as a free 4-vector
(docs/method.md §4); right-multiplying by :func:`attitude_jacobian` turns them into
derivatives along ``q (x) cayley(phi)``.
"""

import numpy as np
from numpy.typing import ArrayLike

H = np.vstack([np.zeros((1, 3)), np.eye(3)])
H.setflags(write=False)
T = np.diag([1.0, -1.0, -1.0, -1.0])
T.setflags(write=False)
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
IDENTITY.setflags(write=False)
_CONJ = np.array([1.0, -1.0, -1.0, -1.0])


def _skew_direct(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _lr_direct(q, sign):
    out = q[0] * np.eye(4)
    out[0, 1:] = -q[1:]
    out[1:, 0] = q[1:]
    out[1:, 1:] += sign * _skew_direct(q[1:])
    return out


# [.]x, L and R are linear in their argument: one tensordot with these basis
# tensors builds a whole batch (cheaper than assembling it element by element).
_SKEW_BASIS = np.stack([_skew_direct(e) for e in np.eye(3)]).reshape(3, 9)
_L_BASIS = np.stack([_lr_direct(e, 1.0) for e in np.eye(4)]).reshape(4, 16)
_R_BASIS = np.stack([_lr_direct(e, -1.0) for e in np.eye(4)]).reshape(4, 16)
# Structure constants of the Hamilton product: row 4 i + j is e_i (x) e_j.
_PRODUCT = np.stack([_lr_direct(a, 1.0) @ b for a in np.eye(4) for b in np.eye(4)])
# A(q) = sum_ij q_i q_j C_ij with C_ij the symmetrised H^T L(e_i) R(e_j)^T H.
_ROTMAT = np.stack([
    0.5 * (_lr_direct(a, 1.0) @ _lr_direct(b, -1.0).T + _lr_direct(b, 1.0) @ _lr_direct(a, -1.0).T)
    [1:, 1:].ravel() for a in np.eye(4) for b in np.eye(4)])


def _linear_map(v, basis, n):
    v = np.asarray(v, dtype=float)
    return (v.reshape(-1, v.shape[-1]) @ basis).reshape(v.shape[:-1] + (n, n))


def skew(v: ArrayLike) -> np.ndarray:
    """Return ``[v]x`` with ``[v]x w = v x w``; shape (..., 3, 3)."""
    return _linear_map(v, _SKEW_BASIS, 3)


def lmat(q: ArrayLike) -> np.ndarray:
    """Left-multiplication matrix L(q), eq. (4): ``L(q) p = q (x) p``; (..., 4, 4)."""
    return _linear_map(q, _L_BASIS, 4)


def rmat(q: ArrayLike) -> np.ndarray:
    """Right-multiplication matrix R(q), eq. (5) (docs/method.md §1): ``R(q) p = p (x) q``."""
    return _linear_map(q, _R_BASIS, 4)


def cross(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """
    Return ``a x b`` for 3-vectors broadcast over leading axes; (..., 3).

    Written out by components: ``np.cross`` moves axes on every call, which
    dominated the small batched products here.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def mul(p: ArrayLike, q: ArrayLike) -> np.ndarray:
    """
    Return the Hamilton product ``p (x) q``, eq. (3); shape (..., 4).

    Computed as ``vec(p q^T) @ C`` with the structure constants
    ``C[i, j] = e_i (x) e_j``: one outer product and one matmul per batch.
    """
    outer = np.asarray(p, dtype=float)[..., :, None] * np.asarray(q, dtype=float)[..., None, :]
    return (outer.reshape(-1, 16) @ _PRODUCT).reshape(outer.shape[:-1])


def conj(q: ArrayLike) -> np.ndarray:
    """Conjugate ``q* = T q``; shape (..., 4)."""
    return np.asarray(q, dtype=float) * _CONJ


def pure(v: ArrayLike) -> np.ndarray:
    """Embed a 3-vector as the pure quaternion ``H v = [0; v]``; (..., 4)."""
    v = np.asarray(v, dtype=float)
    return np.concatenate([np.zeros(v.shape[:-1] + (1,)), v], axis=-1)


def rotmat(q: ArrayLike) -> np.ndarray:
    """
    Rotation matrix ``A(q) = H^T L(q) R(q)^T H``, eq. (5); (..., 3, 3).

    Quadratic in q; equals the usual rotation matrix for unit q. Computed as
    ``vec(q q^T) @ C`` with the constant coefficients C of that quadratic.
    """
    q = np.asarray(q, dtype=float)
    outer = q[..., :, None] * q[..., None, :]
    return (outer.reshape(-1, 16) @ _ROTMAT).reshape(q.shape[:-1] + (3, 3))


def rotate(q: ArrayLike, p: ArrayLike) -> np.ndarray:
    """``A(q) p`` (the vector part of ``q (x) [0; p] (x) q*``); (..., 3)."""
    return np.einsum('...ij,...j->...i', rotmat(q), p)


def drotate_dq(q: ArrayLike, p: ArrayLike) -> np.ndarray:
    """
    Jacobian of ``A(q) p`` with respect to the 4-vector q; (..., 3, 4).

    ``d(q (x) p^ (x) q*) = R(p^ (x) q*) dq + L(q (x) p^) T dq``.
    """
    ph = pure(p)
    m = rmat(mul(ph, conj(q))) + lmat(mul(q, ph)) @ T
    return m[..., 1:, :]


def rotate_hess(p: ArrayLike, w: ArrayLike) -> np.ndarray:
    """
    Hessian in q of ``w^T A(q) p``; (..., 4, 4), constant in q.

    ``w^T A(q) p = q^T S q`` with ``S = L([0; w]) T L([0; p]) T``, so the
    Hessian is ``S + S^T``.
    """
    s = lmat(pure(w)) @ T @ lmat(pure(p)) @ T
    return s + np.swapaxes(s, -1, -2)


def product_cross_hess(w: ArrayLike) -> np.ndarray:
    """
    Mixed Hessian of ``w^T (a (x) b)``: ``d2/da db^T = L(w) T``; (..., 4, 4).

    Follows from ``w^T (a (x) b) = a^T L(w) T b``.
    """
    return lmat(w) @ T


def cayley(phi: ArrayLike) -> np.ndarray:
    """
    Scaled Cayley map ``[1; phi/2] / sqrt(1 + |phi|^2/4)``; (..., 4).

    Scaled so that the derivative of ``q (x) cayley(phi)`` at 0 is
    ``1/2 L(q) H`` (docs/method.md §3), i.e. phi is a rotation vector to first order.
    """
    phi = np.asarray(phi, dtype=float)
    q = np.concatenate([np.ones(phi.shape[:-1] + (1,)), 0.5 * phi], axis=-1)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def cayley_inv(q: ArrayLike) -> np.ndarray:
    """Inverse scaled Cayley map ``phi = 2 v / s``; (..., 3)."""
    q = np.asarray(q, dtype=float)
    return 2.0 * q[..., 1:] / q[..., :1]


def attitude_jacobian(q: ArrayLike) -> np.ndarray:
    """``G(q) = 1/2 L(q) H``, the attitude part of G(x) (docs/method.md §3); (..., 4, 3)."""
    return 0.5 * lmat(q)[..., :, 1:]


def attitude_jacobian_t_grad(b: ArrayLike) -> np.ndarray:
    """
    ``d(G(q)^T b)/dq = 1/2 H^T R(b) T``, the attitude part of grad G; (..., 3, 4).

    Uses ``L(q)^T b = q* (x) b = R(b) T q``.
    """
    return 0.5 * (rmat(b) @ T)[..., 1:, :]


def axis_angle(axis: ArrayLike, angle: ArrayLike) -> np.ndarray:
    """Return the unit quaternion of a rotation by ``angle`` about ``axis``; (..., 4)."""
    axis = np.asarray(axis, dtype=float)
    half = 0.5 * np.asarray(angle, dtype=float)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def from_rotmat(m: ArrayLike) -> np.ndarray:
    """Return the unit quaternion (scalar first, s >= 0) of rotation matrices; (..., 4)."""
    m = np.asarray(m, dtype=float)
    tr = np.trace(m, axis1=-2, axis2=-1)
    cands = np.stack([
        np.stack([1 + tr, m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                  m[..., 1, 0] - m[..., 0, 1]], -1),
        np.stack([m[..., 2, 1] - m[..., 1, 2], 1 + 2 * m[..., 0, 0] - tr,
                  m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0]], -1),
        np.stack([m[..., 0, 2] - m[..., 2, 0], m[..., 0, 1] + m[..., 1, 0],
                  1 + 2 * m[..., 1, 1] - tr, m[..., 1, 2] + m[..., 2, 1]], -1),
        np.stack([m[..., 1, 0] - m[..., 0, 1], m[..., 0, 2] + m[..., 2, 0],
                  m[..., 1, 2] + m[..., 2, 1], 1 + 2 * m[..., 2, 2] - tr], -1),
    ], -2)
    # Pick the best-conditioned of the four standard formulas per matrix.
    diag = np.stack([tr, m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]], -1)
    best = np.argmax(diag, axis=-1)
    q = np.take_along_axis(cands, best[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return q * np.where(q[..., :1] < 0, -1.0, 1.0)
