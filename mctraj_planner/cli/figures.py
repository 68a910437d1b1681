# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The figures of ``mctraj bench --plots DIR``: the paper's Figs. 2-6 and the scaling plot.

Drawn with matplotlib's object API (Agg, no display) from the plain rows of
:func:`mctraj_planner.core.comparison.run_job` (``trace`` for the paper suite).
Each function writes one PNG and returns its path, or None without data.
"""

import pathlib
from typing import List, Optional

import numpy as np

STYLES = {'maximal_exact': '-', 'maximal_lbfgs': '--', 'minimal_lbfgs': ':'}
PROBLEM_TITLES = {'acrobot': 'acrobot swing-up', 'arm': 'arm reach, gravity',
                  'arm_nograv': 'arm reach, no gravity'}


def _figure(**kwargs):
    from matplotlib.figure import Figure
    return Figure(layout='constrained', **kwargs)


def _save(fig, path):
    fig.savefig(path, dpi=100)
    return str(path)


def _held(times, torques):
    """Return times and torques held on each interval, the last one drawn to the end."""
    torques = np.asarray(torques)
    return np.asarray(times), np.concatenate([torques, torques[-1:]])


def _label(row):
    """Return ``formulation (status, iterations, cost)`` of a row."""
    cost = row.get('cost')
    cost = 'n/a' if cost is None else f'{cost:.4g}'
    return f'{row["formulation"]} ({row["status"]}, {row.get("iterations")} it, cost {cost})'


def _traced(rows, problem):
    return [r for r in rows if r['problem'] == problem and isinstance(r.get('trace'), dict)]


def _traced_problems(rows):
    """Return the problems with a traced row, in the order they first appear."""
    return list(dict.fromkeys(r['problem'] for r in rows if isinstance(r.get('trace'), dict)))


def end_effector_paths(rows: List[dict], directory: pathlib.Path,
                       problem: str = 'acrobot') -> Optional[str]:
    """Fig. 2: the end-effector path in the x-z plane coloured by time, per formulation."""
    traced = _traced(rows, problem)
    if not traced:
        return None
    fig = _figure(figsize=(4.2 * len(traced), 4.6))
    axes = np.atleast_1d(fig.subplots(1, len(traced), sharex=True, sharey=True))
    for ax, row in zip(axes, traced):
        path = np.array(row['trace']['ee_positions'])
        times = np.array(row['trace']['times'])
        ax.plot(path[:, 0], path[:, 2], color='0.8', lw=1)
        points = ax.scatter(path[:, 0], path[:, 2], c=times, cmap='viridis', s=14)
        goal = row['trace']['goal']
        ax.scatter([goal[0]], [goal[2]], marker='*', s=160, color='red', label='goal')
        ax.set_aspect('equal')
        ax.set_xlabel('x [m]')
        ax.scatter([path[0, 0]], [path[0, 2]], marker='s', s=50, color='black', label='start')
        ax.set_title(_label(row), fontsize='medium')
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel('z [m]')
    axes[0].legend(loc='lower left')
    fig.colorbar(points, ax=list(axes), label='time [s]')
    fig.suptitle(f'Fig. 2: end-effector path, {PROBLEM_TITLES.get(problem, problem)}')
    return _save(fig, directory / f'fig2_{problem}_ee_path.png')


def _torque_axes(ax, row, joints):
    torques = np.array(row['trace']['torques'])
    times = np.array(row['trace']['times'])
    names = row['trace']['actuated_joint_names']
    times, torques = _held(times, torques)
    for j in joints:
        ax.step(times, torques[:, j], where='post', label=names[j])
    ax.set_xlabel('time [s]')
    ax.set_ylabel('torque [N m]')
    ax.grid(True, alpha=0.3)


def elbow_torque(rows: List[dict], directory: pathlib.Path,
                 problem: str = 'acrobot') -> Optional[str]:
    """Fig. 3: the acrobot's elbow torque against time, every formulation in one axes."""
    traced = _traced(rows, problem)
    if not traced:
        return None
    fig = _figure(figsize=(7, 4))
    ax = fig.subplots()
    for row in traced:
        times, torques = _held(row['trace']['times'], row['trace']['torques'])
        ax.step(times, torques[:, -1], where='post', ls=STYLES.get(row['formulation'], '-'),
                label=_label(row))
    ax.set_xlabel('time [s]')
    ax.set_ylabel('elbow torque [N m]')
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(f'Fig. 3: elbow torque, {PROBLEM_TITLES.get(problem, problem)}')
    return _save(fig, directory / f'fig3_{problem}_elbow_torque.png')


def objective_history(rows: List[dict], directory: pathlib.Path) -> Optional[str]:
    """Fig. 4: objective against iteration, one axes per paper problem."""
    problems = _traced_problems(rows)
    if not problems:
        return None
    fig = _figure(figsize=(5 * len(problems), 4))
    axes = np.atleast_1d(fig.subplots(1, len(problems)))
    for ax, problem in zip(axes, problems):
        positive = True
        for row in _traced(rows, problem):
            it = np.array(row['trace']['iteration'])
            objective = np.array(row['trace']['objective'])
            positive = positive and bool(np.all(objective > 0))
            ax.plot(it, objective, ls=STYLES.get(row['formulation'], '-'),
                    label=row['formulation'])
        if positive:
            ax.set_yscale('log')
        else:
            ax.set_yscale('symlog', linthresh=1.0)
        ax.set_xlabel('iteration')
        ax.set_ylabel('objective')
        ax.set_title(PROBLEM_TITLES.get(problem, problem))
        ax.grid(True, which='both', alpha=0.3)
        ax.legend()
    fig.suptitle('Fig. 4: objective against iteration')
    return _save(fig, directory / 'fig4_objective.png')


def infeasibility_history(rows: List[dict], directory: pathlib.Path) -> Optional[str]:
    """Fig. 5: primal (top) and dual (bottom) infeasibility against iteration, per problem."""
    problems = _traced_problems(rows)
    if not problems:
        return None
    fig = _figure(figsize=(5 * len(problems), 6.5))
    axes = fig.subplots(2, len(problems), squeeze=False, sharex='col')
    for col, problem in enumerate(problems):
        for row in _traced(rows, problem):
            it = np.array(row['trace']['iteration'])
            for r, key in enumerate(('inf_pr', 'inf_du')):
                values = np.array(row['trace'][key], dtype=float)
                axes[r, col].semilogy(it, np.where(values > 0, values, np.nan),
                                      ls=STYLES.get(row['formulation'], '-'),
                                      label=row['formulation'])
        axes[0, col].set_title(PROBLEM_TITLES.get(problem, problem))
        axes[0, col].set_ylabel('primal infeasibility')
        axes[1, col].set_ylabel('dual infeasibility')
        axes[1, col].set_xlabel('iteration')
        for r in range(2):
            axes[r, col].grid(True, which='both', alpha=0.3)
        axes[0, col].legend()
    fig.suptitle('Fig. 5: primal and dual infeasibility against iteration')
    return _save(fig, directory / 'fig5_infeasibility.png')


def arm_torques(rows: List[dict], directory: pathlib.Path) -> Optional[str]:
    """Fig. 6: the arm's six joint torques, one axes per formulation (no gravity if run)."""
    problem = 'arm_nograv' if _traced(rows, 'arm_nograv') else 'arm'
    traced = _traced(rows, problem)
    if not traced:
        return None
    fig = _figure(figsize=(4.5 * len(traced), 4))
    axes = np.atleast_1d(fig.subplots(1, len(traced), sharey=True))
    for ax, row in zip(axes, traced):
        _torque_axes(ax, row, range(np.array(row['trace']['torques']).shape[1]))
        ax.set_title(_label(row), fontsize='medium')
    axes[0].legend(fontsize='small')
    fig.suptitle(f'Fig. 6: joint torques, {PROBLEM_TITLES.get(problem, problem)}')
    return _save(fig, directory / f'fig6_{problem}_torques.png')


def scaling_plot(rows: List[dict], directory: pathlib.Path, base_links: int,
                 base_knots: int) -> Optional[str]:
    """Log-log CPU time per iteration against knots (at ``base_links``) and links."""
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter
    from mctraj_planner.core.comparison_report import fit_exponent

    ran = [r for r in rows if 'cpu_per_iteration_ms' in r]
    if not ran:
        return None
    fig = _figure(figsize=(10, 4.2))
    left, right = fig.subplots(1, 2)
    for form in dict.fromkeys(r['formulation'] for r in ran):
        mine = [r for r in ran if r['formulation'] == form]
        for ax, key, fixed, other in ((left, 'knots', 'links', base_links),
                                      (right, 'links', 'knots', base_knots)):
            sweep = sorted((r for r in mine if r[fixed] == other), key=lambda r: r[key])
            if sweep:
                xs = [r[key] for r in sweep]
                ys = [r['cpu_per_iteration_ms'] for r in sweep]
                ax.loglog(xs, ys, marker='o', ls=STYLES.get(form, '-'),
                          label=f'{form} (p = {fit_exponent(xs, ys):.2f})')
                ax.xaxis.set_major_locator(FixedLocator(xs))
                ax.xaxis.set_major_formatter(ScalarFormatter())
                ax.xaxis.set_minor_formatter(NullFormatter())
    left.set_xlabel('knots N')
    left.set_title(f'{base_links}-link chain')
    right.set_xlabel('links')
    right.set_title(f'N = {base_knots}')
    for ax in (left, right):
        ax.set_ylabel('CPU time per iteration [ms]')
        ax.grid(True, which='both', alpha=0.3)
        ax.legend()
    fig.suptitle('Scaling: CPU time per iteration (log-log; p: fitted exponent of time ~ x^p)')
    return _save(fig, directory / 'scaling.png')


def write_figures(suite: str, rows: List[dict], directory: pathlib.Path,
                  base_links: Optional[int] = None,
                  base_knots: Optional[int] = None) -> List[str]:
    """
    Write the figures of a suite's rows; returns the paths written.

    Parameters
    ----------
    suite : str
        ``paper`` (Figs. 2-6), ``scaling`` (the scaling plot); ``robustness`` has none.
    rows : list of dict
        :func:`mctraj_planner.core.comparison.run_job` results.
    directory : str or pathlib.Path
        Created if missing.
    base_links, base_knots : int, optional
        The scaling sweeps' fixed values.

    Returns
    -------
    list of str

    """
    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    if suite == 'paper':
        paths = [end_effector_paths(rows, directory), elbow_torque(rows, directory),
                 objective_history(rows, directory), infeasibility_history(rows, directory),
                 arm_torques(rows, directory)]
    elif suite == 'scaling':
        paths = [scaling_plot(rows, directory, base_links, base_knots)]
    else:
        paths = []
    return [p for p in paths if p is not None]
