# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
``--resolve``: re-run logged requests through the current planner and compare.

:func:`resolve` re-runs each logged request through ``core.solve.Planner`` on
the robot as logged (URDF and settings from the file's metadata; the shipped
robot of that name if the file has none); :func:`compare` reports per solve
the differences in status, iterations, cost and the largest joint-angle
difference over all knots, and whether any exceeds its tolerance or the
status changed. Incomplete solves (no logged summary) are re-run but not
compared.
"""

import math

from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.log.plots import joint_arrays
from mctraj_planner.log.reader import solve_status
import numpy as np


def _finite(value):
    value = float(value)
    return value if math.isfinite(value) else None


def _logged_models(logs):
    """Robot models rebuilt from the files' metadata (the last file's record wins)."""
    from mctraj_planner.core.mechanism import MechanismModel

    models, notes = {}, []
    for log in logs:
        for name, record in log.robots.items():
            if not record.urdf:
                continue
            # The logged name, not the URDF's <robot name>: requests name the robot so.
            settings = dict(record.settings_dict(), name=name)
            try:
                models[name] = MechanismModel.from_urdf(record.urdf, settings)
            except MctrajError as exc:
                notes.append(f'{log.path}: robot {name!r} as logged does not load '
                             f'({exc.message}); the shipped robot is used')
    return models, notes


def max_joint_difference(logged, result):
    """
    Return the largest joint-angle difference between a logged and a new plan.

    Parameters
    ----------
    logged : trajectory_msgs.msg.JointTrajectory
        The logged plan.
    result : PlanResult
        The new plan.

    Returns
    -------
    float
        In radians; ``inf`` if the joints or knots do not match.

    """
    names, _, positions, _ = joint_arrays(logged)
    new = np.asarray(result.joint_positions, dtype=float)
    if sorted(names) != sorted(result.joint_names) or positions.shape != new.shape:
        return math.inf
    columns = [list(result.joint_names).index(name) for name in names]
    if not positions.size:
        return 0.0
    return float(np.max(np.abs(positions - new[:, columns])))


def compare(solve, result, error, cost_rtol, traj_atol, iter_tol):
    """
    Compare a re-solve with its logged outcome.

    Parameters
    ----------
    solve : LoggedSolve
        The logged solve.
    result : PlanResult or None
        The new plan (None if the request raised).
    error : MctrajError or None
        What the request raised.
    cost_rtol : float
        Largest relative cost difference that counts as the same, >= 0.
    traj_atol : float
        Largest joint-angle difference over all knots, rad, >= 0.
    iter_tol : int
        Largest difference in iteration count, >= 0.

    Returns
    -------
    dict
        JSON-safe: logged and new status, iterations and cost, the differences,
        ``ok`` and ``reasons`` (one line per exceeded tolerance).

    """
    summary = solve.summary
    row = {'file': solve.path, 'index': solve.index, 'robot': solve.robot,
           'solve_id': solve.solve_id, 'logged_status': solve_status(solve)}
    new_status, new_iter, new_cost = _new_outcome(result, error)
    row.update({'new_status': new_status, 'new_iterations': new_iter,
                'new_cost': _finite(new_cost), 'new_message': (
                    error.message if error is not None else result.message)})
    if summary is None:
        row.update({'ok': True, 'compared': False, 'reasons': ['no logged summary to compare'],
                    'logged_iterations': None, 'logged_cost': None, 'iteration_diff': None,
                    'cost_rel_diff': None, 'max_traj_diff': None})
        return row
    reasons = []
    logged_iter, logged_cost = int(summary.iterations), float(summary.cost)
    if new_status != row['logged_status']:
        reasons.append(f'status {row["logged_status"]} -> {new_status}')
    iteration_diff = new_iter - logged_iter
    if abs(iteration_diff) > iter_tol:
        reasons.append(f'iterations {logged_iter} -> {new_iter} (tolerance {iter_tol})')
    cost_diff = _cost_difference(logged_cost, new_cost, cost_rtol, reasons)
    traj_diff = None
    if solve.joint_trajectory is not None and solve.joint_trajectory.points:
        if result is None or not len(result.times):
            traj_diff = math.inf
        else:
            traj_diff = max_joint_difference(solve.joint_trajectory, result)
        if traj_diff > traj_atol:
            reasons.append(f'max joint-angle difference {traj_diff:.3g} rad > '
                           f'{traj_atol:g}')
    row.update({'ok': not reasons, 'compared': True, 'reasons': reasons,
                'logged_iterations': logged_iter, 'logged_cost': _finite(logged_cost),
                'iteration_diff': iteration_diff,
                'cost_rel_diff': None if cost_diff is None else _finite(cost_diff),
                'max_traj_diff': None if traj_diff is None else _finite(traj_diff)})
    if traj_diff is not None and not math.isfinite(traj_diff):
        row['max_traj_diff'] = 'mismatch'
    return row


def _new_outcome(result, error):
    """Return the re-solve's ``(status, iterations, cost)``: ``ok`` or its code's name."""
    if error is not None:
        return error.code.name, 0, math.nan
    status = 'ok' if bool(result.success) else ErrorCode(result.code).name
    return status, int(result.stats.iterations), float(result.stats.cost)


def _cost_difference(logged_cost, new_cost, cost_rtol, reasons):
    """
    Return the relative cost difference (inf: one cost is not finite; None: neither is).

    A difference over ``cost_rtol``, or a cost that became (not) finite, adds
    its line to ``reasons``.
    """
    if math.isfinite(logged_cost) and math.isfinite(new_cost):
        cost_diff = abs(new_cost - logged_cost) / max(abs(logged_cost), 1e-12)
        if cost_diff > cost_rtol:
            reasons.append(f'cost {logged_cost:.9g} -> {new_cost:.9g} (relative '
                           f'{cost_diff:.3g} > {cost_rtol:g})')
        return cost_diff
    if math.isfinite(logged_cost) != math.isfinite(new_cost):
        reasons.append(f'cost {logged_cost:.9g} -> {new_cost:.9g}')
        return math.inf
    return None


def resolve(logs, cost_rtol, traj_atol, iter_tol):
    """
    Re-run every logged request and compare; returns (rows, notes).

    Parameters
    ----------
    logs : list of SolveLogFile
        The files read.
    cost_rtol, traj_atol, iter_tol : float, float, int
        The tolerances of :func:`compare`.

    Returns
    -------
    rows : list of dict
        One :func:`compare` row per solve with a logged request.
    notes : list of str
        Robots that had to fall back to the shipped model, requests that
        could not be rebuilt.

    """
    from mctraj_planner.core.solve import Planner

    models, notes = _logged_models(logs)
    planner = Planner(robots=models.values())
    rows = []
    for log in logs:
        for solve in log.solves:
            if solve.request is None:
                notes.append(f'{solve.path}: solve {solve.index} has no logged request')
                continue
            result, error = None, None
            try:
                result = planner.plan(solve.plan_request())
            except MctrajError as exc:
                error = exc
            rows.append(compare(solve, result, error, cost_rtol, traj_atol, iter_tol))
    return rows, notes
