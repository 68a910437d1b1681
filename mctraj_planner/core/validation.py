# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Validation of a solved plan: the goal, the constraints, a forward simulation, the limits.

:func:`validate_plan` runs the checks a plan must pass before a solve is
called a success (issue 4 item 7); :func:`check_limits` holds the joint
angles, rates and torques to the URDF limits and the terminal mode (issue 17
item 3); :func:`active_limits` names the limits at their bound and
:func:`worst_constraint` the most violated constraint, for the message of a
failed solve.
"""

from typing import Callable, List, TYPE_CHECKING

from mctraj_planner.core import joint_limits
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import quaternion as quat
from mctraj_planner.core import simulate
from mctraj_planner.core.request import Prepared
from mctraj_planner.core.types import Validation
from mctraj_planner.errors import MctrajError
import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.nlp import TrajectoryProblem

MAX_VIOLATION = 1e-6
SIM_CHECK_TOL = 1e-2
SIM_CHECK_FRACTION = 0.25
# The rollout of the check restarts from the plan's own poses every SIM_SEGMENT_TIME s (the
# variational integrator's: it starts from any two knots). An open-loop arm holding a pose
# against gravity diverges exponentially: on the Kinova of the robot suite (issue 9), with its
# 7.4 s horizon, a rollout of a converged plan grew from 1e-14 rad to 6e-2 rad over its first
# quarter, about 30x every 0.22 s, so no plan, however exact, passed the check there. A segment
# of 0.5 s amplifies about 2000x; the shipped robots' quarters (0.25 s, 0.5 s) are one segment.
SIM_SEGMENT_TIME = 0.5
# Limits hold beyond the solver's tolerance: the angle rows meet constr_viol_tol (1e-6), i.e.
# the angle read from the attitudes is within 2e-6 rad of the bounded angle variable; ten times
# that is the slack of plan validation (rad, per interval for velocities, relative for efforts).
LIMIT_TOL = 2e-5


def validate_plan(model: mechanism.MechanismModel, prep: Prepared, x: np.ndarray,
                  u: np.ndarray, angles: np.ndarray, violation: float,
                  simulator: Callable = simulate.simulate) -> Validation:
    """
    Run the checks of issue 4 item 7; returns a :class:`Validation`.

    ``simulator(model, x0, x1, u, h) -> (poses, ...)`` is the forward simulation
    of the formulation's own integrator: the variational integrator for maximal
    coordinates, ``MinimalProblem.simulate`` (implicit midpoint) for minimal ones.
    """
    failures = []
    ee_error = float(np.linalg.norm(kinematics.end_effector_position(model, x[-1]) - prep.goal))
    if not ee_error <= prep.tolerance:
        failures.append(f'end-effector error {ee_error:.3e} m exceeds the goal tolerance '
                        f'{prep.tolerance:.1e} m')
    if prep.orientation is not None:
        rot_err = float(np.linalg.norm(quat.mul(quat.conj(prep.orientation),
                                                x[-1, model.ee_body, 3:])[1:]))
        if not rot_err <= prep.tolerance:
            failures.append(f'end-effector attitude error {rot_err:.3e} exceeds the tolerance')
    if not violation <= MAX_VIOLATION:
        failures.append(f'max constraint violation {violation:.3e} exceeds {MAX_VIOLATION:.0e}')
    step = float(np.max(np.abs(np.diff(angles, axis=0)))) if len(angles) > 1 else 0.0
    max_step = float(model.settings['max_joint_step'])
    if not step <= max_step:
        failures.append(f'a joint moves {step:.3f} rad between two knots (limit {max_step} rad)')
    k = max(3, int(np.ceil(SIM_CHECK_FRACTION * (prep.knots - 1))) + 1)
    try:
        sim_error = _rollout_error(model, x, u, angles, prep.h, k, simulator)
    except MctrajError as exc:
        sim_error = float('inf')
        failures.append(f'forward simulation of the plan failed: {exc.message}')
    if not sim_error <= SIM_CHECK_TOL:
        failures.append(f'forward simulation departs from the plan by {sim_error:.3e} rad '
                        f'(limit {SIM_CHECK_TOL:.0e}) over the first quarter')
    limits = check_limits(model, angles, u, prep.h, prep.velocity_scaling, prep.terminal)
    failures.extend(limits['failures'])
    return Validation(ok=not failures, ee_error=ee_error, max_violation=violation,
                      max_joint_step=step, sim_error=sim_error,
                      position_excess=limits['position'], velocity_excess=limits['velocity'],
                      effort_excess=limits['effort'], final_speed=limits['final_speed'],
                      failures=failures)


def _rollout_error(model, x, u, angles, h, k, simulator):
    """
    Largest joint-angle gap between the plan and the simulation of its torques over knots 0..k-1.

    The variational integrator (:func:`simulate.simulate`) restarts from the
    plan's poses at two consecutive knots every :data:`SIM_SEGMENT_TIME` s, so
    that the check measures the plan's dynamics, not the open-loop instability
    of a pose held against gravity; another formulation's simulator (the
    minimal one starts only from its problem's start) rolls out in one piece.
    """
    if simulator is simulate.simulate:
        step = max(2, int(SIM_SEGMENT_TIME / h + 1e-9))
    else:
        step = k - 1
    error = 0.0
    for first in range(0, k - 1, step):
        last = min(first + step, k - 1)
        if last - first < 2 and first > 0:
            break  # one interval from the plan's own two knots: nothing simulated
        xs, _ = simulator(model, x[first], x[first + 1], u[first:last], h)
        gap = kinematics.joint_angles(model, xs, reference=angles[first]) - angles[first:last + 1]
        error = max(error, float(np.max(np.abs(gap))))
    return error


def _worst(excess, names, what, unit, tol):
    """Largest excess over a limit, and a failure line naming the joint if beyond tol."""
    flat = np.max(excess, axis=0) if excess.ndim > 1 else excess
    j = int(np.argmax(flat))
    worst = float(max(flat[j], 0.0))
    line = (f'joint {names[j]!r} leaves its {what} by {worst:.3g} {unit}'
            if worst > tol else None)
    return worst, line


def check_limits(model: mechanism.MechanismModel, angles: np.ndarray, torques: ArrayLike,
                 h: float, scaling: float = 1.0, terminal: str = 'free') -> dict:
    """
    Check a plan against the URDF limits and the terminal mode (issue 17 item 3).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    angles : ndarray, shape (N, nj)
        Joint angles tracked through their winding.
    torques : array_like, shape (N-1, nu)
        Planned torques.
    h : float
        Time step, s.
    scaling : float
        ``max_velocity_scaling`` the plan was made with; the planned intervals
        (all but the start's, which the request gives) are held to it.
    terminal : str
        ``'rest'`` also requires the last interval to stand still.

    Returns
    -------
    dict
        ``position`` (rad), ``velocity`` (rad/s), ``effort`` (N m): the largest
        excess over a limit (0 inside); ``final_speed`` (rad/s); ``failures``:
        one line per limit left by more than :data:`LIMIT_TOL` (relative for
        efforts), naming the joint and the amount.

    """
    failures = []
    lower, upper = joint_limits.position_bounds(model)
    excess = np.maximum(angles - upper, lower - angles)
    position, line = _worst(excess, model.joint_names, 'position limits', 'rad', LIMIT_TOL)
    failures += [line] if line else []
    rates = joint_limits.interval_rates(angles, h)
    vmax = joint_limits.velocity_limit(model, scaling)
    excess = np.abs(rates[1:]) - vmax if len(rates) > 1 else np.zeros((1, model.nj))
    velocity, line = _worst(excess, model.joint_names, 'velocity limit', 'rad/s', LIMIT_TOL / h)
    failures += [line] if line else []
    limit = np.where(np.isfinite(model.effort_limit), model.effort_limit, np.inf)
    excess = np.abs(np.asarray(torques)) - limit
    effort, line = _worst(excess if excess.size else np.zeros(1), model.actuated_names or ('',),
                          'effort limit', 'N m', LIMIT_TOL * max(1.0, float(np.min(limit))))
    failures += [line] if line else []
    final = np.abs(rates[-1])
    final_speed = float(np.max(final))
    if terminal == 'rest' and final_speed * h > LIMIT_TOL:
        j = int(np.argmax(final))
        failures.append(f'the plan ends moving (rest was asked): joint '
                        f'{model.joint_names[j]!r} at {final_speed:.3g} rad/s over the last '
                        'interval')
    return {'position': position, 'velocity': velocity, 'effort': effort,
            'final_speed': final_speed, 'failures': failures}


def active_limits(problem: 'TrajectoryProblem', z: np.ndarray, c: np.ndarray, lb: np.ndarray,
                  ub: np.ndarray, cl: np.ndarray, cu: np.ndarray,
                  tol: float = 1e-6) -> List[str]:
    """Names of the joint position and velocity limits at or beyond their bound at z."""
    names = problem.model.joint_names
    out = []
    theta = z[problem.idx_theta[2:]]
    lo, hi = lb[problem.idx_theta[2:]], ub[problem.idx_theta[2:]]
    at = (theta <= lo + tol) | (theta >= hi - tol)
    out += [f'{names[j]} position' for j in np.flatnonzero(np.any(at, axis=0))]
    rows = problem.row_joint_step[:-1] if problem.terminal == 'rest' else problem.row_joint_step
    at = (c[rows] <= cl[rows] + tol) | (c[rows] >= cu[rows] - tol)
    at &= cu[rows] < joint_limits.WINDING_STEP
    out += [f'{names[j]} velocity' for j in np.flatnonzero(np.any(at, axis=0))]
    return out


# What each constraint block of nlp.TrajectoryProblem holds, for a failure message: its rows'
# description, what its second axis counts (bodies or joints) and the knot of its first row
# (None: the last knot only).
CONSTRAINT_TEXT = {
    'del': ('dynamics (DEL residual, eq. (25))', 'body', 1),
    'joint': ('revolute joint constraint (eq. (22))', 'joint', 2),
    'norm': ('unit quaternion norm', 'body', 2),
    'step': ('attitude-step limit', 'body', 1),
    'goal': ('end-effector goal position (eq. (29))', None, None),
    'goal_rot': ('end-effector goal attitude', None, None),
    'angle': ('joint angle (position limits)', 'joint', 2),
    'joint_step': ('joint step (velocity limits)', 'joint', 2),
}


def worst_constraint(problem: 'TrajectoryProblem', c: np.ndarray, cl: np.ndarray,
                     cu: np.ndarray) -> str:
    """
    Say which constraint is the most violated at the end of a failed solve.

    Parameters
    ----------
    problem : TrajectoryProblem
        Its ``blocks`` number the rows.
    c, cl, cu : ndarray, shape (m,)
        Constraint values and bounds.

    Returns
    -------
    str
        E.g. ``largest constraint violation 3.1e-03 in the dynamics (DEL
        residual, eq. (25)) at knot 17, body 'link3'``; empty if every row
        holds within the solver tolerance.

    """
    excess = np.where(np.isfinite(c), np.maximum(cl - c, c - cu), np.inf)
    best = None
    for block in problem.blocks:
        rows = np.asarray(block.rows)
        worst = np.max(excess[rows]) if rows.size else -np.inf
        if best is None or worst > best[0]:
            best = (worst, block, np.unravel_index(int(np.argmax(excess[rows])), rows.shape))
    if best is None or not best[0] > MAX_VIOLATION:
        return ''
    worst, block, where = best
    text, axis, first = CONSTRAINT_TEXT.get(block.name, (block.name, None, None))
    out = (f'largest constraint violation {worst:.1e} in the {text}' if np.isfinite(worst)
           else f'a non-finite value in the {text}')
    if first is None:
        return out + ' at the last knot'
    out += f' at knot {int(where[0]) + first}'
    if axis is not None and len(where) > 1:
        model = problem.model
        names = model.link_names if axis == 'body' else model.joint_names
        out += f', {axis} {names[int(where[1])]!r}'
    return out
