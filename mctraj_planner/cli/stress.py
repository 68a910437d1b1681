# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Stress a planner node it starts: goal storm, concurrent clients, soak, faults.

Starts ``planner_node`` (its own namespace, ``--domain-id``, ``LOCALHOST``
discovery, logs in the run's folder), runs the scenarios of ``--only`` in the
order storm, concurrency, soak, faults (see :mod:`mctraj_planner.ros.stress`),
stops the node, reads its MCAP logs, and prints a Markdown table of figures
and checks on stdout (``--json``: one JSON object instead). Exit 0 if every
guarantee held (latency and growth targets are reported, not enforced), 1 if
one failed, 2 for bad arguments, 3 if the node did not come up.
"""

import argparse
import os
import pathlib
import shutil
import tempfile
from typing import List

from mctraj_planner.cli import output
from mctraj_planner.cli.arguments import add_json_argument


def _scenarios(text: str):
    from mctraj_planner.ros.stress_options import SCENARIOS

    names = tuple(name.strip() for name in text.split(',') if name.strip())
    unknown = [name for name in names if name not in SCENARIOS]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f'unknown scenario {", ".join(unknown) or "(none)"}; choose from '
            f'{",".join(SCENARIOS)}')
    return names


def _positive(kind):
    def parse(text):
        value = kind(text)
        if not value > 0:
            raise argparse.ArgumentTypeError(f'must be > 0, not {text}')
        return value
    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``mctraj stress``."""
    parser.add_argument('--only', type=_scenarios, default=None, metavar='LIST',
                        help='comma-separated scenarios among storm,concurrency,soak,faults '
                        '(default: all)')
    parser.add_argument('--storm', type=_positive(int), default=None, metavar='N',
                        help='goals of the storm burst (default 500; --quick 50)')
    parser.add_argument('--duration', type=_positive(float), default=None, metavar='S',
                        help='seconds the concurrent clients call (default 120; --quick 3)')
    parser.add_argument('--clients', type=_positive(int), default=None,
                        help='concurrent service clients (default 4)')
    parser.add_argument('--solves', type=_positive(int), default=None, metavar='N',
                        help='consecutive solves of the soak (default 300; --quick 20)')
    parser.add_argument('--vary-goals', action='store_true',
                        help='soak: each reachable goal at a seeded random fraction of its '
                        'motion (a new initial guess every solve, past every cache size)')
    parser.add_argument('--quick', action='store_true',
                        help='a short run of every scenario (the test command runs it)')
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS_DOMAIN_ID of the node and the clients (default: '
                        '$ROS_DOMAIN_ID, else 0)')
    parser.add_argument('--workdir', default=None,
                        help='keep the node output and logs in this folder (default: a '
                        'temporary folder, removed afterwards)')
    add_json_argument(parser)


def _value(value) -> str:
    if isinstance(value, dict):
        return ', '.join(f'{key} {_value(item)}' for key, item in value.items()
                         if not isinstance(item, (dict, list)))
    if isinstance(value, float):
        return f'{value:.4g}'
    return str(value)


def table(result: dict) -> List[str]:
    """
    Return the Markdown lines of a run: one table of figures, one of checks.

    Parameters
    ----------
    result : dict
        :meth:`~mctraj_planner.ros.stress_report.Report.as_dict` of the run.

    Returns
    -------
    list of str

    """
    lines = ['| scenario | figure | value |', '| --- | --- | --- |']
    for scenario, figures in result['figures'].items():
        for name, value in figures.items():
            if name == 'rows':
                for row, fields in value.items():
                    lines.append(f'| {scenario} | {row} | {_value(fields)} |')
            elif name == 'usage' and isinstance(value, dict):
                for stage, fields in value.items():
                    for group in ('node', 'workers'):
                        lines.append(f'| {scenario} | {stage} {group} | '
                                     f'{_value(fields[group])} |')
            elif name == 'rss_curve_mb' and value:
                for group in ('workers', 'node'):
                    curve = ', '.join(f'{solve}: {mb:g}' for solve, mb in value[group])
                    lines.append(f'| {scenario} | {group} RSS after solve n, MB | {curve} |')
                lines.append(f'| {scenario} | workers RSS growth, MB | '
                             f'{_value(value["growth_mb"])} |')
            elif name not in ('usage_start',):
                lines.append(f'| {scenario} | {name} | {_value(value)} |')
    lines += ['', '| scenario | check | kind | verdict | detail |',
              '| --- | --- | --- | --- | --- |']
    for check in result['checks']:
        verdict = 'ok' if check['ok'] else ('FAILED' if check['kind'] == 'answer' else 'missed')
        detail = str(check['detail']).replace('|', '/')
        lines.append(f'| {check["scenario"]} | {check["name"]} | {check["kind"]} | {verdict} | '
                     f'{detail} |')
    return lines


def main(args: argparse.Namespace) -> int:
    """Run ``mctraj stress``."""
    from mctraj_planner.ros import stress
    from mctraj_planner.ros import stress_options

    domain_id = args.domain_id
    if domain_id is None:
        try:
            domain_id = int(os.environ.get('ROS_DOMAIN_ID', '0') or 0)
        except ValueError:
            output.say('error: ROS_DOMAIN_ID is not an integer; give --domain-id')
            return output.EXIT_USAGE
    if not 0 <= domain_id <= 232:
        output.say(f'error: --domain-id {domain_id} is out of range (0 to 232)')
        return output.EXIT_USAGE
    workdir = pathlib.Path(args.workdir or tempfile.mkdtemp(prefix='mctraj_stress_'))
    workdir.mkdir(parents=True, exist_ok=True)
    options = (stress_options.quick_options(workdir, domain_id) if args.quick
               else stress_options.StressOptions(workdir=workdir, domain_id=domain_id))
    for name in ('storm', 'duration', 'clients', 'solves'):
        if getattr(args, name) is not None:
            setattr(options, name, getattr(args, name))
    if args.only:
        options.only = args.only
    options.vary_goals = bool(args.vary_goals)
    load = os.getloadavg()
    output.say(f'mctraj stress: {",".join(options.only)} against a planner node in '
               f'domain {domain_id} (load {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}); '
               f'node output and logs in {workdir}')
    try:
        report, problem = stress.run(options)
    finally:
        if args.workdir is None:
            shutil.rmtree(workdir, ignore_errors=True)
    result = report.as_dict()
    result['load'] = [round(v, 2) for v in load] + [round(v, 2) for v in os.getloadavg()]
    result['options'] = {'only': list(options.only), 'storm': options.storm,
                         'spread': options.spread, 'spread_time_s': options.spread_time,
                         'duration_s': options.duration, 'clients': options.clients,
                         'solves': options.solves, 'vary_goals': options.vary_goals,
                         'domain_id': domain_id}
    if problem is not None:
        output.say(f'error: {problem}')
        result['success'] = False
        result['error'] = problem
    if args.json:
        output.print_json(result)
    else:
        print('\n'.join(table(result)))
    if problem is not None:
        return output.EXIT_ENVIRONMENT
    return output.EXIT_OK if report.success else output.EXIT_FAILED
