# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Benchmarks of the paper's problems, with Ipopt's own timing split.

``mctraj bench`` prints what :func:`run_problem` measures; nothing here prints.
"""

import dataclasses
import pathlib
import re
import statistics
import tempfile
from typing import List, Optional, Tuple

from mctraj_planner.core import mechanism
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.core.types import PlanResult
from mctraj_planner.core.types import SolveStats

# The paper's problems: name -> (robot, gravity override).
BENCH_PROBLEMS = {'acrobot': ('acrobot', None), 'arm': ('arm', None), 'arm_nograv': ('arm', 0.0)}

_FACTORIZATIONS = re.compile(r'Number of trial factorizations performed:\s+(\d+)')
# A trial factorization Ipopt rejects (ESymSolverStatus: 1 singular, 2 wrong inertia) and
# repeats with a larger perturbation (delta_w, delta_c): the corrections.
_REJECTED = re.compile(r'^Factorization failed with retval = ([12])\s*$', re.MULTILINE)
_TIMER_CPU = re.compile(
    r'^\s*(\S[^.:]*?)\.*:\s+([-\d.e+]+)\s+\(sys:\s+([-\d.e+]+)\s+wall:')
_TIMER = re.compile(
    r'^\s*(\S[^.:]*?)\.*:\s+[-\d.e+]+\s+\(sys:\s+[-\d.e+]+\s+wall:\s+([-\d.e+]+)\)')


@dataclasses.dataclass
class BenchRun:
    """
    The solves of one benchmark problem.

    Attributes
    ----------
    problem : str
        Key of :data:`BENCH_PROBLEMS`.
    results : list of PlanResult
        The timed solves, in order (the first builds the problem).
    split : dict
        What :func:`instrumented_split` measured on one more solve.

    """

    problem: str
    results: List[PlanResult]
    split: dict


def instrumented_split(planner: Planner, request: PlanRequest) -> Tuple[PlanResult, dict]:
    """
    Solve once with Ipopt's timing statistics and factorization counts.

    Parameters
    ----------
    planner : Planner
        Knows the request's robot.
    request : PlanRequest
        Its ``options`` get Ipopt's output-file settings added.

    Returns
    -------
    result : PlanResult
    split : dict
        The wall time Ipopt spent in function evaluations (our callbacks plus
        the value copies of :mod:`.ipopt_c`), in the linear solver, the rest, and the
        number of factorizations (from Ipopt's detailed output, which this
        solve writes to a temporary file), with the trial factorizations
        Ipopt rejected and redid: ``inertia_corrections`` (wrong inertia: the
        Hessian is not positive definite on the constraints' null space, so
        Ipopt adds ``delta_w I``; Ipopt tries ``delta_w = 0`` first in every
        iteration, so each such iteration costs at least two) and
        ``singular_corrections`` (a singular matrix); then the CPU split of
        :func:`cpu_split` and the linear solver's CPU split of
        :func:`factorization_split`.

    """
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / 'ipopt.out'
        request.options = {**request.options, 'output_file': str(out), 'file_print_level': 6,
                           'print_timing_statistics': 'yes'}
        result = planner.plan(request)
        text = out.read_text(errors='replace')
    timers = {}
    for line in text.splitlines():
        m = _TIMER.match(line)
        if m:
            timers[m.group(1).strip()] = float(m.group(2))
    cpu = {}
    for line in text.splitlines():
        m = _TIMER_CPU.match(line)
        if m:
            cpu[m.group(1).strip()] = float(m.group(2)) + float(m.group(3))
    factorizations = sum(int(n) for n in _FACTORIZATIONS.findall(text))
    rejected = _REJECTED.findall(text)
    iterations = max(result.stats.iterations, 1)
    evals = timers.get('Function Evaluations', float('nan'))
    # MUMPS runs inside the augmented-system solves (its factorization timer stays 0).
    linear = timers.get('StdAugSystemSolverMultiSolve', float('nan'))
    return result, {
        'factorizations': factorizations,
        'factorizations_per_iteration': factorizations / iterations,
        'inertia_corrections': rejected.count('2'),
        'inertia_corrections_per_iteration': rejected.count('2') / iterations,
        'singular_corrections': rejected.count('1'),
        'time_function_evaluations_s': evals,
        'time_cyipopt_copies_s': evals - result.stats.time_callbacks,
        'time_linear_solver_s': linear,
        'time_ipopt_other_s': timers.get('OverallAlgorithm', float('nan')) - evals - linear,
        **cpu_split(cpu, result.stats),
        **factorization_split(cpu, factorizations),
    }


def factorization_split(cpu: dict, factorizations: int) -> dict:
    """
    Split the linear solver's CPU time into factorizations and back solves.

    Ipopt times its linear solves as a whole (``StdAugSystemSolverMultiSolve``)
    and the back solves within them (``LinearSystemBackSolve``); MUMPS's
    factorizations have no timer of their own (``LinearSystemFactorization``
    stays 0), so they are the whole less the back solves and the one symbolic
    analysis (``LinearSystemSymbolicFactorization``).

    Parameters
    ----------
    cpu : dict
        Ipopt's timers (user plus system CPU seconds) by name.
    factorizations : int
        Trial factorizations of the solve (rejected ones included).

    Returns
    -------
    dict
        ``cpu_factorizations_s``, ``cpu_per_factorization_ms`` (NaN without a
        factorization), ``cpu_backsolves_s`` and ``cpu_symbolic_s``.

    """
    linear = cpu.get('StdAugSystemSolverMultiSolve', float('nan'))
    backsolves = cpu.get('LinearSystemBackSolve', float('nan'))
    symbolic = cpu.get('LinearSystemSymbolicFactorization', 0.0)
    factoring = linear - backsolves - symbolic
    return {'cpu_factorizations_s': factoring,
            'cpu_per_factorization_ms': (1e3 * factoring / factorizations if factorizations
                                         else float('nan')),
            'cpu_backsolves_s': backsolves, 'cpu_symbolic_s': symbolic}


def cpu_split(cpu: dict, stats: SolveStats) -> dict:
    """
    Split the solve's CPU time: our callbacks, the value copies, the linear solver, the rest.

    The total is the one CPU-time measure of a solve, ``SolveStats.time_solve_cpu``
    (the process CPU time of the Ipopt solve, callbacks included), as the
    comparison suites use it; Ipopt's own timers give only the parts (its
    ``OverallAlgorithm`` CPU timer agrees with the total within a few ms).

    Parameters
    ----------
    cpu : dict
        Ipopt's timers (user plus system CPU seconds) by name.
    stats : SolveStats
        The solve's ``time_solve_cpu`` and ``time_callbacks_cpu`` (CPU seconds
        inside our callbacks).

    Returns
    -------
    dict
        ``cpu_total_s`` (``stats.time_solve_cpu``) and, in seconds and as a
        fraction of it, ``cpu_callbacks``, ``cpu_copies`` (Ipopt's function
        evaluations less our callbacks: the copies of x, the multipliers and
        the values between Ipopt and numpy and the calls through
        :mod:`.ipopt_c`), ``cpu_linear_solver`` and ``cpu_ipopt_other`` (the
        rest). Unlike wall times these hold on a loaded machine.

    """
    total = stats.time_solve_cpu
    callbacks = stats.time_callbacks_cpu
    evals = cpu.get('Function Evaluations', float('nan'))
    linear = cpu.get('StdAugSystemSolverMultiSolve', float('nan'))
    parts = {'cpu_callbacks': callbacks, 'cpu_copies': evals - callbacks,
             'cpu_linear_solver': linear, 'cpu_ipopt_other': total - evals - linear}
    out = {'cpu_total_s': total}
    for name, value in parts.items():
        out[f'{name}_s'] = value
        out[f'{name}_fraction'] = value / total if total > 0 else float('nan')
    return out


def run_problem(problem: str, repeat: int = 3, hessian: str = 'exact',
                planner: Optional[Planner] = None,
                options: Optional[dict] = None) -> BenchRun:
    """
    Solve a paper problem ``repeat`` times, then once instrumented.

    Parameters
    ----------
    problem : str
        Key of :data:`BENCH_PROBLEMS`.
    repeat : int
        Timed solves (at least one).
    hessian : str
        ``exact`` or ``lbfgs``.
    planner : Planner, optional
        A fresh one if None (so that the first solve builds the problem).
    options : dict, optional
        Ipopt options of every solve, over the robot's option set (``mctraj
        bench --option``; e.g. ``linear_solver``).

    Returns
    -------
    BenchRun

    """
    robot, gravity = BENCH_PROBLEMS[problem]
    planner = Planner() if planner is None else planner
    model = planner.robot(robot)

    # The paper's problems end free (issue 17: the robots' own default is rest), and problem A
    # starts from the paper's guess.
    guess = 'paper' if robot == 'acrobot' else 'auto'

    def request():
        return PlanRequest(robot=robot, goal_position=mechanism.default_goal(model),
                           gravity=gravity, hessian=hessian, terminal='free',
                           initial_guess=guess, solve_id=f'bench-{problem}',
                           options=dict(options or {}))

    results = [planner.plan(request()) for _ in range(max(1, repeat))]
    _, split = instrumented_split(planner, request())
    return BenchRun(problem=problem, results=results, split=split)


def figures(run: BenchRun) -> dict:
    """
    Return the figures of a benchmark run: medians over its timed solves and the split.

    Parameters
    ----------
    run : BenchRun
        What :func:`run_problem` measured.

    Returns
    -------
    dict
        ``problem``, ``repeat``, ``median_wall_time_s``, ``min_wall_time_s``,
        ``all_success``, ``iterations_all``, ``median_time_callbacks_s``,
        ``median_time_ipopt_s``, ``first_build_s``, ``repeat_build_s`` (nan
        for one solve), ``linear_solver`` (the one Ipopt ran, after
        :func:`~mctraj_planner.core.linsolve.kkt_solver_options` and any
        fallback) and the keys of :func:`instrumented_split`.

    """
    results = run.results
    walls = [r.stats.wall_time for r in results]
    return {
        'problem': run.problem, 'repeat': len(results),
        'median_wall_time_s': statistics.median(walls),
        'min_wall_time_s': min(walls), 'all_success': all(r.success for r in results),
        'iterations_all': [r.stats.iterations for r in results],
        'median_time_callbacks_s': statistics.median(r.stats.time_callbacks for r in results),
        'median_time_ipopt_s': statistics.median(r.stats.time_ipopt for r in results),
        'first_build_s': results[0].stats.time_build,
        'repeat_build_s': statistics.median(r.stats.time_build for r in results[1:])
        if len(results) > 1 else float('nan'),
        'linear_solver': str(results[0].stats.options.get('linear_solver', '')),
        **run.split,
    }
