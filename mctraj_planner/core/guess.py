# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Initial guesses of a solve, and the reach check and inverse kinematics behind them.

:func:`initial_guess` builds the poses, torques, joint forces, reference
attitudes and warm-start duals that :class:`~mctraj_planner.core.solve.Planner`
starts Ipopt from, by the method of :data:`INITIAL_GUESSES` (documented in
:mod:`mctraj_planner.core.solve`); :func:`check_reach` refuses a goal outside
the workspace before any solve, with a bound on the reach and then inverse
kinematics (:func:`goal_configuration`).
"""

from typing import Optional, Tuple

from mctraj_planner.core import kinematics
from mctraj_planner.core import simulate
from mctraj_planner.core.baseline import inverse_kinematics
from mctraj_planner.core.deadline import check as deadline_check
from mctraj_planner.core.deadline import CHECK_EVERY
from mctraj_planner.core.deadline import Deadline
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np

INITIAL_GUESSES = ('paper', 'gravity_compensation', 'interpolation', 'warm')
IK_REACH_TOL = 1e-4
IK_RESTARTS = 8
IK_SEED = 7
GUESS_PHASE = 'computing the initial guess'


def reach_bound(model) -> Tuple[float, np.ndarray]:
    """Upper bound on the distance from the first joint to the end effector along the tree."""
    child_joint = {int(c): j for j, c in enumerate(model.joint_child)}
    body = model.ee_body
    point = np.asarray(model.ee_offset)
    total = 0.0
    while True:
        j = child_joint[body]
        total += float(np.linalg.norm(point - model.joint_p2[j]))
        parent = int(model.joint_parent[j])
        if parent < 0:
            return total, np.asarray(model.joint_p1[j])
        point = model.joint_p1[j]
        body = parent


def check_reach(model, goal: np.ndarray, orientation: Optional[np.ndarray],
                theta0: np.ndarray) -> None:
    """Raise ``UNREACHABLE`` for a goal outside the workspace (bound, then IK)."""
    bound, base = reach_bound(model)
    distance = float(np.linalg.norm(goal - base))
    if distance > bound * (1.0 + 1e-9):
        raise MctrajError(ErrorCode.UNREACHABLE,
                          f'goal {goal.tolist()} is {distance:.4g} m from the base, beyond the '
                          f'reach of {bound:.4g} m', goal=goal.tolist())
    _, residual = goal_configuration(model, goal, orientation, theta0)
    if residual > IK_REACH_TOL:
        raise MctrajError(ErrorCode.UNREACHABLE,
                          f'goal {goal.tolist()} is outside the workspace: the closest '
                          f'configuration found misses it by {residual:.3g}', goal=goal.tolist())


def goal_configuration(model, goal: np.ndarray, orientation: Optional[np.ndarray],
                       theta0: np.ndarray) -> Tuple[np.ndarray, float]:
    """
    Solve inverse kinematics for the goal; returns ``(theta, residual)``.

    Starts from the request's start, then the configured start and the zero
    configuration, then seeded random restarts (damped least squares stalls
    in local minima, more often with an orientation goal); the first seed
    that reaches the goal wins, else the closest.
    """
    lo = np.where(np.isfinite(model.lower), model.lower, -np.pi)
    hi = np.where(np.isfinite(model.upper), model.upper, np.pi)
    rng = np.random.default_rng(IK_SEED)
    restarts = IK_RESTARTS * (2 if orientation is not None else 1)
    seeds = [np.asarray(theta0, dtype=float), np.asarray(model.start_positions, dtype=float),
             np.clip(np.zeros(model.nj), lo, hi)]
    seeds += [rng.uniform(lo, hi) for _ in range(restarts)]
    best = None
    for seed in seeds:
        cand = inverse_kinematics(model, goal, seed, orientation)
        if best is None or cand[1] < best[1]:
            best = cand
        if best[1] <= IK_REACH_TOL:
            break
    return best


def static_guess(model, x: np.ndarray,
                 deadline: Optional[Deadline] = None) -> Tuple[np.ndarray, np.ndarray]:
    """
    Gravity-compensating torques and multipliers for each pose; (K, nu), (K, nj, 5).

    ``deadline`` is checked every :data:`.deadline.CHECK_EVERY` poses.
    """
    pairs = []
    for k, xk in enumerate(x):
        if k % CHECK_EVERY == 0:
            deadline_check(deadline, GUESS_PHASE)
        pairs.append(simulate.gravity_compensation(model, xk))
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


def initial_guess(prep, problem, request: PlanRequest, sim_cache,
                  deadline: Optional[Deadline] = None) -> tuple:
    """
    Build poses, torques, multipliers, reference attitudes and warm-start duals.

    ``sim_cache`` (a mapping; the planner's is a :class:`~.lru.LRU`) keeps the
    paper guess's forward simulations (deterministic in robot, shape, start
    and torque slope), so a repeat solve redoes none. ``deadline`` is checked
    between the steps of the per-knot loops (:mod:`.deadline`).
    """
    model, n, h = prep.model, prep.knots, prep.h
    lim = np.where(np.isfinite(model.effort_limit), model.effort_limit, np.inf)
    warm = None
    ref_theta = None
    if prep.guess == 'warm':
        prev = request.warm_start
        if prev.solution.get('shape') == problem_key(problem) and 'z' in prev.solution:
            x, u, lam = problem.unpack(prev.solution['z'])
            x[:2] = prep.x_start
            warm = prev.solution
        else:
            t = np.arange(n) * h
            theta = np.stack([np.interp(t * prev.times[-1] / t[-1], prev.times,
                                        prev.joint_positions[:, j]) for j in range(model.nj)],
                             axis=-1)
            theta[0] = prep.theta0
            x = kinematics.forward_kinematics(model, theta)
            u, lam = static_guess(model, x[1:-1], deadline)
            u = np.concatenate([u, u[-1:]])
    elif prep.guess == 'interpolation':
        theta_goal, _ = goal_configuration(model, prep.goal, prep.orientation, prep.theta0)
        s = np.linspace(0.0, 1.0, n)[:, None]
        ref_theta = prep.theta0 + s * (theta_goal - prep.theta0)
        x = kinematics.forward_kinematics(model, ref_theta)
        x[:2] = prep.x_start
        u, lam = static_guess(model, x[1:-1], deadline)
        u = np.concatenate([u, u[-1:]])
    else:
        x = np.broadcast_to(prep.x_start[0], (n, model.nb, 7)).copy()
        x[1] = prep.x_start[1]
        if prep.guess == 'paper':
            slope = float(model.settings['initial_guess']['torque_slope'])
            u = slope * np.arange(n - 1)[:, None] * h * np.ones(model.nu)
            key = (problem_key(problem), prep.x_start.tobytes(), slope)
            if key not in sim_cache:
                try:
                    sim_cache[key] = simulate.simulate(
                        model, prep.x_start[0], prep.x_start[1], u, h,
                        check=lambda: deadline_check(deadline, GUESS_PHASE))[1]
                except MctrajError as exc:
                    if exc.code in (ErrorCode.TIMEOUT, ErrorCode.CANCELLED):
                        raise  # the request's deadline, not a failed simulation
                    sim_cache[key] = np.broadcast_to(
                        simulate.gravity_compensation(model, x[1])[1], (n - 2, model.nj, 5))
            lam = sim_cache[key].copy()
        else:
            ug, lg = simulate.gravity_compensation(model, x[1])
            u = np.broadcast_to(ug, (n - 1, model.nu)).copy()
            lam = np.broadcast_to(lg, (n - 2, model.nj, 5)).copy()
    u = np.clip(u, -lim, lim)
    q_ref = _reference_attitudes(prep, x, ref_theta) if problem.weights.attitude else None
    return x, u, lam, q_ref, warm


def _reference_attitudes(prep, x, ref_theta=None):
    """
    Return the attitude cost's reference ``q_ref``; (N, nb, 4).

    The attitudes along ``ref_theta`` (default: the joint-space line from the
    start to an inverse-kinematics goal configuration), each sign-aligned to
    the guess ``x`` so that ``1 - q . q_ref`` is smooth (docs/method.md §17).
    """
    model = prep.model
    if ref_theta is None:
        theta_goal, _ = goal_configuration(model, prep.goal, prep.orientation, prep.theta0)
        s = np.linspace(0.0, 1.0, prep.knots)[:, None]
        ref_theta = prep.theta0 + s * (theta_goal - prep.theta0)
    q_ref = kinematics.forward_kinematics(model, ref_theta)[..., 3:]
    q_ref *= np.where(np.sum(q_ref * x[..., 3:], axis=-1, keepdims=True) < 0, -1.0, 1.0)
    return q_ref


def problem_key(problem) -> tuple:
    """Return the cache key of a problem (robot, gravity, knots, h, orientation goal, kind)."""
    return (problem.model.name, tuple(problem.model.gravity), problem.knots,
            round(problem.h, 12), problem.orientation_goal,
            getattr(problem, 'coordinates', 'maximal'))
