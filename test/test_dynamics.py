# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""Discrete dynamics: closed forms against definitions, derivatives against FD."""

import types

from mctraj_planner.core import dynamics
from mctraj_planner.core import joints
from mctraj_planner.core import numdiff
from mctraj_planner.core import quaternion as quat
import numpy as np
import pytest

H_STEP = 0.05
TOL = 1e-6


def random_tree_model(rng, nb=3, parents=(-1, 0, 0)):
    """Build a branching mechanism with general inertias, offsets and axes."""
    nj = len(parents)
    a = rng.normal(size=(nb, 3, 3))
    axis = rng.normal(size=(nj, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    perp = np.empty((nj, 2, 3))
    for j in range(nj):
        e1 = np.cross(axis[j], rng.normal(size=3))
        e1 /= np.linalg.norm(e1)
        perp[j] = [e1, np.cross(axis[j], e1)]
    q0 = rng.normal(size=(nj, 4))
    q0 /= np.linalg.norm(q0, axis=-1, keepdims=True)
    return types.SimpleNamespace(
        nb=nb, nj=nj, nu=2, mass=rng.uniform(0.5, 2.0, nb),
        inertia=a @ np.swapaxes(a, -1, -2) + np.eye(3), gravity=np.array([0.1, -0.2, -9.81]),
        joint_parent=np.array(parents), joint_child=np.arange(nj),
        joint_p1=rng.normal(size=(nj, 3)), joint_p2=rng.normal(size=(nj, 3)),
        joint_q0=q0, joint_axis=axis, joint_perp=perp, actuated=np.array([0, 2]),
        ee_body=nb - 1, ee_offset=rng.normal(size=3))


@pytest.fixture
def model(rng):
    return random_tree_model(rng)


def random_poses(rng, shape, unit=False):
    x = rng.normal(size=shape + (7,))
    if unit:
        x[..., 3:] /= np.linalg.norm(x[..., 3:], axis=-1, keepdims=True)
    return x


def test_dlt_is_gt_grad_of_discrete_lagrangian(model, rng):
    x1 = random_poses(rng, (model.nb,), unit=True)
    x2 = random_poses(rng, (model.nb,), unit=True)
    for which, fun in ((0, dynamics.dlt1), (1, dynamics.dlt2)):
        xs = [x1, x2]

        def ld(poses, which=which):
            args = list(xs)
            args[which] = poses
            return np.atleast_1d(np.sum(dynamics.discrete_lagrangian(model, *args, H_STEP)))

        grad = numdiff.approx_tangent_jacobian(ld, xs[which])[0].reshape(model.nb, 6)
        numdiff.assert_derivative(f'dlt{which + 1} vs G^T dL_d', fun(model, x1, x2, H_STEP),
                                  grad, threshold=1e-6)


def test_dlt_jacobians(model, rng):
    x1 = random_poses(rng, (model.nb,))
    x2 = random_poses(rng, (model.nb,))
    blocks = dynamics.dlt_jacobians(model, x1, x2, H_STEP)
    k = 0
    for fun in (dynamics.dlt1, dynamics.dlt2):
        for which in (0, 1):
            for b in range(model.nb):
                def f(v, fun=fun, which=which, b=b):
                    xs = [x1.copy(), x2.copy()]
                    xs[which][b] = v
                    return fun(model, *xs, H_STEP)[b]
                num = numdiff.approx_jacobian(f, [x1, x2][which][b])
                numdiff.assert_derivative(f'{fun.__name__} d/dx{which + 1} body {b}',
                                          blocks[k][b], num, TOL)
            k += 1


def _flat_grad_check(what, grad_fun, z, blocks_dense):
    num = numdiff.approx_jacobian(grad_fun, z)
    numdiff.assert_derivative(what, blocks_dense, 0.5 * (num + num.T), TOL)


def test_dlt_hessian(model, rng):
    x1 = random_poses(rng, (model.nb,))
    x2 = random_poses(rng, (model.nb,))
    mu1 = rng.normal(size=(model.nb, 6))
    mu2 = rng.normal(size=(model.nb, 6))
    h11, h12, h22 = dynamics.dlt_hessian(model, x1, x2, H_STEP, mu1, mu2)
    for b in range(model.nb):
        def grad(z, b=b):
            y1 = x1.copy()
            y2 = x2.copy()
            y1[b, 3:] = z[:4]
            y2[b, 3:] = z[4:]
            j = dynamics.dlt_jacobians(model, y1, y2, H_STEP)
            g1 = mu1[b] @ j[0][b] + mu2[b] @ j[2][b]
            g2 = mu1[b] @ j[1][b] + mu2[b] @ j[3][b]
            return np.concatenate([g1[3:], g2[3:]])
        dense = np.block([[h11[b], h12[b]], [h12[b].T, h22[b]]])
        _flat_grad_check(f'dlt hessian body {b}', grad,
                         np.concatenate([x1[b, 3:], x2[b, 3:]]), dense)


def _joint_args(model, rng):
    xp = random_poses(rng, (model.nj,))
    xc = random_poses(rng, (model.nj,))
    return xp, xc


def test_joint_constraint_jacobians_and_hessian(model, rng):
    xp, xc = _joint_args(model, rng)
    dp, dc = joints.joint_constraint_jacobians(model, xp, xc)
    mu = rng.normal(size=(model.nj, 5))
    hpp, hpc, hcc = joints.joint_constraint_hessian(model, xp, xc, mu)
    for j in range(model.nj):
        def c(z, j=j):
            yp = xp.copy()
            yc = xc.copy()
            yp[j] = z[:7]
            yc[j] = z[7:]
            return joints.joint_constraint(model, yp, yc)[j]
        z = np.concatenate([xp[j], xc[j]])
        num = numdiff.approx_jacobian(c, z)
        numdiff.assert_derivative(f'joint {j} jacobian', np.hstack([dp[j], dc[j]]), num, TOL)

        def grad(w, j=j):
            yp = xp.copy()
            yc = xc.copy()
            yp[j, 3:] = w[:4]
            yc[j, 3:] = w[4:]
            a, b = joints.joint_constraint_jacobians(model, yp, yc)
            return np.concatenate([mu[j] @ a[j][:, 3:], mu[j] @ b[j][:, 3:]])
        dense = np.block([[hpp[j], hpc[j]], [hpc[j].T, hcc[j]]])
        _flat_grad_check(f'joint {j} hessian', grad, np.concatenate([xp[j, 3:], xc[j, 3:]]),
                         dense)


def test_joint_wrench_is_gt_dct_lambda(model, rng):
    xp, xc = _joint_args(model, rng)
    xp[:, 3:] /= np.linalg.norm(xp[:, 3:], axis=-1, keepdims=True)
    xc[:, 3:] /= np.linalg.norm(xc[:, 3:], axis=-1, keepdims=True)
    lam = rng.normal(size=(model.nj, 5))
    wp, wc = joints.joint_wrench(model, xp, xc, lam)
    dp, dc = joints.joint_constraint_jacobians(model, xp, xc)
    for x, d, w, name in ((xp, dp, wp, 'parent'), (xc, dc, wc, 'child')):
        g = np.zeros((model.nj, 7, 6))
        g[:, :3, :3] = np.eye(3)
        g[:, 3:, 3:] = quat.attitude_jacobian(x[:, 3:])
        ref = np.einsum('jki,jk->ji', np.einsum('jck,jki->jci', d, g), lam)
        numdiff.assert_derivative(f'{name} wrench closed form', w, ref, 1e-12)


def test_joint_wrench_jacobians_and_hessian(model, rng):
    xp, xc = _joint_args(model, rng)
    lam = rng.normal(size=(model.nj, 5))
    jac = joints.joint_wrench_jacobians(model, xp, xc, lam)
    mu_p = rng.normal(size=(model.nj, 6))
    mu_c = rng.normal(size=(model.nj, 6))
    hpp, hpc, hcc, hlp, hlc = joints.joint_wrench_hessian(model, xp, xc, lam, mu_p, mu_c)
    for j in range(model.nj):
        def unpack(z, j=j):
            yp = xp.copy()
            yc = xc.copy()
            lm = lam.copy()
            yp[j, 3:] = z[:4]
            yc[j, 3:] = z[4:8]
            lm[j] = z[8:]
            return yp, yc, lm

        def w(z, j=j):
            yp, yc, lm = unpack(z)
            a, b = joints.joint_wrench(model, yp, yc, lm)
            return np.concatenate([a[j], b[j]])
        z = np.concatenate([xp[j, 3:], xc[j, 3:], lam[j]])
        num = numdiff.approx_jacobian(w, z)
        ana = np.block([[jac[0][j][:, 3:], jac[1][j][:, 3:], jac[4][j]],
                        [jac[2][j][:, 3:], jac[3][j][:, 3:], jac[5][j]]])
        numdiff.assert_derivative(f'wrench jacobian joint {j}', ana, num, TOL)
        assert np.all(jac[0][j][:, :3] == 0) and np.all(jac[3][j][:, :3] == 0)

        def grad(z, j=j):
            yp, yc, lm = unpack(z)
            a = joints.joint_wrench_jacobians(model, yp, yc, lm)
            return np.concatenate([mu_p[j] @ a[0][j][:, 3:] + mu_c[j] @ a[2][j][:, 3:],
                                   mu_p[j] @ a[1][j][:, 3:] + mu_c[j] @ a[3][j][:, 3:],
                                   mu_p[j] @ a[4][j] + mu_c[j] @ a[5][j]])
        dense = np.block([[hpp[j], hpc[j], hlp[j].T],
                          [hpc[j].T, hcc[j], hlc[j].T],
                          [hlp[j], hlc[j], np.zeros((5, 5))]])
        _flat_grad_check(f'wrench hessian joint {j}', grad, z, dense)


def test_actuation_is_equal_and_opposite_on_the_manifold(model, rng):
    theta = rng.normal(size=model.nj)
    q = np.empty((model.nb, 4))
    for j in range(model.nj):
        qp = quat.IDENTITY if model.joint_parent[j] < 0 else q[model.joint_parent[j]]
        q[model.joint_child[j]] = quat.mul(quat.mul(qp, model.joint_q0[j]),
                                           quat.axis_angle(model.joint_axis[j], theta[j]))
    b = dynamics.actuation_matrix(model)
    world = np.einsum('bij,bjn->bin', quat.rotmat(q), b[:, 3:, :])
    total = world.sum(axis=0)
    # Joint 0 pushes on the world, so only its reaction is missing from the sum.
    expected = np.zeros((3, model.nu))
    expected[:, 0] = quat.rotate(q[0], model.joint_axis[0])
    numdiff.assert_derivative('actuation balance', total, expected, 1e-12)
