# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
``mctraj replay FILE [FILE...]``: list, republish, re-solve and plot logged solves.

Listing (always): per file whether it was closed or recovered, and per solve
its start time (UTC), robot, solve id, goal, status, iterations, wall time and
cost. Human-readable text goes to stderr; ``--json`` prints one object on
stdout instead::

    {"files": [{"path", "closed", "recovered", "problems", "solves",
                "complete_solves", "incomplete", "robots", "error"}],
     "solves": [{"file", "index", "time", "goal", <every key of the one
                 solve summary, cli.output.SUMMARY_KEYS>}],
     "published": {...} | null, "resolve": [...] | null, "plots": [...] | null,
     "exit_code": int}

(non-finite numbers are ``null``). A solve without a summary (in flight when
the writer was killed) is listed with status ``incomplete``, its logged
iteration count and null figures; a file's incomplete solves are also named
on stderr after the listing.

``--publish`` republishes every logged message at the logged pace
(:mod:`mctraj_planner.ros.republish`: pauses divided by ``--rate``, a pause
between solves capped at ``MAX_SOLVE_GAP``). rclpy is imported only there.

``--resolve`` re-runs each logged request through the current planner and
compares (:mod:`mctraj_planner.log.compare`). Exit code 1 if any solve differs
by more than ``--iter-tol`` iterations, ``--cost-rtol`` relative cost or
``--traj-atol`` radians, or changes status. Incomplete solves (no logged
summary) are re-run but not compared.

``--plots DIR`` writes three PNGs per solve (:mod:`mctraj_planner.log.plots`):
``<file>_<index>_<solve>_convergence.png`` (objective, and inf_pr/inf_du,
against time since the request, log scale), ``..._torques.png`` (the effort of every
actuated joint against time, held per interval) and ``..._ee_path.png`` (the
end-effector path of the ``<robot>/ee_path`` marker, with start, end and goal).

Exit codes: 0 ok; 1 a ``--resolve`` difference beyond the tolerances; 2 usage;
3 a file that is missing, not MCAP, truncated, corrupt or not closed (what
could be read is still listed, and the error says what was recovered).
"""

import argparse
import datetime
import math
import pathlib
from typing import List, Tuple

from mctraj_planner.cli import output
from mctraj_planner.cli.arguments import add_json_argument
from mctraj_planner.errors import MctrajError
from mctraj_planner.log.compare import resolve
from mctraj_planner.log.plots import plot_solve
from mctraj_planner.log.reader import LoggedSolve, read_log
from mctraj_planner.ros.republish import DISCOVERY_WAIT


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``mctraj replay``."""
    parser.add_argument('files', nargs='+', metavar='FILE')
    parser.add_argument('--publish', action='store_true', help='replay the topics onto ROS')
    parser.add_argument('--rate', type=float, default=1.0, help='playback rate for --publish')
    parser.add_argument('--discovery-wait', type=float, default=DISCOVERY_WAIT, metavar='S',
                        help='--publish: wait up to S seconds for every topic to have a '
                             f'subscriber before the first message (default {DISCOVERY_WAIT:g})')
    parser.add_argument('--resolve', action='store_true',
                        help='re-run every logged request and report differences')
    parser.add_argument('--plots', metavar='DIR', help='write convergence/torque/path PNGs here')
    parser.add_argument('--cost-rtol', type=float, default=1e-3,
                        help='--resolve: allowed relative cost difference')
    parser.add_argument('--traj-atol', type=float, default=1e-3,
                        help='--resolve: allowed max joint-angle difference, rad')
    parser.add_argument('--iter-tol', type=int, default=10,
                        help='--resolve: allowed iteration-count difference')
    add_json_argument(parser)


def main(args: argparse.Namespace) -> int:
    """Run ``mctraj replay`` (module docstring); return the exit code."""
    return run_replay(args)


def _iso(ns):
    return datetime.datetime.fromtimestamp(ns / 1e9, datetime.timezone.utc).isoformat(
        timespec='milliseconds')


def _err(text=''):
    output.say(text)


# --------------------------------------------------------------------------- listing


def solve_row(solve: LoggedSolve) -> dict:
    """
    Return the listing entry of a solve as plain JSON-safe data.

    Parameters
    ----------
    solve : LoggedSolve
        A solve read by :func:`~mctraj_planner.log.reader.read_log`.

    Returns
    -------
    dict

    """
    goal = None
    if solve.request is not None:
        p = solve.request.goal.pose.position
        goal = [output.json_safe(float(value)) for value in (p.x, p.y, p.z)]
    row = {'file': solve.path, 'index': solve.index,
           'time': _iso(solve.start_time) if solve.start_time else None, 'goal': goal}
    row.update(output.summary_dict(solve.summary, solve.joint_trajectory, robot=solve.robot,
                                   solve_id=solve.solve_id))
    if solve.summary is None:
        row['iterations'] = len(solve.iterations)
    return row


def _fmt(value, spec, width):
    return f'{"-":>{width}}' if value is None else f'{value:{width}{spec}}'


def _print_listing(files, rows):
    for entry in files:
        if entry['error']:
            continue
        state = 'closed' if entry['closed'] else 'RECOVERED'
        _err(f'{entry["path"]}: {entry["solves"]} solves ({state})')
        mine = [row for row in rows if row['file'] == entry['path']]
        if not mine:
            continue
        _err(f'  {"#":>3}  {"time (UTC)":<23}  {"robot":<10} {"solve id":<24} '
             f'{"goal [m]":<26} {"status":<14} {"iter":>5} {"wall [s]":>9} {"cost":>12}')
        for row in mine:
            goal = ('(' + ', '.join(_fmt(v, '.3f', 6) for v in row['goal']) + ')'
                    if row['goal'] else '-')
            time_text = (row['time'] or '-')[:23].replace('T', ' ')
            _err(f'  {row["index"]:>3}  {time_text:<23}  {row["robot"]:<10} '
                 f'{row["solve_id"]:<24} {goal:<26} {row["status"]:<14} '
                 f'{row["iterations"]:>5} {_fmt(row["wall_time_s"], ".3f", 9)} '
                 f'{_fmt(row["cost"], ".6g", 12)}')


def load_files(paths: List[str]) -> Tuple[List, List[dict], bool]:
    """
    Read every file; return (logs, file entries, ok).

    Parameters
    ----------
    paths : sequence of str
        The log files.

    Returns
    -------
    logs : list of SolveLogFile
        The files that could be read (also recovered ones).
    entries : list of dict
        One JSON-safe entry per path, with ``error`` set for unreadable files.
    ok : bool
        False if any file was unreadable or needed recovery.

    """
    logs, entries, ok = [], [], True
    for path in paths:
        try:
            log = read_log(path)
        except MctrajError as exc:
            ok = False
            entries.append({'path': str(path), 'closed': False, 'recovered': False,
                            'problems': [], 'solves': 0, 'complete_solves': 0,
                            'incomplete': [], 'robots': [], 'error': exc.message})
            continue
        logs.append(log)
        ok = ok and not log.recovered
        entries.append({'path': log.path, 'closed': log.closed, 'recovered': log.recovered,
                        'problems': list(log.problems), 'solves': len(log.solves),
                        'complete_solves': log.complete_solves,
                        'incomplete': [solve.solve_id for solve in log.incomplete_solves],
                        'robots': sorted(log.robots), 'error': None})
    return logs, entries, ok


def _print_resolve(rows, notes):
    for note in notes:
        _err(f'note: {note}')
    for row in rows:
        verdict = 'same' if row['ok'] else 'DIFFERENT'
        if not row['compared']:
            verdict = 'not compared'
        diff = row['max_traj_diff']
        diff_text = '-' if diff is None else (diff if isinstance(diff, str) else f'{diff:.3g}')
        cost = row['cost_rel_diff']
        _err(f'resolve {row["file"]} #{row["index"]} {row["solve_id"]}: {verdict}: status '
             f'{row["logged_status"]} -> {row["new_status"]}, iterations '
             f'{row["logged_iterations"]} -> {row["new_iterations"]}, cost rel. diff '
             f'{"-" if cost is None else f"{cost:.3g}"}, max joint diff {diff_text} rad')
        for reason in row['reasons']:
            if row['compared']:
                _err(f'    {reason}')


# --------------------------------------------------------------------------- command


def _bad_arguments(args):
    """Return what is wrong with the numeric options, or ''."""
    if args.rate <= 0 or not math.isfinite(args.rate):
        return f'--rate must be > 0, got {args.rate}'
    for name in ('cost_rtol', 'traj_atol'):
        if not getattr(args, name) >= 0:
            return f'--{name.replace("_", "-")} must be >= 0'
    if args.iter_tol < 0:
        return '--iter-tol must be >= 0'
    if not args.discovery_wait >= 0:
        return '--discovery-wait must be >= 0'
    return ''


def _act(args, logs, solves, report):
    """Publish, re-solve and plot as asked, filling ``report``; return True on a regression."""
    regression = False
    if args.publish and solves:
        from mctraj_planner.ros.republish import publish

        report['published'] = publish(solves, args.rate, getattr(args, 'ros_argv', ()),
                                      args.discovery_wait)
        if report['published']['interrupted']:
            _err(f'--publish interrupted after {report["published"]["messages"]} messages')
        if not args.json:
            _err(f'published {report["published"]["messages"]} messages on '
                 f'{len(report["published"]["topics"])} topics in '
                 f'{report["published"]["duration"]:.2f} s')
    if args.resolve:
        resolve_rows, notes = resolve(logs, args.cost_rtol, args.traj_atol,
                                      args.iter_tol)
        report['resolve'] = resolve_rows
        report['resolve_notes'] = notes
        if not args.json:
            _print_resolve(resolve_rows, notes)
        if any(not row['ok'] for row in resolve_rows):
            regression = True
    if args.plots:
        written = []
        for solve in solves:
            written.extend(plot_solve(solve, pathlib.Path(args.plots)))
        report['plots'] = written
        if not args.json:
            _err(f'wrote {len(written)} plots to {args.plots}')
    return regression


def run_replay(args: argparse.Namespace) -> int:
    """
    Handle ``mctraj replay`` (see the module docstring); return the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        As parsed by :func:`mctraj_planner.cli.build_parser`.

    Returns
    -------
    int

    """
    problem = _bad_arguments(args)
    if problem:
        _err(f'mctraj replay: error: {problem}')
        return output.EXIT_USAGE
    logs, files, files_ok = load_files(args.files)
    solves = [solve for log in logs for solve in log.solves]
    rows = [solve_row(solve) for solve in solves]
    report = {'files': files, 'solves': rows, 'published': None, 'resolve': None,
              'plots': None}
    exit_code = output.EXIT_OK if files_ok else output.EXIT_ENVIRONMENT
    if not args.json:
        _print_listing(files, rows)
        for entry in files:
            if entry['incomplete']:
                _err(f'{entry["path"]}: incomplete (no summary logged): '
                     + ', '.join(entry['incomplete']))
    for entry, log in _problems(files, logs):
        if entry['error']:
            _err(f'error: {entry["error"]}')
        else:
            _err(f'error: {log.describe()}')
    try:
        if _act(args, logs, solves, report) and exit_code == output.EXIT_OK:
            exit_code = output.EXIT_FAILED
    except MctrajError as exc:
        _err(f'error: {exc.message}')
        report['error'] = exc.message
        exit_code = (output.EXIT_USAGE if exc.fields.get('field') == 'ros_args'
                     else output.EXIT_ENVIRONMENT)
    except OSError as exc:
        _err(f'error: {exc}')
        report['error'] = str(exc)
        exit_code = output.EXIT_ENVIRONMENT
    report['exit_code'] = exit_code
    if args.json:
        output.print_json(report)
    return exit_code


def _problems(files, logs):
    by_path = {log.path: log for log in logs}
    for entry in files:
        log = by_path.get(entry['path'])
        if entry['error'] or (log is not None and log.recovered):
            yield entry, log
