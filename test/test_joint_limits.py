# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Joint angles from link attitudes, limit rows and knot derivatives (issue 17 item 2).

The angle rows' derivatives are checked against central differences
(:mod:`mctraj_planner.core.numdiff`): the Jacobian both with the quaternions as
free 4-vectors (how the NLP uses them, note 4) and along the manifold
(``q (x) cayley(dphi)`` perturbations against ``J G(q)``), the Hessian against
differences of the analytic gradient. Robots: a random branching tree with
general joint frames and axes, and test/data/chain5.urdf.
"""

import pathlib

from mctraj_planner.core import joint_limits
from mctraj_planner.core import joints
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import numdiff
from mctraj_planner.core import quaternion as quat
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np
import pytest

from test_dynamics import random_tree_model

DATA = pathlib.Path(__file__).parent / 'data'
TOL = 1e-6


@pytest.fixture(scope='module')
def chain5():
    return mechanism.MechanismModel.from_urdf(DATA / 'chain5.urdf')


@pytest.fixture(params=['tree', 'chain5'])
def model(request, rng, chain5):
    if request.param == 'chain5':
        return chain5
    return random_tree_model(rng)


def _unit(q):
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _joint_quats(model, rng, unit=True):
    qp = rng.normal(size=(model.nj, 4))
    qc = rng.normal(size=(model.nj, 4))
    return (_unit(qp), _unit(qc)) if unit else (qp, qc)


def test_angle_row_vanishes_at_the_joint_angle_modulo_two_pi(model, rng):
    """On the joint manifold the row is zero exactly at theta = phi + 2 pi n, whatever phi."""
    poses = rng.normal(size=(model.nb, 7))
    poses[:, 3:] = _unit(poses[:, 3:])
    phi = rng.uniform(-7.0, 7.0, model.nj)
    # Child attitudes that realise the angles phi exactly about each joint's axis.
    qp = joints.parent_child_poses(model, poses)[0][:, 3:]
    qc = quat.mul(qp, quat.mul(model.joint_q0, quat.axis_angle(model.joint_axis, phi)))
    for turns in (-2, -1, 0, 1, 2):
        res = joint_limits.angle_residual(model, qp, qc, phi + 2.0 * np.pi * turns)
        assert np.max(np.abs(res)) < 1e-12, f'{turns} turns: residual {res}'
    off = joint_limits.angle_residual(model, qp, qc, phi + 0.3)
    assert np.allclose(np.abs(off), np.sin(0.15), atol=1e-12), (
        f'an angle 0.3 rad off must give |sin(0.15)| = {np.sin(0.15):.6f}, got {off}')
    # The sign of either quaternion (the same rotation) keeps the zero set.
    assert np.max(np.abs(joint_limits.angle_residual(model, -qp, qc, phi))) < 1e-12


def test_angle_row_jacobians_free_quaternions(model, rng):
    qp, qc = _joint_quats(model, rng, unit=False)
    theta = rng.uniform(-7.0, 7.0, model.nj)
    dqp, dqc, dth = joint_limits.angle_residual_jacobians(model, qp, qc, theta)
    for j in range(model.nj):
        def res(z, j=j):
            a, b, t = qp.copy(), qc.copy(), theta.copy()
            a[j], b[j], t[j] = z[:4], z[4:8], z[8]
            return joint_limits.angle_residual(model, a, b, t)[j:j + 1]
        z = np.concatenate([qp[j], qc[j], theta[j:j + 1]])
        num = numdiff.approx_jacobian(res, z)
        ana = np.concatenate([dqp[j], dqc[j], dth[j:j + 1]])[None]
        assert ana.shape == num.shape
        numdiff.assert_derivative(f'angle row {j} jacobian', ana, num, TOL)


def test_angle_row_jacobians_on_the_manifold(model, rng):
    """``J G(q)`` against differences along ``q (x) cayley(dphi)`` of unit quaternions."""
    qp, qc = _joint_quats(model, rng)
    theta = rng.uniform(-7.0, 7.0, model.nj)
    dqp, dqc, _ = joint_limits.angle_residual_jacobians(model, qp, qc, theta)
    for j in range(model.nj):
        def res(poses, j=j):
            a, b = qp.copy(), qc.copy()
            a[j], b[j] = poses[0, 3:], poses[1, 3:]
            return joint_limits.angle_residual(model, a, b, theta)[j:j + 1]
        poses = np.zeros((2, 7))
        poses[0, 3:], poses[1, 3:] = qp[j], qc[j]
        num = numdiff.approx_tangent_jacobian(res, poses).reshape(2, 6)[:, 3:]
        ana = np.stack([dqp[j] @ quat.attitude_jacobian(qp[j]),
                        dqc[j] @ quat.attitude_jacobian(qc[j])])
        assert ana.shape == num.shape
        numdiff.assert_derivative(f'angle row {j} tangent jacobian', ana, num, TOL)


def test_angle_row_hessian(model, rng):
    qp, qc = _joint_quats(model, rng, unit=False)
    theta = rng.uniform(-7.0, 7.0, model.nj)
    mu = rng.normal(size=model.nj)
    hpc, htp, htc, htt = joint_limits.angle_residual_hessian(model, qp, qc, theta, mu)
    for j in range(model.nj):
        def grad(z, j=j):
            a, b, t = qp.copy(), qc.copy(), theta.copy()
            a[j], b[j], t[j] = z[:4], z[4:8], z[8]
            da, db, dt = joint_limits.angle_residual_jacobians(model, a, b, t)
            return mu[j] * np.concatenate([da[j], db[j], dt[j:j + 1]])
        z = np.concatenate([qp[j], qc[j], theta[j:j + 1]])
        num = numdiff.approx_jacobian(grad, z)
        ana = np.block([[np.zeros((4, 4)), hpc[j], htp[j][:, None]],
                        [hpc[j].T, np.zeros((4, 4)), htc[j][:, None]],
                        [htp[j][None], htc[j][None], htt[j:j + 1][None]]])
        assert ana.shape == num.shape
        numdiff.assert_derivative(f'angle row {j} hessian', ana, num, TOL)


def test_step_bounds_velocity_scaling_and_rest(chain5):
    h = 0.04
    lo, hi = joint_limits.step_bounds(chain5, 11, h, scaling=0.5, terminal='free')
    assert lo.shape == hi.shape == (9, chain5.nj)
    expect = np.minimum(0.5 * chain5.velocity_limit * h, joint_limits.WINDING_STEP)
    assert np.array_equal(hi, np.broadcast_to(expect, hi.shape)) and np.array_equal(lo, -hi)
    lo, hi = joint_limits.step_bounds(chain5, 11, h, terminal='rest')
    assert np.all(hi[-1] == 0.0) and np.all(lo[-1] == 0.0)
    assert np.all(hi[:-1] == np.minimum(chain5.velocity_limit * h, joint_limits.WINDING_STEP))


def test_model_carries_urdf_velocity_limits(chain5):
    assert np.array_equal(chain5.velocity_limit, np.full(5, 10.0))
    assert np.isinf(chain5.lower[1]) and np.isinf(chain5.upper[1])   # joint2 is continuous
    assert (chain5.lower[0], chain5.upper[0]) == (-3.0, 3.0)


@pytest.mark.parametrize('value', [0.0, -0.1, 1.5, float('nan'), 'fast', True])
def test_bad_velocity_scaling_is_refused(value):
    with pytest.raises(MctrajError, match='max_velocity_scaling') as info:
        joint_limits.check_velocity_scaling(value)
    assert info.value.code == ErrorCode.INVALID_REQUEST


def test_bad_terminal_is_refused():
    with pytest.raises(MctrajError, match="terminal must be one of rest, free, got 'still'"):
        joint_limits.check_terminal('still')


def test_start_outside_limits_names_joint_value_and_limits(chain5):
    theta0 = np.zeros(chain5.nj)
    theta0[0] = 4.0
    with pytest.raises(MctrajError) as info:
        joint_limits.check_start(chain5, theta0, np.zeros(chain5.nj))
    assert info.value.code == ErrorCode.INVALID_REQUEST
    assert info.value.message == (
        "start position 4 rad of joint 'joint1' is outside its limits [-3, 3]")
    theta0[0] = 0.0
    rates = np.zeros(chain5.nj)
    rates[3] = -10.5
    with pytest.raises(MctrajError, match="start velocity -10.5 rad/s of joint 'joint4' is "
                       r'outside its limits \[-10, 10\]'):
        joint_limits.check_start(chain5, theta0, rates)
    theta0[1] = 40.0   # continuous: no position limit
    joint_limits.check_start(chain5, theta0, np.zeros(chain5.nj))


def test_knot_derivatives_are_those_of_the_discrete_path(rng):
    h = 0.05
    theta = np.cumsum(rng.normal(scale=0.1, size=(9, 3)), axis=0)
    v0 = rng.normal(size=3)
    theta[1] = theta[0] + h * v0        # the fixed start knots move at the start velocity
    vel, acc = joint_limits.knot_derivatives(theta, h, v0, 'free')
    assert vel.shape == acc.shape == theta.shape
    assert np.allclose(vel[1:-1], (theta[2:] - theta[:-2]) / (2 * h), atol=1e-12)
    assert np.allclose(acc[1:-1], (theta[2:] - 2 * theta[1:-1] + theta[:-2]) / h ** 2,
                       atol=1e-9)
    assert np.allclose(vel[0], v0, atol=1e-12) and np.allclose(acc[0], 0.0, atol=1e-9)
    assert np.allclose(vel[-1], (theta[-1] - theta[-2]) / h) and np.all(acc[-1] == 0.0)
    rest = theta.copy()
    rest[-1] = rest[-2] + 1e-10          # at rest within the solver's tolerance
    vel, acc = joint_limits.knot_derivatives(rest, h, v0, 'rest')
    assert np.all(vel[-1] == 0.0) and np.all(acc[-1] == 0.0)
    assert np.allclose(vel[-2], 0.5 * (rest[-2] - rest[-3]) / h, atol=1e-12)


def test_planner_refuses_a_start_outside_the_limits_unwrapped(arm):
    """Issue 10 defect 5: 4.0 rad on a +-pi arm joint is refused, not wrapped to -2.28."""
    from mctraj_planner.core.solve import Planner
    from mctraj_planner.core.types import JointStart, PlanRequest

    request = PlanRequest(robot='arm', goal_position=mechanism.default_goal(arm),
                          start=JointStart(('joint3',), np.array([4.0])))
    with pytest.raises(MctrajError) as info:
        Planner().validate(request)
    assert info.value.code == ErrorCode.INVALID_REQUEST
    assert info.value.message == ("start position 4 rad of joint 'joint3' is outside its limits "
                                  '[-3.14159, 3.14159]')


def test_problem_angles_follow_the_winding_from_the_start(chain5):
    """Joint-angle variables from a start several turns out: rows zero, no wrap anywhere."""
    from mctraj_planner.core import nlp

    knots, h = 8, 0.05
    theta = np.zeros((knots, chain5.nj))
    theta[:, 1] = 40.0 + np.linspace(0.0, 2.8, knots)      # continuous joint2, 6+ turns out
    theta[:, 0] = np.linspace(0.0, -2.9, knots)             # joint1 towards its limit -3
    x = kinematics.forward_kinematics(chain5, theta)
    problem = nlp.TrajectoryProblem(chain5, knots, h, nlp.CostWeights())
    problem.set_parameters(x[:2], np.zeros(3), 1e-4, theta_start=theta[:2], terminal='free')
    u = np.zeros((knots - 1, chain5.nu))
    lam = np.zeros((knots - 2, chain5.nj, 5))
    z = problem.pack(x, u, lam)
    np.testing.assert_allclose(problem.angles(z), theta, atol=1e-12)
    c = problem.constraints(z)
    assert np.max(np.abs(c[problem.row_angle])) < 1e-12
    np.testing.assert_allclose(c[problem.row_joint_step], np.diff(theta, axis=0)[1:], atol=1e-12)
    lb, ub, cl, cu = problem.bounds(chain5.effort_limit)
    assert lb[problem.idx_theta[2, 0]] == -3.0 and ub[problem.idx_theta[2, 1]] == joint_limits.INF
    # The same path read back from the poses alone, from the start angle.
    np.testing.assert_allclose(kinematics.joint_angles(chain5, x, reference=theta[0]), theta,
                               atol=1e-9)


def test_active_limits_name_exactly_the_joints_at_a_bound(chain5):
    """
    The limits a failed solve names (``validation.active_limits``), on a built path.

    joint1 ends on its lower position limit -3 and joint4 takes one step of
    exactly its velocity bound (10 rad/s x h); the other joints move or stay
    inside theirs: those two, and only those, are named.
    """
    from mctraj_planner.core import nlp
    from mctraj_planner.core import validation

    knots, h = 10, 0.05
    problem = nlp.TrajectoryProblem(chain5, knots, h, nlp.CostWeights())
    theta = np.zeros((knots, chain5.nj))
    # At rest in the two start knots (the problem's parameters), then moving.
    problem.set_parameters(kinematics.forward_kinematics(chain5, theta)[:2], np.zeros(3), 1e-4,
                           theta_start=theta[:2], terminal='free')
    lb, ub, cl, cu = problem.bounds(chain5.effort_limit)
    step = cu[problem.row_joint_step][0, 3]
    assert step == 0.5     # 10 rad/s for 0.05 s
    theta[1:, 0] = np.linspace(0.0, lb[problem.idx_theta[2, 0]], knots - 1)   # 0.375 a step
    theta[1:, 1] = np.linspace(0.0, 0.5 * step * (knots - 2), knots - 1)
    theta[6:, 3] = step
    x = kinematics.forward_kinematics(chain5, theta)
    z = problem.pack(x, np.zeros((knots - 1, chain5.nu)), np.zeros((knots - 2, chain5.nj, 5)))
    c = problem.constraints(z)
    assert validation.active_limits(problem, z, c, lb, ub, cl, cu) == [
        'joint1 position', 'joint4 velocity']
    theta[6:, 3] = 0.5 * step
    z = problem.pack(kinematics.forward_kinematics(chain5, theta),
                     np.zeros((knots - 1, chain5.nu)), np.zeros((knots - 2, chain5.nj, 5)))
    assert validation.active_limits(problem, z, problem.constraints(z), lb, ub, cl, cu) == [
        'joint1 position']


def test_a_failed_solve_names_its_active_velocity_limits(arm):
    """
    README (Executable plans): a failed solve names the limits active where it stopped.

    The arm's default reach in 0.5 s at 2 % of its velocity limits cannot be
    done; after 30 iterations Ipopt stops with the joint-step rows at their
    bounds, and the message lists them by joint.
    """
    from mctraj_planner.core.solve import Planner
    from mctraj_planner.core.types import PlanRequest

    result = Planner().plan(PlanRequest(
        robot='arm', goal_position=mechanism.default_goal(arm), knots=21, duration=0.5,
        max_velocity_scaling=0.02, timeout=3600.0, options={'max_iter': 30}))
    assert result.code == ErrorCode.SOLVER_FAILED, result.message
    assert '; active limits: ' in result.message, result.message
    named = result.message.split('; active limits: ')[1].split(', ')
    kinds = {name.rsplit(' ', 1)[1] for name in named}
    joints = {name.rsplit(' ', 1)[0] for name in named}
    assert 'velocity' in kinds and kinds <= {'position', 'velocity'}, named
    assert joints <= set(arm.joint_names), named
