# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
``mctraj replay FILE [FILE...]``: list, republish, re-solve and plot logged solves.

Listing (always): per file whether it was closed or recovered, and per solve
its start time (UTC), robot, solve id, goal, status, iterations, wall time and
cost. Human-readable text goes to stderr; ``--json`` prints one object on
stdout instead::

    {"files": [{"path", "closed", "recovered", "problems", "solves",
                "complete_solves", "robots", "error"}],
     "solves": [{"file", "index", "time", "robot", "solve_id", "goal",
                 "status", "success", "iterations", "wall_time", "cost"}],
     "published": {...} | null, "resolve": [...] | null, "plots": [...] | null,
     "exit_code": int}

(non-finite numbers are ``null``).

``--publish`` republishes every logged message, its original CDR bytes, on its
logged topic (the node's own names, see :mod:`.writer`) and type, with the
QoS the node offers (results reliable and transient-local, iterations best
effort; :data:`.writer.TOPIC_QOS`). Messages keep their logged spacing divided
by ``--rate``, except that a pause between two solves longer than
:data:`MAX_SOLVE_GAP` seconds (e.g. hours between solves of a node run) is
shortened to it. Header stamps are the logged ones. rclpy is imported only here.

``--resolve`` re-runs each logged request through the current planner
(``core.solve.Planner``), on the robot as logged (URDF and settings from the
file's metadata; the shipped robot of that name if the file has none), and
reports per solve the differences in status, iterations, cost and the largest
joint-angle difference over all knots. Exit code 1 if any solve differs by
more than ``--iter-tol`` iterations, ``--cost-rtol`` relative cost or
``--traj-atol`` radians, or changes status. Incomplete solves (no logged
summary) are re-run but not compared.

``--plots DIR`` writes three PNGs per solve (matplotlib, Agg, no display):
``<file>_<index>_<solve>_convergence.png`` (objective, and inf_pr/inf_du,
against the iteration, log scale), ``..._torques.png`` (the effort of every
actuated joint against time, held per interval) and ``..._ee_path.png`` (the
end-effector path of the ``<robot>/ee_path`` marker, with start, end and goal).

Exit codes: 0 ok; 1 a ``--resolve`` difference beyond the tolerances; 2 usage;
3 a file that is missing, not MCAP, truncated, corrupt or not closed (what
could be read is still listed, and the error says what was recovered).
"""

import datetime
import json
import math
import pathlib
import re
import sys
import time

from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.log.reader import message_class
from mctraj_planner.log.reader import read_log
from mctraj_planner.log.writer import TOPIC_QOS
from mctraj_planner.ros import qos
import numpy as np

EXIT_OK = 0
EXIT_REGRESSION = 1
EXIT_USAGE = 2
EXIT_IO = 3

# Longest pause between two solves kept by --publish, s (after --rate).
MAX_SOLVE_GAP = 1.0
# How long --publish waits for subscribers to match before the first message, s.
DISCOVERY_WAIT = 2.0
# How long --publish waits for reliable deliveries to be acknowledged at the end, s.
ACK_WAIT = 2.0


def _finite(value):
    value = float(value)
    return value if math.isfinite(value) else None


def _iso(ns):
    return datetime.datetime.fromtimestamp(ns / 1e9, datetime.timezone.utc).isoformat(
        timespec='milliseconds')


def _err(text=''):
    sys.stderr.write(text + '\n')


# --------------------------------------------------------------------------- listing


def solve_status(solve):
    """
    Return the status word of a logged solve.

    Parameters
    ----------
    solve : LoggedSolve
        A solve read by :func:`~mctraj_planner.log.reader.read_log`.

    Returns
    -------
    str
        ``ok``, ``incomplete`` or the error code name (e.g. ``SOLVER_FAILED``).

    """
    if solve.summary is None:
        return 'incomplete'
    if solve.summary.success:
        return 'ok'
    try:
        return ErrorCode(solve.summary.error_code).name
    except ValueError:
        return f'error {solve.summary.error_code}'


def solve_row(solve):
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
        goal = [_finite(p.x), _finite(p.y), _finite(p.z)]
    summary = solve.summary
    return {
        'file': solve.path,
        'index': solve.index,
        'time': _iso(solve.start_time) if solve.start_time else None,
        'robot': solve.robot,
        'solve_id': solve.solve_id,
        'goal': goal,
        'status': solve_status(solve),
        'success': bool(summary.success) if summary is not None else None,
        'message': summary.message if summary is not None else '',
        'iterations': int(summary.iterations) if summary is not None else len(solve.iterations),
        'wall_time': _finite(summary.wall_time) if summary is not None else None,
        'cost': _finite(summary.cost) if summary is not None else None,
    }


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
                 f'{row["iterations"]:>5} {_fmt(row["wall_time"], ".3f", 9)} '
                 f'{_fmt(row["cost"], ".6g", 12)}')


def load_files(paths):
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
                            'robots': [], 'error': exc.message})
            continue
        logs.append(log)
        ok = ok and not log.recovered
        entries.append({'path': log.path, 'closed': log.closed, 'recovered': log.recovered,
                        'problems': list(log.problems), 'solves': len(log.solves),
                        'complete_solves': log.complete_solves,
                        'robots': sorted(log.robots), 'error': None})
    return logs, entries, ok


# --------------------------------------------------------------------------- arrays


def joint_arrays(msg):
    """
    Return the arrays of a ``trajectory_msgs/JointTrajectory``.

    Parameters
    ----------
    msg : trajectory_msgs.msg.JointTrajectory
        One point per knot.

    Returns
    -------
    names : list of str
    times : ndarray, shape (N,)
    positions : ndarray, shape (N, nj)
    efforts : ndarray, shape (N, nj)
        Zeros where the points carry no effort.

    """
    names = list(msg.joint_names)
    n_joints = len(names)
    times = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec
                      for p in msg.points], dtype=float)
    positions = np.array([list(p.positions) for p in msg.points], dtype=float).reshape(
        -1, n_joints)
    efforts = np.zeros_like(positions)
    for k, point in enumerate(msg.points):
        if len(point.effort) == n_joints:
            efforts[k] = point.effort
    return names, times, positions, efforts


def ee_path(markers):
    """
    Return the end-effector path drawn in a plan's markers; (N, 3) or None.

    Parameters
    ----------
    markers : visualization_msgs.msg.MarkerArray or None
        The markers of ``convert.result_to_markers`` (namespace ``<robot>/ee_path``).

    Returns
    -------
    ndarray, shape (N, 3), or None

    """
    if markers is None:
        return None
    for marker in markers.markers:
        if marker.ns.endswith('/ee_path') and marker.points:
            return np.array([[p.x, p.y, p.z] for p in marker.points], dtype=float)
    return None


# --------------------------------------------------------------------------- --resolve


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


def compare(solve, result, error, args):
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
    args : argparse.Namespace
        ``cost_rtol``, ``traj_atol``, ``iter_tol``.

    Returns
    -------
    dict
        JSON-safe: logged and new status, iterations and cost, the differences,
        ``ok`` and ``reasons`` (one line per exceeded tolerance).

    """
    summary = solve.summary
    row = {'file': solve.path, 'index': solve.index, 'robot': solve.robot,
           'solve_id': solve.solve_id, 'logged_status': solve_status(solve)}
    if error is not None:
        new_status, new_success, new_iter, new_cost = error.code.name, False, 0, math.nan
    else:
        new_success = bool(result.success)
        new_status = 'ok' if new_success else ErrorCode(result.code).name
        new_iter, new_cost = int(result.stats.iterations), float(result.stats.cost)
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
    if abs(iteration_diff) > args.iter_tol:
        reasons.append(f'iterations {logged_iter} -> {new_iter} (tolerance {args.iter_tol})')
    cost_diff = None
    if math.isfinite(logged_cost) and math.isfinite(new_cost):
        cost_diff = abs(new_cost - logged_cost) / max(abs(logged_cost), 1e-12)
        if cost_diff > args.cost_rtol:
            reasons.append(f'cost {logged_cost:.9g} -> {new_cost:.9g} (relative '
                           f'{cost_diff:.3g} > {args.cost_rtol:g})')
    elif math.isfinite(logged_cost) != math.isfinite(new_cost):
        cost_diff = math.inf
        reasons.append(f'cost {logged_cost:.9g} -> {new_cost:.9g}')
    traj_diff = None
    if solve.joint_trajectory is not None and solve.joint_trajectory.points:
        if result is None or not len(result.times):
            traj_diff = math.inf
        else:
            traj_diff = max_joint_difference(solve.joint_trajectory, result)
        if traj_diff > args.traj_atol:
            reasons.append(f'max joint-angle difference {traj_diff:.3g} rad > '
                           f'{args.traj_atol:g}')
    row.update({'ok': not reasons, 'compared': True, 'reasons': reasons,
                'logged_iterations': logged_iter, 'logged_cost': _finite(logged_cost),
                'iteration_diff': iteration_diff,
                'cost_rel_diff': None if cost_diff is None else _finite(cost_diff),
                'max_traj_diff': None if traj_diff is None else _finite(traj_diff)})
    if traj_diff is not None and not math.isfinite(traj_diff):
        row['max_traj_diff'] = 'mismatch'
    return row


def resolve(logs, args):
    """
    Re-run every logged request and compare; returns (rows, notes).

    Parameters
    ----------
    logs : list of SolveLogFile
        The files read.
    args : argparse.Namespace
        The tolerances.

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
            rows.append(compare(solve, result, error, args))
    return rows, notes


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


# --------------------------------------------------------------------------- --plots


def _safe(text):
    return re.sub(r'[^A-Za-z0-9_.-]+', '_', text) or 'solve'


def plot_solve(solve, directory):
    """
    Draw the convergence, torques and end-effector path of one solve to PNG.

    Parameters
    ----------
    solve : LoggedSolve
        The solve.
    directory : pathlib.Path
        Where the files go (created if missing).

    Returns
    -------
    list of str
        The files written (a plot without data is left out).

    """
    from matplotlib.figure import Figure

    directory.mkdir(parents=True, exist_ok=True)
    stem = f'{_safe(pathlib.Path(solve.path).stem)}_{solve.index:03d}_{_safe(solve.solve_id)}'
    title = f'{solve.robot} {solve.solve_id} ({solve_status(solve)})'
    written = []
    if solve.iterations:
        k = np.array([msg.iteration for msg in solve.iterations], dtype=float)
        objective = np.array([msg.objective for msg in solve.iterations], dtype=float)
        fig = Figure(figsize=(7, 6), layout='constrained')
        top, bottom = fig.subplots(2, 1, sharex=True)
        top.plot(k, objective, marker='.', label='objective')
        top.set_yscale('log' if np.all(objective > 0) else 'symlog')
        top.set_ylabel('objective')
        for name in ('inf_pr', 'inf_du'):
            values = np.array([getattr(msg, name) for msg in solve.iterations], dtype=float)
            bottom.semilogy(k, np.where(values > 0, values, np.nan), marker='.', label=name)
        bottom.set_xlabel('iteration')
        bottom.set_ylabel('infeasibility')
        for ax in (top, bottom):
            ax.grid(True, which='both', alpha=0.3)
            ax.legend()
        fig.suptitle(f'convergence: {title}')
        written.append(_save(fig, directory / f'{stem}_convergence.png'))
    if solve.joint_trajectory is not None and solve.joint_trajectory.points:
        names, times, _, efforts = joint_arrays(solve.joint_trajectory)
        active = [j for j in range(len(names)) if np.any(efforts[:, j] != 0.0)]
        fig = Figure(figsize=(7, 4), layout='constrained')
        ax = fig.subplots()
        for j in active or range(len(names)):
            ax.step(times, efforts[:, j], where='post', label=names[j])
        ax.set_xlabel('time [s]')
        ax.set_ylabel('torque [N m]')
        ax.grid(True, alpha=0.3)
        ax.legend()
        ax.set_title(f'torques: {title}')
        written.append(_save(fig, directory / f'{stem}_torques.png'))
    path = ee_path(solve.markers)
    if path is not None:
        fig = Figure(figsize=(6, 6), layout='constrained')
        ax = fig.add_subplot(projection='3d')
        ax.plot(path[:, 0], path[:, 1], path[:, 2], label='end effector')
        ax.scatter(*path[0], marker='o', label='start')
        ax.scatter(*path[-1], marker='s', label='end')
        if solve.request is not None:
            p = solve.request.goal.pose.position
            ax.scatter([p.x], [p.y], [p.z], marker='*', s=120, label='goal')
        ax.set_xlabel('x [m]')
        ax.set_ylabel('y [m]')
        ax.set_zlabel('z [m]')
        ax.set_box_aspect(None, zoom=0.85)
        ax.legend()
        ax.set_title(f'end-effector path: {title}')
        written.append(_save(fig, directory / f'{stem}_ee_path.png'))
    return written


def _save(fig, path):
    fig.savefig(path, dpi=100)
    return str(path)


# --------------------------------------------------------------------------- --publish


def schedule(solves, rate):
    """
    Return (seconds after start, LoggedMessage) of every message, for ``--publish``.

    Logged spacing divided by ``rate``; pauses between solves capped at
    :data:`MAX_SOLVE_GAP` s.

    Parameters
    ----------
    solves : list of LoggedSolve
        In replay order.
    rate : float
        Playback rate, > 0.

    Returns
    -------
    list of tuple

    """
    out = []
    clock = 0.0
    previous = None
    for solve in solves:
        for message in solve.messages:
            if previous is not None:
                step = max(0.0, (message.log_time - previous) * 1e-9 / rate)
                if message is solve.messages[0]:
                    step = min(step, MAX_SOLVE_GAP)
                clock += step
            previous = message.log_time
            out.append((clock, message))
    return out


def publish(solves, args):
    """
    Publish the logged messages onto ROS with their timing; returns a summary dict.

    Parameters
    ----------
    solves : list of LoggedSolve
        In replay order.
    args : argparse.Namespace
        ``rate`` and ``ros_argv`` (the arguments after ``--ros-args``).

    Returns
    -------
    dict
        ``messages`` published, ``topics`` and ``duration`` in seconds.

    Raises
    ------
    MctrajError
        If a logged type is not installed, or ``INVALID_REQUEST`` (field
        ``ros_args``) for bad ROS arguments.

    """
    import rclpy
    from rclpy.duration import Duration
    from rclpy.executors import ExternalShutdownException

    from mctraj_planner.ros.client import init_context

    ros_args = list(getattr(args, 'ros_argv', []) or [])
    ros_args = ros_args[ros_args.index('--ros-args'):] if '--ros-args' in ros_args else []
    context = init_context(ros_args)
    node = None
    published = 0
    started = time.monotonic()
    try:
        node = rclpy.create_node('mctraj_replay', context=context)
        plan = schedule(solves, args.rate)
        publishers, kinds = {}, {}
        for _, message in plan:
            if message.topic not in publishers:
                kinds[message.topic] = message.kind
                publishers[message.topic] = node.create_publisher(
                    message_class(message.type_name), message.topic, qos.profile(message.kind))
        deadline = time.monotonic() + DISCOVERY_WAIT
        while (time.monotonic() < deadline
               and not all(pub.get_subscription_count() for pub in publishers.values())):
            time.sleep(0.05)
        started = time.monotonic()
        for offset, message in plan:
            delay = started + offset - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            publishers[message.topic].publish(message.data)
            published += 1
        for topic, pub in publishers.items():
            if TOPIC_QOS.get(kinds[topic], {}).get('reliability') == 'reliable':
                pub.wait_for_all_acked(Duration(seconds=ACK_WAIT))
    except (KeyboardInterrupt, ExternalShutdownException):
        _err(f'--publish interrupted after {published} messages')
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    topics = sorted({message.topic for solve in solves for message in solve.messages})
    return {'messages': published, 'topics': topics,
            'duration': round(time.monotonic() - started, 3)}


# --------------------------------------------------------------------------- command


def run_replay(args):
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
    if args.rate <= 0 or not math.isfinite(args.rate):
        _err(f'mctraj replay: error: --rate must be > 0, got {args.rate}')
        return EXIT_USAGE
    for name in ('cost_rtol', 'traj_atol'):
        if not getattr(args, name) >= 0:
            _err(f'mctraj replay: error: --{name.replace("_", "-")} must be >= 0')
            return EXIT_USAGE
    if args.iter_tol < 0:
        _err('mctraj replay: error: --iter-tol must be >= 0')
        return EXIT_USAGE
    logs, files, files_ok = load_files(args.files)
    solves = [solve for log in logs for solve in log.solves]
    rows = [solve_row(solve) for solve in solves]
    report = {'files': files, 'solves': rows, 'published': None, 'resolve': None,
              'plots': None}
    exit_code = EXIT_OK if files_ok else EXIT_IO
    if not args.json:
        _print_listing(files, rows)
    for entry, log in _problems(files, logs):
        if entry['error']:
            _err(f'error: {entry["error"]}')
        else:
            _err(f'error: {log.describe()}')
    try:
        if args.publish and solves:
            report['published'] = publish(solves, args)
            if not args.json:
                _err(f'published {report["published"]["messages"]} messages on '
                     f'{len(report["published"]["topics"])} topics in '
                     f'{report["published"]["duration"]:.2f} s')
        if args.resolve:
            resolve_rows, notes = resolve(logs, args)
            report['resolve'] = resolve_rows
            report['resolve_notes'] = notes
            if not args.json:
                _print_resolve(resolve_rows, notes)
            if any(not row['ok'] for row in resolve_rows) and exit_code == EXIT_OK:
                exit_code = EXIT_REGRESSION
        if args.plots:
            written = []
            for solve in solves:
                written.extend(plot_solve(solve, pathlib.Path(args.plots)))
            report['plots'] = written
            if not args.json:
                _err(f'wrote {len(written)} plots to {args.plots}')
    except MctrajError as exc:
        _err(f'error: {exc.message}')
        report['error'] = exc.message
        exit_code = EXIT_USAGE if exc.fields.get('field') == 'ros_args' else EXIT_IO
    except OSError as exc:
        _err(f'error: {exc}')
        report['error'] = str(exc)
        exit_code = EXIT_IO
    report['exit_code'] = exit_code
    if args.json:
        sys.stdout.write(json.dumps(report, allow_nan=False) + '\n')
    return exit_code


def _problems(files, logs):
    by_path = {log.path: log for log in logs}
    for entry in files:
        log = by_path.get(entry['path'])
        if entry['error'] or (log is not None and log.recovered):
            yield entry, log
