# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Poses on R3 x S3: composition (eq. 13), error-state Jacobian G(x), retraction.

A pose is an array shaped ``(..., 7)``: ``x = [r; q]`` with the position r
(3, planning frame) and a unit quaternion q (4, scalar first, body to
planning frame). The error state is ``dx = [dr; dphi]`` shaped ``(..., 6)``
and acts as ``[r + dr; q (x) cayley(dphi)]`` (Jackson, eqs. (13)-(16);
docs/method.md §2-§3). All rotation algebra comes from
:mod:`mctraj_planner.core.quaternion`; every function broadcasts over the
leading axes.
"""

from mctraj_planner.core import quaternion
import numpy as np
from numpy.typing import ArrayLike

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
IDENTITY.setflags(write=False)


def compose(x1: ArrayLike, x2: ArrayLike) -> np.ndarray:
    """
    Pose composition as the paper defines it, eq. (13) (docs/method.md §2).

    Parameters
    ----------
    x1, x2 : array_like, shape (..., 7)
        The two poses.

    Returns
    -------
    ndarray, shape (..., 7)
        ``[r1 + r2; q1 (x) q2]`` (positions add; this is not the SE(3) product).

    """
    x1 = np.asarray(x1, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    return np.concatenate([x1[..., :3] + x2[..., :3],
                           quaternion.mul(x1[..., 3:], x2[..., 3:])], axis=-1)


def error_jacobian(x: ArrayLike) -> np.ndarray:
    """
    Error-state Jacobian ``G(x) = blkdiag(I3, 1/2 L(q) H)``, eq. (16) (docs/method.md §3).

    The derivative of :func:`integrate` with respect to dx at ``dx = 0``.

    Parameters
    ----------
    x : array_like, shape (..., 7)
        Poses ``[r; q]``.

    Returns
    -------
    ndarray, shape (..., 7, 6)

    """
    x = np.asarray(x, dtype=float)
    out = np.zeros(x.shape[:-1] + (7, 6))
    out[..., :3, :3] = np.eye(3)
    out[..., 3:, 3:] = quaternion.attitude_jacobian(x[..., 3:])
    return out


def integrate(x: ArrayLike, dx: ArrayLike) -> np.ndarray:
    """
    Retraction ``[r + dr; q (x) cayley(dphi)]`` (the Newton/solver update).

    Parameters
    ----------
    x : array_like, shape (..., 7)
        Poses ``[r; q]``.
    dx : array_like, shape (..., 6)
        ``[dr; dphi]``; dphi is a body-frame rotation vector to first order.

    Returns
    -------
    ndarray, shape (..., 7)

    """
    x = np.asarray(x, dtype=float)
    dx = np.asarray(dx, dtype=float)
    return np.concatenate([x[..., :3] + dx[..., :3],
                           quaternion.mul(x[..., 3:], quaternion.cayley(dx[..., 3:]))], axis=-1)


def difference(x1: ArrayLike, x2: ArrayLike) -> np.ndarray:
    """
    Inverse of :func:`integrate`: dx with ``integrate(x1, dx) = x2``.

    Parameters
    ----------
    x1, x2 : array_like, shape (..., 7)
        From and to poses.

    Returns
    -------
    ndarray, shape (..., 6)
        ``[r2 - r1; cayley_inv(q1* (x) q2)]``. Undefined for relative
        rotations of pi (the Cayley map's singularity); ``q1* (x) q2`` and its
        negative give the same result.

    """
    x1 = np.asarray(x1, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    dq = quaternion.mul(quaternion.conj(x1[..., 3:]), x2[..., 3:])
    return np.concatenate([x2[..., :3] - x1[..., :3], quaternion.cayley_inv(dq)], axis=-1)


def transform_point(x: ArrayLike, p: ArrayLike) -> np.ndarray:
    """
    Express a point given in the pose's frame in the outer frame.

    Parameters
    ----------
    x : array_like, shape (..., 7)
        Poses ``[r; q]``.
    p : array_like, shape (..., 3)
        Points in the pose's frame.

    Returns
    -------
    ndarray, shape (..., 3)
        ``r + A(q) p``.

    """
    x = np.asarray(x, dtype=float)
    return x[..., :3] + quaternion.rotate(x[..., 3:], p)
