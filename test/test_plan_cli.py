# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
``mctraj plan`` and ``mctraj bench`` (issue 4 item 6), in-process and as the console script.

Most runs call :func:`mctraj_planner.cli.main` with pytest's ``capsys``. The
problems are short so that the default run stays fast: the acrobot over 1 s
with 21 knots towards the end-effector position of a small joint motion, and
``test/data/chain5.urdf`` with default settings towards the end-effector
position of small joint angles.
"""

import json
import math
import pathlib
import shutil
import subprocess
import sys

from mctraj_planner import cli
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.log.reader import read_log
import numpy as np
import pytest
from test_cli import check_summary_keys

DATA = pathlib.Path(__file__).parent / 'data'
CHAIN5 = DATA / 'chain5.urdf'
CHAIN5_EE_LINK = 'tool'
CHAIN5_ANGLES = (0.1, -0.1, 0.1, 0.1, 0.0)
# The longest time limit: a slow machine must not fail a solve. The short acrobot goal is no
# equilibrium of its passive first joint, so it is planned with a free end (--terminal free,
# also checking that the flag reaches the request).
SHORT = ('--knots', '21', '--duration', '1.0', '--timeout', '3600', '--terminal', 'free')
# Acrobot joint motion from its hanging start whose end-effector position is the goal.
ACROBOT_MOTION = (0.6, -0.4)
GOAL_TOL = 1e-4
MAX_VIOLATION = 1e-6
SUBPROCESS_TIMEOUT = 120.0

REQUIRED_KEYS = ('robot', 'status', 'success', 'iterations', 'wall_time_s', 'cost', 'ee_error',
                 'max_violation', 'n_variables', 'n_constraints', 'nnz_jac', 'nnz_hess')
BENCH_KEYS = ('median_wall_time_s', 'factorizations_per_iteration',
              'inertia_corrections_per_iteration', 'time_cyipopt_copies_s',
              'cpu_total_s', 'cpu_callbacks_fraction', 'cpu_copies_fraction',
              'cpu_linear_solver_fraction', 'cpu_ipopt_other_fraction',
              'cpu_per_factorization_ms', 'cpu_backsolves_s')


def goal_args(model, angles):
    theta = np.asarray(angles, dtype=float)
    goal = kinematics.end_effector_position(model, kinematics.forward_kinematics(model, theta))
    return ['--goal', *(repr(float(v)) for v in goal)]


@pytest.fixture(scope='module')
def acrobot_goal(acrobot):
    return goal_args(acrobot, acrobot.start_positions + np.array(ACROBOT_MOTION))


@pytest.fixture(scope='module')
def chain5_goal():
    settings = robot_settings.default_settings(CHAIN5)
    settings['ee_link'] = CHAIN5_EE_LINK
    return goal_args(mechanism.MechanismModel.from_urdf(CHAIN5, settings), CHAIN5_ANGLES)


def run(capsys, *argv):
    """Run ``mctraj ARGV`` in-process; return (exit code, stdout, stderr)."""
    try:
        code = cli.main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def one_json_object(out):
    """Parse stdout, which must hold exactly one JSON object (on one line)."""
    lines = out.strip().splitlines()
    assert len(lines) == 1, f'stdout holds {len(lines)} lines, not one JSON object: {out!r}'
    obj = json.loads(lines[0])
    assert isinstance(obj, dict), f'stdout is a {type(obj).__name__}, not an object: {out!r}'
    return obj


def check_success(obj, robot):
    check_summary_keys(obj)
    missing = [k for k in REQUIRED_KEYS if k not in obj]
    assert not missing, f'JSON lacks {missing}: {obj}'
    assert obj['robot'] == robot and obj['status'] == 'ok' and obj['success'] is True, obj
    assert obj['ee_error'] <= GOAL_TOL, f'ee_error {obj["ee_error"]}'
    assert obj['max_violation'] <= MAX_VIOLATION, f'max_violation {obj["max_violation"]}'
    for key in ('iterations', 'n_variables', 'n_constraints', 'nnz_jac', 'nnz_hess'):
        assert isinstance(obj[key], int) and obj[key] > 0, f'{key} = {obj[key]!r}'
    for key in ('wall_time_s', 'cost'):
        assert isinstance(obj[key], float) and math.isfinite(obj[key]), f'{key} = {obj[key]!r}'
    print(f'{robot}: {obj["iterations"]} iterations, {obj["wall_time_s"]:.3f} s, cost '
          f'{obj["cost"]:.6g}, ee error {obj["ee_error"]:.2e} m, n={obj["n_variables"]}, '
          f'm={obj["n_constraints"]}, nnz(jac)={obj["nnz_jac"]}, nnz(hess)={obj["nnz_hess"]}')


def test_plan_json_prints_one_object(capsys, acrobot_goal):
    code, out, err = run(capsys, 'plan', '--robot', 'acrobot', *SHORT, *acrobot_goal, '--json')
    assert code == 0, f'exit {code}; stderr: {err}'
    obj = one_json_object(out)
    check_success(obj, 'acrobot')
    assert obj['knots'] == 21 and obj['duration_s'] == pytest.approx(1.0), obj
    assert 'acrobot: OK' in err and 'iterations' in err, f'human summary missing: {err!r}'


def test_plan_human_summary_goes_to_stderr(capsys, acrobot_goal):
    code, out, err = run(capsys, 'plan', '--robot', 'acrobot', *SHORT, *acrobot_goal)
    assert code == 0, f'exit {code}; stderr: {err}'
    assert out == '', f'stdout without --json: {out!r}'
    assert 'acrobot: OK' in err and 'nnz(jac)' in err, err


def test_plan_lbfgs_reports_no_hessian(capsys, acrobot_goal):
    code, out, err = run(capsys, 'plan', '--robot', 'acrobot', *SHORT, *acrobot_goal,
                         '--hessian', 'lbfgs', '--json')
    obj = one_json_object(out)
    print(f'lbfgs: exit {code}, {obj["status"]}, {obj["iterations"]} iterations')
    assert obj['nnz_hess'] == 0, f'nnz_hess {obj["nnz_hess"]} under lbfgs'
    assert code == 0, f'exit {code}; stderr: {err}'
    check_summary_keys(obj)
    assert obj['success'] is True and obj['status'] == 'ok', obj
    assert obj['ee_error'] <= GOAL_TOL and obj['max_violation'] <= MAX_VIOLATION, obj


USAGE_ERRORS = {
    'no_robot': (['plan'], 'give --robot NAME or --urdf FILE', 'invalid_request'),
    'bad_option': (['plan', '--robot', 'acrobot', '--option', 'max_iter'], 'not NAME=VALUE',
                   'invalid_request'),
    'unknown_robot': (['plan', '--robot', 'r2d2'], "unknown robot 'r2d2'", 'unknown_robot'),
    'urdf_without_ee_link': (['plan', '--urdf', str(CHAIN5), '--goal', '0', '0', '1'],
                             '--ee-link', 'invalid_request'),
    'unreachable_goal': (['plan', '--robot', 'arm', '--goal', '5', '0', '0'], 'beyond the reach',
                         'unreachable'),
}


@pytest.mark.parametrize('name', list(USAGE_ERRORS))
def test_usage_errors_exit_2(name, capsys):
    argv, phrase, status = USAGE_ERRORS[name]
    code, out, err = run(capsys, *argv)
    assert code == 2, f'{name}: exit {code}; stderr: {err}'
    assert out == '', f'{name}: stdout without --json: {out!r}'
    assert phrase in err, f'{name}: stderr {err!r} lacks {phrase!r}'
    code, out, err = run(capsys, *argv, '--json')
    assert code == 2, f'{name} --json: exit {code}; stderr: {err}'
    obj = one_json_object(out)
    check_summary_keys(obj)
    assert obj['success'] is False and obj['status'] == status, f'{name}: {obj}'
    assert phrase in obj['message'], f'{name}: message {obj["message"]!r}'


@pytest.mark.parametrize('argv, phrase', [
    (['plan', '--robot', 'acrobot', '--hessian', 'bfgs'], 'invalid choice'),
    (['plan', '--robot', 'acrobot', '--knots', 'many'], 'invalid int value'),
    (['plan', '--robot', 'acrobot', '--goal', '0', '1'], 'expected 3 arguments'),
])
def test_argparse_errors_exit_2(argv, phrase, capsys):
    code, out, err = run(capsys, *argv)
    assert code == 2 and phrase in err, f'exit {code}; stderr {err!r}'
    assert out == ''


def test_failed_solve_exits_1(capsys, acrobot_goal):
    code, out, err = run(capsys, 'plan', '--robot', 'acrobot', *SHORT, *acrobot_goal,
                         '--option', 'max_iter=2', '--json')
    obj = one_json_object(out)
    assert code == 1, f'exit {code}; {obj}'
    assert obj['success'] is False and obj['status'] == 'solver_failed', obj
    assert obj['iterations'] == 2 and 'Maximum_Iterations_Exceeded' in obj['solver_status_text']
    assert 'SOLVER_FAILED' in err, err


def test_plan_any_urdf_with_default_settings(capsys, chain5_goal):
    code, out, err = run(capsys, 'plan', '--urdf', CHAIN5, '--ee-link', CHAIN5_EE_LINK,
                         *chain5_goal, '--timeout', '3600', '--json')
    assert code == 0, f'exit {code}; stderr: {err}'
    obj = one_json_object(out)
    check_success(obj, 'chain5')
    # Default settings: the horizon and knots from the motion and the limits, as the
    # service and the topic goal get them (the same Planner._prepare).
    settings = robot_settings.default_settings(CHAIN5)
    settings['ee_link'] = CHAIN5_EE_LINK
    model = mechanism.MechanismModel.from_urdf(CHAIN5, settings)
    goal = np.array([float(v) for v in chain5_goal[1:]])
    prep = Planner([model])._prepare(PlanRequest(robot=model.name, goal_position=goal))
    assert obj['knots'] == prep.knots and obj['duration_s'] == pytest.approx(
        prep.h * (prep.knots - 1)), obj


def test_plan_writes_a_readable_mcap(capsys, tmp_path, acrobot_goal):
    path = tmp_path / 'plan.mcap'
    code, out, err = run(capsys, 'plan', '--robot', 'acrobot', *SHORT, *acrobot_goal, '--json',
                         '--mcap', path)
    assert code == 0, f'exit {code}; stderr: {err}'
    obj = one_json_object(out)
    log = read_log(path)
    print(f'{path.name}: {log.size} bytes, {log.messages} messages, {len(log.solves)} solves')
    assert log.closed and not log.problems, f'{log.describe()}: {log.problems}'
    assert len(log.solves) == 1 and log.complete_solves == 1, log.describe()
    solve = log.solves[0]
    assert solve.robot == 'acrobot' and 'acrobot' in log.robots, (solve.robot, log.robots)
    assert solve.summary.success and solve.summary.iterations == obj['iterations'], (
        f'summary {solve.summary.success}, {solve.summary.iterations} iterations; JSON {obj}')
    assert solve.iterations and solve.joint_trajectory is not None, 'no iterations/trajectory'
    assert len(solve.joint_trajectory.points) == obj['knots']


def test_console_script(acrobot_goal):
    script = pathlib.Path(sys.executable).with_name('mctraj')
    if not script.exists():
        script = shutil.which('mctraj')
    assert script, 'the mctraj console script is not installed (make setup)'
    proc = subprocess.run([str(script), 'plan', '--robot', 'acrobot', *SHORT, *acrobot_goal,
                           '--json'], capture_output=True, text=True,
                          timeout=SUBPROCESS_TIMEOUT)
    assert proc.returncode == 0, f'exit {proc.returncode}; stderr: {proc.stderr}'
    check_success(one_json_object(proc.stdout), 'acrobot')
    assert 'acrobot: OK' in proc.stderr, proc.stderr


@pytest.mark.slow
def test_bench_json(capsys):
    code, out, err = run(capsys, 'bench', '--robot', 'arm', '--repeat', '1', '--json')
    report = one_json_object(out)
    assert code == 0, f'exit {code}; stderr: {err}'
    assert list(report) == ['arm'], f'problems {list(report)}'
    entry = report['arm']
    check_summary_keys(entry)
    missing = [k for k in BENCH_KEYS if k not in entry]
    assert not missing, f'bench lacks {missing}: {sorted(entry)}'
    for key in BENCH_KEYS:
        assert isinstance(entry[key], float) and math.isfinite(entry[key]), f'{key} {entry[key]}'
    assert entry['success'] and entry['median_wall_time_s'] > 0.0, entry
    assert entry['factorizations_per_iteration'] >= 1.0, entry
    # Every rejected trial factorization (wrong inertia, singular) is one of the factorizations,
    # and every iteration keeps one: the rest.
    corrections = entry['inertia_corrections'] + entry['singular_corrections']
    assert entry['factorizations'] - corrections >= entry['iterations'], entry
    assert f'{entry["inertia_corrections_per_iteration"]:.2f} inertia corrections/it' in err, err
    assert 0.0 < entry['cpu_callbacks_fraction'] < 1.0, entry
    assert 0.0 < entry['cpu_linear_solver_fraction'] < 1.0, entry
    # The linear solver's CPU is its factorizations, its back solves and one analysis.
    assert 0.0 < entry['cpu_backsolves_s'] < entry['cpu_linear_solver_s'], entry
    assert entry['cpu_factorizations_s'] == pytest.approx(
        entry['factorizations'] * entry['cpu_per_factorization_ms'] / 1e3), entry
    assert entry['cpu_factorizations_s'] > entry['cpu_backsolves_s'], entry
    assert f'factorizations {entry["cpu_per_factorization_ms"]:.1f} ms each' in err, err
    print(f'bench arm: {entry["iterations"]} iterations, median wall '
          f'{entry["median_wall_time_s"]:.3f} s, {entry["factorizations_per_iteration"]:.2f} '
          f'factorizations/iteration, cyipopt copies {entry["time_cyipopt_copies_s"]:.3f} s, '
          f'linear solver {entry.get("time_linear_solver_s", float("nan")):.3f} s')
    assert 'arm: OK' in err, err


def test_bench_cpu_total_is_the_solves_cpu_time():
    """The bench's CPU total is ``SolveStats.time_solve_cpu``; Ipopt's timers give the parts."""
    from mctraj_planner.core import bench
    from mctraj_planner.core.types import SolveStats

    timers = {'OverallAlgorithm': 3.9, 'Function Evaluations': 1.0,
              'StdAugSystemSolverMultiSolve': 2.0}
    split = bench.cpu_split(timers, SolveStats(time_solve_cpu=4.0, time_callbacks_cpu=0.75))
    assert split['cpu_total_s'] == 4.0, split
    parts = {'cpu_callbacks': 0.75, 'cpu_copies': 0.25, 'cpu_linear_solver': 2.0,
             'cpu_ipopt_other': 1.0}
    for name, seconds in parts.items():
        assert split[f'{name}_s'] == pytest.approx(seconds, abs=1e-12), (name, split)
        assert split[f'{name}_fraction'] == pytest.approx(seconds / 4.0, abs=1e-12), (name, split)


def test_bench_factorization_time_is_the_linear_solver_less_its_back_solves():
    """Factorizations: the linear solves less their back solves and the one analysis."""
    from mctraj_planner.core import bench

    timers = {'StdAugSystemSolverMultiSolve': 2.0, 'LinearSystemBackSolve': 0.3,
              'LinearSystemSymbolicFactorization': 0.1}
    split = bench.factorization_split(timers, 32)
    assert split['cpu_factorizations_s'] == pytest.approx(1.6, abs=1e-12), split
    assert split['cpu_per_factorization_ms'] == pytest.approx(50.0, abs=1e-9), split
    assert split['cpu_backsolves_s'] == 0.3 and split['cpu_symbolic_s'] == 0.1, split
    assert math.isnan(bench.factorization_split(timers, 0)['cpu_per_factorization_ms'])


def test_plan_minimal_coordinates(capsys, acrobot_goal):
    """``--coordinates minimal`` plans the baseline formulation (limited memory by default)."""
    code, out, err = run(capsys, 'plan', '--robot', 'acrobot', *SHORT, *acrobot_goal,
                         '--coordinates', 'minimal', '--json')
    assert code == 0, f'exit {code}; stderr: {err}'
    obj = one_json_object(out)
    assert obj['success'] is True and obj['nnz_hess'] == 0, obj
    # Joint angles and rates at knots 1..N-1, one torque per interval.
    assert obj['n_variables'] == 20 * (2 * 2 + 1), obj
    code, out, err = run(capsys, 'plan', '--robot', 'acrobot', *SHORT, *acrobot_goal,
                         '--coordinates', 'minimal', '--hessian', 'exact', '--json')
    assert code == 2 and 'lbfgs' in one_json_object(out)['message'], (code, out, err)
