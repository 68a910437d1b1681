# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""Quaternion algebra (eqs. 1-16, notes 1-4): identities and finite differences."""

from mctraj_planner.core import numdiff
from mctraj_planner.core import quaternion as quat
import numpy as np
from scipy.spatial.transform import Rotation

SAMPLES = 8
TIGHT = 1e-12
FD_TOL = 1e-8


def random_unit(rng, n=SAMPLES):
    """Draw unit quaternions shaped (n, 4), scalar sign mixed."""
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def test_left_right_matrices_agree_with_product(rng):
    q1, q2 = random_unit(rng), rng.normal(size=(SAMPLES, 4))
    left = np.einsum('nij,nj->ni', quat.lmat(q1), q2)
    right = np.einsum('nij,nj->ni', quat.rmat(q2), q1)
    prod = quat.mul(q1, q2)
    assert np.allclose(left, prod, atol=TIGHT), f'L(q1) q2 != q1 (x) q2: {abs(left - prod).max()}'
    err = abs(right - prod).max()
    assert err < TIGHT, f'R(q2) q1 != q1 (x) q2: {err}'


def test_product_is_associative_and_conjugate_inverts(rng):
    a, b, c = random_unit(rng), random_unit(rng), random_unit(rng)
    lhs = quat.mul(quat.mul(a, b), c)
    rhs = quat.mul(a, quat.mul(b, c))
    assert np.allclose(lhs, rhs, atol=TIGHT), 'Hamilton product is not associative'
    ident = quat.mul(a, quat.conj(a))
    assert np.allclose(ident, quat.IDENTITY, atol=TIGHT), 'q (x) q* != identity'
    tq = np.einsum('ij,nj->ni', quat.T, a)
    assert np.allclose(tq, quat.conj(a), atol=TIGHT), 'T q != q*'


def test_rotation_is_sandwich_product(rng):
    q, v = random_unit(rng), rng.normal(size=(SAMPLES, 3))
    sandwich = quat.mul(quat.mul(q, quat.pure(v)), quat.conj(q))
    assert np.allclose(sandwich[:, 0], 0.0, atol=TIGHT), 'q v q* has a scalar part'
    err = abs(quat.rotate(q, v) - sandwich[:, 1:]).max()
    assert err < TIGHT, f'A(q) v != vec(q (x) [0; v] (x) q*): {err}'
    hlrh = quat.H.T @ quat.lmat(q) @ np.swapaxes(quat.rmat(q), -1, -2) @ quat.H
    err = abs(quat.rotmat(q) - hlrh).max()
    assert err < TIGHT, f'rotmat != H^T L R^T H (eq. 5, note 4): {err}'


def test_rotmat_agrees_with_scipy(rng):
    q = random_unit(rng)
    expected = Rotation.from_quat(q, scalar_first=True).as_matrix()
    err = abs(quat.rotmat(q) - expected).max()
    assert err < TIGHT, f'rotmat disagrees with scipy Rotation: {err}'
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = 1.234
    expected = Rotation.from_rotvec(angle * axis).as_matrix()
    err = abs(quat.rotmat(quat.axis_angle(axis, angle)) - expected).max()
    assert err < TIGHT, f'axis_angle disagrees with scipy rotvec: {err}'


def test_from_rotmat_inverts_rotmat(rng):
    # Include rotations near pi about each axis (negative trace branches).
    near_pi = np.stack([quat.axis_angle(np.eye(3)[k], np.pi - 1e-3) for k in range(3)])
    q = np.concatenate([random_unit(rng), near_pi, quat.IDENTITY[None]])
    back = quat.from_rotmat(quat.rotmat(q))
    err = np.minimum(abs(back - q).max(-1), abs(back + q).max(-1)).max()
    assert err < 1e-12, f'from_rotmat(rotmat(q)) != +-q: {err}'
    assert np.all(back[:, 0] >= 0), 'from_rotmat must return s >= 0'


def test_cayley_round_trip_and_unit_norm(rng):
    phi = rng.normal(size=(SAMPLES, 3))
    q = quat.cayley(phi)
    assert np.allclose(np.linalg.norm(q, axis=-1), 1.0, atol=TIGHT), 'cayley(phi) not unit'
    err = abs(quat.cayley_inv(q) - phi).max()
    assert err < 1e-12, f'cayley_inv(cayley(phi)) != phi: {err}'


def test_attitude_jacobian_is_derivative_of_cayley_retraction(rng):
    for q in random_unit(rng, 4):
        numeric = numdiff.approx_jacobian(lambda phi, q=q: quat.mul(q, quat.cayley(phi)),
                                          np.zeros(3))
        numdiff.assert_derivative('G(q) vs d(q (x) cayley(phi))/dphi at 0',
                                  quat.attitude_jacobian(q), numeric, FD_TOL)
        expected = 0.5 * quat.lmat(q) @ quat.H
        err = abs(quat.attitude_jacobian(q) - expected).max()
        assert err < TIGHT, f'G(q) != 1/2 L(q) H: {err}'


def test_drotate_dq_matches_finite_differences(rng):
    for q, p in zip(random_unit(rng, 4), rng.normal(size=(4, 3))):
        numeric = numdiff.approx_jacobian(lambda x, p=p: quat.rotate(x, p), q)
        numdiff.assert_derivative('d(A(q) p)/dq', quat.drotate_dq(q, p), numeric, FD_TOL)


def test_rotate_hess_matches_finite_differences(rng):
    for q, p, w in zip(random_unit(rng, 4), rng.normal(size=(4, 3)), rng.normal(size=(4, 3))):
        numeric = numdiff.approx_jacobian(lambda x, p=p, w=w: w @ quat.drotate_dq(x, p), q)
        numdiff.assert_derivative('d2(w^T A(q) p)/dq2', quat.rotate_hess(p, w), numeric, FD_TOL)
        hess = quat.rotate_hess(p, w)
        assert np.allclose(hess, hess.T, atol=TIGHT), 'rotate_hess is not symmetric'


def test_product_cross_hess_matches_finite_differences(rng):
    for a, b, w in zip(random_unit(rng, 4), random_unit(rng, 4), rng.normal(size=(4, 4))):
        # d/db of the gradient in a of w^T (a (x) b) = R(b)^T w.
        numeric = numdiff.approx_jacobian(lambda x, w=w: quat.rmat(x).T @ w, b)
        numdiff.assert_derivative('d2(w^T (a (x) b))/da db', quat.product_cross_hess(w),
                                  numeric, FD_TOL)
        grad_a = numdiff.approx_jacobian(lambda x, b=b, w=w: w @ quat.mul(x, b), a)
        err = abs(grad_a - quat.rmat(b).T @ w).max()
        assert err < FD_TOL, f'gradient in a of w^T (a (x) b) != R(b)^T w: {err}'


def test_attitude_jacobian_t_grad_matches_finite_differences(rng):
    for q, b in zip(random_unit(rng, 4), rng.normal(size=(4, 4))):
        numeric = numdiff.approx_jacobian(lambda x, b=b: quat.attitude_jacobian(x).T @ b, q)
        numdiff.assert_derivative('d(G(q)^T b)/dq', quat.attitude_jacobian_t_grad(b), numeric,
                                  FD_TOL)


def test_functions_broadcast_over_leading_axes(rng):
    q = random_unit(rng, 6).reshape(2, 3, 4)
    v = rng.normal(size=(2, 3, 3))
    shapes = {
        'mul': (quat.mul(q, quat.IDENTITY).shape, (2, 3, 4)),
        'lmat': (quat.lmat(q).shape, (2, 3, 4, 4)),
        'rotmat': (quat.rotmat(q).shape, (2, 3, 3, 3)),
        'rotate': (quat.rotate(q, v).shape, (2, 3, 3)),
        'drotate_dq': (quat.drotate_dq(q, v).shape, (2, 3, 3, 4)),
        'attitude_jacobian': (quat.attitude_jacobian(q).shape, (2, 3, 4, 3)),
        'cayley': (quat.cayley(v).shape, (2, 3, 4)),
        'from_rotmat': (quat.from_rotmat(quat.rotmat(q)).shape, (2, 3, 4)),
    }
    for name, (got, want) in shapes.items():
        assert got == want, f'{name} returned shape {got}, expected {want}'
    flat = quat.rotate(q.reshape(-1, 4), v.reshape(-1, 3)).reshape(2, 3, 3)
    assert np.allclose(quat.rotate(q, v), flat, atol=TIGHT), 'batched rotate != flat rotate'
