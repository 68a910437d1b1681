# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The paper's comparison, reproduced: maximal against minimal coordinates (issue 11).

Three suites of solves, each a list of :class:`~.comparison_jobs.Job` (plain,
picklable data: ``paper``, ``robustness`` and ``scaling``, made by
:mod:`.comparison_jobs`), run by :func:`run_job` in this process or spread
over a process pool by :func:`run_jobs` (the same jobs give the same iterates,
iterations, costs and statuses either way; only the timings differ).

Both formulations use the same robot settings (cost weights, goal tolerance,
joint-step limit, initial guess) and the same Ipopt option set
(``config/solver``), so the tolerances are the same. What differs is listed in
:data:`.comparison_report.DIFFERENCES`. The paper's published figures are data
(:mod:`.comparison_report`), printed beside ours; nothing here prints.
"""

import concurrent.futures
import dataclasses
import os
import statistics
import time
from typing import Callable, List, Optional, Sequence

from mctraj_planner.core import bench
from mctraj_planner.core import mechanism
from mctraj_planner.core.comparison_jobs import FORMULATIONS, Job, PAPER_GUESS
from mctraj_planner.core.request_limits import MAX_TIMEOUT
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import JointStart, PlanRequest
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np

# Ipopt's status Maximum_CpuTime_Exceeded.
IPOPT_CPU_LIMIT = -4


def _request(job, planner, formulation=None, warm_start=None):
    """Build the job's request (in ``formulation`` instead, with the guess the job would use)."""
    form = formulation or job.formulation
    coordinates, hessian = FORMULATIONS[form]
    model = planner.robot(job.robot)
    start = None
    if job.start is not None:
        start = JointStart(names=model.joint_names, positions=np.array(job.start))
    guess = job.initial_guess
    if formulation is not None and guess == 'warm':
        guess = PAPER_GUESS.get(job.robot, 'auto')
    return PlanRequest(robot=job.robot, goal_position=np.array(job.goal), start=start,
                       duration=job.duration, knots=job.knots, timeout=MAX_TIMEOUT,
                       options={'max_cpu_time': float(job.timeout)},
                       hessian=hessian, coordinates=coordinates, gravity=job.gravity,
                       terminal=job.terminal, initial_guess=guess, warm_start=warm_start,
                       solve_id=f'{job.suite}-{job.problem}-{form}')


def _status(result):
    """Return the row status: the result code, ``cpu_limit`` at Ipopt's max_cpu_time."""
    if result.stats.solver_status == IPOPT_CPU_LIMIT:
        return 'cpu_limit'
    return result.code.name.lower()


def run_job(job: Job) -> dict:
    """
    Solve one job in this process; returns its figures as a plain dict.

    Parameters
    ----------
    job : Job
        The configuration.

    Returns
    -------
    dict
        The job's fields; ``status``, ``success``, ``iterations``, ``cost``,
        ``ee_error``, ``max_violation``, ``n_variables``, ``n_constraints``,
        ``nnz_jac``, ``nnz_hess``, ``nnz_kkt`` (Jacobian, Hessian lower triangle
        and the diagonal), ``jac_density``; medians over the timed solves (just
        the first when it fails: a failed solve is not repeated and gets no
        instrumented solve, it would only end at its status or limit again) of
        ``wall_time_s``, ``time_solve_s`` (callbacks plus Ipopt),
        ``time_callbacks_s``, ``time_ipopt_s`` and ``time_per_iteration_ms``
        (solve time / iterations), and the same in process CPU time, which
        holds on a loaded machine: ``cpu_solve_s`` (the Ipopt solve,
        callbacks included: ``SolveStats.time_solve_cpu``) and
        ``cpu_per_iteration_ms``; with ``instrument`` the keys of
        ``bench.instrumented_split``; with ``trace`` the ``trace`` dict
        (iterations, times, end-effector path, torques); ``cpu_time_s``, this
        process's CPU time for the whole job (every solve). A request the core
        refuses gives ``status`` = its error code and no figures; a solve
        ended by the CPU-time limit gives ``status`` ``cpu_limit``.

    """
    cpu_start = time.process_time()
    planner = Planner()
    if job.urdf is not None:
        settings = {'ee_link': job.ee_link, 'ee_offset': list(job.ee_offset)}
        planner.add_robot(mechanism.MechanismModel.from_urdf(job.urdf, settings))
    out = dataclasses.asdict(job)
    out.pop('urdf')
    out['coordinates'], out['hessian'] = FORMULATIONS[job.formulation]
    iterations = []
    try:
        results, split = _solves(job, planner, out, iterations)
    except MctrajError as exc:
        out.update({'status': exc.code.name.lower(), 'success': False, 'message': exc.message})
        return out
    out.update(_figures(results))
    out.update(split)
    out['cpu_time_s'] = time.process_time() - cpu_start
    if job.trace:
        out['trace'] = _trace(job, results[0], iterations)
    return out


def _solves(job, planner, out, iterations):
    """
    Run the solves of one job (:func:`run_job`); return ``(results, split)``.

    The warm-start solve first (its figures go into ``out``), then one
    instrumented solve, or ``job.repeat`` timed ones (the first one's
    iterations appended to ``iterations``) and an instrumented one after a
    success; a failed solve is not repeated. ``split`` holds the keys of
    ``bench.instrumented_split`` (empty without ``instrument``).
    """
    split = {}
    results = []
    warm = None
    if job.warm_from:
        warm = planner.plan(_request(job, planner, formulation=job.warm_from))
        out.update(warm_from_status=warm.code.name.lower(),
                   warm_from_iterations=warm.stats.iterations, warm_from_cost=warm.stats.cost)
    if job.instrument and job.repeat <= 1 and not job.trace:
        # One solve gives every figure (its timings include Ipopt's output file).
        result, split = bench.instrumented_split(planner,
                                                 _request(job, planner, warm_start=warm))
        return [result], split
    for i in range(max(1, job.repeat)):
        results.append(planner.plan(
            _request(job, planner, warm_start=warm),
            on_iteration=iterations.append if i == 0 else None))
        if not results[0].success:
            # A failed solve repeats identically (to its limit): one run measures it.
            break
    if job.instrument and results[0].success:
        split = bench.instrumented_split(planner, _request(job, planner, warm_start=warm))[1]
    return results, split


def _figures(results):
    """Return the row figures of a job's solves (:func:`run_job`): the first's, medians."""
    first = results[0]
    s = first.stats
    solve = [r.stats.time_callbacks + r.stats.time_ipopt for r in results]
    cpu_solve = statistics.median(r.stats.time_solve_cpu for r in results)
    return {
        'status': _status(first), 'success': all(r.success for r in results),
        'message': first.message, 'iterations': s.iterations, 'cost': s.cost,
        'ee_error': s.ee_error, 'max_violation': s.max_violation, 'fidelity': s.fidelity,
        'n_variables': s.n_variables, 'n_constraints': s.n_constraints, 'nnz_jac': s.nnz_jac,
        'nnz_hess': s.nnz_hess, 'nnz_kkt': s.nnz_jac + s.nnz_hess + s.n_variables
        + s.n_constraints, 'jac_density': s.nnz_jac / max(1, s.n_variables * s.n_constraints),
        'iterations_all': [r.stats.iterations for r in results],
        'wall_time_s': statistics.median(r.stats.wall_time for r in results),
        'time_solve_s': statistics.median(solve),
        'time_callbacks_s': statistics.median(r.stats.time_callbacks for r in results),
        'time_ipopt_s': statistics.median(r.stats.time_ipopt for r in results),
        'time_per_iteration_ms': 1e3 * statistics.median(solve) / max(1, s.iterations),
        'cpu_solve_s': cpu_solve, 'cpu_per_iteration_ms': 1e3 * cpu_solve / max(1, s.iterations),
    }


def _trace(job, first, iterations):
    """Return the ``trace`` of a job (:func:`run_job`): its iterations and its plan."""
    return {
        'iteration': [it.iteration for it in iterations],
        'objective': [it.objective for it in iterations],
        'inf_pr': [it.inf_pr for it in iterations],
        'inf_du': [it.inf_du for it in iterations],
        'restoration': [it.restoration for it in iterations],
        'times': first.times.tolist(), 'ee_positions': first.ee_positions.tolist(),
        'torques': first.torques.tolist(),
        'actuated_joint_names': list(first.actuated_joint_names),
        'goal': list(job.goal)}


def default_jobs_count() -> int:
    """Return the number of cores this process may use (the ``--jobs`` default)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def run_jobs(jobs: Sequence[Job], workers: int = 1,
             on_result: Optional[Callable[[dict], None]] = None) -> List[dict]:
    """
    Run jobs serially (``workers`` 1) or over a process pool; results in job order.

    Every job builds its own planner, so a job's iterates do not depend on the
    others or on the worker it lands on.

    Parameters
    ----------
    jobs : sequence of Job
        What to solve.
    workers : int
        Processes (>= 1).
    on_result : callable, optional
        Called with each result as it is collected, in job order (progress).

    Returns
    -------
    list of dict
        :func:`run_job` of each job.

    """
    jobs = list(jobs)
    workers = int(workers)
    if workers < 1:
        raise MctrajError(ErrorCode.INVALID_REQUEST, f'jobs must be >= 1, got {workers}',
                          field='jobs')
    report = on_result or (lambda row: None)
    rows = []
    if workers == 1 or len(jobs) <= 1:
        for job in jobs:
            rows.append(run_job(job))
            report(rows[-1])
        return rows
    with concurrent.futures.ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        for row in pool.map(run_job, jobs):
            rows.append(row)
            report(row)
    return rows
