# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The comparison suites (issue 11 items 2-6): job lists, fits, and the CI subset.

The CI subset runs one small problem per suite (``slow``: real solves, kept
to a few seconds each): the paper acrobot in both coordinates, one arm goal and
one acrobot start for robustness, 2- and 3-link chains at few knots for
scaling, a process pool against a serial run, and ``mctraj bench --suite`` with
``--json`` and ``--plots``. The full suites are benchmarks that print figures
(README), not tests.
"""

import json

from mctraj_planner import cli
from mctraj_planner.cli import figures
from mctraj_planner.core import baseline
from mctraj_planner.core import chain
from mctraj_planner.core import comparison
from mctraj_planner.core import comparison_jobs
from mctraj_planner.core import comparison_report
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
import numpy as np
from planner_doubles import SOLVE_TIMEOUT
import pytest

TINY_LINKS = (2, 3)
TINY_KNOTS = (21, 31)
# Solves that must succeed get the longest limit, so that a loaded machine cannot fail them.


def test_chain_urdf_builds_an_n_link_chain():
    for links in (1, 2, 5):
        model = comparison_jobs.chain_model(links, knots=11)
        assert (model.nb, model.nj, model.nu) == (links, links, links), repr(model)
        total = np.sum(kinematics.end_effector_position(
            model, kinematics.forward_kinematics(model, np.zeros(links))))
        assert total == pytest.approx(chain.CHAIN_LENGTH), f'upright tip z = {total}'
    with pytest.raises(comparison_jobs.MctrajError):
        chain.chain_urdf(0)


def test_fit_exponent_recovers_a_power_law():
    x = np.array([51.0, 101.0, 201.0, 401.0])
    assert comparison_report.fit_exponent(x, 3.0 * x ** 1.5) == pytest.approx(1.5)
    assert np.isnan(comparison_report.fit_exponent([51.0], [1.0]))
    assert comparison_report.fit_exponent([1.0, 2.0, 4.0, 8.0], [1.0, 2.0, float('nan'), 8.0]) == (
        pytest.approx(1.0))


def test_scaling_exponents_are_fitted_on_cpu_time():
    # Wall times of a sweep that ran while the load fell (each row faster than the linear
    # trend): the fit must follow the CPU times, which are linear in knots and links.
    rows = []
    for form in ('maximal_exact', 'minimal_lbfgs'):
        for links, knots, wall in ((4, 51, 40.0), (4, 101, 30.0), (4, 201, 20.0), (2, 51, 80.0),
                                   (8, 51, 60.0)):
            cpu = 0.01 * links * knots
            rows.append({'formulation': form, 'links': links, 'knots': knots, 'iterations': 10,
                         'time_per_iteration_ms': wall, 'time_solve_s': wall / 100.0,
                         'cpu_per_iteration_ms': cpu, 'cpu_solve_s': cpu / 100.0,
                         'cpu_callbacks_s': 0.2 * cpu / 100.0, 'nnz_kkt': 9 * links * knots,
                         'cpu_linear_solver_s': 0.7 * cpu * links / 100.0})
    summary = comparison_report.scaling_summary(rows, base_links=4, base_knots=51)
    assert [s['formulation'] for s in summary] == ['maximal_exact', 'minimal_lbfgs']
    for s in summary:
        for sweep in ('knots', 'links'):
            for part in ('', '_total', '_callbacks', '_nnz_kkt'):
                assert s[f'exponent_{sweep}{part}'] == pytest.approx(1.0), (sweep, part, s)
        # The linear solver's part grows as links^2 here (a banded factorization).
        assert s['exponent_knots_linear_solver'] == pytest.approx(1.0), s
        assert s['exponent_links_linear_solver'] == pytest.approx(2.0), s


def test_job_lists():
    paper = comparison_jobs.paper_jobs()
    problems = len(comparison_jobs.PAPER_PROBLEMS)
    assert len(paper) == problems * (len(comparison_jobs.FORMULATIONS) + 2), len(paper)
    crossed = [job for job in paper if job.warm_from]
    assert {(job.formulation, job.warm_from) for job in crossed} == {
        comparison_jobs.CROSS, comparison_jobs.CROSS[::-1]}
    assert all(job.initial_guess == 'warm' and job.repeat == 1 for job in crossed)
    assert len(comparison_jobs.paper_jobs(formulations=('maximal_exact',))) == problems
    robust = comparison_jobs.robustness_jobs()
    assert len(robust) == 2 * (comparison_jobs.ROBUST_ARM_GOALS
                               + comparison_jobs.ROBUST_ACROBOT_STARTS)
    assert robust == comparison_jobs.robustness_jobs(), 'seeded draws must repeat'
    arm = mechanism.load_robot('arm')
    goals = {job.goal for job in robust if job.robot == 'arm'}
    assert len(goals) == comparison_jobs.ROBUST_ARM_GOALS, f'{len(goals)} distinct arm goals'
    for goal in list(goals)[:3]:
        _, residual = baseline.inverse_kinematics(arm, goal, arm.start_positions)
        assert residual < 1e-6, f'arm goal {goal} not reached by IK: {residual:.2e}'
    scaling = comparison_jobs.scaling_jobs()
    shapes = {(job.links, job.knots) for job in scaling}
    assert len(shapes) == (len(comparison_jobs.SCALING_LINKS)
                           + len(comparison_jobs.SCALING_KNOTS) - 1)
    with pytest.raises(comparison_jobs.MctrajError):
        comparison_jobs.suite_jobs('everything')


def without_timings(row):
    """Drop the fields that depend on the machine's load (times, CPU times), not the iterates."""
    return {k: v for k, v in row.items()
            if not (k.startswith(('time_', 'cpu_')) or k == 'wall_time_s')}


@pytest.mark.slow
def test_paper_subset_both_coordinates(tmp_path):
    jobs = comparison_jobs.paper_jobs(problems=('acrobot',),
                                      formulations=('maximal_exact', 'minimal_lbfgs'), repeat=1,
                                      timeout=SOLVE_TIMEOUT)
    rows = comparison.run_jobs(jobs, 1)
    assert len(rows) == 4, [(r['formulation'], r['warm_from']) for r in rows]
    for row in rows:
        assert row['success'], f'{row["formulation"]}: {row["status"]} {row["message"]}'
        assert np.isfinite(row['fidelity']) and row['fidelity'] > 0.0, row['fidelity']
    maximal, minimal, max_from_min, min_from_max = rows
    for row in (maximal, minimal):
        assert row['factorizations_per_iteration'] >= 1.0, row
        assert len(row['trace']['iteration']) >= row['iterations'], row['formulation']
    assert minimal['nnz_hess'] == 0 and maximal['nnz_hess'] > 0
    assert minimal['n_variables'] == 100 * 5, minimal['n_variables']
    # The cross-check: its first (untimed) solve is the other row's solve, iterate for iterate.
    assert (max_from_min['warm_from'], min_from_max['warm_from']) == (
        'minimal_lbfgs', 'maximal_exact')
    assert max_from_min['warm_from_iterations'] == minimal['iterations']
    assert max_from_min['warm_from_cost'] == minimal['cost']
    assert min_from_max['warm_from_iterations'] == maximal['iterations']
    assert max_from_min['trace'] is False, 'the cross-check keeps no trace'
    assert 'factorizations_per_iteration' not in max_from_min
    # Figs. 2-5 from the traced rows only (Fig. 6 needs the arm).
    paths = figures.write_figures('paper', rows, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        'fig2_acrobot_ee_path.png', 'fig3_acrobot_elbow_torque.png', 'fig4_objective.png',
        'fig5_infeasibility.png'], paths


@pytest.mark.slow
def test_robustness_subset():
    rows = comparison.run_jobs(comparison_jobs.robustness_jobs(
        arm_goals=1, acrobot_starts=1, timeout=SOLVE_TIMEOUT), 1)
    summary = comparison_report.robustness_summary(rows)
    assert {(s['set'], s['formulation']) for s in summary} == {
        (robot, form) for robot in ('arm', 'acrobot')
        for form in ('maximal_exact', 'minimal_lbfgs')}
    for s in summary:
        mine = [r for r in rows if (r['robot'], r['formulation']) == (s['set'], s['formulation'])]
        assert s['count'] == len(mine) == 1, s
        assert s['successes'] == sum(bool(r['success']) for r in mine), (s, mine)
        assert s['success_rate'] == s['successes'] / s['count'], s
        if s['set'] == 'arm':
            # The first seeded arm goal is reachable by construction; both formulations solve it.
            assert s['successes'] == 1, mine
    print(summary)


@pytest.mark.slow
def test_scaling_subset_pool_equals_serial():
    jobs = comparison_jobs.scaling_jobs(links=TINY_LINKS, knots=TINY_KNOTS, base_links=2,
                                        base_knots=21, timeout=SOLVE_TIMEOUT)
    serial = comparison.run_jobs(jobs, 1)
    pooled = comparison.run_jobs(jobs, 2)
    for row in serial + pooled:
        # The solve's process CPU time: positive, and within the whole job's CPU time.
        assert 0.0 < row['cpu_solve_s'] <= row['cpu_time_s'], row
        assert row['cpu_per_iteration_ms'] == pytest.approx(
            1e3 * row['cpu_solve_s'] / row['iterations']), row
    assert [without_timings(r) for r in serial] == [without_timings(r) for r in pooled]
    summary = comparison_report.scaling_summary(serial, base_links=2, base_knots=21)
    for s in summary:
        assert np.isfinite(s['exponent_links']) and np.isfinite(s['exponent_knots']), s


@pytest.mark.slow
def test_bench_suite_cli_json_and_plots(capsys, tmp_path):
    code = cli.main(['bench', '--suite', 'scaling', '--links', '2', '--knots', '21', '31',
                     '--jobs', '1', '--timeout', str(SOLVE_TIMEOUT), '--json', '--plots',
                     str(tmp_path)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    report = json.loads(captured.out)
    assert report['suite'] == 'scaling' and len(report['rows']) == 4, report.keys()
    assert '| formulation |' in captured.err, 'the Markdown tables go to stderr with --json'
    assert [p.name for p in tmp_path.iterdir()] == ['scaling.png']
    assert (tmp_path / 'scaling.png').stat().st_size > 0


def test_bench_suite_bad_arguments(capsys):
    assert cli.main(['bench', '--suite', 'paper', '--jobs', '0']) == 2
    assert '--jobs' in capsys.readouterr().err
    assert cli.main(['bench', '--suite', 'paper', '--robot', 'pendulum']) == 2
