# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Call the ~/plan service and print the summary.

Exit codes as :data:`~.output.EXIT_CODES` of the answer's error code; 2 for
bad arguments, 3 if no service answers within ``--wait``.
"""

import argparse
import time
from typing import Any, Callable, List

from mctraj_planner.cli import output
from mctraj_planner.cli.arguments import add_motion_arguments
from mctraj_planner.cli.arguments import add_planner_arguments
from mctraj_planner.cli.arguments import goal_position
from mctraj_planner.errors import MctrajError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``mctraj call``."""
    add_planner_arguments(parser)
    add_motion_arguments(parser)


def summary_line(summary: Any) -> str:
    """Return one human line of a ``mctraj_msgs/SolveSummary``."""
    if summary.success:
        return (f'{summary.robot}: OK in {summary.iterations} iterations, '
                f'{summary.wall_time:.2f} s, cost {summary.cost:.6g}, end-effector error '
                f'{summary.ee_error:.2e} m')
    return f'{summary.robot}: {output.status_name(summary.error_code).upper()}: {summary.message}'


def no_goal(robot: str) -> int:
    """Say that ``--xyz`` is needed; return the usage exit code."""
    output.say(f'error: --xyz is required for robot {robot!r} (it has no shipped default goal)')
    return output.EXIT_USAGE


def run_session(args: argparse.Namespace, name: str,
                body: Callable[[Any, List[float]], int]) -> int:
    """
    Run ``body(session, goal position)`` in a client session; return its exit code.

    The goal is ``--xyz`` or the robot's shipped default (2 without either),
    the session a :class:`~mctraj_planner.ros.client.Session` of the ROS
    arguments (2 if rclpy refuses them); Ctrl-C or a shutdown gives 1.
    """
    position = goal_position(args.robot, args.goal)
    if position is None:
        return no_goal(args.robot)
    from rclpy.executors import ExternalShutdownException

    from mctraj_planner.ros.client import Session

    try:
        session = Session(args.ros_argv, name)
    except MctrajError as exc:
        output.say(f'error: {exc.message}')
        return output.EXIT_USAGE
    try:
        return body(session, position)
    except (KeyboardInterrupt, ExternalShutdownException):
        return output.EXIT_FAILED
    finally:
        session.close()


def _call(args, session, position):
    from mctraj_msgs.srv import PlanTrajectory

    from mctraj_planner.ros import client as ros_client

    service = f'{args.node.rstrip("/")}/plan'
    client = session.node.create_client(PlanTrajectory, service)
    start = time.monotonic()
    if not client.wait_for_service(timeout_sec=args.wait):
        output.say(f'error: no service {service} after {args.wait:g} s (is planner_node '
                   'running, with the same ROS_DOMAIN_ID and discovery range?)')
        return output.EXIT_ENVIRONMENT
    request = ros_client.plan_request(
        args.robot, ros_client.pose_stamped(args.frame, position, args.orientation),
        args.orientation is not None, args.duration, args.knots, args.timeout,
        terminal=args.terminal, max_velocity_scaling=args.max_velocity_scaling)
    output.say(f'calling {service} for {args.robot} at {position} ...')
    future = client.call_async(request)
    remaining = max(0.0, args.wait - (time.monotonic() - start))
    if not session.spin_until(future.done, remaining):
        output.say(f'error: {service} gave no answer within {args.wait:g} s (--wait)')
        return output.EXIT_ENVIRONMENT
    response = future.result()
    output.say(summary_line(response.summary))
    if args.json:
        output.print_json(output.summary_dict(response.summary, response.trajectory))
    return output.exit_code(response.error_code)


def main(args: argparse.Namespace) -> int:
    """Run ``mctraj call``: one ``<node>/plan`` call."""
    return run_session(args, 'call', lambda session, position: _call(args, session, position))
