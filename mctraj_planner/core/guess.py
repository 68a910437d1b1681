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

from typing import MutableMapping, Optional, Tuple, TYPE_CHECKING

from mctraj_planner.core import kinematics
from mctraj_planner.core import simulate
from mctraj_planner.core.baseline import inverse_kinematics
from mctraj_planner.core.deadline import check as deadline_check
from mctraj_planner.core.deadline import CHECK_EVERY
from mctraj_planner.core.deadline import Deadline
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.ipopt_run import Problem
    from mctraj_planner.core.mechanism import MechanismModel
    from mctraj_planner.core.request import Prepared

INITIAL_GUESSES = ('paper', 'gravity_compensation', 'interpolation', 'rest_to_rest', 'warm')
IK_REACH_TOL = 1e-4
IK_RESTARTS = 8
IK_SEED = 7
# Inverse-kinematics solutions compared for the one closest to the start.
IK_SOLUTIONS = 3
GUESS_PHASE = 'computing the initial guess'


def check_reach(model: 'MechanismModel', goal: np.ndarray, orientation: Optional[np.ndarray],
                theta0: np.ndarray) -> np.ndarray:
    """
    Raise ``UNREACHABLE`` for a goal outside the workspace (bound, then IK); return the IK angles.

    The reach bound is checked first; then inverse kinematics within the
    joint position limits (:func:`goal_configuration`): a goal that no seed
    reaches within the limits is refused before any solve, with the miss.

    Returns
    -------
    ndarray, shape (nj,)
        The goal configuration (within the limits, closest to ``theta0``).

    """
    bound, base = kinematics.reach_bound(model)
    distance = float(np.linalg.norm(goal - base))
    if distance > bound * (1.0 + 1e-9):
        raise MctrajError(ErrorCode.UNREACHABLE,
                          f'goal {goal.tolist()} is {distance:.4g} m from the base, beyond the '
                          f'reach of {bound:.4g} m', goal=goal.tolist())
    theta, residual = goal_configuration(model, goal, orientation, theta0)
    if residual > IK_REACH_TOL:
        what = 'goal' if orientation is None else 'goal pose'
        raise MctrajError(ErrorCode.UNREACHABLE,
                          f'{what} {goal.tolist()} is outside the workspace within the joint '
                          f'position limits: the closest configuration found misses it by '
                          f'{residual:.3g} (tolerance {IK_REACH_TOL:g})', goal=goal.tolist())
    return theta


def nearest_winding(model: 'MechanismModel', theta: np.ndarray,
                    reference: np.ndarray) -> np.ndarray:
    """
    Shift each angle by whole turns towards ``reference`` while it stays within its limits.

    The same end-effector pose, closer to the start: a joint with a range
    wider than 2 pi (UR joints: +-2 pi) or a continuous joint has several
    angles for one pose.

    Parameters
    ----------
    model : MechanismModel
        The robot (``lower``, ``upper``).
    theta, reference : ndarray, shape (nj,)
        Angles to shift, and the angles to approach.

    Returns
    -------
    ndarray, shape (nj,)

    """
    turn = 2.0 * np.pi
    shifted = theta + turn * np.round((reference - theta) / turn)
    shifted = np.where(shifted > model.upper, shifted - turn, shifted)
    shifted = np.where(shifted < model.lower, shifted + turn, shifted)
    inside = (shifted >= model.lower) & (shifted <= model.upper)
    return np.where(inside, shifted, theta)


def goal_configuration(model: 'MechanismModel', goal: np.ndarray,
                       orientation: Optional[np.ndarray],
                       theta0: np.ndarray) -> Tuple[np.ndarray, float]:
    """
    Solve inverse kinematics for the goal within the limits; returns ``(theta, residual)``.

    Starts from the request's start, then the configured start and the zero
    configuration, then seeded random restarts (damped least squares stalls
    in local minima, more often with an orientation goal). Of the first
    :data:`IK_SOLUTIONS` seeds that reach the goal (each moved by whole turns
    towards the start, :func:`nearest_winding`), the one closest to the start
    wins, the distance of each joint measured in time at its velocity limit
    (so the motion, and the horizon chosen from it, is shortest); if none
    reaches it, the closest miss.
    """
    theta0 = np.asarray(theta0, dtype=float)
    lo = np.where(np.isfinite(model.lower), model.lower, -np.pi)
    hi = np.where(np.isfinite(model.upper), model.upper, np.pi)
    rng = np.random.default_rng(IK_SEED)
    restarts = IK_RESTARTS * (2 if orientation is not None else 1)
    seeds = [theta0, np.asarray(model.start_positions, dtype=float),
             np.clip(np.zeros(model.nj), lo, hi)]
    seeds += [rng.uniform(lo, hi) for _ in range(restarts)]
    speed = np.where(np.isfinite(model.velocity_limit) & (model.velocity_limit > 0),
                     model.velocity_limit, 1.0)
    best, reached = None, []
    for seed in seeds:
        cand = inverse_kinematics(model, goal, seed, orientation)
        if best is None or cand[1] < best[1]:
            best = cand
        if cand[1] <= IK_REACH_TOL:
            theta = nearest_winding(model, cand[0], theta0)
            reached.append((float(np.linalg.norm((theta - theta0) / speed)), theta, cand[1]))
            if len(reached) >= IK_SOLUTIONS:
                break
    if reached:
        _, theta, residual = min(reached, key=lambda r: r[0])
        return theta, residual
    return best


def rest_to_rest_profile(knots: int) -> np.ndarray:
    """
    Path parameter of a rest-to-rest motion over the knots; (N,) from 0 to 1.

    0 at knots 0 and 1 (the fixed start, at rest), 1 at knots N-2 and N-1
    (the terminal rest of issue 17: equal poses at the last two knots), and
    the minimum-jerk quintic ``10 tau^3 - 15 tau^4 + 6 tau^5`` between, whose
    rate and acceleration are zero at both ends: the guess moves smoothly and
    already satisfies the terminal rest rows.
    """
    tau = np.clip((np.arange(knots) - 1.0) / max(knots - 3, 1), 0.0, 1.0)
    return tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)


def interpolated_angles(prep: 'Prepared', method: str = 'rest_to_rest') -> np.ndarray:
    """
    Joint angles of the interpolation guesses; (N, nj).

    ``rest_to_rest``: from the start knots (``theta0``, then ``theta0 + h
    dtheta0``) to the inverse-kinematics goal configuration ``prep.theta_goal``
    along :func:`rest_to_rest_profile`. ``interpolation``: the straight line
    at constant rate from ``theta0`` to it over the whole horizon.
    """
    if method == 'interpolation':
        s = np.linspace(0.0, 1.0, prep.knots)[:, None]
        return prep.theta0 + s * (prep.theta_goal - prep.theta0)
    theta1 = prep.theta0 + prep.h * prep.dtheta0
    s = rest_to_rest_profile(prep.knots)[:, None]
    theta = theta1 + s * (prep.theta_goal - theta1)
    theta[0] = prep.theta0
    return theta


def static_guess(model: 'MechanismModel', x: np.ndarray,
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


def initial_guess(prep: 'Prepared', problem: 'Problem', request: PlanRequest,
                  sim_cache: MutableMapping[tuple, np.ndarray],
                  deadline: Optional[Deadline] = None
                  ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, Optional[np.ndarray],
                             Optional[dict]]:
    """
    Build poses, torques, multipliers, reference attitudes and warm-start duals.

    ``sim_cache`` (a mapping; the planner's is a :class:`~.lru.LRU`) keeps the
    paper guess's forward simulations (deterministic in robot, shape, start
    and torque slope), so a repeat solve redoes none. ``deadline`` is checked
    between the steps of the per-knot loops (:mod:`.deadline`).
    """
    model, h = prep.model, prep.h
    lim = np.where(np.isfinite(model.effort_limit), model.effort_limit, np.inf)
    warm = None
    ref_theta = None
    if prep.guess == 'warm':
        x, u, lam, warm = _warm_guess(prep, problem, request.warm_start, deadline)
    elif prep.guess in ('interpolation', 'rest_to_rest'):
        ref_theta = interpolated_angles(prep, prep.guess)
        x = kinematics.forward_kinematics(model, ref_theta)
        x[:2] = prep.x_start
        if prep.guess == 'rest_to_rest':
            deadline_check(deadline, GUESS_PHASE)
            u, lam = simulate.inverse_dynamics(model, x, h)
        else:
            u, lam = static_guess(model, x[1:-1], deadline)
            u = np.concatenate([u, u[-1:]])
    else:
        x, u, lam = _guess_at_start(prep, problem, sim_cache, deadline)
    u = np.clip(u, -lim, lim)
    q_ref = _reference_attitudes(prep, x, ref_theta) if problem.weights.attitude else None
    return x, u, lam, q_ref, warm


def _warm_guess(prep, problem, prev, deadline):
    """
    Return ``(x, u, lam, warm)`` from a previous plan ``prev`` (``initial_guess: warm``).

    Its optimum and duals when it solved the same problem shape; else its
    joint path stretched over this horizon, with static torques along it
    (``warm`` None).
    """
    model, n, h = prep.model, prep.knots, prep.h
    if prev.solution.get('shape') == problem_key(problem) and 'z' in prev.solution:
        x, u, lam = problem.unpack(prev.solution['z'])
        x[:2] = prep.x_start
        return x, u, lam, prev.solution
    t = np.arange(n) * h
    theta = np.stack([np.interp(t * prev.times[-1] / t[-1], prev.times,
                                prev.joint_positions[:, j]) for j in range(model.nj)],
                     axis=-1)
    theta[0] = prep.theta0
    x = kinematics.forward_kinematics(model, theta)
    u, lam = static_guess(model, x[1:-1], deadline)
    return x, np.concatenate([u, u[-1:]]), lam, None


def _guess_at_start(prep, problem, sim_cache, deadline):
    """
    Return ``(x, u, lam)`` of a guess that holds the start pose (``paper`` or ``static``).

    ``paper``: the torque ramp ``u(t) = slope t`` and the multipliers of its
    forward simulation (cached in ``sim_cache``; gravity compensation's if the
    simulation fails); otherwise gravity compensation at the start.
    """
    model, n, h = prep.model, prep.knots, prep.h
    x = np.broadcast_to(prep.x_start[0], (n, model.nb, 7)).copy()
    x[1] = prep.x_start[1]
    if prep.guess != 'paper':
        ug, lg = simulate.gravity_compensation(model, x[1])
        return (x, np.broadcast_to(ug, (n - 1, model.nu)).copy(),
                np.broadcast_to(lg, (n - 2, model.nj, 5)).copy())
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
    return x, u, sim_cache[key].copy()


def _reference_attitudes(prep, x, ref_theta=None):
    """
    Return the attitude cost's reference ``q_ref``; (N, nb, 4).

    The attitudes along ``ref_theta`` (default: the joint-space line of
    :func:`interpolated_angles` from the start to the inverse-kinematics goal
    configuration), each sign-aligned to
    the guess ``x`` so that ``1 - q . q_ref`` is smooth (docs/method.md §17).
    """
    model = prep.model
    if ref_theta is None:
        ref_theta = interpolated_angles(prep, 'interpolation')
    q_ref = kinematics.forward_kinematics(model, ref_theta)[..., 3:]
    q_ref *= np.where(np.sum(q_ref * x[..., 3:], axis=-1, keepdims=True) < 0, -1.0, 1.0)
    return q_ref


def problem_key(problem: 'Problem') -> tuple:
    """Return the cache key of a problem (robot, gravity, knots, h, orientation goal, kind)."""
    return (problem.model.name, tuple(problem.model.gravity), problem.knots,
            round(problem.h, 12), problem.orientation_goal,
            getattr(problem, 'coordinates', 'maximal'))
