# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
A request is bounded in time over all its phases, a planner in memory (issue 10, defects 2 and 3).

The deadline tests run out of time at a chosen check (a deadline that expires
there, as if that step had taken longer than the timeout), so they show where
the checks are without depending on how fast the machine is; the node test
with a real 2 s timeout is in test_node.py.
"""

import threading
import time

from mctraj_planner.core import deadline as deadline_module
from mctraj_planner.core import guess as guesses
from mctraj_planner.core import ipopt_run
from mctraj_planner.core import kinematics
from mctraj_planner.core import nlp
from mctraj_planner.core import solve
from mctraj_planner.core.deadline import Deadline
from mctraj_planner.core.lru import LRU
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import JointStart, PlanRequest
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np
import pytest

KNOTS = 21
# Enough knots for a per-knot loop of the guess to pass several checks.
GUESS_KNOTS = 3 * deadline_module.CHECK_EVERY + 1
BUILD = f'building the problem structure ({KNOTS} knots)'
GUESS = 'computing the initial guess'


def expiring_at(phase, nth, seen):
    """Return a Deadline class whose time runs out at the ``nth`` check of ``phase``."""
    class Expiring(Deadline):
        """A deadline that has passed once the request reaches a chosen step."""

        def check(self, name):
            seen.append(name)
            if name == phase and seen.count(phase) == nth:
                self.at = self.start - 1.0
            super().check(name)

    return Expiring


def goal_of(acrobot, motion=(0.6, -0.4)):
    theta = acrobot.start_positions + np.array(motion)
    return kinematics.end_effector_position(acrobot, kinematics.forward_kinematics(acrobot,
                                                                                   theta))


def request(acrobot, **fields):
    fields.setdefault('knots', KNOTS)
    fields.setdefault('timeout', 30.0)
    return PlanRequest(robot='acrobot', goal_position=goal_of(acrobot), duration=1.0,
                       terminal='free', **fields)


def test_the_build_stops_between_its_steps_and_caches_nothing(acrobot, monkeypatch):
    seen = []
    monkeypatch.setattr(solve, 'Deadline', expiring_at(BUILD, 3, seen))
    planner = Planner()
    with pytest.raises(MctrajError) as info:
        planner.plan(request(acrobot))
    assert info.value.code == ErrorCode.TIMEOUT
    assert f'ran out of its 30 s timeout while {BUILD}' in info.value.message
    assert info.value.fields['phase'] == BUILD
    # It stopped at the third check inside the build, not after it.
    assert seen == ['checking the request', BUILD, BUILD, BUILD]
    assert not any(key[2] == KNOTS for key in planner._problems)
    monkeypatch.undo()
    result = planner.plan(request(acrobot))
    assert result.success, result.message
    # Ipopt gets the time that is left, not the whole timeout.
    assert 0.0 < float(result.stats.options['max_wall_time']) < 30.0


def test_a_build_has_checks_of_bounded_size(acrobot, monkeypatch):
    """The merge of the sparsity is checked per bucket; the buckets give one np.unique."""
    weights = nlp.CostWeights(**dict(acrobot.settings['cost']))
    whole = nlp.TrajectoryProblem(acrobot, 101, 0.01, weights)
    seen = []
    monkeypatch.setattr(nlp, 'FINISH_CHUNK', 500)
    chunked = nlp.TrajectoryProblem(acrobot, 101, 0.01, weights,
                                    deadline=expiring_at('never', 1, seen)(30.0))
    entries = whole.jac.inverse.size + whole.hess.inverse.size
    pieces = len(whole.jac.shapes) + len(whole.hess.shapes)
    assert len(seen) >= pieces + entries // 500
    for name in ('jac', 'hess'):
        a, b = getattr(whole, name), getattr(chunked, name)
        assert np.array_equal(a.rows, b.rows) and np.array_equal(a.cols, b.cols)
        assert np.array_equal(a.inverse, b.inverse)


@pytest.mark.parametrize('method', ['interpolation', 'paper'])
def test_the_guess_stops_between_knots_and_caches_nothing(acrobot, monkeypatch, method):
    seen = []
    monkeypatch.setattr(solve, 'Deadline', expiring_at(GUESS, 2, seen))
    planner = Planner()
    with pytest.raises(MctrajError) as info:
        planner.plan(request(acrobot, knots=GUESS_KNOTS, initial_guess=method))
    assert info.value.code == ErrorCode.TIMEOUT
    assert f'while {GUESS}' in info.value.message
    assert seen.count(GUESS) == 2 and seen[-1] == GUESS
    assert len(planner._guesses) == 0
    # The structure was built in time and is kept for the next request.
    assert any(key[2] == GUESS_KNOTS for key in planner._problems)


def test_a_cancel_before_the_solve_is_answered_cancelled(acrobot):
    cancel = threading.Event()
    cancel.set()
    with pytest.raises(MctrajError) as info:
        Planner().plan(request(acrobot), cancel=cancel)
    assert info.value.code == ErrorCode.CANCELLED
    assert 'while checking the request' in info.value.message


def test_lru_drops_the_least_recently_used():
    cache = LRU(2)
    cache['a'], cache['b'] = 1, 2
    assert cache['a'] == 1  # a read is a use
    cache['c'] = 3
    assert list(cache) == ['a', 'c']
    assert 'b' not in cache and 'a' in cache
    cache.drop(lambda key: key == 'a')
    assert list(cache) == ['c']
    with pytest.raises(ValueError):
        LRU(0)


def test_guess_simulations_are_kept_least_recently_used_first(acrobot):
    """The paper guess's simulations are bounded like the structures (issue 10 defect 3)."""
    planner = Planner(max_guesses=2)
    assert planner._guesses.maxsize == 2
    assert Planner()._guesses.maxsize == solve.MAX_CACHED_GUESSES
    keys = []
    for angle in (0.1, 0.2, 0.1, 0.3):
        req = request(acrobot, initial_guess='paper',
                      start=JointStart(names=('joint1',), positions=np.array([-np.pi + angle])))
        prep = planner._prepare(req)
        problem, _ = planner.problem(prep.model, prep.knots, prep.h, False)
        guesses.initial_guess(prep, problem, req, planner._guesses)
        keys.append(prep.x_start.tobytes())
    cached = [key[1] for key in planner._guesses]
    # 0.1 was used again after 0.2, so 0.2 went when 0.3 came.
    assert cached == [keys[0], keys[3]]


def test_ipopt_starts_only_if_its_first_iteration_fits(acrobot):
    planner = Planner()
    result = planner.plan(request(acrobot))
    assert result.success, result.message
    rate = planner._first_iteration_rate
    assert rate is not None and rate > 0.0
    # As if the first iteration had taken an hour per nonzero on that solve.
    planner._first_iteration_rate = 3600.0
    with pytest.raises(MctrajError) as info:
        planner.plan(request(acrobot))
    assert info.value.code == ErrorCode.TIMEOUT
    assert 'timeout while setting up Ipopt' in info.value.message
    assert 'left for a step of about' in info.value.message


def test_an_iteration_that_would_end_past_the_deadline_is_not_started():
    adapter = ipopt_run.IpoptAdapter(None, None, None, time.perf_counter() + 1000.0, True)
    args = (0.0, 1.0, 1.0, 0.1, 0.0, 0.0, 1.0, 1.0, 0)
    assert adapter.intermediate(0, 0, *args) and adapter.stop_reason is None
    assert adapter.intermediate(0, 1, *args) and adapter.stop_reason is None
    adapter._resumed -= 2000.0  # Ipopt's iteration 2 took 2000 s: a third would end too late
    assert not adapter.intermediate(0, 2, *args)
    assert adapter.stop_reason == ErrorCode.TIMEOUT and adapter.iteration_time >= 2000.0
