# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The horizon and knot count of a request that gives none, from the motion and the limits.

A robot whose settings leave ``duration`` or ``knots`` at 0 (every URDF
planned with default settings) gets them per request from the joint-space
motion of the ``rest_to_rest`` guess (:func:`~mctraj_planner.core.guess.interpolated_angles`:
from the start to the inverse-kinematics goal configuration along the
rest-to-rest quintic profile) and the URDF's limits:

- velocity: the quintic's peak rate is ``15/8 |dtheta_j| / T_m`` over the
  moving time ``T_m`` (knots 1 to N-2), so each joint needs
  ``T_m >= 15/8 |dtheta_j| / (AUTO_LIMIT_FRACTION * s * v_j)`` (``s`` the
  request's ``max_velocity_scaling``);
- effort: along a path, scaling time by ``a`` scales the inertial and
  Coriolis torques by ``1/a^2`` and leaves gravity: RNEA on the profile over
  ``T_m = 1`` gives ``tau = g + d``, and the smallest ``a`` with
  ``|g + d / a^2| <= AUTO_LIMIT_FRACTION * effort`` at every sample and
  actuated joint is taken (a joint whose gravity torque alone is beyond that
  is left to the solver);
- the duration is the larger moving time plus the start and the rest
  interval, at least :data:`~mctraj_planner.core.request_limits.AUTO_MIN_DURATION`;
  the knots step it at about :data:`~mctraj_planner.core.request_limits.AUTO_KNOT_INTERVAL`
  within ``[AUTO_MIN_KNOTS, AUTO_MAX_KNOTS]`` (longer intervals stretch the
  duration so that the moving time still fits in N - 3 of them).

The constants are in :mod:`mctraj_planner.core.request_limits`, so the CLI, the
service and the topic goal (all of which send 0 for "the default") get the
same horizon. A warm-started request keeps its previous plan's horizon when its own is
within :data:`~mctraj_planner.core.request_limits.AUTO_WARM_HORIZON_BAND` of it
(:func:`warm_start_horizon`), so that it starts from that plan's optimum and multipliers.
"""

import math
from typing import Tuple, TYPE_CHECKING

from mctraj_planner.core import fidelity
from mctraj_planner.core.request_limits import AUTO_EFFORT_ROOM, AUTO_KNOT_INTERVAL
from mctraj_planner.core.request_limits import AUTO_LIMIT_FRACTION, AUTO_MAX_KNOTS
from mctraj_planner.core.request_limits import AUTO_MIN_DURATION, AUTO_MIN_KNOTS
from mctraj_planner.core.request_limits import AUTO_WARM_HORIZON_BAND
from mctraj_planner.core.request_limits import MAX_DURATION
import numpy as np

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel

# Samples of the profile at which the effort rule evaluates RNEA.
EFFORT_SAMPLES = 21
# Peak rate of the quintic 10 t^3 - 15 t^4 + 6 t^5 per unit of travel and time.
QUINTIC_PEAK_RATE = 15.0 / 8.0


def quintic(tau: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return the rest-to-rest quintic and its first two derivatives at ``tau`` in [0, 1].

    Parameters
    ----------
    tau : ndarray, shape (K,)
        Normalised time.

    Returns
    -------
    s, ds, dds : ndarray, shape (K,)

    """
    tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return (tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2),
            30.0 * tau ** 2 * (1.0 - tau) ** 2,
            60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau))


def velocity_time(model: 'MechanismModel', travel: np.ndarray, scaling: float = 1.0) -> float:
    """
    Return the moving time the velocity limits need for the quintic over ``travel``, s.

    Parameters
    ----------
    model : MechanismModel
        The robot (``velocity_limit``; a limit that is not finite and
        positive is no limit).
    travel : ndarray, shape (nj,)
        Joint-space distance ``theta_goal - theta_start``, rad.
    scaling : float
        ``max_velocity_scaling`` of the request.

    """
    limit = np.asarray(model.velocity_limit, dtype=float)
    has = np.isfinite(limit) & (limit > 0.0)
    if not np.any(has):
        return 0.0
    return float(np.max(QUINTIC_PEAK_RATE * np.abs(travel[has])
                        / (AUTO_LIMIT_FRACTION * scaling * limit[has])))


def effort_time(model: 'MechanismModel', theta_start: np.ndarray, travel: np.ndarray) -> float:
    """
    Return the moving time the effort limits need for the quintic over ``travel``, s.

    Parameters
    ----------
    model : MechanismModel
        The robot (``effort_limit`` of the actuated joints).
    theta_start : ndarray, shape (nj,)
        Start angles.
    travel : ndarray, shape (nj,)
        Joint-space distance, rad.

    """
    limit = AUTO_LIMIT_FRACTION * np.asarray(model.effort_limit, dtype=float)
    if not np.any(np.isfinite(limit)) or not np.any(travel):
        return 0.0
    s, ds, dds = quintic(np.linspace(0.0, 1.0, EFFORT_SAMPLES))
    theta = theta_start + s[:, None] * travel
    zero = np.zeros_like(theta)
    gravity = fidelity.rnea_torques(model, theta, zero, zero)[:, model.actuated]
    moving = fidelity.rnea_torques(model, theta, ds[:, None] * travel,
                                   dds[:, None] * travel)[:, model.actuated] - gravity
    # |g + d y| <= L with y = 1/a^2 > 0: y <= (L - g)/d for d > 0, (L + g)/|d| for d < 0.
    room = np.where(moving > 0.0, limit - gravity, limit + gravity)
    # Where gravity alone takes (nearly) all of that, the motion still has the margin up to the
    # full limit and other paths than the quintic: at least AUTO_EFFORT_ROOM of the limit.
    room = np.maximum(room, AUTO_EFFORT_ROOM * np.asarray(model.effort_limit, dtype=float))
    usable = np.isfinite(limit) & (np.abs(moving) > 0.0) & (room > 0.0)
    if not np.any(usable):
        return 0.0
    y_max = float(np.min(room[usable] / np.abs(moving[usable])))
    return 1.0 / math.sqrt(y_max)


def choose_horizon(model: 'MechanismModel', theta_start: np.ndarray, theta_goal: np.ndarray,
                   scaling: float = 1.0, duration: float = 0.0,
                   knots: int = 0) -> Tuple[float, int]:
    """
    Return the duration and knots of a request from the motion and the limits (module doc).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    theta_start, theta_goal : ndarray, shape (nj,)
        Start angles and the goal configuration.
    scaling : float
        ``max_velocity_scaling`` of the request.
    duration : float
        A given duration (0: chosen here).
    knots : int
        A given knot count (0: chosen here).

    Returns
    -------
    duration : float
        Seconds, within ``(0, MAX_DURATION]``.
    knots : int

    """
    if duration:
        return float(duration), int(knots) or _knots(duration)
    travel = np.asarray(theta_goal, dtype=float) - np.asarray(theta_start, dtype=float)
    moving = max(velocity_time(model, travel, scaling), effort_time(model, theta_start, travel))
    duration = max(moving + 2.0 * AUTO_KNOT_INTERVAL, AUTO_MIN_DURATION)
    knots = int(knots) or _knots(duration)
    # The quintic moves over N - 3 of the N - 1 intervals (the start and the rest interval).
    duration = max(duration, moving * (knots - 1) / max(knots - 3, 1))
    return float(min(duration, MAX_DURATION)), knots


def warm_start_horizon(previous_times: np.ndarray, duration: float,
                       knots: int) -> Tuple[float, int]:
    """
    Return the horizon of a warm-started request whose horizon is automatic.

    The previous plan's duration and knots if this request's own automatic
    ``duration`` is within :data:`~mctraj_planner.core.request_limits.AUTO_WARM_HORIZON_BAND`
    of that plan's (so that Ipopt starts from its optimum and multipliers:
    docs/method.md §22), else ``(duration, knots)``.

    Parameters
    ----------
    previous_times : ndarray, shape (N,)
        The knot times of the warm start's plan.
    duration : float
        This request's automatic duration, s.
    knots : int
        This request's automatic knot count.

    Returns
    -------
    duration : float
    knots : int

    """
    times = np.asarray(previous_times, dtype=float)
    if times.size >= 2:
        previous = float(times[-1] - times[0])
        if 0.0 < previous <= MAX_DURATION and (
                abs(duration - previous) <= AUTO_WARM_HORIZON_BAND * previous):
            return previous, int(times.size)
    return float(duration), int(knots)


def _knots(duration):
    return int(np.clip(round(duration / AUTO_KNOT_INTERVAL) + 1, AUTO_MIN_KNOTS, AUTO_MAX_KNOTS))
