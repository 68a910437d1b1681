# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The paper's comparison, reproduced: maximal against minimal coordinates (issue 11).

Three suites of solves, each a list of :class:`Job` (plain, picklable data) run
by :func:`run_job` in this process or spread over a process pool by
:func:`run_jobs` (the same jobs give the same iterates, iterations, costs and
statuses either way; only the timings differ):

``paper``
    Table I (acrobot swing-up) and Table II (arm reach, without gravity as in
    the paper and with gravity) in every formulation of :data:`FORMULATIONS`.
``robustness``
    Seeded random reachable goals for the arm under gravity (end-effector
    positions of random joint angles) and random acrobot start angles.
``scaling``
    Generated n-link chains (:func:`.chain.chain_urdf`) against the number of
    links at fixed knots and against the number of knots at fixed links, with
    the fitted exponents of time per iteration
    (:func:`.comparison_report.fit_exponent`).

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
from typing import Any, Callable, List, Optional, Sequence

from mctraj_planner.core import bench
from mctraj_planner.core import chain
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core.request_limits import MAX_TIMEOUT
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import JointStart, PlanRequest
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np

SUITES = ('paper', 'robustness', 'scaling')
# name -> (coordinates, hessian). The minimal formulation has no exact Hessian
# (core.minimal): limited memory is its best available.
FORMULATIONS = {
    'maximal_exact': ('maximal', 'exact'),
    'maximal_lbfgs': ('maximal', 'lbfgs'),
    'minimal_lbfgs': ('minimal', 'lbfgs'),
}
UNAVAILABLE = {
    'minimal_exact': 'not available: pinocchio 4.1 binds no second-order ABA/RNEA derivatives, '
                     'so minimal_lbfgs is the best available minimal formulation',
}
# The paper's problems: name -> (robot, gravity override, table).
PAPER_PROBLEMS = {
    'acrobot': ('acrobot', None, 'I'),
    'arm_nograv': ('arm', 0.0, 'II'),
    'arm': ('arm', None, 'II'),
}
DEFAULT_TIMEOUT = 300.0
# Per-solve limits of each suite in s of CPU time (Ipopt's max_cpu_time: the process's CPU
# time, so that the load of a shared machine does not decide which solves finish; the wall
# limit is request_limits.MAX_TIMEOUT). paper and robustness: above the slowest solve that
# converges (the maximal limited-memory acrobot, ~60 s), so a limit ends only solves that
# stall; scaling: its figures are per iteration, and 15 s gives the 32-link chain several. A
# full run with --jobs 2 then takes at most about 20-30 min on an idle 2-core machine.
SUITE_TIMEOUTS = {'paper': 240.0, 'robustness': 30.0, 'scaling': 15.0}
# The paper's problems as published: no terminal condition; the acrobot from the paper's guess.
PAPER_TERMINAL = 'free'
PAPER_GUESS = {'acrobot': 'paper'}
ROBUST_ARM_GOALS = 30
ROBUST_ACROBOT_STARTS = 10
ROBUST_SEED = 11
ROBUST_ARM_ANGLE = 1.2
ROBUST_ACROBOT_ANGLE = 0.5
SCALING_LINKS = (2, 4, 8, 16, 32)
SCALING_KNOTS = (51, 101, 201, 401)
SCALING_BASE_LINKS = 4
SCALING_BASE_KNOTS = 51
SCALING_DURATION = 1.0
SCALING_BEND = 1.2
SCALING_FORMULATIONS = ('maximal_exact', 'minimal_lbfgs')
# Ipopt's status Maximum_CpuTime_Exceeded.
IPOPT_CPU_LIMIT = -4
# The paper suite's cross-check: each of these started from the other's optimum.
CROSS = ('maximal_exact', 'minimal_lbfgs')


@dataclasses.dataclass(frozen=True)
class Job:
    """
    One benchmark configuration: plain data, so that it pickles to a worker.

    Attributes
    ----------
    suite, problem : str
        Suite and problem label (e.g. ``'paper'``, ``'acrobot'``).
    formulation : str
        Key of :data:`FORMULATIONS`.
    robot : str
        Shipped robot name, or the name of ``urdf``.
    goal : tuple of float
        End-effector goal (3,).
    gravity : float or None
        Gravity override (m/s^2 along -z).
    start : tuple of float or None
        Start joint angles (at rest); None for the robot's start.
    knots : int
        0 for the robot's default.
    duration : float
        0 for the robot's default.
    repeat : int
        Timed solves; the figures are their medians.
    instrument : bool
        Also one solve with Ipopt's timing statistics (factorizations, split);
        with ``repeat`` 1 and no ``trace`` that one solve gives every figure.
    trace : bool
        Keep the iteration history and trajectory of the first solve (plots).
    timeout : float
        Per-solve limit, s of CPU time (Ipopt's ``max_cpu_time``; the wall
        limit is ``request_limits.MAX_TIMEOUT``).
    urdf : str or None
        URDF text of a generated robot (``ee_link`` and ``ee_offset`` with it).
    ee_link : str or None
    ee_offset : tuple of float or None
    links : int
        Number of links (scaling suite; 0 otherwise).
    terminal : str
        ``PlanRequest.terminal`` (``''``: the robot's setting).
    initial_guess : str
        ``PlanRequest.initial_guess``.
    warm_from : str
        Key of :data:`FORMULATIONS` (or ``''``): first solve the problem in that
        formulation (untimed), then start this one from its joint trajectory
        (``PlanRequest.warm_start``; across coordinates the path is carried
        over, the torques restart from gravity compensation along it). The
        cross-check of :func:`paper_jobs`: local minimum or discretisation?

    """

    suite: str
    problem: str
    formulation: str
    robot: str
    goal: tuple
    gravity: Optional[float] = None
    start: Optional[tuple] = None
    knots: int = 0
    duration: float = 0.0
    repeat: int = 1
    instrument: bool = True
    trace: bool = False
    timeout: float = DEFAULT_TIMEOUT
    urdf: Optional[str] = None
    ee_link: Optional[str] = None
    ee_offset: Optional[tuple] = None
    links: int = 0
    terminal: str = ''
    initial_guess: str = 'auto'
    warm_from: str = ''


# --------------------------------------------------------------------------- robots


def chain_model(links: int, knots: int = SCALING_BASE_KNOTS,
                duration: float = SCALING_DURATION) -> mechanism.MechanismModel:
    """Return the :class:`MechanismModel` of :func:`.chain.chain_urdf` (ee at the tip)."""
    settings = {'ee_link': f'link{links}', 'ee_offset': [0.0, 0.0, chain.CHAIN_LENGTH / links],
                'knots': int(knots), 'duration': float(duration)}
    return mechanism.MechanismModel.from_urdf(chain.chain_urdf(links), settings)


# --------------------------------------------------------------------------- jobs


def paper_jobs(problems: Sequence[str] = tuple(PAPER_PROBLEMS),
               formulations: Sequence[str] = tuple(FORMULATIONS), repeat: int = 3,
               timeout: float = SUITE_TIMEOUTS['paper'], cross: bool = True) -> List[Job]:
    """
    Jobs of the ``paper`` suite: every problem in every formulation, and the cross-check.

    As in the paper: no terminal condition (``terminal`` free) and, for the
    acrobot, the paper's initial guess (``u(t) = 5 t``); the arm keeps its
    setting (interpolation towards an inverse-kinematics goal). The
    cross-check (``cross``, when both formulations of :data:`CROSS` are
    asked for) starts each of them from the other's optimum (``Job.warm_from``,
    one untimed solve each): if the maximal solve then reaches the minimal
    cost, the costs differed by local minima; if it climbs back, by the
    discretisation or the limits.

    Parameters
    ----------
    problems : sequence of str
        Keys of :data:`PAPER_PROBLEMS`.
    formulations : sequence of str
        Keys of :data:`FORMULATIONS`.
    repeat : int
        Timed solves per job (medians).
    timeout : float
        Per-solve limit, s of CPU time.
    cross : bool
        Add the cross-check jobs (after the others).

    Returns
    -------
    list of Job

    """
    jobs = []
    crossed = []
    for name in problems:
        robot, gravity, _ = PAPER_PROBLEMS[name]
        goal = tuple(float(v) for v in mechanism.default_goal(mechanism.load_robot(robot)))
        base = Job(suite='paper', problem=name, formulation='', robot=robot, goal=goal,
                   gravity=gravity, repeat=repeat, trace=True, timeout=timeout,
                   terminal=PAPER_TERMINAL, initial_guess=PAPER_GUESS.get(robot, 'auto'))
        jobs += [dataclasses.replace(base, formulation=form) for form in formulations]
        if cross and set(CROSS) <= set(formulations):
            crossed += [dataclasses.replace(base, formulation=form, warm_from=other, repeat=1,
                                            trace=False, instrument=False, initial_guess='warm')
                        for form, other in (CROSS, CROSS[::-1])]
    return jobs + crossed


def robustness_jobs(arm_goals: int = ROBUST_ARM_GOALS,
                    acrobot_starts: int = ROBUST_ACROBOT_STARTS,
                    formulations: Sequence[str] = ('maximal_exact', 'minimal_lbfgs'),
                    seed: int = ROBUST_SEED,
                    timeout: float = SUITE_TIMEOUTS['robustness']) -> List[Job]:
    """
    Jobs of the ``robustness`` suite, drawn from one seeded generator.

    Arm under gravity: goals at the end-effector position of joint angles
    uniform in +-``ROBUST_ARM_ANGLE`` rad (so every goal is reachable).
    Acrobot: start angles uniform within ``ROBUST_ACROBOT_ANGLE`` rad of
    hanging down (both joints), goal upright.

    Parameters
    ----------
    arm_goals, acrobot_starts : int
        Numbers of draws.
    formulations : sequence of str
        Keys of :data:`FORMULATIONS`.
    seed : int
        Of ``numpy.random.default_rng``.
    timeout : float
        Per-solve limit, s of CPU time.

    Returns
    -------
    list of Job

    """
    rng = np.random.default_rng(seed)
    arm = mechanism.load_robot('arm')
    acrobot = mechanism.load_robot('acrobot')
    cases = []
    for i in range(arm_goals):
        theta = rng.uniform(-ROBUST_ARM_ANGLE, ROBUST_ARM_ANGLE, arm.nj)
        goal = kinematics.end_effector_position(arm, kinematics.forward_kinematics(arm, theta))
        cases.append((f'arm_goal_{i:02d}', 'arm', tuple(float(v) for v in goal), None))
    goal = tuple(float(v) for v in mechanism.default_goal(acrobot))
    for i in range(acrobot_starts):
        start = acrobot.start_positions + rng.uniform(-ROBUST_ACROBOT_ANGLE,
                                                      ROBUST_ACROBOT_ANGLE, acrobot.nj)
        cases.append((f'acrobot_start_{i:02d}', 'acrobot', goal,
                      tuple(float(v) for v in start)))
    return [Job(suite='robustness', problem=name, formulation=form, robot=robot, goal=goal,
                start=start, instrument=False, timeout=timeout)
            for name, robot, goal, start in cases for form in formulations]


def scaling_jobs(links: Sequence[int] = SCALING_LINKS, knots: Sequence[int] = SCALING_KNOTS,
                 base_links: int = SCALING_BASE_LINKS, base_knots: int = SCALING_BASE_KNOTS,
                 formulations: Sequence[str] = SCALING_FORMULATIONS,
                 timeout: float = SUITE_TIMEOUTS['scaling']) -> List[Job]:
    """
    Jobs of the ``scaling`` suite: links at ``base_knots``, knots at ``base_links``.

    Each chain starts upright at rest under gravity and reaches the tip
    position of a uniform bend of ``SCALING_BEND`` rad in total, in
    ``SCALING_DURATION`` s.

    Parameters
    ----------
    links, knots : sequence of int
        The two sweeps.
    base_links, base_knots : int
        The fixed value of the other variable in each sweep.
    formulations : sequence of str
        Keys of :data:`FORMULATIONS`.
    timeout : float
        Per-solve limit, s of CPU time.

    Returns
    -------
    list of Job

    """
    shapes = [(n, base_knots) for n in links] + [(base_links, k) for k in knots]
    shapes = list(dict.fromkeys(shapes))
    jobs = []
    for n, k in shapes:
        model = chain_model(n, k)
        theta = np.full(n, SCALING_BEND / n)
        goal = kinematics.end_effector_position(model, kinematics.forward_kinematics(model, theta))
        for form in formulations:
            jobs.append(Job(
                suite='scaling', problem=f'chain{n}_N{k}', formulation=form, robot=model.name,
                goal=tuple(float(v) for v in goal), knots=k, duration=SCALING_DURATION,
                urdf=model.urdf, ee_link=f'link{n}', ee_offset=(0.0, 0.0, chain.CHAIN_LENGTH / n),
                links=n, timeout=timeout))
    return jobs


def suite_jobs(suite: str, **params: Any) -> List[Job]:
    """Jobs of a named suite; ``params`` go to its ``*_jobs`` function."""
    makers = {'paper': paper_jobs, 'robustness': robustness_jobs, 'scaling': scaling_jobs}
    if suite not in makers:
        raise MctrajError(ErrorCode.INVALID_REQUEST,
                          f'unknown suite {suite!r} (one of {", ".join(SUITES)})', field='suite')
    return makers[suite](**params)


# --------------------------------------------------------------------------- running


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
