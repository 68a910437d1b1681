# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The one central-difference helper, for tests only (never in a solver path).

Step sizes follow scipy.optimize's ``approx_derivative``: relative step
``EPS**(1/3) * max(1, |x|)`` for central differences. The error metric is
scipy's ``check_derivative``: relative where ``|J| > 1``, absolute elsewhere.
"""

from typing import Callable, Optional

from mctraj_planner.core import quaternion
import numpy as np
from numpy.typing import ArrayLike

EPS = np.finfo(float).eps


class NumDiffError(AssertionError):
    """An analytic derivative disagrees with central differences."""

    def __init__(self, what: str, error: float, threshold: float) -> None:
        self.error = error
        self.threshold = threshold
        super().__init__(f'{what}: error {error:.3e} exceeds threshold {threshold:.1e}')


def approx_jacobian(fun: Callable[[np.ndarray], ArrayLike], x: ArrayLike,
                    rel_step: Optional[float] = None) -> np.ndarray:
    """
    Central-difference Jacobian of ``fun`` at the flat vector x.

    Parameters
    ----------
    fun : callable
        Maps an ndarray of shape (n,) to an ndarray of shape (m,) (or scalar).
    x : array_like, shape (n,)
        The point.
    rel_step : float, optional
        Relative step; default ``EPS**(1/3)``.

    Returns
    -------
    ndarray, shape (m, n)

    """
    x = np.asarray(x, dtype=float)
    rel_step = EPS ** (1.0 / 3.0) if rel_step is None else rel_step
    steps = rel_step * np.maximum(1.0, np.abs(x))
    cols = []
    for i in range(x.size):
        dx = np.zeros_like(x)
        dx[i] = steps[i]
        cols.append((np.atleast_1d(fun(x + dx)) - np.atleast_1d(fun(x - dx))) / (2 * steps[i]))
    return np.stack(cols, axis=-1)


def approx_tangent_jacobian(fun: Callable[[np.ndarray], ArrayLike], poses: ArrayLike,
                            rel_step: Optional[float] = None) -> np.ndarray:
    """
    Central differences of ``fun`` along the error state of poses.

    Each pose ``[r; q]`` is perturbed as ``[r + dr; q (x) cayley(dphi)]``
    (6 tangent coordinates per pose), never by adding to q.

    Parameters
    ----------
    fun : callable
        Maps poses of shape (nb, 7) to an ndarray of shape (m,).
    poses : array_like, shape (nb, 7)
        The point.
    rel_step : float, optional
        Relative step; default ``EPS**(1/3)``.

    Returns
    -------
    ndarray, shape (m, 6 * nb)

    """
    poses = np.asarray(poses, dtype=float)
    nb = poses.shape[0]

    def plus(d):
        d = d.reshape(nb, 6)
        out = poses.copy()
        out[:, :3] += d[:, :3]
        out[:, 3:] = quaternion.mul(poses[:, 3:], quaternion.cayley(d[:, 3:]))
        return fun(out)

    return approx_jacobian(plus, np.zeros(6 * nb), rel_step=rel_step)


def derivative_error(analytic: ArrayLike, numeric: ArrayLike) -> float:
    """
    Return scipy's ``check_derivative`` metric: max of relative/absolute error.

    Raises
    ------
    ValueError
        If the two arrays differ in shape (broadcasting would compare the
        wrong entries) or hold no entry at all (nothing would be compared).

    """
    analytic = np.asarray(analytic, dtype=float)
    numeric = np.asarray(numeric, dtype=float)
    if analytic.shape != numeric.shape:
        raise ValueError(f'derivative shapes differ: analytic {analytic.shape}, '
                         f'numeric {numeric.shape}')
    if not numeric.size:
        raise ValueError(f'empty derivatives of shape {numeric.shape}: nothing to compare')
    err = np.abs(analytic - numeric)
    big = np.abs(numeric) > 1.0
    err[big] /= np.abs(numeric[big])
    return float(err.max())


def assert_derivative(what: str, analytic: ArrayLike, numeric: ArrayLike,
                      threshold: float = 1e-6) -> float:
    """
    Raise :class:`NumDiffError` if the error metric exceeds ``threshold``.

    Shapes must match exactly (``ValueError`` otherwise, from
    :func:`derivative_error`); returns the error.
    """
    error = derivative_error(analytic, numeric)
    if not error <= threshold:
        raise NumDiffError(what, error, threshold)
    return error
