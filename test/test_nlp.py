# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The NLP of problem (28) (issue 4 items 1-2): sizes, structures, derivatives, bounds.

No solves here. Derivatives are checked against dense central differences
(:mod:`mctraj_planner.core.numdiff`) at a random point with random multipliers
and every cost weight nonzero, on three robots at few knots: the acrobot, the
arm with an orientation goal, and ``test/data/chain5.urdf`` with default
settings. The Hessian of the Lagrangian is checked against central
differences of its gradient ``sigma grad f + J^T lambda`` (itself checked
against the objective and constraints), symmetrised, lower triangle.
"""

import pathlib

from mctraj_planner.core import constraints
from mctraj_planner.core import dynamics
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import nlp
from mctraj_planner.core import numdiff
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.core.joint_limits import INF
from mctraj_planner.core.solve import Planner
import numpy as np
import pytest

DATA = pathlib.Path(__file__).parent / 'data'
CHAIN5_EE_LINK = 'tool'
# Module-scoped cases draw from their own generator (the ``rng`` fixture is per test).
CASE_SEED = 12345
DERIV_KNOTS = 6
DERIV_H = 0.1
DERIV_TOL = 1e-6
# Every weight nonzero, all different, so that each cost term is exercised.
ALL_WEIGHTS = nlp.CostWeights(ee=1.3, velocity_linear=0.2, velocity_angular=0.3, control=0.1,
                              attitude=0.4)
# The random point: poses from random joint angles, then moved off the
# constraint manifold (so joint, unit-norm and DEL rows are not at zero).
ANGLE_RANGE = 1.0
POSE_NOISE = 0.05
MAX_STEP = 0.4
GOAL_TOL = 1e-4
CONSTR_VIOL_TOL = 1e-6

# The published NLP at the paper's knots (Tables I/II): acrobot 101*14 poses + 100*(1 + 10)
# torques and forces = 2514 variables, 99*12 DEL + 100*10 joint + 100*2 norm + 3 goal = 2391
# constraints; arm 51*42 + 50*(6 + 30) = 3942 variables, 3567 constraints.
PAPER_SIZES = {'acrobot': (2514, 2391), 'arm': (3942, 3567)}


@pytest.fixture(scope='module')
def chain5():
    """Return test/data/chain5.urdf with default settings, end effector on its tool link."""
    path = DATA / 'chain5.urdf'
    settings = robot_settings.default_settings(path)
    settings['ee_link'] = CHAIN5_EE_LINK
    return mechanism.MechanismModel.from_urdf(path, settings)


def paper_sizes(model, knots):
    """
    Variables and constraints of the published NLP, as the paper counts them.

    Poses at every knot, torques and 5 forces per joint at k = 1..N-1; DEL at
    the interior knots, joint and unit-norm rows at k = 2..N, a 3-row goal.
    """
    nb, nj, nu = model.nb, model.nj, model.nu
    n = knots * nb * 7 + (knots - 1) * (nu + 5 * nj)
    m = (knots - 2) * nb * 6 + (knots - 1) * nj * 5 + (knots - 1) * nb + 3
    return n, m


def our_sizes(model, knots, orientation_goal=False):
    """Variables and constraints as stated in the :mod:`nlp` module docstring."""
    nb, nj, nu = model.nb, model.nj, model.nu
    n = (knots - 2) * nb * 7 + (knots - 1) * nu + (knots - 2) * nj * 5 + (knots - 2) * nj
    m = ((knots - 2) * nb * 6 + (knots - 2) * nj * 5 + 2 * (knots - 2) * nb
         + (6 if orientation_goal else 3) + 2 * (knots - 2) * nj)
    return n, m


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def dense(rows, cols, values, shape):
    """Scatter triplets (unique indices) into a dense array."""
    out = np.zeros(shape)
    out[rows, cols] = values
    return out


def random_problem(model, orientation_goal, rng):
    """
    Build a small problem and a random point, multipliers and objective factor.

    Returns
    -------
    tuple
        ``(problem, z, lagrange, obj_factor)``.

    """
    problem = nlp.TrajectoryProblem(model, DERIV_KNOTS, DERIV_H, ALL_WEIGHTS, orientation_goal)
    theta = model.start_positions + rng.uniform(-ANGLE_RANGE, ANGLE_RANGE,
                                                (DERIV_KNOTS, model.nj))
    x = kinematics.forward_kinematics(model, theta)
    q_ref = unit(x[..., 3:] + 0.1 * rng.normal(size=x[..., 3:].shape))
    problem.set_parameters(
        x[:2], rng.normal(scale=0.5, size=3), GOAL_TOL,
        unit(rng.normal(size=4)) if orientation_goal else None, q_ref, max_step=MAX_STEP,
        constr_viol_tol=CONSTR_VIOL_TOL)
    x = x + POSE_NOISE * rng.normal(size=x.shape)
    u = rng.normal(size=(DERIV_KNOTS - 1, model.nu))
    lam = rng.normal(size=(DERIV_KNOTS - 2, model.nj, 5))
    return problem, problem.pack(x, u, lam), rng.normal(size=problem.m), rng.uniform(0.5, 2.0)


@pytest.fixture(scope='module', params=['acrobot', 'arm_orientation_goal', 'chain5'])
def case(request, acrobot, arm, chain5):
    """
    One small problem with its analytic and central-difference derivatives, computed once.

    The central-difference Hessian is that of the Lagrangian gradient built
    from the analytic gradient and Jacobian; both are checked on their own.
    """
    model, orientation_goal = {'acrobot': (acrobot, False), 'arm_orientation_goal': (arm, True),
                               'chain5': (chain5, False)}[request.param]
    rng = np.random.default_rng(CASE_SEED)
    problem, z, lagrange, obj_factor = random_problem(model, orientation_goal, rng)
    jrows, jcols = problem.jacobianstructure()
    hrows, hcols = problem.hessianstructure()

    def lagrangian_gradient(v):
        return obj_factor * problem.gradient(v) + np.bincount(
            jcols, weights=problem.jacobian(v) * lagrange[jrows], minlength=problem.n)

    hess_fd = numdiff.approx_jacobian(lagrangian_gradient, z)
    asym = float(np.max(np.abs(hess_fd - hess_fd.T)))
    data = {
        'name': request.param, 'problem': problem, 'z': z,
        'grad': problem.gradient(z), 'grad_fd': numdiff.approx_jacobian(problem.objective, z)[0],
        'jac': dense(jrows, jcols, problem.jacobian(z), (problem.m, problem.n)),
        'jac_fd': numdiff.approx_jacobian(problem.constraints, z),
        'hess': dense(hrows, hcols, problem.hessian(z, lagrange, obj_factor),
                      (problem.n, problem.n)),
        'hess_fd': np.tril(0.5 * (hess_fd + hess_fd.T)), 'hess_fd_asymmetry': asym,
    }
    print(f'{request.param}: N={DERIV_KNOTS}, n={problem.n}, m={problem.m}, '
          f'nnz(jac)={problem.jac.nnz} (FD nonzeros {np.count_nonzero(data["jac_fd"])}), '
          f'nnz(hess)={problem.hess.nnz} (FD nonzeros {np.count_nonzero(data["hess_fd"])}), '
          f'FD Hessian asymmetry {asym:.1e}')
    return data


# --------------------------------------------------------------------------- sizes


@pytest.mark.parametrize('robot', ['acrobot', 'arm'])
def test_problem_sizes_at_default_knots(robot, acrobot, arm):
    """
    Sizes of the paper's problems at their default knots, against the documented formula.

    Against the paper: knots 0 and 1 are the start
    state, so their poses (2 nb 7) are parameters, not variables; the forces of
    the last interval (5 nj), which nothing used, are gone; the joint and
    unit-norm rows of the fixed knot 1 (5 nj + nb), constant there, are gone;
    and there is one attitude-step row per body and interior knot,
    (N - 2) nb, which the paper does not have; nor has it the joint angles of
    the free knots, (N - 2) nj variables with one angle row and one step row
    each (issue 17).
    """
    model = {'acrobot': acrobot, 'arm': arm}[robot]
    knots = int(model.settings['knots'])
    h = float(model.settings['duration']) / (knots - 1)
    problem, _ = Planner().problem(model, knots, h, False)
    n_paper, m_paper = paper_sizes(model, knots)
    assert (n_paper, m_paper) == PAPER_SIZES[robot], (
        f'{robot}: the published formulation counts {n_paper} variables, {m_paper} '
        f'constraints; the paper says {PAPER_SIZES[robot]}')
    n_doc, m_doc = our_sizes(model, knots)
    nb, nj = model.nb, model.nj
    print(f'{robot}: N={knots}, n={problem.n} (paper {n_paper}), m={problem.m} '
          f'(paper {m_paper}), nnz(jac)={problem.jac.nnz} '
          f'(density {problem.jac.nnz / (problem.n * problem.m):.2%}), '
          f'nnz(hess)={problem.hess.nnz}')
    assert problem.n == n_doc, f'{robot}: n = {problem.n}, docstring formula {n_doc}'
    assert problem.m == m_doc, f'{robot}: m = {problem.m}, docstring formula {m_doc}'
    assert problem.n == n_paper - 2 * nb * 7 - 5 * nj + (knots - 2) * nj, (
        f'{robot}: n = {problem.n}, paper {n_paper} less 2 start knots and the last forces, '
        'plus the joint angles')
    assert problem.m == m_paper - 5 * nj - nb + (knots - 2) * nb + 2 * (knots - 2) * nj, (
        f"{robot}: m = {problem.m}, paper {m_paper} less the fixed knot's joint and norm rows "
        'plus the step rows and the joint-angle rows')
    assert problem.jac.nnz == problem.jac.rows.size and problem.hess.nnz == problem.hess.rows.size


def test_orientation_goal_adds_three_rows(arm):
    plain = nlp.TrajectoryProblem(arm, DERIV_KNOTS, DERIV_H, ALL_WEIGHTS, False)
    oriented = nlp.TrajectoryProblem(arm, DERIV_KNOTS, DERIV_H, ALL_WEIGHTS, True)
    assert (oriented.n, oriented.m) == (plain.n, plain.m + 3) == (
        our_sizes(arm, DERIV_KNOTS)[0], our_sizes(arm, DERIV_KNOTS, True)[1]), (
        f'sizes without/with orientation goal: {(plain.n, plain.m)} / '
        f'{(oriented.n, oriented.m)}')


def test_knots_below_three_are_refused(acrobot):
    with pytest.raises(ValueError, match='knots'):
        nlp.TrajectoryProblem(acrobot, 2, DERIV_H, ALL_WEIGHTS)


# --------------------------------------------------------------------------- structures


def test_nothing_is_inert(case):
    """Every variable enters some constraint and every row depends on some variable (note 14)."""
    jac_fd = case['jac_fd']
    empty_cols = np.flatnonzero(~np.any(jac_fd != 0.0, axis=0))
    empty_rows = np.flatnonzero(~np.any(jac_fd != 0.0, axis=1))
    assert empty_cols.size == 0, f'{case["name"]}: variables {empty_cols} enter no constraint'
    assert empty_rows.size == 0, f'{case["name"]}: rows {empty_rows} depend on no variable'


def _check_triplets(name, rows, cols, shape):
    assert rows.shape == cols.shape and rows.ndim == 1, (
        f'{name}: shapes {rows.shape}, {cols.shape}')
    assert np.issubdtype(rows.dtype, np.integer) and np.issubdtype(cols.dtype, np.integer)
    assert rows.min() >= 0 and rows.max() < shape[0], (
        f'{name}: rows span [{rows.min()}, {rows.max()}], shape {shape}')
    assert cols.min() >= 0 and cols.max() < shape[1], (
        f'{name}: cols span [{cols.min()}, {cols.max()}], shape {shape}')
    keys = rows.astype(np.int64) * shape[1] + cols
    assert np.unique(keys).size == keys.size, (
        f'{name}: {keys.size - np.unique(keys).size} repeated entries')


def test_jacobian_structure_covers_every_nonzero(case):
    problem = case['problem']
    rows, cols = problem.jacobianstructure()
    _check_triplets(f'{case["name"]} Jacobian', rows, cols, (problem.m, problem.n))
    pattern = dense(rows, cols, True, (problem.m, problem.n)).astype(bool)
    missing = np.argwhere((case['jac_fd'] != 0.0) & ~pattern)
    assert missing.size == 0, (
        f'{case["name"]}: {len(missing)} FD nonzeros outside the structure, first (row, col) '
        f'{missing[:5].tolist()}')
    print(f'{case["name"]}: Jacobian structure {rows.size} entries, '
          f'{rows.size - np.count_nonzero(case["jac_fd"])} of them zero at this point '
          '(robot-specific zeros of the generic block patterns)')


def test_hessian_structure_is_lower_and_covers_every_nonzero(case):
    problem = case['problem']
    rows, cols = problem.hessianstructure()
    _check_triplets(f'{case["name"]} Hessian', rows, cols, (problem.n, problem.n))
    upper = np.count_nonzero(rows < cols)
    assert upper == 0, f'{case["name"]}: {upper} Hessian entries above the diagonal'
    pattern = dense(rows, cols, True, (problem.n, problem.n)).astype(bool)
    missing = np.argwhere((case['hess_fd'] != 0.0) & ~pattern)
    assert missing.size == 0, (
        f'{case["name"]}: {len(missing)} FD Hessian nonzeros outside the structure, first '
        f'(row, col) {missing[:5].tolist()}')


# --------------------------------------------------------------------------- values


def test_gradient_matches_central_differences(case):
    error = numdiff.assert_derivative(f'{case["name"]} gradient', case['grad'],
                                      case['grad_fd'], DERIV_TOL)
    print(f'{case["name"]}: gradient error {error:.2e}')


def test_jacobian_matches_central_differences(case):
    error = numdiff.assert_derivative(f'{case["name"]} Jacobian', case['jac'], case['jac_fd'],
                                      DERIV_TOL)
    print(f'{case["name"]}: Jacobian error {error:.2e}')


def test_hessian_matches_central_differences(case):
    assert case['hess_fd_asymmetry'] <= DERIV_TOL, (
        f'{case["name"]}: FD Hessian asymmetry {case["hess_fd_asymmetry"]:.2e}')
    error = numdiff.assert_derivative(f'{case["name"]} Hessian of the Lagrangian', case['hess'],
                                      case['hess_fd'], DERIV_TOL)
    print(f'{case["name"]}: Hessian error {error:.2e}')


def test_callbacks_return_flat_arrays_of_the_structure_size(case):
    problem, z = case['problem'], case['z']
    lagrange = np.ones(problem.m)
    assert problem.constraints(z).shape == (problem.m,)
    assert problem.gradient(z).shape == (problem.n,)
    assert problem.jacobian(z).shape == (problem.jac.nnz,)
    assert problem.hessian(z, lagrange, 1.0).shape == (problem.hess.nnz,)
    assert isinstance(problem.objective(z), float)


def test_callbacks_at_one_point_give_the_same_bits_in_any_order(case):
    # The blocks keep what their value, Jacobian and Hessian share in the point's state:
    # a callback must not depend on which one ran first (nor an array be changed in place).
    problem, z = case['problem'], case['z']
    lagrange = np.random.default_rng(CASE_SEED + 1).normal(size=problem.m)
    calls = {'constraints': lambda: problem.constraints(z),
             'jacobian': lambda: problem.jacobian(z),
             'hessian': lambda: problem.hessian(z, lagrange, 0.7)}
    fresh = {}
    for name, call in calls.items():
        problem._cache_key = None
        fresh[name] = call().tobytes()
    for order in (('constraints', 'jacobian', 'hessian'), ('hessian', 'jacobian', 'constraints')):
        problem._cache_key = None
        for name in order:
            assert calls[name]().tobytes() == fresh[name], f'{name} after {order}'
    # ... and the shared terms are those the dynamics functions compute by themselves.
    st = problem._state(z)
    del_rows = [block for block in problem.blocks if block.name == 'del'][0]
    alone = dynamics.del_residual(problem.model, st['x'], st['u'], st['lam'], problem.h)
    assert del_rows.value(problem, st).tobytes() == alone.tobytes()


# --------------------------------------------------------------------------- packing, bounds


def test_pack_unpack_round_trip(arm, rng):
    problem, z, _, _ = random_problem(arm, False, rng)
    x, u, lam = problem.unpack(z)
    assert x.shape == (DERIV_KNOTS, arm.nb, 7) and u.shape == (DERIV_KNOTS - 1, arm.nu)
    assert lam.shape == (DERIV_KNOTS - 2, arm.nj, 5)
    np.testing.assert_array_equal(x[:2], problem.x_start, 'unpack: start knots are parameters')
    np.testing.assert_array_equal(problem.pack(x, u, lam), z, 'pack(unpack(z)) != z')
    x2 = rng.normal(size=x.shape)
    back = problem.unpack(problem.pack(x2, u, lam))
    np.testing.assert_array_equal(back[0][2:], x2[2:], 'unpack(pack(x)) lost free poses')
    np.testing.assert_array_equal(back[0][:2], problem.x_start, 'pack kept the start knots')
    np.testing.assert_array_equal(back[1], u)
    np.testing.assert_array_equal(back[2], lam)


def test_bounds(arm, rng):
    problem, _, _, _ = random_problem(arm, True, rng)
    lb, ub, cl, cu = problem.bounds(arm.effort_limit)
    assert lb.shape == ub.shape == (problem.n,) and cl.shape == cu.shape == (problem.m,)
    limits = np.broadcast_to(arm.effort_limit, problem.idx_u.shape)
    assert np.all(np.isfinite(arm.effort_limit)), f'arm effort limits {arm.effort_limit}'
    np.testing.assert_array_equal(lb[problem.idx_u], -limits, 'torque lower bounds')
    np.testing.assert_array_equal(ub[problem.idx_u], limits, 'torque upper bounds')
    angles = problem.idx_theta[2:]
    np.testing.assert_array_equal(lb[angles], np.broadcast_to(arm.lower, angles.shape),
                                  'joint-angle lower bounds: URDF position limits')
    np.testing.assert_array_equal(ub[angles], np.broadcast_to(arm.upper, angles.shape),
                                  'joint-angle upper bounds: URDF position limits')
    free = np.ones(problem.n, dtype=bool)
    free[problem.idx_u] = False
    free[angles] = False
    assert np.all(lb[free] == -INF) and np.all(ub[free] == INF), (
        'poses and joint forces must be unbounded')
    box = GOAL_TOL / np.sqrt(3.0) - CONSTR_VIOL_TOL
    np.testing.assert_allclose(cu[problem.row_goal], box, rtol=1e-15, err_msg='goal box')
    np.testing.assert_allclose(cl[problem.row_goal], -box, rtol=1e-15, err_msg='goal box')
    corner = np.sqrt(3.0) * (box + CONSTR_VIOL_TOL)
    assert corner <= GOAL_TOL * (1 + 1e-12), (
        f"a box corner at Ipopt's allowed violation is {corner:.6e} m from the goal, "
        f'tolerance {GOAL_TOL:.1e}')
    assert np.all(cl[problem.row_step] == 0.0) and np.all(cu[problem.row_step] == INF)
    equality = np.concatenate([problem.row_del.ravel(), problem.row_joint.ravel(),
                               problem.row_norm.ravel()])
    assert np.all(cl[equality] == 0.0) and np.all(cu[equality] == 0.0)
    assert np.all(cl[problem.row_angle] == 0.0) and np.all(cu[problem.row_angle] == 0.0)
    step = np.minimum(arm.velocity_limit * DERIV_H, np.pi / 2)
    assert problem.terminal == 'rest'
    np.testing.assert_array_equal(cu[problem.row_joint_step[:-1]],
                                  np.broadcast_to(step, (DERIV_KNOTS - 3, arm.nj)))
    np.testing.assert_array_equal(cl[problem.row_joint_step[:-1]],
                                  -cu[problem.row_joint_step[:-1]])
    assert np.all(cl[problem.row_joint_step[-1]] == 0) and np.all(
        cu[problem.row_joint_step[-1]] == 0), 'at rest the last interval does not move'
    rows = np.concatenate([equality, problem.row_step.ravel(), problem.row_goal,
                           problem.row_angle.ravel(), problem.row_joint_step.ravel()])
    assert np.array_equal(np.sort(rows), np.arange(problem.m)), 'row maps do not tile 0..m-1'


def test_unlimited_effort_is_unbounded(acrobot, rng):
    problem, _, _, _ = random_problem(acrobot, False, rng)
    lb, ub, _, _ = problem.bounds(np.full(acrobot.nu, np.inf))
    assert np.all(lb[problem.idx_u] == -INF) and np.all(ub[problem.idx_u] == INF)


@pytest.mark.parametrize('fraction, sign', [(0.9, 1.0), (1.1, -1.0)])
def test_step_rows_bound_each_turn(acrobot, fraction, sign):
    """A turn below max_step between two knots gives a positive step row, one above a negative."""
    knots = DERIV_KNOTS
    problem = nlp.TrajectoryProblem(acrobot, knots, DERIV_H, ALL_WEIGHTS)
    theta = np.tile(acrobot.start_positions, (knots, 1))
    x = kinematics.forward_kinematics(acrobot, theta)
    problem.set_parameters(x[:2], np.zeros(3), GOAL_TOL, max_step=MAX_STEP)
    # Joint 1 turns both links by fraction * max_step between knots 1 and 2 (interval 0).
    theta[2:, 0] += fraction * MAX_STEP
    x = kinematics.forward_kinematics(acrobot, theta)
    z = problem.pack(x, np.zeros((knots - 1, acrobot.nu)), np.zeros((knots - 2, acrobot.nj, 5)))
    c = problem.constraints(z)
    first = c[problem.row_step[0]]
    rest = c[problem.row_step[1:]]
    assert np.all(sign * first > 0.0), (
        f'turn {fraction} max_step: step rows {first}, expected sign {sign:+.0f}')
    bound = np.tan(0.5 * MAX_STEP) ** 2
    np.testing.assert_allclose(rest, bound, rtol=1e-12,
                               err_msg='no turn: step rows at tan^2(max_step / 2)')
    exact = np.tan(0.5 * fraction * MAX_STEP) ** 2
    # [s; v] = q_k* q_k+1 of a turn by a: s = cos(a/2), |v| = sin(a/2).
    expected = np.cos(0.5 * fraction * MAX_STEP) ** 2 * (bound - exact)
    np.testing.assert_allclose(first, expected, rtol=1e-9, err_msg='step row value')


# --------------------------------------------------------------------------- structure once


def test_structure_is_built_once_and_cached(acrobot, rng):
    planner = Planner()
    first, key = planner.problem(acrobot, DERIV_KNOTS, DERIV_H, False)
    again, key_again = planner.problem(acrobot, DERIV_KNOTS, DERIV_H, False)
    assert again is first and key_again == key, 'Planner.problem rebuilt a cached shape'
    other, other_key = planner.problem(acrobot, DERIV_KNOTS + 1, DERIV_H, False)
    assert other is not first and other_key != key, 'a different shape shares a structure'
    rows, cols = first.jacobianstructure()
    hrows, hcols = first.hessianstructure()
    theta = acrobot.start_positions + rng.uniform(-1, 1, (DERIV_KNOTS, acrobot.nj))
    x = kinematics.forward_kinematics(acrobot, theta)
    first.set_parameters(x[:2], np.zeros(3), GOAL_TOL)
    z = first.pack(x, np.ones((DERIV_KNOTS - 1, acrobot.nu)),
                   np.ones((DERIV_KNOTS - 2, acrobot.nj, 5)))
    first.jacobian(z)
    first.hessian(z, np.ones(first.m), 1.0)
    r2, c2 = first.jacobianstructure()
    h2, hc2 = first.hessianstructure()
    assert r2 is rows and c2 is cols, 'jacobianstructure() built new arrays'
    assert h2 is hrows and hc2 is hcols, 'hessianstructure() built new arrays'


# --------------------------------------------------------------------------- blocks


@pytest.mark.parametrize('orientation_goal', [False, True])
def test_blocks_number_the_rows_in_registration_order(arm, rng, orientation_goal):
    """The registered blocks tile the rows in order, and each fills the pieces it declares."""
    problem = nlp.TrajectoryProblem(arm, DERIV_KNOTS, DERIV_H, ALL_WEIGHTS, orientation_goal)
    names = [block.name for block in problem.blocks]
    expected = [cls.name for cls in constraints.CONSTRAINTS if cls.enabled(problem)]
    assert names == expected and len(set(names)) == len(names), names
    assert ('goal_rot' in names) == orientation_goal, names
    rows = np.concatenate([block.rows.ravel() for block in problem.blocks])
    np.testing.assert_array_equal(rows, np.arange(problem.m), 'blocks must tile the rows')
    theta = arm.start_positions + rng.uniform(-1, 1, (DERIV_KNOTS, arm.nj))
    x = kinematics.forward_kinematics(arm, theta)
    goal_q = x[-1, arm.ee_body, 3:] if orientation_goal else None
    problem.set_parameters(x[:2], np.zeros(3), GOAL_TOL, goal_q)
    z = problem.pack(x, rng.normal(size=(DERIV_KNOTS - 1, arm.nu)),
                     rng.normal(size=(DERIV_KNOTS - 2, arm.nj, 5)))
    st = problem._state(z)
    for block in problem.blocks:
        assert np.shape(block.value(problem, st)) == block.rows.shape, block.name
        assert len(block.jacobian(problem, st)) == len(block.jacobian_structure(problem)), (
            f'{block.name}: Jacobian values and pieces differ in number')
        assert len(block.hessian(problem, st, np.ones(block.rows.shape))) == len(
            block.hessian_structure(problem)), f'{block.name}: Hessian values and pieces differ'
    for term in problem.terms:
        assert len(term.hessian(problem, st, 1.0, 1.0)) == len(
            term.hessian_structure(problem)), f'{term.name}: Hessian values and pieces differ'
        assert hasattr(ALL_WEIGHTS, term.weight), f'{term.name}: no weight {term.weight!r}'
