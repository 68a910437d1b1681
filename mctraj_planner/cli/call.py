# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Plan through the ~/plan action and print the summary.

The goal goes to the ``mctraj_msgs/action/PlanTrajectory`` action; on a
terminal a progress line (iteration, objective, infeasibility) follows its
feedback, and ``Ctrl-C`` cancels the goal (the planner answers it
``ERROR_CANCELLED``, exit code 1). Exit codes as :data:`~.output.EXIT_CODES` of
the answer's error code (a goal the planner rejects as busy: 3); 2 for bad
arguments, 3 if no action server answers within ``--wait``.
"""

import argparse
import sys
from typing import Callable, List, TYPE_CHECKING

from mctraj_planner.cli import output
from mctraj_planner.cli.arguments import add_motion_arguments
from mctraj_planner.cli.arguments import add_planner_arguments
from mctraj_planner.cli.arguments import goal_position
from mctraj_planner.errors import MctrajError

if TYPE_CHECKING:  # for the annotations only (rclpy loads after the ROS arguments split)
    from mctraj_msgs.action import PlanTrajectory
    from mctraj_msgs.msg import SolveSummary
    from mctraj_planner.ros.client import Session


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``mctraj call``."""
    add_planner_arguments(parser)
    add_motion_arguments(parser)


def summary_line(summary: 'SolveSummary') -> str:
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
                body: Callable[['Session', List[float]], int]) -> int:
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


def progress_line(feedback: 'PlanTrajectory.Feedback') -> str:
    """Return the progress line of one ``PlanTrajectory.Feedback``."""
    return (f'iteration {feedback.iteration:4d}  objective {feedback.objective:12.6g}  '
            f'inf_pr {feedback.inf_pr:9.2e}  inf_du {feedback.inf_du:9.2e}')


def _call(args, session, position):
    from mctraj_planner.ros import client as ros_client

    terminal = sys.stderr.isatty()

    def on_feedback(feedback):
        if terminal:
            sys.stderr.write(f'\r{progress_line(feedback)}')
            sys.stderr.flush()

    action = f'{args.node.rstrip("/")}/plan'
    goal = ros_client.plan_request(
        args.robot, ros_client.pose_stamped(args.frame, position, args.orientation),
        args.orientation is not None, args.duration, args.knots, args.timeout,
        terminal=args.terminal, max_velocity_scaling=args.max_velocity_scaling, action=True)
    output.say(f'planning through {action} for {args.robot} at {position} ...')
    try:
        result, cancelled = ros_client.plan_action(session, action, goal, args.wait,
                                                   on_feedback)
    except ros_client.NoAnswer as exc:
        output.say(f'error: {exc} (is planner_node running, with the same ROS_DOMAIN_ID and '
                   'discovery range?)')
        return output.EXIT_ENVIRONMENT
    except MctrajError as exc:
        output.say(f'{args.robot}: {exc.code.name}: {exc.message}')
        if args.json:
            output.print_json(output.summary_dict(exc, robot=args.robot))
        return output.exit_code(exc.code)
    finally:
        if terminal:
            sys.stderr.write('\n')
    if cancelled:
        output.say('cancelled (Ctrl-C)')
    output.say(summary_line(result.summary))
    if args.json:
        output.print_json(output.summary_dict(result.summary, result.trajectory))
    return output.exit_code(result.error_code)


def main(args: argparse.Namespace) -> int:
    """Run ``mctraj call``: one goal of the ``<node>/plan`` action."""
    return run_session(args, 'call', lambda session, position: _call(args, session, position))
