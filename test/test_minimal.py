# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The minimal-coordinate transcription (issue 11 item 1): sizes, derivatives, cost, integrator.

Derivatives are checked against dense central differences
(:mod:`mctraj_planner.core.numdiff`) at a random point with every cost weight
nonzero, on the acrobot, the arm with an orientation goal and
``test/data/chain5.urdf`` (rpy joint origins, off-diagonal inertias, merged
fixed links). Joint angles are a flat space, so plain central differences are
the manifold ones here. The objective is checked to be the maximal problem's on
the same trajectory, and the integrator to converge at second order to
pinocchio's RK4 solution (:mod:`.baseline`).
"""

import pathlib

from mctraj_planner.core import baseline
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import minimal
from mctraj_planner.core import nlp
from mctraj_planner.core import numdiff
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np
from planner_doubles import SOLVE_TIMEOUT
import pytest

DATA = pathlib.Path(__file__).parent / 'data'
CASE_SEED = 2468
KNOTS = 6
H = 0.1
DERIV_TOL = 1e-6
ALL_WEIGHTS = nlp.CostWeights(ee=1.3, velocity_linear=0.2, velocity_angular=0.3, control=0.1,
                              attitude=0.4)
GOAL_TOL = 1e-4
MAX_STEP = 0.4
COST_RTOL = 1e-12
SIM_ORDER_MIN = 1.8
# Solves that must succeed get the longest limit, so that a loaded machine cannot fail them.


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@pytest.fixture(scope='module')
def chain5():
    """Return test/data/chain5.urdf with default settings, end effector on its tool link."""
    path = DATA / 'chain5.urdf'
    settings = robot_settings.default_settings(path)
    settings['ee_link'] = 'tool'
    return mechanism.MechanismModel.from_urdf(path, settings)


def random_problem(model, orientation_goal, rng, weights=ALL_WEIGHTS):
    """Build a small minimal problem at a random start with random parameters and point."""
    problem = minimal.MinimalProblem(model, KNOTS, H, weights, orientation_goal)
    theta = model.start_positions + rng.uniform(-1.0, 1.0, (KNOTS, model.nj))
    x = kinematics.forward_kinematics(model, theta)
    q_ref = unit(x[..., 3:] + 0.1 * rng.normal(size=x[..., 3:].shape))
    problem.set_parameters(x[:2], rng.normal(scale=0.5, size=3), GOAL_TOL,
                           unit(rng.normal(size=4)) if orientation_goal else None, q_ref,
                           max_step=MAX_STEP)
    omega = rng.normal(size=theta.shape)
    u = rng.normal(size=(KNOTS - 1, model.nu))
    return problem, problem.pack_states(theta, omega, u), theta, u


@pytest.fixture(scope='module', params=['acrobot', 'arm_orientation_goal', 'chain5'])
def case(request, acrobot, arm, chain5):
    """One small problem with analytic and central-difference derivatives, computed once."""
    model, orientation_goal = {'acrobot': (acrobot, False), 'arm_orientation_goal': (arm, True),
                               'chain5': (chain5, False)}[request.param]
    problem, z, _, _ = random_problem(model, orientation_goal, np.random.default_rng(CASE_SEED))
    rows, cols = problem.jacobianstructure()
    jac = np.zeros((problem.m, problem.n))
    jac[rows, cols] = problem.jacobian(z)
    return {'name': request.param, 'problem': problem, 'z': z, 'rows': rows, 'cols': cols,
            'jac': jac, 'jac_fd': numdiff.approx_jacobian(problem.constraints, z),
            'grad': problem.gradient(z),
            'grad_fd': numdiff.approx_jacobian(problem.objective, z).ravel()}


def test_sizes(acrobot, arm):
    """Variables ``(N-1)(2 nj + nu)``; rows ``(N-1) 3 nj`` plus 3 (6 with an attitude goal)."""
    for model in (acrobot, arm):
        n = int(model.settings['knots'])
        for oriented in (False, True):
            problem = minimal.MinimalProblem(model, n, 0.02, ALL_WEIGHTS, oriented)
            expected = ((n - 1) * (2 * model.nj + model.nu),
                        (n - 1) * 3 * model.nj + (6 if oriented else 3))
            assert (problem.n, problem.m) == expected, (
                f'{model.name}: (n, m) = {(problem.n, problem.m)}, expected {expected}')
    # The paper's acrobot (Table I, min coords): 504 variables with the start
    # state kept as fixed variables, 403 rows without our joint-step rows.
    problem = minimal.MinimalProblem(acrobot, 101, 0.02, ALL_WEIGHTS)
    assert problem.n + 4 == 504 and problem.m - problem.row_joint_step.size == 403, (
        f'acrobot: n = {problem.n} (+4 start), m = {problem.m} '
        f'(- {problem.row_joint_step.size} step rows)')


def test_jacobian_structure(case):
    """Indices unique and in bounds; every central-difference nonzero is declared."""
    problem, rows, cols = case['problem'], case['rows'], case['cols']
    assert rows.size == problem.jac.nnz, f'{case["name"]}: {rows.size} != nnz {problem.jac.nnz}'
    assert rows.min() >= 0 and rows.max() < problem.m and cols.min() >= 0 and (
        cols.max() < problem.n), f'{case["name"]}: indices out of bounds'
    keys = rows.astype(np.int64) * problem.n + cols
    assert np.unique(keys).size == keys.size, f'{case["name"]}: repeated (row, col) pairs'
    declared = np.zeros((problem.m, problem.n), dtype=bool)
    declared[rows, cols] = True
    outside = np.abs(case['jac_fd'][~declared])
    assert outside.size == 0 or outside.max() < 1e-7, (
        f'{case["name"]}: central differences find nonzeros outside the structure '
        f'(largest {outside.max():.2e})')


def test_jacobian_against_central_differences(case):
    numdiff.assert_derivative(f'{case["name"]} constraint Jacobian', case['jac'], case['jac_fd'],
                              DERIV_TOL)


def test_gradient_against_central_differences(case):
    numdiff.assert_derivative(f'{case["name"]} objective gradient', case['grad'],
                              case['grad_fd'], DERIV_TOL)


def test_pose_jacobians_against_central_differences(chain5, rng):
    theta = rng.uniform(-1.0, 1.0, (1, chain5.nj))
    _, dr, dq, _, _ = kinematics.pose_jacobians(chain5, theta)
    numeric = numdiff.approx_jacobian(
        lambda t: kinematics.forward_kinematics(chain5, t[None])[0].ravel(), theta[0])
    numeric = numeric.reshape(chain5.nb, 7, chain5.nj)
    numdiff.assert_derivative('d r / d theta', dr[0], numeric[:, :3], DERIV_TOL)
    numdiff.assert_derivative('d q / d theta', dq[0], numeric[:, 3:], DERIV_TOL)


@pytest.mark.parametrize('robot', ['acrobot', 'arm'])
def test_objective_is_the_maximal_problems(robot, acrobot, arm, rng):
    """On the same trajectory both formulations' objectives agree (same cost, notes 16-17)."""
    model = {'acrobot': acrobot, 'arm': arm}[robot]
    mini, z, theta, u = random_problem(model, False, rng)
    maxi = nlp.TrajectoryProblem(model, KNOTS, H, ALL_WEIGHTS)
    x = kinematics.forward_kinematics(model, theta)
    maxi.set_parameters(x[:2], mini.goal_position, GOAL_TOL, None, mini.q_ref, MAX_STEP)
    expected = maxi.objective(maxi.pack(x, u, np.zeros((KNOTS - 2, model.nj, 5))))
    got = mini.objective(z)
    assert abs(got - expected) <= COST_RTOL * abs(expected), (
        f'{robot}: minimal objective {got!r}, maximal {expected!r}')


def test_simulation_satisfies_the_dynamics_rows(arm, rng):
    """The integrator's trajectory zeroes the NLP's dynamics rows (same discretisation)."""
    problem, _, theta, _ = random_problem(arm, False, rng)
    u = rng.normal(scale=2.0, size=(KNOTS - 1, arm.nu))
    x, _ = problem.simulate(arm, None, None, u, H)
    angles = kinematics.joint_angles(arm, x, reference=problem.theta0)
    assert np.allclose(angles[0], problem.theta0, atol=1e-12), 'simulation must start at theta0'
    omega = np.empty_like(angles)
    omega[0] = problem.omega0
    for k in range(KNOTS - 1):
        omega[k + 1] = 2.0 * (angles[k + 1] - angles[k]) / H - omega[k]
    c = problem.constraints(problem.pack_states(angles, omega, u))
    residual = float(np.max(np.abs(c[problem.row_dyn])))
    assert residual < 1e-9, f'dynamics rows at the simulated trajectory: {residual:.2e}'


def test_integrator_converges_at_second_order(acrobot):
    """Implicit midpoint against pinocchio RK4 at a fine step: error ratio about 4 per halving."""
    theta0, omega0, torque, duration = np.array([-2.5, 0.4]), np.array([0.5, -1.0]), 1.5, 0.4
    _, ref, _ = baseline.simulate_minimal(acrobot, theta0, omega0, [torque], duration, 1e-4)
    errors = []
    for h in (0.02, 0.01, 0.005):
        knots = int(round(duration / h)) + 1
        problem = minimal.MinimalProblem(acrobot, knots, h, ALL_WEIGHTS)
        x_start = kinematics.forward_kinematics(acrobot, np.stack([theta0, theta0 + h * omega0]))
        problem.set_parameters(x_start, np.zeros(3), GOAL_TOL)
        problem.omega0 = omega0
        x, _ = problem.simulate(acrobot, None, None, np.full((knots - 1, 1), torque), h)
        angles = kinematics.joint_angles(acrobot, x, reference=theta0)
        errors.append(float(np.max(np.abs(angles[-1] - ref[-1]))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > SIM_ORDER_MIN), f'errors {errors}, observed orders {orders}'


def test_bad_coordinates_and_hessian_are_refused(acrobot):
    planner = Planner([acrobot])
    goal = mechanism.default_goal(acrobot)
    with pytest.raises(MctrajError) as err:
        planner.validate(PlanRequest(robot='acrobot', goal_position=goal, coordinates='polar'))
    assert err.value.code == ErrorCode.INVALID_REQUEST and 'coordinates' in err.value.message
    with pytest.raises(MctrajError) as err:
        planner.validate(PlanRequest(robot='acrobot', goal_position=goal, coordinates='minimal',
                                     hessian='exact'))
    assert err.value.code == ErrorCode.INVALID_REQUEST and 'lbfgs' in err.value.message


@pytest.mark.slow
def test_arm_minimal_plan_succeeds(arm):
    """The arm reach in minimal coordinates through the same Planner.plan (limited memory)."""
    planner = Planner([arm])
    result = planner.plan(PlanRequest(robot='arm', goal_position=mechanism.default_goal(arm),
                                      coordinates='minimal', hessian='lbfgs',
                                      timeout=SOLVE_TIMEOUT))
    assert result.success, result.message
    assert result.stats.n_variables == 50 * 18 and result.stats.nnz_hess == 0
    assert result.stats.ee_error <= float(arm.settings['goal_tolerance'])
