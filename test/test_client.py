# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
``mctraj goal``, ``mctraj call`` and ``mctraj demo`` against a real planner node.

The planner runs in this process under the namespace ``/cli_test_<pid>`` (so
that it cannot be confused with another planner on the test domain, from a
concurrent run included), spun in a thread; each command makes its own rclpy
context and talks to it over DDS. Every ``--json`` object is checked for the
documented summary keys (:data:`test_cli.SUMMARY_KEYS`).
"""

import json
import os
import pathlib

from mctraj_planner import cli
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from node_harness import NodeHarness
from node_harness import own_context
from node_harness import start_planner_node
import numpy as np
from planner_doubles import SOLVE_TIMEOUT
import pytest
from test_cli import check_summary_keys
from test_node import write_arm21
import yaml

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[1]
NAMESPACE = f'/cli_test_{os.getpid()}'
DEMO_NAMESPACE = f'/demo_test_{os.getpid()}'
DEMO_BAD_NAMESPACE = f'/demo_bad_{os.getpid()}'
# --wait of the calls that reach the planner: a cap for a loaded machine, not a bound.
WAIT = ('--wait', '300')
NODE = f'{NAMESPACE}/mctraj_planner'


def write_short_acrobot(folder):
    """
    Write the acrobot's settings over 1 s and 21 knots; return the YAML path.

    Its swing-up to the default goal is then infeasible: Ipopt ends with
    ``Infeasible_Problem_Detected`` (SOLVER_FAILED), the same every run.
    """
    settings = yaml.safe_load((mechanism.config_dir() / 'robots' / 'acrobot.yaml').read_text())
    settings['urdf'] = str(mechanism.config_dir() / 'robots' / 'acrobot.urdf')
    settings.update(knots=21, duration=1.0)
    path = pathlib.Path(folder) / 'acrobot_short.yaml'
    path.write_text(yaml.safe_dump(settings))
    return path


@pytest.fixture(scope='module')
def planner(tmp_path_factory):
    folder = tmp_path_factory.mktemp('cli')
    with own_context() as context:
        node = start_planner_node(context, NAMESPACE, {
            'log_directory': str(folder / 'logs'),
            'robots.arm.settings': str(write_arm21(folder)),
            'robots.acrobot.settings': str(write_short_acrobot(folder)),
            # Plans must not fail for a slow (shared) machine: the longest time limit.
            'timeout': SOLVE_TIMEOUT})
        harness = NodeHarness(context, node)
        try:
            yield node
        finally:
            harness.close()


def run(capsys, *argv):
    code = cli.main(list(argv))
    captured = capsys.readouterr()
    out = captured.out.strip()
    return code, (json.loads(out) if out else None), captured.err


@pytest.mark.slow
def test_call_plans_and_prints_one_json_object(planner, capsys):
    code, out, err = run(capsys, 'call', '--robot', 'arm', '--json', '--node', NODE, *WAIT)
    assert code == 0, err
    check_summary_keys(out)
    assert out['success'] and out['status'] == 'ok' and out['error_code'] == 0
    assert out['knots'] == 21
    assert out['ee_error'] <= 1e-4 and out['iterations'] > 0
    model = planner.models['arm']
    angles = np.array([out['final_positions'][name] for name in model.joint_names])
    ee = kinematics.end_effector_position(model, kinematics.forward_kinematics(model, angles))
    assert np.linalg.norm(ee - mechanism.default_goal(model)) <= 1e-4
    assert 'arm: OK in' in err


@pytest.mark.parametrize('argv, code, status', [
    (['--xyz', 'nan', '0', '0.5'], 2, 'invalid_request'),
    (['--xyz', '3', '0', '0.5'], 2, 'unreachable'),
    (['--xyz', '0.3', '0.2', '0.5', '--frame', 'base_link'], 2, 'invalid_request'),
    (['--knots', '2'], 2, 'invalid_request'),
])
def test_call_reports_bad_input(planner, capsys, argv, code, status):
    got, out, err = run(capsys, 'call', '--robot', 'arm', '--json', '--node', NODE, *WAIT,
                        *argv)
    assert got == code, err
    check_summary_keys(out)
    assert out['success'] is False and out['status'] == status


@pytest.mark.parametrize('command', ['call', 'goal'])
def test_a_failed_solve_exits_1(planner, capsys, command):
    code, out, err = run(capsys, command, '--robot', 'acrobot', '--json', '--node', NODE,
                         *WAIT)
    assert code == 1, err
    check_summary_keys(out)
    assert out['success'] is False and out['status'] == 'solver_failed', out
    assert out['iterations'] > 0 and out['solver_status_text'], out
    assert 'SOLVER_FAILED' in err, err


def test_call_unknown_robot_without_goal_is_a_usage_error(capsys):
    code, out, err = run(capsys, 'call', '--robot', 'r2d2', '--node', NODE)
    assert code == 2 and out is None
    assert '--xyz is required' in err


def test_call_without_a_planner_is_an_environment_error(capsys):
    code, out, err = run(capsys, 'call', '--robot', 'arm', '--node', '/nobody/mctraj_planner',
                         '--wait', '1.5')
    assert code == 3 and out is None
    assert 'no action server /nobody/mctraj_planner/plan' in err


@pytest.mark.parametrize('command', ['call', 'goal', 'demo'])
def test_bad_ros_arguments_are_a_usage_error(capsys, command):
    argv = [] if command == 'demo' else ['--robot', 'arm', '--wait', '1']
    code, out, err = run(capsys, command, *argv, '--ros-args', '--no-such-ros-arg')
    assert code == 2 and out is None
    assert 'bad ROS arguments' in err and 'Traceback' not in err


@pytest.mark.slow
def test_goal_publishes_and_waits_for_the_plan(planner, capsys):
    code, out, err = run(capsys, 'goal', '--robot', 'arm', '--xyz', '0.3', '0.2', '0.5',
                         '--json', '--node', NODE, *WAIT)
    model = planner.models['arm']
    assert code == 0, err
    check_summary_keys(out)
    assert out['success'] and out['knots'] == 21
    angles = np.array([out['final_positions'][name] for name in model.joint_names])
    ee = kinematics.end_effector_position(model, kinematics.forward_kinematics(model, angles))
    assert np.linalg.norm(ee - [0.3, 0.2, 0.5]) <= 1e-4


def test_goal_refused_is_reported(planner, capsys):
    code, out, err = run(capsys, 'goal', '--robot', 'arm', '--xyz', '0.3', '0.2', '0.5',
                         '--frame', 'tool0', '--json', '--node', NODE, *WAIT)
    assert code == 2, err
    check_summary_keys(out)
    assert out['status'] == 'invalid_request' and "'tool0'" in out['message']
    assert 'goal refused' in err


def test_goal_without_a_planner_is_an_environment_error(capsys):
    code, _, err = run(capsys, 'goal', '--robot', 'arm', '--node', '/nobody/mctraj_planner',
                       '--wait', '1.5')
    assert code == 3 and 'no planner subscribes' in err


@pytest.mark.slow
def test_demo_plans_both_robots_and_logs(tmp_path, capsys):
    params = tmp_path / 'demo.yaml'
    params.write_text(yaml.safe_dump({f'{DEMO_NAMESPACE}/mctraj_planner': {
        'ros__parameters': {'robots.arm.settings': str(write_arm21(tmp_path)),
                            'log_directory': str(tmp_path / 'logs'),
                            'timeout': SOLVE_TIMEOUT}}}))
    code, out, err = run(capsys, 'demo', '--params-file', str(params), '--json',
                         '--ros-args', '-r', f'__ns:={DEMO_NAMESPACE}')
    assert code == 0, err
    assert out['success']
    for solve in out['solves']:
        check_summary_keys(solve)
    assert [(s['robot'], s['task'], s['success']) for s in out['solves']] == [
        ('acrobot', 'swing-up', True), ('arm', 'reach', True)]
    assert all(s['ee_error'] <= 1e-4 for s in out['solves'])
    assert out['log_directory'] == str(tmp_path / 'logs')
    assert out['log_files'] and all(pathlib.Path(f).is_file() for f in out['log_files'])
    assert 'acrobot swing-up: OK' in err and 'arm reach: OK' in err and 'MCAP log:' in err


def test_demo_with_a_bad_parameter_is_a_usage_error(tmp_path, capsys):
    params = tmp_path / 'bad.yaml'
    params.write_text(yaml.safe_dump({f'{DEMO_BAD_NAMESPACE}/mctraj_planner': {
        'ros__parameters': {'timeout': -1.0}}}))
    code, _, err = run(capsys, 'demo', '--params-file', str(params), '--ros-args', '-r',
                       f'__ns:={DEMO_BAD_NAMESPACE}')
    assert code == 2 and "parameter 'timeout' = -1.0 is invalid" in err
