# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
What the comparison reports beside its rows: the paper's figures, the differences, summaries.

The paper's published figures are data (:data:`PAPER_TABLES`,
:data:`PAPER_NOTES`), printed beside ours; :data:`DIFFERENCES` lists what
differs between our two formulations. :func:`robustness_summary` and
:func:`scaling_summary` (with :func:`fit_exponent`) condense the rows of
:func:`mctraj_planner.core.comparison.run_job`. Nothing here prints.
"""

import statistics
from typing import List, Sequence

from mctraj_planner.core.comparison_jobs import SCALING_BASE_KNOTS, SCALING_BASE_LINKS
import numpy as np

# The paper's published figures (Jackson, "Trajectory Optimization in Maximal
# Coordinates", Tables I and II), as printed. Keys as in our rows.
PAPER_TABLES = {
    'acrobot': {
        'minimal': {'n_variables': 504, 'n_constraints': 403, 'nnz_jac': 3606,
                    'jac_density': 0.018, 'iterations': 93, 'cost': 19683.0,
                    'wall_time_s': 6.54, 'time_per_iteration_ms': 70.0},
        'maximal': {'n_variables': 2514, 'n_constraints': 2391, 'nnz_jac': 45773,
                    'jac_density': 0.008, 'iterations': 388, 'cost': 429.0,
                    'wall_time_s': 13.5, 'time_per_iteration_ms': 145.0},
    },
    'arm_nograv': {
        'maximal': {'n_variables': 3942, 'n_constraints': 3567, 'nnz_jac': 84269,
                    'jac_density': 0.006, 'iterations': 235, 'cost': 140.0,
                    'wall_time_s': 39.17, 'time_per_iteration_ms': 167.0},
    },
}
PAPER_NOTES = (
    'Paper: Intel i7-1165G7; both of its formulations ran Ipopt with the limited-memory '
    'Hessian (no Hessian was supplied); acrobot tol = 1.0, constr_viol_tol = 1e-5; arm '
    'tol = 1e-2, constr_viol_tol = 1e-6. Ours: tol = constr_viol_tol = 1e-6 in every row.',
    "Table I's maximal-coordinate time per iteration (145 ms) divides the run time by the "
    'minimal-coordinate iteration count (13.5 s / 93); per its own 388 iterations it is '
    '13.5 s / 388 = 35 ms.',
    "The paper's nnz(jac) counts dense blocks including structural zeros; the structural "
    'counts of its formulation are 25727 (acrobot) and 47571 (arm). Ours are structural.',
    "The paper's minimal-coordinate model (implicit midpoint) did not match its maximal one "
    'exactly, so its minimal cost (19683) is not comparable with its maximal cost (429).',
    'The paper solved the arm without gravity only (with gravity it did not converge); its '
    'Table II has no minimal-coordinate column.',
    'The paper kept inert variables and rows (the start knots, an unused multiplier column); '
    'our sizes leave them out.',
)
DIFFERENCES = (
    'Same in both formulations: robot (URDF and settings), cost function and weights, '
    'end-effector goal box, effort limits, initial guess (translated: joint angles of the '
    'guessed poses, rates by differences, same torques; the joint forces of the maximal '
    'guess have no counterpart), Ipopt option set and tolerances.',
    'Dynamics: maximal = discrete Euler-Lagrange (variational integrator) with joint '
    'constraints, torques averaged over the two intervals at a knot; minimal = implicit '
    'midpoint on pinocchio ABA, torque of the interval. Both converge at second order to the '
    'same ODE, but the optima found differ (see the costs); the cross-check separates the '
    'discretisation from local minima.',
    'Step limit: maximal bounds the turn of every body per knot by max_joint_step / 2 '
    '(against the one-step flip of the maximal DEL); minimal bounds the step of every joint '
    'by max_joint_step. Relaxing the maximal limit did not lower its arm cost (measured).',
    'Angle and velocity limits: both bound the joint angles by the URDF position limits and '
    'the joint steps by the URDF velocity limits times h (maximal: through its joint-angle '
    'variables and rows, core/joint_limits.py).',
    'Hessian: maximal exact or limited-memory; minimal limited-memory only.',
)


def fit_exponent(x: Sequence[float], y: Sequence[float]) -> float:
    """
    Least-squares slope of ``log y`` against ``log x`` (``y ~ x^p``); nan if < 2 points.

    Parameters
    ----------
    x, y : sequence of float
        Positive values; pairs with a non-finite or non-positive member are left out.

    Returns
    -------
    float

    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if np.count_nonzero(ok) < 2 or np.unique(x[ok]).size < 2:
        return float('nan')
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def robustness_summary(rows: Sequence[dict]) -> List[dict]:
    """
    Success rate, median and worst iterations and time per set and formulation.

    Parameters
    ----------
    rows : list of dict
        :func:`run_job` results of the robustness suite.

    Returns
    -------
    list of dict
        One per (set, formulation): ``set`` (``arm`` or ``acrobot``),
        ``formulation``, ``count``, ``successes``, ``success_rate``,
        ``median_iterations``, ``worst_iterations``, ``median_time_s``,
        ``worst_time_s`` (wall) and ``median_cpu_s``, ``worst_cpu_s`` (process
        CPU time of the solve; over all solves, failed ones included).

    """
    groups = {}
    for row in rows:
        groups.setdefault((row['robot'], row['formulation']), []).append(row)
    out = []
    for (robot, form), group in groups.items():
        ran = [r for r in group if 'iterations' in r]
        its = [r['iterations'] for r in ran]
        times = [r['wall_time_s'] for r in ran]
        cpu = [r['cpu_solve_s'] for r in ran]
        successes = sum(1 for r in group if r['success'])
        out.append({
            'set': robot, 'formulation': form, 'count': len(group), 'successes': successes,
            'success_rate': successes / len(group),
            'median_iterations': statistics.median(its) if its else float('nan'),
            'worst_iterations': max(its) if its else float('nan'),
            'median_time_s': statistics.median(times) if times else float('nan'),
            'worst_time_s': max(times) if times else float('nan'),
            'median_cpu_s': statistics.median(cpu) if cpu else float('nan'),
            'worst_cpu_s': max(cpu) if cpu else float('nan')})
    return out


def scaling_summary(rows: Sequence[dict], base_links: int = SCALING_BASE_LINKS,
                    base_knots: int = SCALING_BASE_KNOTS) -> List[dict]:
    """
    Fitted exponents of CPU time per iteration against knots and against links.

    The times are process CPU times of the solves (``cpu_per_iteration_ms``,
    ``cpu_solve_s``), not wall times: on a shared machine a solve's share of a
    core changes during a sweep, and a wall-time fit measures that instead.

    Parameters
    ----------
    rows : list of dict
        :func:`run_job` results of the scaling suite.
    base_links, base_knots : int
        The fixed value of the other variable in each sweep.

    Returns
    -------
    list of dict
        One per formulation: ``formulation``, ``exponent_knots`` (at
        ``base_links``), ``exponent_links`` (at ``base_knots``), and the same
        for the total CPU time of the solve (``exponent_knots_total``,
        ``exponent_links_total``), for the parts of the CPU time per iteration
        that Ipopt's timers split off (``exponent_{knots,links}_callbacks``:
        our callbacks; ``exponent_{knots,links}_linear_solver``: the KKT
        factorizations and solves; nan without an instrumented solve) and for
        the KKT nonzeros (``exponent_{knots,links}_nnz_kkt``). Failed solves
        count (their time per iteration is still a measurement); refused ones
        are left out.

    """
    out = []
    for form in dict.fromkeys(r['formulation'] for r in rows):
        mine = [r for r in rows if r['formulation'] == form and 'iterations' in r]
        by_knots = sorted((r for r in mine if r['links'] == base_links), key=lambda r: r['knots'])
        by_links = sorted((r for r in mine if r['knots'] == base_knots), key=lambda r: r['links'])
        entry = {'formulation': form}
        for name, sweep, key in (('knots', by_knots, 'knots'), ('links', by_links, 'links')):
            xs = [r[key] for r in sweep]
            entry[f'exponent_{name}'] = fit_exponent(xs,
                                                     [r['cpu_per_iteration_ms'] for r in sweep])
            entry[f'exponent_{name}_total'] = fit_exponent(xs, [r['cpu_solve_s'] for r in sweep])
            for part in ('callbacks', 'linear_solver'):
                entry[f'exponent_{name}_{part}'] = fit_exponent(xs, [
                    r.get(f'cpu_{part}_s', float('nan')) / max(1, r['iterations'])
                    for r in sweep])
            entry[f'exponent_{name}_nnz_kkt'] = fit_exponent(xs, [r['nnz_kkt'] for r in sweep])
        out.append(entry)
    return out
