# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""The central-difference helpers the derivative tests rely on, checked on known functions."""

from mctraj_planner.core import numdiff
from mctraj_planner.core import quaternion
import numpy as np
import pytest


def test_approx_jacobian_of_a_known_function(rng):
    x = rng.normal(size=3)

    def fun(v):
        return np.array([v[0] * v[1], np.sin(v[2]), v[0] ** 3])

    exact = np.array([[x[1], x[0], 0.0], [0.0, 0.0, np.cos(x[2])], [3 * x[0] ** 2, 0.0, 0.0]])
    assert numdiff.assert_derivative('known', exact, numdiff.approx_jacobian(fun, x)) < 1e-8


def test_tangent_jacobian_of_a_rotated_point(rng):
    q = quaternion.cayley(rng.normal(size=3))
    poses = np.concatenate([rng.normal(size=3), q])[None]
    point = rng.normal(size=3)

    def fun(p):
        return p[0, :3] + quaternion.rotate(p[0, 3:], point)

    # Right-perturbed attitude: d/dphi R(q cayley(phi)) p = -R skew(p) (phi = 0).
    rot = quaternion.rotmat(q)
    exact = np.hstack([np.eye(3), -rot @ quaternion.skew(point)])
    numeric = numdiff.approx_tangent_jacobian(fun, poses)
    assert numeric.shape == (3, 6)
    assert numdiff.assert_derivative('rotated point', exact, numeric) < 1e-7


def test_a_wrong_derivative_is_caught():
    with pytest.raises(numdiff.NumDiffError, match='off: error 1.000e-02'):
        numdiff.assert_derivative('off', np.array([1.0, 0.01]), np.array([1.0, 0.0]))


def test_the_metric_is_relative_above_one():
    assert numdiff.derivative_error([200.0, 0.5], [100.0, 0.5]) == pytest.approx(1.0)
    assert numdiff.derivative_error([0.75], [0.5]) == pytest.approx(0.25)


@pytest.mark.parametrize('analytic, numeric', [
    (np.zeros((3, 4)), np.zeros(4)),
    (np.zeros(4), np.zeros((1, 4))),
    (np.zeros((4, 3)), np.zeros((3, 4))),
])
def test_shapes_must_match_exactly(analytic, numeric):
    with pytest.raises(ValueError, match='shapes differ'):
        numdiff.assert_derivative('shape', analytic, numeric)


def test_nothing_to_compare_is_an_error():
    with pytest.raises(ValueError, match='nothing to compare'):
        numdiff.assert_derivative('empty', np.zeros((0, 3)), np.zeros((0, 3)))
