# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Warm starts from the closest previous solve (core/warm.py) and the worker that uses them.

The choice is tested on stand-in results; one test runs a real worker on the
arm: a goal 2 cm from the one it solved before starts from that solve and
takes fewer iterations, exactly as many as the core's warm start from it.
"""

import dataclasses
import threading
import types

from mctraj_planner.core import ipopt_options
from mctraj_planner.core import mechanism
from mctraj_planner.core import suite
from mctraj_planner.core import warm
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import JointStart, PlanRequest
import numpy as np
import pytest


def _request(goal, **fields):
    fields.setdefault('robot', 'arm')
    return PlanRequest(goal_position=np.asarray(goal, dtype=float), **fields)


def _result(name, success=True):
    return types.SimpleNamespace(solve_id=name, success=success, solution={'z': np.zeros(3)})


def test_the_closest_goal_of_the_same_problem_is_chosen():
    starts = warm.WarmStarts(radius=0.1)
    starts.remember(_request([0.5, 0.0, 0.5], timeout=5.0), _result('far'))
    starts.remember(_request([0.52, 0.0, 0.5]), _result('near'))
    starts.remember(_request([0.51, 0.0, 0.5], knots=31), _result('other knots'))
    starts.remember(_request([0.505, 0.0, 0.5]), _result('failed', success=False))
    request = _request([0.51, 0.0, 0.5], solve_id='new', timeout=9.0)
    assert starts.choose(request).solve_id == 'near'
    completed = starts.complete(request)
    assert completed.warm_start.solve_id == 'near' and completed.solve_id == 'new'
    assert request.warm_start is None


def test_no_warm_start_beyond_the_radius_or_for_another_problem():
    starts = warm.WarmStarts(radius=0.1)
    starts.remember(_request([0.5, 0.0, 0.5]), _result('a'))
    assert starts.choose(_request([0.5, 0.0, 0.65])) is None
    start = JointStart(names=('joint1',), positions=np.array([0.1]))
    for fields in ({'terminal': 'free'}, {'options': {'tol': 1e-7}}, {'gravity': 0.0},
                   {'start': start}, {'goal_orientation': np.array([1.0, 0.0, 0.0, 0.0])},
                   {'hessian': 'lbfgs'}, {'robot': 'acrobot'}):
        assert starts.choose(_request([0.51, 0.0, 0.5], **fields)) is None, fields


def test_a_named_guess_an_own_warm_start_or_the_same_goal_solve_cold():
    starts = warm.WarmStarts(radius=0.1)
    starts.remember(_request([0.5, 0.0, 0.5]), _result('a'))
    starts.remember(_request([0.52, 0.0, 0.5]), _result('b'))
    assert starts.choose(_request([0.5, 0.0, 0.5])) is None
    assert starts.choose(_request([0.51, 0.0, 0.5], initial_guess='interpolation')) is None
    assert starts.choose(_request([0.51, 0.0, 0.5], warm_start=_result('own'))) is None
    assert warm.WarmStarts(radius=0.0).choose(_request([0.51, 0.0, 0.5])) is None


def test_only_successful_results_with_a_solution_are_kept():
    starts = warm.WarmStarts(radius=0.1)
    for result in ('done', ('done', 'x'), None, types.SimpleNamespace(success=True),
                   types.SimpleNamespace(success=True, solution=None)):
        starts.remember(_request([0.5, 0.0, 0.5]), result)
    assert starts.choose(_request([0.51, 0.0, 0.5])) is None


def test_the_history_is_bounded():
    starts = warm.WarmStarts(radius=1.0, size=2)
    for i in range(3):
        starts.remember(_request([0.5 + 0.01 * i, 0.0, 0.5]), _result(str(i)))
    assert starts.choose(_request([0.499, 0.0, 0.5])).solve_id == '1'


def test_nudged_goals_step_from_each_other():
    goals = warm.nudged_goals(np.zeros(3), count=4, step=0.02, seed=1)
    steps = np.linalg.norm(np.diff(np.vstack([np.zeros(3), goals]), axis=0), axis=1)
    np.testing.assert_allclose(steps, 0.02)
    np.testing.assert_array_equal(goals, warm.nudged_goals(np.zeros(3), 4, 0.02, 1))


def test_a_near_goal_pushes_the_warm_start_less_into_the_interior():
    near = ipopt_options.warm_start_options(0.9 * ipopt_options.WARM_START_NEAR_RADIUS)
    assert near == {**ipopt_options.WARM_START, **ipopt_options.WARM_START_NEAR}
    assert near['warm_start_bound_push'] == near['warm_start_slack_bound_push'] == 1e-5
    for far in (1.1 * ipopt_options.WARM_START_NEAR_RADIUS, np.inf):
        assert ipopt_options.warm_start_options(far) == ipopt_options.WARM_START


def test_a_suite_arm_streams_from_its_first_suite_goal():
    # mctraj bench --suite warm --arm ur3: a URDF with default settings has no goal of its own.
    model = suite.load_arm('ur3')
    rows = warm.stream_figures(Planner([model]), 'ur3', count=1, timeout=600.0, cold=False)
    np.testing.assert_allclose(rows[0]['goal'], suite.suite_goals(model, 1)[0].position)
    assert rows[1]['distance'] == pytest.approx(warm.STREAM_STEP)
    assert rows[0]['cold']['status'] == 'OK' and rows[1]['warm']['status'] == 'OK'
    assert rows[1]['warm']['iterations'] < rows[0]['cold']['iterations']
    print(f"ur3, 2 cm nudge: {rows[1]['warm']['iterations']} iterations warm, "
          f"{rows[0]['cold']['iterations']} for its first suite goal cold")


def test_a_warm_start_begins_at_the_previous_multipliers_unclipped():
    # Iteration 0 of a warm start from the optimum of the same problem: the dual
    # infeasibility is the optimum's. Clipped to Ipopt's default warm_start_mult_init_max
    # (1e6; the arm's largest constraint multiplier is about 1.3e6) it was 2.7e5.
    planner = Planner()
    goal = mechanism.default_goal(planner.robot('arm'))
    first = planner.plan(_request(goal, timeout=600.0, solve_id='cold'))
    assert first.success, first.message
    assert 'warm_start_mult_init_max' in ipopt_options.WARM_START

    def start(options):
        infos = []
        again = planner.plan(_request(goal, timeout=600.0, warm_start=first, options=options),
                             on_iteration=infos.append)
        assert again.success, again.message
        assert infos and infos[0].iteration == 0
        return infos[0], again

    unclipped, again = start({})
    clipped, _ = start({'warm_start_mult_init_max': 1e6})
    assert unclipped.inf_du < 10.0 < 1e3 < clipped.inf_du, (unclipped.inf_du, clipped.inf_du)
    assert abs(again.stats.cost - first.stats.cost) <= 1e-4 * abs(first.stats.cost)
    print(f'arm, warm start at its own optimum: iteration 0 dual infeasibility '
          f'{unclipped.inf_du:.3g} ({clipped.inf_du:.3g} with multipliers clipped at 1e6)')


class _Outcomes:

    def __init__(self):
        self.items = []
        self.event = threading.Condition()

    def __call__(self, job, outcome):
        with self.event:
            self.items.append(outcome)
            self.event.notify_all()

    def wait(self, count, timeout=300.0):
        with self.event:
            return self.event.wait_for(lambda: len(self.items) >= count, timeout)


def test_worker_warm_starts_a_nudged_goal_from_its_previous_solve():
    from mctraj_planner.ros.job_queue import Job
    from mctraj_planner.ros.worker import RobotWorker

    model = mechanism.load_robot('arm')
    goal = np.asarray(mechanism.default_goal(model), dtype=float)
    nudged = goal + np.array([0.012, 0.0, -0.016])  # 2 cm
    outcomes = _Outcomes()
    worker = RobotWorker(model, outcomes)
    worker.start()
    try:
        assert worker.wait_ready(90.0)
        # Generous time limits: the iteration counts, not the time, are the figures.
        worker.submit(Job(request=_request(goal, timeout=600.0, solve_id='first'),
                          source='service'))
        assert outcomes.wait(1), 'the first solve did not finish'
        worker.submit(Job(request=_request(nudged, timeout=600.0, solve_id='second'),
                          source='service'))
        assert outcomes.wait(2), 'the second solve did not finish'
    finally:
        worker.stop()
    first, second = outcomes.items
    assert first.success and second.success, (first.message, second.message)
    assert second.stats.iterations < first.stats.iterations, (
        second.stats.iterations, first.stats.iterations)
    # A 2 cm change: the near pushes (a request's own options would win).
    assert float(second.stats.options['warm_start_bound_push']) == 1e-5
    # Exactly the core's warm start from the first solve.
    again = Planner().plan(dataclasses.replace(_request(nudged, timeout=600.0),
                                               warm_start=first))
    assert again.success
    assert again.stats.iterations == second.stats.iterations
    print(f'arm, 2 cm nudge through the worker: {second.stats.iterations} iterations warm, '
          f'{first.stats.iterations} for the first goal cold')
