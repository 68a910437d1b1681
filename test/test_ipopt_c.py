# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The C-interface driver (core/ipopt_c) against cyipopt.Problem on the same Ipopt.

Hock and Schittkowski problem 71 (cyipopt's examples/hs071.py): both drivers
must give the same iterates bit for bit, and the driver must keep cyipopt's
callback semantics (evaluation errors, kept exceptions, a stop from
``intermediate``). Each solve takes a few milliseconds.
"""

import cyipopt
from mctraj_planner.core import ipopt_c
import numpy as np
import pytest

X0 = np.array([1.0, 5.0, 5.0, 1.0])
BOUNDS = {'lb': [1.0] * 4, 'ub': [5.0] * 4, 'cl': [25.0, 40.0], 'cu': [2.0e19, 40.0]}


class HS071:
    """min x0 x3 (x0 + x1 + x2) + x2, x0 x1 x2 x3 >= 25, |x|^2 = 40, 1 <= x <= 5."""

    def __init__(self):
        self.iterates = []
        self.objective_calls = 0
        self.fail_objective_call = None
        self.raise_in_jacobian = None
        self.stop_at = None

    def objective(self, x):
        self.objective_calls += 1
        if self.objective_calls == self.fail_objective_call:
            raise cyipopt.CyIpoptEvaluationError()
        return x[0] * x[3] * np.sum(x[0:3]) + x[2]

    def gradient(self, x):
        return np.array([x[0] * x[3] + x[3] * np.sum(x[0:3]), x[0] * x[3],
                         x[0] * x[3] + 1.0, x[0] * np.sum(x[0:3])])

    def constraints(self, x):
        return np.array([np.prod(x), np.dot(x, x)])

    def jacobianstructure(self):
        return np.repeat([0, 1], 4), np.tile(np.arange(4), 2)

    def jacobian(self, x):
        if self.raise_in_jacobian is not None:
            raise self.raise_in_jacobian
        return np.concatenate([np.prod(x) / x, 2 * x])

    def hessianstructure(self):
        return np.nonzero(np.tril(np.ones((4, 4))))

    def hessian(self, x, lagrange, obj_factor):
        h = obj_factor * np.array([[2 * x[3], 0, 0, 0], [x[3], 0, 0, 0],
                                   [x[3], 0, 0, 0],
                                   [2 * x[0] + x[1] + x[2], x[0], x[0], 0]])
        h += lagrange[0] * np.array([[0, 0, 0, 0], [x[2] * x[3], 0, 0, 0],
                                     [x[1] * x[3], x[0] * x[3], 0, 0],
                                     [x[1] * x[2], x[0] * x[2], x[0] * x[1], 0]])
        h += lagrange[1] * 2 * np.eye(4)
        return h[self.hessianstructure()]

    def intermediate(self, alg_mod, iter_count, obj_value, inf_pr, inf_du, mu, d_norm,
                     regularization_size, alpha_du, alpha_pr, ls_trials):
        self.iterates.append((iter_count, obj_value, inf_pr, inf_du, mu, d_norm,
                              regularization_size, alpha_du, alpha_pr, ls_trials))
        return self.stop_at is None or iter_count < self.stop_at


def _solve(driver, problem, **options):
    nlp = driver(n=4, m=2, problem_obj=problem, **BOUNDS)
    try:
        for name, value in {'print_level': 0, 'sb': 'yes', **options}.items():
            nlp.add_option(name, value)
        nlp.set_problem_scaling(2.0, [1.0, 2.0, 0.5, 1.0], None)
        return nlp.solve(X0)
    finally:
        nlp.close()


def test_same_solve_as_cyipopt_bit_for_bit():
    ours, theirs = HS071(), HS071()
    x, info = _solve(ipopt_c.IpoptProblem, ours, nlp_scaling_method='user-scaling')
    x_cy, info_cy = _solve(cyipopt.Problem, theirs, nlp_scaling_method='user-scaling')
    assert info['status'] == info_cy['status'] == 0
    assert ours.iterates == theirs.iterates and len(ours.iterates) > 3
    assert x.tobytes() == x_cy.tobytes()
    for key in ('g', 'mult_g', 'mult_x_L', 'mult_x_U'):
        assert info[key].tobytes() == info_cy[key].tobytes(), key
    assert info['obj_val'] == info_cy['obj_val']
    np.testing.assert_allclose(x, [1.0, 4.743, 3.82115, 1.379408], atol=1e-5)


def test_evaluation_error_shortens_the_step():
    # The objective fails at the first trial point; Ipopt backtracks, as under cyipopt.
    ours, theirs, plain = HS071(), HS071(), HS071()
    ours.fail_objective_call = theirs.fail_objective_call = 2
    x, info = _solve(ipopt_c.IpoptProblem, ours)
    x_cy, info_cy = _solve(cyipopt.Problem, theirs)
    _solve(ipopt_c.IpoptProblem, plain)
    assert info['status'] == info_cy['status'] == 0
    assert ours.iterates == theirs.iterates
    assert ours.iterates[1][-1] > plain.iterates[1][-1]  # more line-search trials
    assert x.tobytes() == x_cy.tobytes()


def test_an_exception_in_a_callback_is_raised_after_the_solve():
    problem = HS071()
    problem.raise_in_jacobian = KeyError('from the jacobian')
    with pytest.raises(KeyError, match='from the jacobian'):
        _solve(ipopt_c.IpoptProblem, problem)
    # The solve stopped at the next iteration, not at max_iter.
    assert len(problem.iterates) <= 1


def test_intermediate_false_stops_the_solve():
    problem = HS071()
    problem.stop_at = 2
    _, info = _solve(ipopt_c.IpoptProblem, problem)
    assert info['status'] == 5  # User_Requested_Stop
    assert [it[0] for it in problem.iterates] == [0, 1, 2]


def test_bad_sizes_and_options_are_refused():
    with pytest.raises(ValueError, match='bounds'):
        ipopt_c.IpoptProblem(n=4, m=2, problem_obj=HS071(), lb=[1.0] * 3, ub=[5.0] * 4,
                             cl=BOUNDS['cl'], cu=BOUNDS['cu'])
    nlp = ipopt_c.IpoptProblem(n=4, m=2, problem_obj=HS071(), **BOUNDS)
    try:
        with pytest.raises(TypeError):
            nlp.add_option('no_such_option', 1)
        with pytest.raises(ValueError, match='starting point'):
            nlp.solve(X0[:3])
    finally:
        nlp.close()
