# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Plots of logged solves (matplotlib, Agg, no display) and the arrays they need.

:func:`plot_solve` writes three PNGs per solve:
``<file>_<index>_<solve>_convergence.png`` (objective, and inf_pr/inf_du,
against the time since the solve's request, log scale: when each iteration
happened), ``..._torques.png`` (the effort of every actuated joint against
time, held per interval) and ``..._ee_path.png`` (the end-effector path of the
``<robot>/ee_path`` marker, with start, end and goal).
"""

import pathlib
import re

from mctraj_planner.log.reader import solve_status
import numpy as np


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
        The markers of ``markers.result_to_markers`` (namespace ``<robot>/ee_path``).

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


def iteration_times(solve):
    """
    Return when each iteration of a solve was logged, seconds after its first record.

    Parameters
    ----------
    solve : LoggedSolve
        A solve read by :func:`~mctraj_planner.log.reader.read_log`.

    Returns
    -------
    ndarray, shape (len(solve.iterations),)

    """
    times = [m.log_time for m in solve.messages if m.kind == 'iterations']
    return (np.array(times, dtype=float) - solve.start_time) * 1e-9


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
        k = iteration_times(solve)
        objective = np.array([msg.objective for msg in solve.iterations], dtype=float)
        fig = Figure(figsize=(7, 6), layout='constrained')
        top, bottom = fig.subplots(2, 1, sharex=True)
        top.plot(k, objective, marker='.', label='objective')
        top.set_yscale('log' if np.all(objective > 0) else 'symlog')
        top.set_ylabel('objective')
        for name in ('inf_pr', 'inf_du'):
            values = np.array([getattr(msg, name) for msg in solve.iterations], dtype=float)
            bottom.semilogy(k, np.where(values > 0, values, np.nan), marker='.', label=name)
        bottom.set_xlabel('time since the request [s]')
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
        ax.grid(True, alpha=0.3)
        _label(ax, f'torques: {title}', x='time [s]', y='torque [N m]')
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
        ax.set_box_aspect(None, zoom=0.85)
        _label(ax, f'end-effector path: {title}', x='x [m]', y='y [m]', z='z [m]')
        written.append(_save(fig, directory / f'{stem}_ee_path.png'))
    return written


def _label(ax, title, **labels):
    """Label the axes (``x='time [s]'``, ...), add the legend and the title."""
    for axis, text in labels.items():
        getattr(ax, f'set_{axis}label')(text)
    ax.legend()
    ax.set_title(title)


def _save(fig, path):
    fig.savefig(path, dpi=100)
    return str(path)
