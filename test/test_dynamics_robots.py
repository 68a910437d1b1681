# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Discrete-dynamics derivatives on real models (issue 3 item 4).

The finite-difference checks of ``test_dynamics.py`` (written against a random
branching model) are run again on the shipped ``acrobot`` and ``arm`` and on
the 5-link test chain (rotated joint origins, an unaligned axis, merged fixed
links), at random states and random multipliers. The actuation checks are
written here for any tree: the random model's version assumes joint 0 is
actuated, which the acrobot's is not.
"""

import pathlib

from mctraj_planner.core import dynamics
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import numdiff
from mctraj_planner.core import quaternion as quat
import numpy as np
import pytest
import test_dynamics

CHAIN5_URDF = pathlib.Path(__file__).parent / 'data' / 'chain5.urdf'
ROBOTS = ('acrobot', 'arm', 'chain5')
BALANCE_TOL = 1e-12
WORK_TOL = 1e-6

# Each takes (model, rng), draws its own random poses and multipliers, and
# raises numdiff.NumDiffError (with the measured error) on a mismatch.
FD_CHECKS = (
    test_dynamics.test_dlt_is_gt_grad_of_discrete_lagrangian,
    test_dynamics.test_dlt_jacobians,
    test_dynamics.test_dlt_hessian,
    test_dynamics.test_joint_constraint_jacobians_and_hessian,
    test_dynamics.test_joint_wrench_is_gt_dct_lambda,
    test_dynamics.test_joint_wrench_jacobians_and_hessian,
)


def _load(name):
    if name == 'chain5':
        return mechanism.MechanismModel.from_urdf(CHAIN5_URDF)
    return mechanism.load_robot(name)


@pytest.fixture(scope='module', params=ROBOTS)
def robot(request):
    """Return each real model in turn."""
    return _load(request.param)


def test_chain5_exercises_the_general_joint_path():
    chain5 = _load('chain5')
    rotated = ~np.all(np.isclose(chain5.joint_q0, quat.IDENTITY), axis=-1)
    unaligned = np.sum(np.abs(chain5.joint_axis) > 1e-9, axis=-1) > 1
    assert chain5.nb == 5 and rotated.any() and unaligned.any(), \
        f'chain5: nb {chain5.nb}, rotated origins {rotated}, unaligned axes {unaligned}'


@pytest.mark.parametrize('check', FD_CHECKS, ids=lambda check: check.__name__[len('test_'):])
def test_derivatives_match_finite_differences(robot, rng, check):
    check(robot, rng)


def _random_angles(model, rng):
    lower = np.where(np.isfinite(model.lower), model.lower, -np.pi)
    upper = np.where(np.isfinite(model.upper), model.upper, np.pi)
    return rng.uniform(lower, upper)


def test_actuation_is_equal_and_opposite_on_the_manifold(robot, rng):
    x = kinematics.forward_kinematics(robot, _random_angles(robot, rng))
    b = dynamics.actuation_matrix(robot)
    world = np.einsum('bij,bjn->bin', quat.rotmat(x[:, 3:]), b[:, 3:, :])
    expected = np.zeros((3, robot.nu))
    for i, j in enumerate(robot.actuated):
        if robot.joint_parent[j] < 0:
            # Only the reaction on the fixed root is missing from the sum.
            expected[:, i] = quat.rotate(x[robot.joint_child[j], 3:], robot.joint_axis[j])
    assert np.all(b[:, :3, :] == 0.0), 'actuation must be pure torques'
    numdiff.assert_derivative(f'{robot.name} actuation balance', world.sum(axis=0), expected,
                              BALANCE_TOL)


def test_actuation_does_the_virtual_work_of_the_joint_torques(robot, rng):
    # Along any joint motion dtheta, B u does the work u . dtheta[actuated]:
    # body angular velocity 2 vec(q* dq) against the body-frame torques.
    theta = _random_angles(robot, rng)
    dx = numdiff.approx_jacobian(
        lambda t: kinematics.forward_kinematics(robot, t).ravel(), theta)
    dq = dx.reshape(robot.nb, 7, robot.nj)[:, 3:, :]
    q = kinematics.forward_kinematics(robot, theta)[:, 3:]
    omega = 2.0 * np.einsum('bki,bkj->bij', quat.lmat(q), dq)[:, 1:, :]
    work = np.einsum('bkj,bkn->jn', omega, dynamics.actuation_matrix(robot)[:, 3:, :])
    expected = np.zeros((robot.nj, robot.nu))
    expected[robot.actuated, np.arange(robot.nu)] = 1.0
    numdiff.assert_derivative(f'{robot.name} actuation virtual work', work, expected, WORK_TOL)
