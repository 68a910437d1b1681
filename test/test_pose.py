# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""Poses on R3 x S3 (eqs. 13-16, notes 2-3): composition, retraction, G(x)."""

from mctraj_planner.core import numdiff
from mctraj_planner.core import pose
from mctraj_planner.core import quaternion as quat
import numpy as np

SAMPLES = 8
TIGHT = 1e-12
FD_TOL = 1e-8


def random_poses(rng, n=SAMPLES):
    """Poses shaped (n, 7) with unit quaternions."""
    q = rng.normal(size=(n, 4))
    return np.concatenate([rng.normal(size=(n, 3)), q / np.linalg.norm(q, axis=-1,
                                                                       keepdims=True)], -1)


def test_compose_adds_positions_and_multiplies_attitudes(rng):
    x1, x2 = random_poses(rng), random_poses(rng)
    x = pose.compose(x1, x2)
    assert np.allclose(x[:, :3], x1[:, :3] + x2[:, :3], atol=TIGHT), 'eq. (13): r1 + r2'
    assert np.allclose(x[:, 3:], quat.mul(x1[:, 3:], x2[:, 3:]), atol=TIGHT), 'eq. (13): q1 q2'
    ident = pose.compose(x1, pose.IDENTITY)
    assert np.allclose(ident, x1, atol=TIGHT), 'x (+) identity != x'
    assert not pose.IDENTITY.flags.writeable, 'pose.IDENTITY must be read-only'


def test_integrate_difference_round_trip(rng):
    x = random_poses(rng)
    dx = 0.7 * rng.normal(size=(SAMPLES, 6))
    y = pose.integrate(x, dx)
    assert np.allclose(np.linalg.norm(y[:, 3:], axis=-1), 1.0, atol=TIGHT), 'integrate not unit'
    err = abs(pose.difference(x, y) - dx).max()
    assert err < 1e-12, f'difference(x, integrate(x, dx)) != dx: {err}'
    y_neg = y.copy()
    y_neg[:, 3:] *= -1.0
    err = abs(pose.difference(x, y_neg) - dx).max()
    assert err < 1e-12, f'difference must not depend on the quaternion sign: {err}'
    back = pose.integrate(x, pose.difference(x, y))
    err = abs(back - y).max()
    assert err < 1e-12, f'integrate(x, difference(x, y)) != y: {err}'
    assert np.allclose(pose.integrate(x, np.zeros(6)), x, atol=TIGHT), 'integrate(x, 0) != x'


def test_error_jacobian_is_derivative_of_integrate(rng):
    for x in random_poses(rng, 4):
        numeric = numdiff.approx_jacobian(lambda d, x=x: pose.integrate(x, d), np.zeros(6))
        numdiff.assert_derivative('G(x) vs d integrate(x, dx)/d dx at 0',
                                  pose.error_jacobian(x), numeric, FD_TOL)
    g = pose.error_jacobian(random_poses(rng))
    assert g.shape == (SAMPLES, 7, 6), f'G(x) shape {g.shape}'
    gtg = np.swapaxes(g[:, 3:, 3:], -1, -2) @ g[:, 3:, 3:]
    assert np.allclose(gtg, 0.25 * np.eye(3), atol=TIGHT), 'attitude block: G^T G != I/4'


def test_tangent_fd_helper_agrees_with_error_jacobian(rng):
    x = random_poses(rng, 3)

    def fun(poses):
        return poses.reshape(-1)

    numeric = numdiff.approx_tangent_jacobian(fun, x)
    analytic = np.zeros((21, 18))
    for b in range(3):
        analytic[7 * b:7 * b + 7, 6 * b:6 * b + 6] = pose.error_jacobian(x[b])
    numdiff.assert_derivative('tangent FD of the identity map vs blkdiag G', analytic, numeric,
                              FD_TOL)


def test_transform_point(rng):
    x, p = random_poses(rng), rng.normal(size=(SAMPLES, 3))
    got = pose.transform_point(x, p)
    want = x[:, :3] + np.einsum('nij,nj->ni', quat.rotmat(x[:, 3:]), p)
    assert np.allclose(got, want, atol=TIGHT), f'r + A(q) p: {abs(got - want).max()}'
    batched = pose.transform_point(x.reshape(2, 4, 7), p.reshape(2, 4, 3))
    assert batched.shape == (2, 4, 3), f'transform_point batched shape {batched.shape}'
