# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark the paper problems and print figures.

Each problem's entry is :func:`~.output.summary_dict` of its first solve plus
the figures of :func:`mctraj_planner.core.bench.figures`.
"""

import argparse

from mctraj_planner.cli import output
from mctraj_planner.cli.arguments import add_json_argument


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``mctraj bench``."""
    parser.add_argument('--robot', action='append', metavar='PROBLEM',
                        help='problem to run: acrobot, arm or arm_nograv (repeatable; '
                        'default all)')
    parser.add_argument('--repeat', type=int, default=3,
                        help='solves per problem (median reported)')
    parser.add_argument('--hessian', choices=('exact', 'lbfgs'), default='exact')
    add_json_argument(parser)


def _line(name, entry):
    cost = float('nan') if entry['cost'] is None else entry['cost']
    return (f'{name}: {"OK" if entry["all_success"] else "FAILED"}  {entry["iterations"]} it'
            f'  median {entry["median_wall_time_s"]:.3f} s  (callbacks '
            f'{entry["median_time_callbacks_s"]:.3f}, Ipopt {entry["median_time_ipopt_s"]:.3f}'
            f'; of which copies ~{entry["time_cyipopt_copies_s"]:.3f}, linear solver '
            f'{entry["time_linear_solver_s"]:.3f}); {entry["factorizations_per_iteration"]:.2f}'
            f' factorizations/it; build first {entry["first_build_s"]:.3f} s, repeat '
            f'{entry["repeat_build_s"]:.3f} s; cost {cost:.6g}')


def main(args: argparse.Namespace) -> int:
    """Run ``mctraj bench``: exit 0 if every solve succeeded, else 1."""
    from mctraj_planner.core import bench

    unknown = [name for name in args.robot or () if name not in bench.BENCH_PROBLEMS]
    if unknown:
        output.say(f'mctraj bench: error: unknown problem {unknown[0]!r} (choose from '
                   f'{", ".join(bench.BENCH_PROBLEMS)})')
        return output.EXIT_USAGE
    report = {}
    for name in args.robot or bench.BENCH_PROBLEMS:
        run = bench.run_problem(name, repeat=args.repeat, hessian=args.hessian)
        entry = output.summary_dict(run.results[0])
        entry.update(bench.figures(run))
        report[name] = entry
        output.say(_line(name, entry))
    if args.json:
        output.print_json(report)
    return output.EXIT_OK if all(e['all_success'] for e in report.values()) else output.EXIT_FAILED
