# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Warm starts from the closest previous solve of the same robot (docs/method.md §22).

A goal near one solved before (a nudged goal, a stream of topic goals) starts
Ipopt from that solve's primal solution and multipliers (the ``warm`` initial
guess: ``warm_start_init_point`` with the constraint and bound multipliers).
:class:`WarmStarts` keeps the last successful solves of a worker and picks,
for a new request, the one whose goal is closest, if it is within
:data:`WARM_START_RADIUS` and the request is the same problem otherwise: the
same robot, start, horizon, knots, terminal mode, options and formulation
(every :class:`PlanRequest` field but the goal position, the solve id, the
timeout and the warm start itself). Only requests with ``initial_guess:
auto`` are warm-started, so naming a guess solves from it, and a repeat of
a goal solved before is solved from its cold guess again (its answer is
reproducible, as a replay of its log).

:func:`stream_figures` is ``mctraj bench --suite warm``: a stream of goals,
each nudged :data:`STREAM_STEP` from the previous one, planned warm and cold.
"""

import collections
import dataclasses
from typing import List, Optional, TYPE_CHECKING

from mctraj_planner.core import mechanism
from mctraj_planner.core.types import PlanRequest, PlanResult
import numpy as np

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.solve import Planner

# Largest goal change (m) that starts from a previous solve. Measured on the arm (rest at the
# goal, default settings), warm against 106-206 cold: 9 iterations for a 2 cm change, 11 for
# 5 cm, 15 for 10 cm, 20 for 20 cm.
WARM_START_RADIUS = 0.2
# Successful solves a worker remembers.
HISTORY = 8
# mctraj bench --suite warm: goal change per step (m), steps, seed.
STREAM_STEP = 0.02
STREAM_GOALS = 4
STREAM_SEED = 2026

_NOT_COMPARED = ('goal_position', 'solve_id', 'timeout', 'warm_start')


def _same(a, b) -> bool:
    """Whether two request field values are equal (arrays element-wise, nested)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if dataclasses.is_dataclass(a) and dataclasses.is_dataclass(b):
        return type(a) is type(b) and all(
            _same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, (np.ndarray, list, tuple)) or isinstance(b, (np.ndarray, list, tuple)):
        try:
            return np.array_equal(np.asarray(a), np.asarray(b))
        except (TypeError, ValueError):
            return False
    return type(a) is type(b) and a == b


def same_problem(a: PlanRequest, b: PlanRequest) -> bool:
    """Whether two requests differ at most in goal position, solve id, timeout, warm start."""
    return all(_same(getattr(a, f.name), getattr(b, f.name))
               for f in dataclasses.fields(PlanRequest) if f.name not in _NOT_COMPARED)


class WarmStarts:
    """
    The last successful solves of one worker, and the choice of a warm start.

    Parameters
    ----------
    radius : float
        Largest goal distance (m) that is warm-started; 0 disables.
    size : int
        Solves remembered (the oldest dropped first).

    """

    def __init__(self, radius: float = WARM_START_RADIUS, size: int = HISTORY) -> None:
        self.radius = float(radius)
        self._history = collections.deque(maxlen=int(size))

    def remember(self, request: PlanRequest, result: PlanResult) -> None:
        """Keep a successful maximal-coordinate solve (anything else is never a warm start)."""
        solution = getattr(result, 'solution', None)
        if getattr(result, 'success', False) is True and isinstance(solution, dict) and (
                'z' in solution):
            self._history.append((dataclasses.replace(request, warm_start=None), result))

    def choose(self, request: PlanRequest) -> Optional[PlanResult]:
        """
        Return the remembered solve to start ``request`` from, or None.

        The closest goal within :attr:`radius` among the solves of the same
        problem (:func:`same_problem`); None if the request names its guess,
        brings its own warm start, or repeats a goal solved before (a repeat
        is solved cold, so that it gives the answer the first solve gave).
        """
        if request.initial_guess != 'auto' or request.warm_start is not None or (
                self.radius <= 0.0):
            return None
        goal = np.asarray(request.goal_position, dtype=float)
        best, best_distance = None, self.radius
        for previous, result in reversed(self._history):
            if not same_problem(previous, request):
                continue
            distance = float(np.linalg.norm(goal - np.asarray(previous.goal_position, float)))
            if distance == 0.0:
                return None
            if distance <= best_distance and (best is None or distance < best_distance):
                best, best_distance = result, distance
        return best

    def complete(self, request: PlanRequest) -> PlanRequest:
        """Return ``request`` with its warm start chosen (itself if there is none)."""
        chosen = self.choose(request)
        return request if chosen is None else dataclasses.replace(request, warm_start=chosen)


def nudged_goals(start: np.ndarray, count: int = STREAM_GOALS, step: float = STREAM_STEP,
                 seed: int = STREAM_SEED) -> np.ndarray:
    """
    Return a stream of goals, each ``step`` from the previous one in a seeded direction.

    Parameters
    ----------
    start : ndarray, shape (3,)
        The first goal (not included).
    count : int
        Goals in the stream.
    step : float
        Distance between consecutive goals, m.
    seed : int
        Seed of the directions.

    Returns
    -------
    ndarray, shape (count, 3)

    """
    rng = np.random.default_rng(seed)
    directions = rng.normal(size=(int(count), 3))
    directions *= step / np.linalg.norm(directions, axis=1, keepdims=True)
    return np.asarray(start, dtype=float) + np.cumsum(directions, axis=0)


def stream_figures(planner: 'Planner', robot: str = 'arm', count: int = STREAM_GOALS,
                   step: float = STREAM_STEP, seed: int = STREAM_SEED,
                   timeout: float = 0.0, cold: bool = True) -> List[dict]:
    """
    Plan a stream of nudged goals warm (each from the previous solve) and cold.

    Parameters
    ----------
    planner : Planner
        Knows ``robot``.
    robot : str
        Robot to plan for, with its default settings, start and goal (a
        robot whose settings give no goal, as a robot-suite URDF: the
        position of its first suite goal, :func:`~mctraj_planner.core.suite.suite_goals`).
    count, step, seed
        The stream (:func:`nudged_goals`) after that first goal.
    timeout : float
        Per-solve time limit, s (0: the default).
    cold : bool
        Also plan each goal from its cold guess, for comparison.

    Returns
    -------
    list of dict
        One row per goal (the first: the default goal, cold): ``goal``,
        ``distance`` (m, from the previous goal), ``warm`` and ``cold``, each
        None or a dict of ``status``, ``iterations``, ``wall_time_s``, ``cost``.

    """
    model = planner.robot(robot)
    warm = WarmStarts()

    def figures(result):
        return {'status': result.code.name, 'iterations': result.stats.iterations,
                'wall_time_s': result.stats.wall_time, 'cost': result.stats.cost}

    first = mechanism.default_goal(model)
    if first is None:
        from mctraj_planner.core import suite  # the planner and benchmarks: only when needed
        first = suite.suite_goals(model, 1)[0].position
    first = np.asarray(first, dtype=float)
    goals = np.vstack([first, nudged_goals(first, count, step, seed)])
    rows = []
    for i, goal in enumerate(goals):
        request = PlanRequest(robot=robot, goal_position=goal, timeout=timeout,
                              solve_id=f'warm-{i}')
        completed = warm.complete(request)
        row = {'goal': goal.tolist(),
               'distance': float(np.linalg.norm(goal - goals[i - 1])) if i else 0.0,
               'warm': None, 'cold': None}
        result = planner.plan(completed)
        row['warm' if completed.warm_start is not None else 'cold'] = figures(result)
        warm.remember(request, result)
        if cold and row['cold'] is None:
            row['cold'] = figures(planner.plan(dataclasses.replace(request,
                                                                   solve_id=f'cold-{i}')))
        rows.append(row)
    return rows
