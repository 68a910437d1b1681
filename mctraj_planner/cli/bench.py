# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark the paper problems and print figures.

Without ``--suite``, each problem's entry is :func:`~.output.summary_dict` of
its first solve plus the figures of :func:`mctraj_planner.core.bench.figures`.

With ``--suite shipped`` it plans both shipped robots at rest and free and at
0.5x, 1x, 2x their knots (issue 17's figures; :func:`mctraj_planner.core.suite.shipped_figures`),
with ``--suite robots`` real arms of ``example-robot-data`` with default settings
and seeded goals (:func:`mctraj_planner.core.suite.run`), with ``--suite warm``
a stream of nudged arm goals warm-started from the previous solve and planned
cold (:func:`mctraj_planner.core.warm.stream_figures`).

With ``--suite paper|robustness|scaling`` it runs the comparison of maximal and
minimal coordinates (:mod:`mctraj_planner.core.comparison`) over ``--jobs``
processes and prints Markdown tables on stdout, the paper's published figures
beside ours (or, with ``--json``, one JSON object on stdout and the tables on
stderr); ``--plots DIR`` writes the PNGs of :mod:`.figures`.
"""

import argparse
import math
import os
import statistics
import time
from types import ModuleType
from typing import List

from mctraj_planner.cli import output
from mctraj_planner.cli.arguments import add_json_argument


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``mctraj bench``."""
    parser.add_argument('--robot', action='append', metavar='PROBLEM',
                        help='problem to run: acrobot, arm or arm_nograv (repeatable; '
                        'default all)')
    parser.add_argument('--repeat', type=int, default=3,
                        help='solves per problem (median reported)')
    parser.add_argument('--hessian', choices=('exact', 'lbfgs'), default='exact',
                        help='without --suite: the Hessian of every solve')
    parser.add_argument('--option', action='append', default=[], metavar='NAME=VALUE',
                        help='without --suite: Ipopt option of every solve, over the '
                        "robot's option set (repeatable), e.g. linear_solver=mumps")
    parser.add_argument('--suite',
                        choices=('paper', 'robustness', 'scaling', 'shipped', 'robots', 'warm'),
                        help='maximal against minimal coordinates: the paper tables, random '
                        'goals and starts, or n-link chains against knots and links; '
                        'shipped: both shipped robots at rest and free, and the fidelity figure '
                        'at 0.5x, 1x, 2x their knots; robots: real arms of example-robot-data '
                        'with default settings and seeded goals (--arm, --goals, --seed); warm: '
                        'a stream of --goals goals on the arm, each 2 cm from the previous one, '
                        'warm-started from the previous solve and planned cold')
    parser.add_argument('--jobs', type=int, default=None,
                        help='worker processes (default: the cores of this machine); results '
                        'are those of a serial run, only the timings compete for cores')
    parser.add_argument('--plots', metavar='DIR', help='write the figures (PNG) here')
    parser.add_argument('--formulation', action='append',
                        choices=('maximal_exact', 'maximal_lbfgs', 'minimal_lbfgs'),
                        help='formulations to run (repeatable; default: per suite)')
    parser.add_argument('--timeout', type=float, default=None,
                        help='per-solve time limit in s; of CPU time for paper, robustness, '
                        'scaling and robots (default 240, 30, 15, 60); of wall time (default: '
                        'the robot settings) otherwise')
    parser.add_argument('--arm-goals', type=int, default=None,
                        help='robustness: random arm goals (default 30)')
    parser.add_argument('--acrobot-starts', type=int, default=None,
                        help='robustness: random acrobot starts (default 10)')
    parser.add_argument('--links', type=int, nargs='+', default=None,
                        help='scaling: chain lengths (default 2 4 8 16 32)')
    parser.add_argument('--knots', type=int, nargs='+', default=None,
                        help='scaling: knot counts (default 51 101 201 401)')
    parser.add_argument('--arm', action='append', metavar='NAME',
                        help='--suite robots: arm to plan (repeatable; default all); '
                        '--suite warm: suite arm whose stream to plan instead of the shipped '
                        'arm (repeatable; arm: the shipped arm with its own settings)')
    parser.add_argument('--goals', type=int, default=None,
                        help='--suite robots: goals per robot (default 20); --suite warm: '
                        'nudged goals (default 4)')
    parser.add_argument('--seed', type=int, default=None,
                        help='--suite robots|warm: seed of the goals (default: the suite seed)')
    add_json_argument(parser)


def _line(name, entry):
    cost = float('nan') if entry['cost'] is None else entry['cost']
    return (f'{name}: {"OK" if entry["all_success"] else "FAILED"}  {entry["iterations"]} it'
            f' on {entry["linear_solver"]}'
            f'  median {entry["median_wall_time_s"]:.3f} s  (callbacks '
            f'{entry["median_time_callbacks_s"]:.3f}, Ipopt {entry["median_time_ipopt_s"]:.3f}'
            f'; of which copies ~{entry["time_cyipopt_copies_s"]:.3f}, linear solver '
            f'{entry["time_linear_solver_s"]:.3f}); {entry["factorizations_per_iteration"]:.2f}'
            f' factorizations/it ({entry["inertia_corrections_per_iteration"]:.2f} inertia '
            f'corrections/it, {entry["singular_corrections"]} singular); build first '
            f'{entry["first_build_s"]:.3f} s, repeat '
            f'{entry["repeat_build_s"]:.3f} s; cost {cost:.6g}; CPU '
            f'{entry["cpu_total_s"]:.3f} s: callbacks '
            f'{100 * entry["cpu_callbacks_fraction"]:.0f}%, copies '
            f'{100 * entry["cpu_copies_fraction"]:.0f}%, linear solver '
            f'{100 * entry["cpu_linear_solver_fraction"]:.0f}% (factorizations '
            f'{entry["cpu_per_factorization_ms"]:.1f} ms each, back solves '
            f'{entry["cpu_backsolves_s"]:.3f} s), rest of Ipopt '
            f'{100 * entry["cpu_ipopt_other_fraction"]:.0f}%')


def _known_arms(names) -> bool:
    """Whether every ``--arm`` is a suite robot; says which is not."""
    from mctraj_planner.core import suite

    unknown = [name for name in names or () if name not in suite.ARMS]
    if unknown:
        output.say(f'mctraj bench: error: unknown arm {unknown[0]!r} (choose from '
                   f'{", ".join(suite.ARMS)})')
    return not unknown


def _warm(args: argparse.Namespace) -> int:
    """Run ``mctraj bench --suite warm`` (issue 14 item 5)."""
    from mctraj_planner.core import mechanism, suite, warm
    from mctraj_planner.core.solve import Planner

    if not _known_arms(args.arm):
        return output.EXIT_USAGE
    seed = warm.STREAM_SEED if args.seed is None else args.seed
    planner = Planner()
    streams = {}
    for robot in args.arm or ['arm']:
        if robot not in mechanism.available_robots():  # a shipped robot keeps its settings
            planner.add_robot(suite.load_arm(robot))
        streams[robot] = warm.stream_figures(planner, robot, count=args.goals or
                                             warm.STREAM_GOALS, seed=seed,
                                             timeout=args.timeout or 300.0)

    def text(fig):
        if fig is None:
            return 'n/a'
        return (f'{fig["status"]} {fig["iterations"]} it {fig["wall_time_s"]:.2f} s cost '
                f'{fig["cost"]:.6g}')

    for robot, rows in streams.items():
        for i, row in enumerate(rows):
            output.say(f'{robot} goal {i} ({row["distance"] * 100:.1f} cm from the previous): '
                       f'warm {text(row["warm"])}; cold {text(row["cold"])}')
        nudged = [row['warm']['iterations'] for row in rows if row['warm'] is not None]
        if nudged:
            output.say(f'{robot} warm starts: median {statistics.median(nudged):g} it, worst '
                       f'{max(nudged)} it over {len(nudged)} nudged goals')
    if args.json:
        output.print_json({'seed': seed, 'step_m': warm.STREAM_STEP, 'robots': streams})
    ok = all(fig['status'] == 'OK' for rows in streams.values() for row in rows
             for fig in (row['warm'], row['cold']) if fig)
    return output.EXIT_OK if ok else output.EXIT_FAILED


def _suite(args: argparse.Namespace) -> int:
    """Run ``mctraj bench --suite shipped`` (issue 17's figures)."""
    from mctraj_planner.core import suite
    from mctraj_planner.core.solve import Planner

    report = suite.shipped_figures(Planner(), timeout=args.timeout or 0.0)
    for robot, entry in report.items():
        for key, fig in [(k, entry[k]) for k in ('rest', 'free')] + [
                (f'rest, N={n}', f) for n, f in entry['knots'].items()]:
            output.say(f'{robot} {key}: {fig["status"]} {fig["iterations"]} it, '
                       f'{fig["wall_time_s"]:.2f} s, fidelity {fig["fidelity"]:.4f}, final '
                       f'speed {fig["final_speed"]:.2e} rad/s, knots {fig["knots"]}')
    ok = all(f['status'] == 'OK' for e in report.values()
             for f in [e['rest'], e['free'], *e['knots'].values()])
    if args.json:
        output.print_json(report)
    return output.EXIT_OK if ok else output.EXIT_FAILED


def _robots(args: argparse.Namespace) -> int:
    """Run ``mctraj bench --suite robots`` (issue 9); exit 0 once every goal was planned."""
    from mctraj_planner.core import suite
    from mctraj_planner.core.solve import Planner

    planner = Planner()
    if not _known_arms(args.arm):
        return output.EXIT_USAGE
    seed = suite.SUITE_SEED if args.seed is None else args.seed
    locked = {}

    def progress(plan):
        row = plan.row()
        locked[plan.robot] = planner.robot(plan.robot).auto_locked
        output.say(f'{row["robot"]} {row["kind"]} {row["goal"]}: {row["status"]} '
                   f'{row["iterations"]} it, {row["wall_time_s"]:.2f} s (CPU '
                   f'{row["cpu_time_s"]:.2f} s), {row["factorizations"]} factorizations, '
                   f'fidelity {row["fidelity"]:.4f}, final speed {row["final_speed"]:.1e}'
                   + ('' if plan.result.success else f'; {row["message"]}'))

    goals = suite.DEFAULT_GOALS if args.goals is None else args.goals
    cpu_limit = args.timeout or suite.SUITE_CPU_LIMIT
    cpu_start = time.process_time()
    plans = suite.run(planner, args.arm, goals, seed, cpu_limit=cpu_limit, on_plan=progress)
    cpu = time.process_time() - cpu_start
    summary = suite.table(plans)
    for line in suite.markdown(summary, locked):
        output.say(line)
    for name, row in summary['robots'].items():
        for failure in row['failures']:
            output.say(f'failed {failure}')
    output.say(f'{len(plans)} plans, each limited to {cpu_limit:g} s of CPU time (Ipopt '
               f'max_cpu_time), took {cpu / 60.0:.1f} CPU-minutes in all; load average '
               f'{os.getloadavg()[0]:.1f}')
    if args.json:
        output.print_json({
            'seed': seed, 'goals_per_robot': goals, 'cpu_limit_s': cpu_limit,
            'cpu_total_s': round(cpu, 1),
            'robots': {name: dict(row, auto_locked=list(locked.get(name, ())))
                       for name, row in summary['robots'].items()},
            'all': summary['all'], 'plans': [p.row() for p in plans]})
    # A failed goal is a figure of the suite.
    return output.EXIT_OK


def main(args: argparse.Namespace) -> int:
    """
    Run ``mctraj bench``.

    Without ``--suite``: exit 0 if every solve succeeded, else 1. With it: 0
    once every job ran (a failed solve is a figure of the comparison), 1 if
    the core refused one, 2 for bad arguments.
    """
    if args.suite == 'warm':
        return _warm(args)
    if args.suite == 'shipped':
        return _suite(args)
    if args.suite == 'robots':
        return _robots(args)
    if args.suite:
        return run_suite(args)
    from mctraj_planner.core import bench
    from mctraj_planner.core import ipopt_options
    from mctraj_planner.errors import MctrajError

    unknown = [name for name in args.robot or () if name not in bench.BENCH_PROBLEMS]
    if unknown:
        output.say(f'mctraj bench: error: unknown problem {unknown[0]!r} (choose from '
                   f'{", ".join(bench.BENCH_PROBLEMS)})')
        return output.EXIT_USAGE
    try:
        options = ipopt_options.check(ipopt_options.parse(args.option, field='--option'),
                                      field='--option')
    except MctrajError as exc:
        output.say(f'mctraj bench: error: {exc}')
        return output.EXIT_USAGE
    report = {}
    for name in args.robot or bench.BENCH_PROBLEMS:
        run = bench.run_problem(name, repeat=args.repeat, hessian=args.hessian,
                                options=options)
        entry = output.summary_dict(run.results[0])
        entry.update(bench.figures(run))
        report[name] = entry
        output.say(_line(name, entry))
    if args.json:
        output.print_json(report)
    return output.EXIT_OK if all(e['all_success'] for e in report.values()) else output.EXIT_FAILED


# --------------------------------------------------------------------------- --suite

PAPER_ROWS = (
    ('Variables', 'n_variables', 'd'), ('Constraints', 'n_constraints', 'd'),
    ('nnz(jac)', 'nnz_jac', 'd'), ('Jac density', 'jac_density', '%'),
    ('nnz(hess)', 'nnz_hess', 'd'), ('Iterations', 'iterations', 'd'), ('Cost', 'cost', 'g'),
    ('Fidelity (RNEA gap)', 'fidelity', '.3g'), ('EE error (m)', 'ee_error', '.2g'),
    ('Run time (s)', 'wall_time_s', '.3g'), ('Time/iter (ms)', 'time_per_iteration_ms', '.3g'),
    ('CPU time (s)', 'cpu_solve_s', '.3g'), ('CPU/iter (ms)', 'cpu_per_iteration_ms', '.3g'),
    ('Callbacks (s)', 'time_callbacks_s', '.3g'), ('Ipopt (s)', 'time_ipopt_s', '.3g'),
    ('Linear solver (s)', 'time_linear_solver_s', '.3g'),
    ('Factorizations/iter', 'factorizations_per_iteration', '.3g'),
    ('Status', 'status', 's'))


def _cell(value, spec):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return 'n/a'
    if spec == 'd':
        return f'{int(value)}'
    if spec == '%':
        return f'{100.0 * value:.3g}%'
    if spec == 's':
        return str(value)
    return format(value, spec)


def _table(header, rows):
    lines = ['| ' + ' | '.join(header) + ' |',
             '|' + '|'.join([' --- '] + [' ---: '] * (len(header) - 1)) + '|']
    lines += ['| ' + ' | '.join(row) + ' |' for row in rows]
    return '\n'.join(lines)


def paper_markdown(rows: List[dict], comparison_jobs: ModuleType, report: ModuleType,
                   machine: str) -> str:
    """Tables I and II as measured here, with the paper's columns and footnotes."""
    parts = [f'## Paper suite (Tables I and II), measured here\n\n{machine}\n']
    crossed = [r for r in rows if r.get('warm_from')]
    rows = [r for r in rows if not r.get('warm_from')]
    for problem in dict.fromkeys(r['problem'] for r in rows):
        mine = [r for r in rows if r['problem'] == problem]
        published = report.PAPER_TABLES.get(problem, {})
        header = ['Value'] + [r['formulation'] for r in mine] + [
            f'paper {kind}' for kind in published]
        table = []
        for label, key, spec in PAPER_ROWS:
            table.append([label] + [_cell(r.get(key), spec) for r in mine] + [
                _cell(published[kind].get(key), spec) for kind in published])
        robot, gravity, number = comparison_jobs.PAPER_PROBLEMS[problem]
        title = {'acrobot': 'acrobot swing-up', 'arm': 'arm reach under gravity',
                 'arm_nograv': 'arm reach without gravity (as in the paper)'}[problem]
        parts.append(f'### {problem}: {title} (paper Table {number})\n\n'
                     + _table(header, table) + '\n')
    if crossed:
        parts.append(cross_markdown(crossed))
    parts.append('Not run: ' + '; '.join(
        f'{k}: {v}' for k, v in comparison_jobs.UNAVAILABLE.items()) + '\n')
    parts.append('Notes on the published figures:\n\n' + '\n'.join(
        f'{i}. {note}' for i, note in enumerate(report.PAPER_NOTES, 1)) + '\n')
    parts.append('What differs between our two formulations:\n\n' + '\n'.join(
        f'- {note}' for note in report.DIFFERENCES) + '\n')
    return '\n'.join(parts)


def cross_markdown(rows: List[dict]) -> str:
    """Tabulate the cross-check: each formulation started from the other's optimum."""
    table = [[r['problem'], r['formulation'], r['warm_from'],
              _cell(r.get('warm_from_status'), 's'), _cell(r.get('warm_from_cost'), 'g'),
              _cell(r.get('iterations'), 'd'), _cell(r.get('cost'), 'g'),
              _cell(r.get('fidelity'), '.3g'), _cell(r.get('status'), 's')] for r in rows]
    return ("### Cross-check: each formulation started from the other's optimum\n\n"
            "The second solve starts from the first one's joint path (torques from gravity "
            "compensation along it: `warm_start` across coordinates). Reaching the other's "
            'cost means the costs above differ by local minima; stopping above it means the '
            'discretisation (or the limits) differ. Fidelity: RMS gap between the planned '
            'torques and those of continuous-time RNEA on the planned path, relative.\n\n'
            + _table(['problem', 'formulation', 'started from', 'its status', 'its cost',
                      'iterations', 'cost', 'fidelity', 'status'], table) + '\n')


def robustness_markdown(rows: List[dict], report: ModuleType, machine: str) -> str:
    """Success rate and iteration/time spread per set and formulation."""
    summary = report.robustness_summary(rows)
    table = [[s['set'], s['formulation'], f'{s["successes"]}/{s["count"]}',
              _cell(s['success_rate'], '%'), _cell(s['median_iterations'], '.3g'),
              _cell(s['worst_iterations'], '.3g'), _cell(s['median_time_s'], '.3g'),
              _cell(s['worst_time_s'], '.3g'), _cell(s['median_cpu_s'], '.3g'),
              _cell(s['worst_cpu_s'], '.3g')] for s in summary]
    failed = [f'{r["problem"]} {r["formulation"]}: {r["status"]} ({r.get("message", "")})'
              for r in rows if not r['success']]
    text = (f'## Robustness suite, measured here\n\n{machine}\n\n'
            + _table(['set', 'formulation', 'solved', 'rate', 'median it', 'worst it',
                      'median s', 'worst s', 'median CPU s', 'worst CPU s'], table) + '\n')
    if failed:
        text += '\nFailures:\n\n' + '\n'.join(f'- {line}' for line in failed) + '\n'
    return text


def scaling_markdown(rows: List[dict], report: ModuleType, machine: str, base_links: int,
                     base_knots: int) -> str:
    """Per-shape figures and the fitted exponents of CPU time per iteration."""
    table = [[r['problem'], r['formulation'], str(r['links']), str(r['knots']),
              _cell(r.get('status'), 's'), _cell(r.get('iterations'), 'd'),
              _cell(r.get('cpu_per_iteration_ms'), '.3g'), _cell(r.get('cpu_solve_s'), '.3g'),
              _cell(r.get('time_per_iteration_ms'), '.3g'),
              _cell(r.get('factorizations_per_iteration'), '.3g'), _cell(r.get('nnz_kkt'), 'd')]
             for r in rows]
    summary = report.scaling_summary(rows, base_links, base_knots)
    fits = [[s['formulation']] + [_cell(s[f'exponent_{sweep}{part}'], '.2f')
                                  for part in ('', '_total') for sweep in ('knots', 'links')]
            for s in summary]
    parts = [[s['formulation']] + [_cell(s[f'exponent_{sweep}_{part}'], '.2f')
                                   for part in ('callbacks', 'linear_solver', 'nnz_kkt')
                                   for sweep in ('knots', 'links')]
             for s in summary]
    return (f'## Scaling suite, measured here\n\n{machine}\n\n'
            + _table(['problem', 'formulation', 'links', 'knots', 'status', 'iterations',
                      'CPU ms/iter', 'CPU solve s', 'wall ms/iter', 'factorizations/iter',
                      'nnz(KKT)'], table)
            + f'\n\nFitted exponents p of CPU time ~ x^p (process CPU time of the solve, '
            'not wall time, so that the load does not enter; knots at '
            f'{base_links} links, links at N = {base_knots}; a failed solve still measures its '
            'time per iteration):\n\n'
            + _table(['formulation', 'CPU/iter vs knots', 'CPU/iter vs links',
                      'CPU total vs knots', 'CPU total vs links'], fits)
            + "\n\nThe same per iteration for the parts of Ipopt's CPU timers (our callbacks; "
            'the linear solver: KKT factorizations and solves), and for nnz(KKT):\n\n'
            + _table(['formulation', 'callbacks vs knots', 'callbacks vs links',
                      'linear solver vs knots', 'linear solver vs links', 'nnz(KKT) vs knots',
                      'nnz(KKT) vs links'], parts) + '\n')


def _suite_params(args, comparison_jobs):
    """Return the ``suite_jobs`` keywords of the options, and the scaling base shape."""
    params = {}
    if args.timeout is not None:
        params['timeout'] = args.timeout
    if args.formulation:
        params['formulations'] = tuple(args.formulation)
    if args.suite == 'paper':
        params['repeat'] = args.repeat
        if args.robot:
            params['problems'] = tuple(args.robot)
    elif args.suite == 'robustness':
        for key in ('arm_goals', 'acrobot_starts'):
            if getattr(args, key) is not None:
                params[key] = getattr(args, key)
    base_links, base_knots = comparison_jobs.SCALING_BASE_LINKS, comparison_jobs.SCALING_BASE_KNOTS
    if args.suite == 'scaling':
        if args.links:
            params['links'] = tuple(args.links)
            base_links = args.links[0] if base_links not in args.links else base_links
        if args.knots:
            params['knots'] = tuple(args.knots)
            base_knots = args.knots[0] if base_knots not in args.knots else base_knots
        params.update(base_links=base_links, base_knots=base_knots)
    return params, base_links, base_knots


def _machine_note(jobs, rows, workers: int, load: float) -> str:
    """Return the line under a suite's tables: machine, load, per-solve limit, CPU used."""
    limits = sorted({job.timeout for job in jobs})
    cpu = sum(r.get('cpu_time_s', 0.0) for r in rows)
    return (f'Machine: {os.cpu_count()} cores, shared with other users while measured '
            f'(--jobs {workers}; 1-min load average {load:.1f} at the start, '
            f'{os.getloadavg()[0]:.1f} at the end): wall times are noisy, iteration counts '
            f'are exact. Per-solve limit: {", ".join(f"{t:g}" for t in limits)} s of CPU '
            f'time (Ipopt max_cpu_time). The jobs took {cpu / 60.0:.1f} CPU-minutes in '
            f'all (about {cpu / 60.0 / workers:.1f} min of wall time on {workers} idle '
            'cores).')


def run_suite(args: argparse.Namespace) -> int:
    """Run one comparison suite (``--suite``); see :func:`main` for the exit code."""
    from mctraj_planner.core import comparison
    from mctraj_planner.core import comparison_jobs
    from mctraj_planner.core import comparison_report as report
    from mctraj_planner.errors import ErrorCode, MctrajError

    workers = comparison.default_jobs_count() if args.jobs is None else args.jobs
    params, base_links, base_knots = _suite_params(args, comparison_jobs)
    try:
        if workers < 1:
            raise MctrajError(ErrorCode.INVALID_REQUEST,
                              f'--jobs must be >= 1, got {workers}', field='jobs')
        jobs = comparison_jobs.suite_jobs(args.suite, **params)
    except (MctrajError, KeyError) as exc:
        output.say(f'mctraj bench: error: {exc}')
        return output.EXIT_USAGE
    output.say(f'mctraj bench --suite {args.suite}: {len(jobs)} jobs on {workers} processes')
    total = len(jobs)

    def progress(row):
        progress.done += 1
        output.say(f'[{progress.done}/{total}] {row["problem"]} {row["formulation"]}: '
                   f'{row["status"]}, {row.get("iterations", "-")} iterations, '
                   f'{row.get("wall_time_s", float("nan")):.3g} s')

    progress.done = 0
    load = os.getloadavg()[0]
    rows = comparison.run_jobs(jobs, workers, on_result=progress)
    machine = _machine_note(jobs, rows, workers, load)
    if args.suite == 'paper':
        text = paper_markdown(rows, comparison_jobs, report, machine)
    elif args.suite == 'robustness':
        text = robustness_markdown(rows, report, machine)
    else:
        text = scaling_markdown(rows, report, machine, base_links, base_knots)
    plots = []
    if args.plots:
        from mctraj_planner.cli import figures
        plots = figures.write_figures(args.suite, rows, args.plots, base_links, base_knots)
        output.say(f'wrote {len(plots)} figures to {args.plots}')
    if args.json:
        output.say(text)
        out = {'suite': args.suite, 'jobs': workers, 'rows': rows, 'plots': plots}
        if args.suite == 'paper':
            out.update(paper=report.PAPER_TABLES, notes=list(report.PAPER_NOTES),
                       differences=list(report.DIFFERENCES),
                       unavailable=comparison_jobs.UNAVAILABLE)
        elif args.suite == 'robustness':
            out['summary'] = report.robustness_summary(rows)
        else:
            out['summary'] = report.scaling_summary(rows, base_links, base_knots)
        output.print_json(out)
    else:
        print(text)
    refused = [r for r in rows if 'iterations' not in r]
    return output.EXIT_FAILED if refused else output.EXIT_OK
