# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The main job: start the node, plan both robots via ~/plan.

Starts the planner node in this process (parameters from ``--params-file``,
default the shipped ``config/planner.yaml``, then the ``--ros-args``), plans
the acrobot swing-up and an arm reach (each robot's default goal) through its
``~/plan`` service, prints a summary of each and where the MCAP log went.
Exit 0 if every plan succeeded, 1 if one failed, 2 for bad parameters, 3 if
the node did not answer.
"""

import argparse
import os
import threading

from mctraj_planner.cli import output
from mctraj_planner.cli.arguments import add_json_argument

# What the demo plans: robot -> what the motion is called.
DEMO_TASKS = (('acrobot', 'swing-up'), ('arm', 'reach'))
# How long the in-process service may take to appear, and one plan to come back, s.
SERVICE_WAIT = 30.0
ANSWER_WAIT = 300.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``mctraj demo``."""
    parser.add_argument('--params-file',
                        help='node parameters (default: the shipped planner.yaml)')
    add_json_argument(parser)


def _plan(client, client_executor, node, robot, task):
    """Plan ``robot``'s default goal through ``client``; return its entry, or None to skip."""
    from mctraj_msgs.srv import PlanTrajectory

    from mctraj_planner.core import mechanism

    model = node.models.get(robot)
    goal = None if model is None else mechanism.default_goal(model)
    if goal is None:
        output.say(f'{robot}: skipped (not configured, or no default goal)')
        return None
    output.say(f'{robot} {task}: planning to {goal.round(4).tolist()} ...')
    request = PlanTrajectory.Request(robot=robot)
    request.goal.header.frame_id = model.root_frame
    position = request.goal.pose.position
    position.x, position.y, position.z = (float(v) for v in goal)
    request.goal.pose.orientation.w = 1.0
    future = client.call_async(request)
    client_executor.spin_until_future_complete(future, timeout_sec=ANSWER_WAIT)
    if not future.done():
        raise TimeoutError(f'no answer for {robot} within {ANSWER_WAIT:g} s')
    response = future.result()
    entry = output.summary_dict(response.summary, response.trajectory)
    entry['task'] = task
    summary = response.summary
    status = 'OK' if response.success else entry['status'].upper()
    output.say(f'  {robot} {task}: {status}, {summary.iterations} iterations, '
               f'{summary.wall_time:.2f} s, end-effector error {summary.ee_error:.2e} m'
               + ('' if response.success else f' ({response.message})'))
    return entry


def _run(context, node, results):
    """Spin ``node`` in a thread and plan every demo task; return the exit code."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from mctraj_msgs.srv import PlanTrajectory

    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, name='planner', daemon=True)
    thread.start()
    client_node = rclpy.create_node(f'mctraj_demo_{os.getpid()}', context=context)
    client_executor = SingleThreadedExecutor(context=context)
    try:
        client_executor.add_node(client_node)
        service = f'{node.get_fully_qualified_name()}/plan'
        client = client_node.create_client(PlanTrajectory, service)
        if not client.wait_for_service(timeout_sec=SERVICE_WAIT):
            output.say(f'error: the in-process planner offers no {service}')
            return output.EXIT_ENVIRONMENT
        output.say(f'planner started ({service})')
        for robot, task in DEMO_TASKS:
            try:
                entry = _plan(client, client_executor, node, robot, task)
            except TimeoutError as exc:
                output.say(f'error: {exc}')
                return output.EXIT_ENVIRONMENT
            if entry is not None:
                results.append(entry)
        return output.EXIT_OK
    finally:
        executor.shutdown()
        thread.join(10.0)
        # Before the node: the client executor's wait keeps the service client in use.
        client_executor.shutdown()
        client_node.destroy_node()


def _report_log(args, node, results):
    """Say where the log went; print the JSON; return the exit code."""
    log_directory = node.log_directory
    log_files = [str(path) for path in node.log_paths]
    if log_directory is None:
        output.say('MCAP log: off (log.enabled is false)')
    else:
        output.say(f'MCAP log: {", ".join(log_files) or "(no file)"} '
                   f'(replay: mctraj replay {log_files[-1] if log_files else log_directory})')
    ok = bool(results) and all(entry['success'] for entry in results)
    if args.json:
        output.print_json({'success': ok, 'solves': results,
                           'log_directory': None if log_directory is None else str(log_directory),
                           'log_files': log_files})
    return output.EXIT_OK if ok else output.EXIT_FAILED


def main(args: argparse.Namespace) -> int:
    """Run ``mctraj demo``."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from mctraj_planner.core import mechanism
    from mctraj_planner.ros.client import init_context
    from mctraj_planner.ros.parameters import ParameterError
    from mctraj_planner.ros.node import PlannerNode

    params_file = args.params_file or str(mechanism.config_dir() / 'planner.yaml')
    node_args = ['--ros-args', '--params-file', params_file, *args.ros_argv[1:]]
    output.say(f'parameters from {params_file}')
    context = init_context([])
    node = None
    results = []
    try:
        try:
            node = PlannerNode(context=context, cli_args=node_args)
        except ParameterError as exc:
            output.say(f'error: {exc}')
            return output.EXIT_USAGE
        except RuntimeError as exc:  # rclpy's RCLError: unparsable --ros-args
            output.say(f'error: bad ROS arguments: {exc}')
            return output.EXIT_USAGE
        code = _run(context, node, results)
        if code != output.EXIT_OK:
            return code
        return _report_log(args, node, results)
    except (KeyboardInterrupt, ExternalShutdownException):
        return output.EXIT_FAILED
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
