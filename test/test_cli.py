# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The ``mctraj`` package itself: verbs, ``--ros-args`` split, summary dict, exit codes.

No solve runs here; the verbs' own outputs are checked in ``test_plan_cli.py``,
``test_client.py`` and ``test_replay.py`` against :data:`SUMMARY_KEYS` below.
"""

import pathlib
import re

from mctraj_planner import cli
from mctraj_planner.cli import output
from mctraj_planner.cli.arguments import split_ros_args
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]

# The documented key set of a solve summary (README "--json output"), written out here
# rather than imported so that a change to the code's list fails this test.
SUMMARY_KEYS = (
    'robot', 'solve_id', 'status', 'success', 'error_code', 'message', 'iterations',
    'wall_time_s', 'cost', 'ee_error', 'max_violation', 'n_variables', 'n_constraints',
    'nnz_jac', 'nnz_hess', 'solver_status', 'solver_status_text', 'time_build_s',
    'time_guess_s', 'time_callbacks_s', 'time_ipopt_s', 'regularised_iterations', 'terminal',
    'fidelity', 'knots', 'duration_s', 'final_positions', 'validation',
)


def check_summary_keys(obj):
    """Assert that ``obj`` holds the summary keys, in the documented order."""
    keys = [key for key in obj if key in SUMMARY_KEYS]
    assert keys == list(SUMMARY_KEYS), f'summary keys {list(obj)}'


def test_verbs_are_modules_with_add_arguments_and_main():
    assert cli.VERBS == ('plan', 'bench', 'goal', 'call', 'demo', 'replay', 'stress')
    for name in cli.VERBS:
        module = __import__(f'mctraj_planner.cli.{name}', fromlist=['main'])
        assert callable(module.add_arguments) and callable(module.main), name
        assert module.__doc__.strip(), f'{name} has no help line'


@pytest.mark.parametrize('argv, user, ros', [
    (['call', '--robot', 'arm'], ['call', '--robot', 'arm'], []),
    (['call', '--ros-args', '-r', '__ns:=/x'], ['call'], ['--ros-args', '-r', '__ns:=/x']),
    (['call', '--ros-args', '-r', '__ns:=/x', '--', '--robot', 'arm'],
     ['call', '--robot', 'arm'], ['--ros-args', '-r', '__ns:=/x']),
    (['demo', '--ros-args', '-p', 'a:=1', '--', '--json', '--ros-args', '-p', 'b:=2'],
     ['demo', '--json'], ['--ros-args', '-p', 'a:=1', '-p', 'b:=2']),
    (['call', '--ros-args'], ['call'], ['--ros-args']),
    (['replay', '--', '-file.mcap'], ['replay', '--', '-file.mcap'], []),
    (['call', '--ros-args', '--', '--'], ['call', '--'], ['--ros-args']),
])
def test_split_ros_args(argv, user, ros):
    assert split_ros_args(argv) == (user, ros)


def test_ros_args_never_reach_argparse(monkeypatch):
    seen = {}
    monkeypatch.setattr('mctraj_planner.cli.bench.main',
                        lambda args: seen.update(vars(args)) or 0)
    code = cli.main(['bench', '--ros-args', '-r', '__ns:=/x', '--', '--repeat', '2', '--json'])
    assert code == 0
    assert seen['repeat'] == 2 and seen['json'] is True
    assert seen['ros_argv'] == ['--ros-args', '-r', '__ns:=/x']


def test_bench_refuses_an_unknown_problem(capsys):
    assert cli.main(['bench', '--robot', 'r2d2']) == 2
    assert "unknown problem 'r2d2'" in capsys.readouterr().err


def test_bench_refuses_an_unknown_suite_arm(capsys):
    for suite_name in ('robots', 'warm'):
        assert cli.main(['bench', '--suite', suite_name, '--arm', 'r2d2']) == 2
        assert "unknown arm 'r2d2'" in capsys.readouterr().err


def test_bench_warm_streams_the_shipped_arm_or_suite_arms(monkeypatch):
    seen = {}

    def stream(planner, robot, **kwargs):
        seen[robot] = planner.robot(robot).settings['duration']
        return []

    monkeypatch.setattr('mctraj_planner.core.warm.stream_figures', stream)
    assert cli.main(['bench', '--suite', 'warm']) == 0
    assert list(seen) == ['arm'] and seen['arm'] > 0.0, 'the shipped arm, its own horizon'
    seen.clear()
    assert cli.main(['bench', '--suite', 'warm', '--arm', 'ur3', '--arm', 'arm']) == 0
    assert seen == {'ur3': 0.0, 'arm': seen['arm']} and seen['arm'] > 0.0


def test_exit_codes_of_every_error_code():
    expected = {'OK': 0, 'INVALID_REQUEST': 2, 'UNKNOWN_ROBOT': 2, 'UNREACHABLE': 2,
                'SOLVER_FAILED': 1, 'TIMEOUT': 1, 'BUSY': 3, 'CANCELLED': 1, 'INTERNAL': 1}
    assert {code.name: output.exit_code(code) for code in ErrorCode} == expected
    assert output.exit_code(200) == 1, 'a code from a newer planner counts as a failure'


def test_summary_of_an_error():
    obj = output.summary_dict(MctrajError(ErrorCode.UNREACHABLE, 'too far'), robot='arm',
                              solve_id='s1')
    check_summary_keys(obj)
    assert (obj['robot'], obj['solve_id'], obj['status'], obj['success'], obj['error_code'],
            obj['message']) == ('arm', 's1', 'unreachable', False, 3, 'too far')
    assert obj['iterations'] is None and obj['cost'] is None


def test_summary_of_a_missing_summary_is_incomplete():
    obj = output.summary_dict(None, robot='arm', solve_id='s2')
    check_summary_keys(obj)
    assert obj['status'] == 'incomplete' and obj['success'] is None and obj['robot'] == 'arm'


def test_summary_of_a_message_and_trajectory():
    from builtin_interfaces.msg import Duration
    from mctraj_msgs.msg import SolveSummary
    from trajectory_msgs.msg import JointTrajectory
    from trajectory_msgs.msg import JointTrajectoryPoint

    msg = SolveSummary(robot='acrobot', solve_id='s3', error_code=5, success=False,
                       message='late', iterations=12, wall_time=1.5, time_callbacks=0.5,
                       time_ipopt=0.75, cost=float('nan'), max_violation=0.25, ee_error=0.125,
                       n_variables=10, n_constraints=8, nnz_jacobian=30, nnz_hessian=20,
                       solver_status=-4, solver_status_text='Maximum_CpuTime_Exceeded',
                       terminal='rest', fidelity=0.0625)
    trajectory = JointTrajectory(joint_names=['a', 'b'], points=[
        JointTrajectoryPoint(positions=[0.0, 0.0], time_from_start=Duration()),
        JointTrajectoryPoint(positions=[0.5, -0.25],
                             time_from_start=Duration(sec=2, nanosec=500000000))])
    obj = output.summary_dict(msg, trajectory)
    check_summary_keys(obj)
    assert obj == {**dict.fromkeys(SUMMARY_KEYS), **{
        'robot': 'acrobot', 'solve_id': 's3', 'status': 'timeout', 'success': False,
        'error_code': 5, 'message': 'late', 'iterations': 12, 'wall_time_s': 1.5,
        'cost': None, 'ee_error': 0.125, 'max_violation': 0.25, 'n_variables': 10,
        'n_constraints': 8, 'nnz_jac': 30, 'nnz_hess': 20, 'solver_status': -4,
        'solver_status_text': 'Maximum_CpuTime_Exceeded', 'time_callbacks_s': 0.5,
        'time_ipopt_s': 0.75, 'terminal': 'rest', 'fidelity': 0.0625, 'knots': 2,
        'duration_s': 2.5,
        'final_positions': {'a': 0.5, 'b': -0.25}}}


def test_print_json_is_one_strict_line(capsys):
    output.print_json({'a': float('inf'), 'b': [float('nan'), 1.0], 'c': {'d': -float('inf')}})
    assert capsys.readouterr().out == '{"a": null, "b": [null, 1.0], "c": {"d": null}}\n'


def test_readme_documents_the_summary_keys():
    text = (ROOT / 'README.md').read_text()
    section = text.split('### `--json` output', 1)[1].split('\n## ', 1)[0]
    documented = tuple(re.findall(r'^\| `(\w+)` \|', section, flags=re.M))
    assert documented == SUMMARY_KEYS
    assert output.SUMMARY_KEYS == SUMMARY_KEYS


def _cli_functions():
    import ast

    for path in sorted((ROOT / 'mctraj_planner' / 'cli').glob('*.py')):
        tree = ast.parse(path.read_text())
        for node in tree.body:
            if isinstance(node, ast.FunctionDef):
                yield path, node


MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 60


def test_cli_modules_and_functions_stay_small():
    """No cli module over 500 lines; no function over 60 without its docstring saying why."""
    long_modules = [path.name for path in (ROOT / 'mctraj_planner' / 'cli').glob('*.py')
                    if len(path.read_text().splitlines()) > MAX_MODULE_LINES]
    assert not long_modules, long_modules
    import ast
    long_functions = [
        f'{path.name}:{node.name} ({node.end_lineno - node.lineno + 1} lines)'
        for path, node in _cli_functions()
        if node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
        and 'long because' not in (ast.get_docstring(node) or '')]
    assert not long_functions, long_functions


def test_python_dash_m_runs_the_same_command():
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, '-m', 'mctraj_planner', '--help'], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    for verb in cli.VERBS:
        assert verb in proc.stdout, proc.stdout
    proc = subprocess.run([sys.executable, '-m', 'mctraj_planner', 'bench', '--robot', 'x'],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "unknown problem 'x'" in proc.stderr, proc.stderr
