# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
``launch/planner.launch.py`` and the ``/**`` keying of ``config/planner.yaml`` (issue 15).

The ``launch`` and ``launch_ros`` packages are not available from this
project's registries, so the launch file is tested without them: it is run
against small stand-ins of the four classes it uses, which record what they
are given; the test checks its arguments, that every parameter it sets is one
the node declares, and then starts the equivalent command line (what
launch_ros would run) in a namespace and reads the parameters back from the
running node.
"""

import os
import pathlib
import subprocess
import sys
import types

import pytest
from test_node import _env
from test_node import _planner_node
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
LAUNCH_FILE = ROOT / 'launch' / 'planner.launch.py'
NAMESPACE = f'/launch_test_{os.getpid()}'


class Recorded:
    """A stand-in that keeps its constructor's arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class LaunchConfiguration(Recorded):
    """Stand-in of launch.substitutions.LaunchConfiguration."""

    @property
    def name(self):
        return self.args[0]


@pytest.fixture
def description(monkeypatch):
    """Run the launch file's generate_launch_description against the stand-ins."""
    launch = types.ModuleType('launch')
    launch.LaunchDescription = Recorded
    actions = types.ModuleType('launch.actions')
    actions.DeclareLaunchArgument = type('DeclareLaunchArgument', (Recorded,), {})
    substitutions = types.ModuleType('launch.substitutions')
    substitutions.LaunchConfiguration = LaunchConfiguration
    launch_ros = types.ModuleType('launch_ros')
    ros_actions = types.ModuleType('launch_ros.actions')
    ros_actions.Node = type('Node', (Recorded,), {})
    for name, module in (('launch', launch), ('launch.actions', actions),
                         ('launch.substitutions', substitutions), ('launch_ros', launch_ros),
                         ('launch_ros.actions', ros_actions)):
        monkeypatch.setitem(sys.modules, name, module)
    code = compile(LAUNCH_FILE.read_text(), str(LAUNCH_FILE), 'exec')
    namespace = {'__name__': 'planner_launch', '__file__': str(LAUNCH_FILE)}
    exec(code, namespace)  # noqa: S102 - the project's own launch file
    return namespace['generate_launch_description']()


def parts(description):
    """Return ({argument: default}, the Node's keyword arguments)."""
    entities = description.args[0]
    arguments = {e.args[0]: e.kwargs['default_value'] for e in entities
                 if type(e).__name__ == 'DeclareLaunchArgument'}
    nodes = [e for e in entities if type(e).__name__ == 'Node']
    assert len(nodes) == 1
    return arguments, nodes[0].kwargs


def resolve(value, arguments):
    return arguments[value.name] if isinstance(value, LaunchConfiguration) else value


def command_line(node, arguments):
    """Return what launch_ros runs for the Node with these argument values."""
    params_file, overrides = node['parameters']
    command = _planner_node() + ['--ros-args', '-r', f'__node:={node["name"]}']
    namespace = resolve(node['namespace'], arguments)
    if namespace:
        command += ['-r', f'__ns:={namespace}']
    command += ['--params-file', resolve(params_file, arguments)]
    for name, value in overrides.items():
        command += ['-p', f'{name}:={resolve(value, arguments)}']
    return command


def test_launch_file_structure(description):
    from mctraj_planner.ros import parameters

    arguments, node = parts(description)
    assert set(arguments) == {'namespace', 'params_file', 'robots', 'use_sim_time'}
    assert pathlib.Path(arguments['params_file']).resolve() == (
        ROOT / 'config' / 'planner.yaml').resolve()
    assert yaml.safe_load(arguments['robots']) == list(parameters.DEFAULT_ROBOTS)
    assert yaml.safe_load(arguments['use_sim_time']) is False
    assert (node['package'], node['executable'], node['name']) == (
        'mctraj_planner', 'planner_node', 'mctraj_planner')
    assert isinstance(node['namespace'], LaunchConfiguration)
    params_file, overrides = node['parameters']
    assert params_file.name == 'params_file'
    # Every parameter it sets is one the node declares (use_sim_time: every rclpy node).
    for name, value in overrides.items():
        assert name == 'use_sim_time' or parameters.spec_for(name) is not None, name
        assert value.name in arguments


def test_shipped_parameters_are_keyed_for_every_namespace():
    shipped = yaml.safe_load((ROOT / 'config' / 'planner.yaml').read_text())
    assert list(shipped) == ['/**']


def changed_params(folder):
    """Write the shipped planner.yaml (same keys) with timeout 12.5; return the path."""
    shipped = yaml.safe_load((ROOT / 'config' / 'planner.yaml').read_text())
    shipped['/**']['ros__parameters']['timeout'] = 12.5
    path = pathlib.Path(folder) / 'planner.yaml'
    path.write_text(yaml.safe_dump(shipped))
    return path


def test_a_namespaced_node_reads_the_params_file(ros_context, tmp_path):
    from mctraj_planner.ros.node import PlannerNode

    node = PlannerNode(context=ros_context, namespace=f'{NAMESPACE}_inprocess/robot1',
                       cli_args=['--ros-args', '--params-file', str(changed_params(tmp_path)),
                                 '-p', 'log.enabled:=false', '-p', 'robots:=[acrobot]'])
    try:
        assert node.get_namespace() == f'{NAMESPACE}_inprocess/robot1'
        assert node.get_parameter('timeout').value == 12.5
        assert node.workers['acrobot'].default_timeout == 12.5
    finally:
        node.destroy_node()


def test_the_launch_command_line_starts_the_node_in_a_namespace(
        description, ros_context, tmp_path):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter_client import AsyncParameterClient

    arguments, node = parts(description)
    arguments.update(namespace=f'{NAMESPACE}/robot1', robots='[arm]', use_sim_time='true',
                     params_file=str(changed_params(tmp_path)))
    command = command_line(node, arguments) + ['-p', f'log_directory:={tmp_path / "logs"}']
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, env=_env())
    client_node = rclpy.create_node('test_launch_client', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(client_node)
    try:
        client = AsyncParameterClient(client_node, f'{NAMESPACE}/robot1/mctraj_planner')
        assert client.wait_for_services(timeout_sec=30.0), 'the node is not in the namespace'
        future = client.get_parameters(['robots', 'use_sim_time', 'timeout'])
        executor.spin_until_future_complete(future, timeout_sec=30.0)
        assert future.done(), 'no answer from the parameter service'
        robots, use_sim_time, timeout = future.result().values
        assert list(robots.string_array_value) == ['arm']
        assert use_sim_time.bool_value is True
        assert timeout.double_value == 12.5
    finally:
        process.terminate()
        try:
            output, _ = process.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            output, _ = process.communicate()
        executor.shutdown()
        client_node.destroy_node()
    assert process.returncode == 0, output
