# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
An independent dynamics check of whole plans (issue 13 item 2, issue 17 item 6).

:mod:`mctraj_planner.core.fidelity` compares the planned torques with those
pinocchio's RNEA (minimal coordinates, continuous time, none of the planner's
maximal-coordinate code) needs for the planned joint trajectory, at every
interior knot of the whole horizon; a passive joint's planned torque is 0.

Tolerance, from the discretisation: the DEL equations are a second-order
accurate variational integrator and the knot derivatives central
differences, so the gap is O(h^2). Measured here (arm reach under gravity,
free end): figure 0.157 at N = 26, 0.048 at N = 51 (h = 0.02 s), 0.012 at
N = 101, i.e. ratios 0.30 and 0.26 per halving of h (1/4 expected). The tests
ask the ratio to be below :data:`MAX_HALVING_RATIO` (second order, with room for
the pre-asymptotic part) and, at the default knots, the figure to be below
:data:`FIDELITY_TOL`, about twice the largest measured default-knot figure
(arm 0.048; acrobot 0.030 at rest, 0.035 free). A plan whose torques did not
produce its motion (an error in the dynamics or a plan whose torques were
tampered with) gives a figure of order 1.
"""

from mctraj_planner.core import baseline
from mctraj_planner.core import fidelity
from mctraj_planner.core import mechanism
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import PlanRequest
import numpy as np
from planner_doubles import SOLVE_TIMEOUT
import pytest

FIDELITY_TOL = 0.1
MAX_HALVING_RATIO = 0.4
TAMPER = 0.3   # relative error put on every planned torque


def test_rnea_at_rest_is_gravity_compensation(arm, rng):
    theta = rng.uniform(-1.0, 1.0, (4, arm.nj))
    tau = fidelity.rnea_torques(arm, theta, np.zeros_like(theta), np.zeros_like(theta))
    expected = np.array([baseline.static_torques(arm, t) for t in theta])
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-9)


def test_planned_knot_torques_average_neighbour_intervals(acrobot, rng):
    torques = rng.normal(size=(6, acrobot.nu))
    knot = fidelity.planned_knot_torques(acrobot, torques)
    assert knot.shape == (5, acrobot.nj)
    np.testing.assert_array_equal(knot[:, 0], 0.0)           # joint1 is passive
    np.testing.assert_allclose(knot[:, 1], 0.5 * (torques[:-1, 0] + torques[1:, 0]))


def test_consistent_torques_give_a_small_figure_and_tampered_ones_a_large_one(arm):
    """Torques from RNEA on a smooth path itself: the figure is the differencing error only."""
    h = 0.01
    rates = np.linspace(1.0, 2.0, arm.nj)

    def path(t):
        return (0.5 * np.sin(np.outer(t, rates)), 0.5 * rates * np.cos(np.outer(t, rates)),
                -0.5 * rates ** 2 * np.sin(np.outer(t, rates)))

    t = np.arange(101) * h
    theta, vel, _ = path(t)
    # Interval torques: the exact RNEA torque at each interval's midpoint.
    torques = fidelity.rnea_torques(arm, *path(t[:-1] + 0.5 * h))[:, arm.actuated]
    good = fidelity.plan_fidelity(arm, theta, h, torques, vel[0], 'free')
    bad = fidelity.plan_fidelity(arm, theta, h, torques * (1.0 + TAMPER), vel[0], 'free')
    print(f'smooth path: figure {good.figure:.2e}, tampered {bad.figure:.2e}')
    assert good.figure < 1e-3 < 0.1 < bad.figure


@pytest.fixture(scope='module')
def planner():
    return Planner()


def _plan(planner, robot, knots=0, terminal=''):
    model = planner.robot(robot)
    result = planner.plan(PlanRequest(robot=robot, goal_position=mechanism.default_goal(model),
                                      knots=knots, terminal=terminal, timeout=SOLVE_TIMEOUT,
                                      solve_id=f'fidelity-{robot}-{knots}-{terminal}'))
    assert result.success, f'{robot} N={knots}: {result.message}'
    return result


@pytest.mark.slow
@pytest.mark.parametrize('robot', ['acrobot', 'arm'])
def test_whole_plans_obey_continuous_dynamics(default_plan, robot):
    model, result = default_plan(robot)
    assert result.success, f'{robot}: {result.message}'
    fig = fidelity.plan_fidelity(model, result.joint_positions, result.times[1], result.torques,
                                 np.zeros(model.nj), result.terminal)
    print(f'{robot} ({result.terminal}, N={result.times.size}): figure {fig.figure:.4f}, RMS '
          f'gap {fig.rms_error:.3g} N m of {fig.rms_torque:.3g}; per joint {fig.max_error}')
    assert fig.figure == pytest.approx(result.stats.fidelity, rel=1e-12)
    assert fig.figure < FIDELITY_TOL
    assert fig.tau_rnea.shape == (result.times.size - 2, model.nj)


@pytest.mark.slow
def test_fidelity_falls_as_h_squared(planner):
    coarse = _plan(planner, 'arm', knots=51, terminal='free').stats.fidelity
    fine = _plan(planner, 'arm', knots=101, terminal='free').stats.fidelity
    print(f'arm free: fidelity {coarse:.4f} at N=51, {fine:.4f} at N=101, ratio '
          f'{fine / coarse:.3f}')
    assert fine / coarse < MAX_HALVING_RATIO
