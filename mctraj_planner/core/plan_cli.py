# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Handlers of ``mctraj plan`` and ``mctraj bench`` (offline, no ROS graph).

Human-readable text goes to stderr; ``--json`` prints one object on stdout.
"""

import json
import math
import pathlib
import re
import statistics
import sys
import tempfile
import time

from mctraj_planner.core import mechanism
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_ENVIRONMENT = 0, 1, 2, 3

# The paper's problems: (name, robot, gravity override).
BENCH_PROBLEMS = {'acrobot': ('acrobot', None), 'arm': ('arm', None), 'arm_nograv': ('arm', 0.0)}

_FACTORIZATIONS = re.compile(r'Number of trial factorizations performed:\s+(\d+)')
_TIMER = re.compile(
    r'^\s*(\S[^.:]*?)\.*:\s+[-\d.e+]+\s+\(sys:\s+[-\d.e+]+\s+wall:\s+([-\d.e+]+)\)')


def _err(text):
    print(text, file=sys.stderr)


def _option_value(text):
    # Ipopt tells integer from real options: '3' is an int, '3.0' or '1e-8' a real.
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def parse_options(pairs):
    """``['tol=1e-8', 'mu_strategy=monotone']`` -> ``{'tol': 1e-08, ...}``."""
    options = {}
    for pair in pairs:
        name, sep, value = pair.partition('=')
        if not sep or not name:
            raise MctrajError(ErrorCode.INVALID_REQUEST,
                              f'Ipopt option {pair!r} is not NAME=VALUE', option=pair)
        options[name.strip()] = _option_value(value.strip())
    return options


def summary_dict(result):
    """Return the JSON form of a result's figures (issue 4 item 6 keys first)."""
    s = result.stats
    return {
        'robot': result.robot, 'status': result.code.name.lower(), 'success': result.success,
        'iterations': s.iterations, 'wall_time_s': s.wall_time, 'cost': s.cost,
        'ee_error': s.ee_error, 'max_violation': s.max_violation,
        'n_variables': s.n_variables, 'n_constraints': s.n_constraints,
        'nnz_jac': s.nnz_jac, 'nnz_hess': s.nnz_hess, 'solver_status': s.solver_status,
        'solver_status_text': s.solver_status_text, 'message': result.message,
        'time_build_s': s.time_build, 'time_guess_s': s.time_guess,
        'regularised_iterations': s.regularised_iterations, 'time_callbacks_s': s.time_callbacks,
        'time_ipopt_s': s.time_ipopt, 'knots': int(result.times.size),
        'duration_s': float(result.times[-1]),
        'validation': {'ok': result.validation.ok,
                       'max_joint_step': result.validation.max_joint_step,
                       'sim_error': result.validation.sim_error,
                       'failures': list(result.validation.failures)},
    }


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def _print_json(obj):
    print(json.dumps(_json_safe(obj), sort_keys=False))


def _human(result):
    s = result.stats
    head = 'OK' if result.success else result.code.name
    return (f'{result.robot}: {head} - {result.message}\n'
            f'  {s.iterations} iterations, {s.wall_time:.3f} s (build {s.time_build:.3f}, '
            f'guess {s.time_guess:.3f}, '
            f'callbacks {s.time_callbacks:.3f}, Ipopt {s.time_ipopt:.3f}); cost {s.cost:.6g}; '
            f'ee error {s.ee_error:.2e} m; max violation {s.max_violation:.1e}\n'
            f'  {s.n_variables} variables, {s.n_constraints} constraints, '
            f'nnz(jac) {s.nnz_jac}, nnz(hess) {s.nnz_hess}')


def _request_from_args(args, planner):
    if args.urdf:
        if not args.ee_link:
            raise MctrajError(ErrorCode.INVALID_REQUEST, '--urdf needs --ee-link')
        settings = mechanism.default_settings(args.urdf)
        settings['ee_link'] = args.ee_link
        if args.ee_offset is not None:
            settings['ee_offset'] = list(args.ee_offset)
        model = mechanism.MechanismModel.from_urdf(args.urdf, settings)
        planner.add_robot(model)
    elif args.robot:
        if args.ee_link or args.ee_offset is not None:
            raise MctrajError(ErrorCode.INVALID_REQUEST, '--ee-link/--ee-offset go with --urdf')
        model = planner.robot(args.robot) if '/' not in args.robot and not args.robot.endswith(
            ('.yaml', '.yml')) else mechanism.load_robot(args.robot)
        planner.add_robot(model)
    else:
        raise MctrajError(ErrorCode.INVALID_REQUEST, 'give --robot NAME or --urdf FILE')
    goal = args.goal if args.goal is not None else mechanism.default_goal(model)
    if goal is None:
        raise MctrajError(ErrorCode.INVALID_REQUEST,
                          f'robot {model.name!r} has no default goal: give --goal X Y Z')
    return model, PlanRequest(
        robot=model.name, goal_position=np.array(goal, dtype=float),
        goal_orientation=None if args.orientation is None else np.array(args.orientation),
        duration=args.duration, knots=args.knots, timeout=args.timeout,
        hessian=args.hessian or ('lbfgs' if args.coordinates == 'minimal' else 'exact'),
        coordinates=args.coordinates, initial_guess=args.initial_guess, gravity=args.gravity,
        options=parse_options(args.option), solve_id=f'cli-{time.time_ns()}')


def run_plan(args):
    """``mctraj plan``: one offline solve; exit 0 on success, 1 if it failed."""
    planner = Planner()
    try:
        model, request = _request_from_args(args, planner)
    except MctrajError as exc:
        _err(f'mctraj plan: {exc}')
        if args.json:
            _print_json({'success': False, 'status': exc.code.name.lower(),
                         'message': exc.message})
        return EXIT_USAGE
    iterations = []

    def on_iteration(info):
        iterations.append(info)
        if args.verbose:
            _err(f'  iter {info.iteration:4d}  f {info.objective:12.6e}  inf_pr {info.inf_pr:.2e}'
                 f'  inf_du {info.inf_du:.2e}  lg(mu) {math.log10(max(info.mu, 1e-300)):5.1f}'
                 f'  alpha {info.alpha_pr:.2e}')

    try:
        outcome = planner.plan(request, on_iteration=on_iteration)
    except MctrajError as exc:
        outcome = exc
    if args.mcap:
        code = _write_mcap(args.mcap, request, outcome, model, iterations)
        if code:
            return code
    if isinstance(outcome, MctrajError):
        _err(f'mctraj plan: {outcome}')
        if args.json:
            _print_json({'robot': request.robot, 'success': False,
                         'status': outcome.code.name.lower(), 'message': outcome.message})
        return EXIT_USAGE
    _err(_human(outcome))
    if args.json:
        _print_json(summary_dict(outcome))
    return EXIT_OK if outcome.success else EXIT_FAILED


def _write_mcap(path, request, outcome, model, iterations):
    try:
        from mctraj_planner.log.writer import SolveLog
        with SolveLog.to_file(path) as log:
            log.add_robot(model.name, model.urdf, mechanism.thaw(model.settings))
            log.record_plan(request, outcome, model=model, iterations=iterations)
            if log.last_error:
                raise OSError(log.last_error)
    except (OSError, MctrajError) as exc:
        _err(f'mctraj plan: cannot write {path}: {exc}')
        return EXIT_ENVIRONMENT
    _err(f'solve log written to {path}')
    return EXIT_OK


def instrumented_split(planner, request):
    """
    Solve once with Ipopt's timing statistics and factorization counts.

    Returns the result and a dict with the wall time Ipopt spent in function
    evaluations (our callbacks plus cyipopt's value copies), in the linear
    solver, and the number of factorizations (from Ipopt's detailed output,
    which this solve writes to a temporary file).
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
    factorizations = sum(int(n) for n in _FACTORIZATIONS.findall(text))
    evals = timers.get('Function Evaluations', float('nan'))
    # MUMPS runs inside the augmented-system solves (its factorization timer stays 0).
    linear = timers.get('StdAugSystemSolverMultiSolve', float('nan'))
    return result, {
        'factorizations': factorizations,
        'factorizations_per_iteration': factorizations / max(result.stats.iterations, 1),
        'time_function_evaluations_s': evals,
        'time_cyipopt_copies_s': evals - result.stats.time_callbacks,
        'time_linear_solver_s': linear,
        'time_ipopt_other_s': timers.get('OverallAlgorithm', float('nan')) - evals - linear,
    }


def run_bench(args):
    """``mctraj bench``: the paper's problems; medians over ``--repeat`` solves."""
    names = args.robot or list(BENCH_PROBLEMS)
    report = {}
    for name in names:
        robot, gravity = BENCH_PROBLEMS[name]
        planner = Planner()
        model = planner.robot(robot)

        def request():
            return PlanRequest(robot=robot, goal_position=mechanism.default_goal(model),
                               gravity=gravity, hessian=args.hessian, solve_id=f'bench-{name}')

        results = [planner.plan(request()) for _ in range(max(1, args.repeat))]
        first = results[0]
        _, split = instrumented_split(planner, request())
        walls = [r.stats.wall_time for r in results]
        entry = summary_dict(first)
        entry.update({
            'problem': name, 'repeat': len(results),
            'median_wall_time_s': statistics.median(walls),
            'min_wall_time_s': min(walls), 'all_success': all(r.success for r in results),
            'iterations_all': [r.stats.iterations for r in results],
            'median_time_callbacks_s': statistics.median(r.stats.time_callbacks
                                                         for r in results),
            'median_time_ipopt_s': statistics.median(r.stats.time_ipopt for r in results),
            'first_build_s': first.stats.time_build,
            'repeat_build_s': statistics.median(r.stats.time_build for r in results[1:])
            if len(results) > 1 else float('nan'),
        })
        entry.update(split)
        report[name] = entry
        _err(f'{name}: {"OK" if entry["all_success"] else "FAILED"}  {first.stats.iterations} it'
             f'  median {entry["median_wall_time_s"]:.3f} s  (callbacks '
             f'{entry["median_time_callbacks_s"]:.3f}, Ipopt {entry["median_time_ipopt_s"]:.3f}'
             f'; of which copies ~{split["time_cyipopt_copies_s"]:.3f}, linear solver '
             f'{split["time_linear_solver_s"]:.3f}); {split["factorizations_per_iteration"]:.2f}'
             f' factorizations/it; build first {entry["first_build_s"]:.3f} s, repeat '
             f'{entry["repeat_build_s"]:.3f} s; cost {first.stats.cost:.6g}')
    if args.json:
        _print_json(report)
    return EXIT_OK if all(e['all_success'] for e in report.values()) else EXIT_FAILED
