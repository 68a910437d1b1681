# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Publish a goal on ~/<robot>/goal and wait for the plan.

The outcome is read from ``<node>/status``: the planner reports the solve id
it gave the goal together with the goal's own ``header.stamp``
(``last_goal_solve_id``, ``last_goal_stamp``), and then that solve's
``last_summary`` or ``last_error``; the trajectory is the first that arrives
after the goal went out. Only this goal's own stamp is compared (for
equality), so planner and CLI need not share a clock. Exit codes as for
``mctraj call``.
"""

import argparse
import time

from mctraj_planner.cli import output
from mctraj_planner.cli.arguments import add_planner_arguments
from mctraj_planner.cli.call import run_session
from mctraj_planner.cli.call import summary_line
from mctraj_planner.errors import MctrajError

# How long to wait for the trajectory of a successful plan after its summary, s.
TRAJECTORY_WAIT = 10.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``mctraj goal``."""
    add_planner_arguments(parser)


def _subscribe(session, base, robot):
    """
    Subscribe to the status and the robot's trajectory; return the two lists they fill.

    Trajectories are kept with their arrival time (monotonic): their stamp is
    zero by default (``joint_trajectory.stamp``), so it cannot tell a new
    plan from the latched one.
    """
    from mctraj_msgs.msg import PlannerStatus
    from rclpy.qos import DurabilityPolicy
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from trajectory_msgs.msg import JointTrajectory

    statuses, trajectories = [], []
    session.node.create_subscription(
        PlannerStatus, f'{base}/status',
        lambda msg: statuses.append(msg) if msg.robot == robot else None, QoSProfile(depth=20))
    session.node.create_subscription(
        JointTrajectory, f'{base}/{robot}/joint_trajectory',
        lambda msg: trajectories.append((time.monotonic(), msg)),
        QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL))
    return statuses, trajectories


def _report(args, session, result, trajectories, sent_monotonic):
    """Print the outcome of the goal; return the exit code."""
    from mctraj_planner.ros import client as ros_client

    if isinstance(result, str):
        code, message = ros_client.parse_status_error(result)
        output.say(f'{args.robot}: goal refused: {code.name}: {message}')
        if args.json:
            output.print_json(output.summary_dict(MctrajError(code, message), robot=args.robot))
        return output.exit_code(code)
    trajectory = None
    if result.success:
        def fresh():
            # Arrived (this process's clock) after the goal went out.
            return [t for arrived, t in trajectories if arrived >= sent_monotonic]
        session.spin_until(lambda: bool(fresh()), TRAJECTORY_WAIT)
        trajectory = (fresh() or [None])[-1]
    output.say(summary_line(result))
    if args.json:
        output.print_json(output.summary_dict(result, trajectory))
    return output.exit_code(result.error_code)


def _goal(args, session, position):
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import QoSProfile

    from mctraj_planner.ros import client as ros_client

    base = args.node.rstrip('/')
    topic = f'{base}/{args.robot}/goal'
    statuses, trajectories = _subscribe(session, base, args.robot)
    publisher = session.node.create_publisher(PoseStamped, topic, QoSProfile(depth=1))
    deadline = time.monotonic() + args.wait
    if not session.spin_until(lambda: publisher.get_subscription_count() > 0
                              and statuses, args.wait):
        output.say(f'error: no planner subscribes to {topic} or publishes {base}/status '
                   f'after {args.wait:g} s (is planner_node running, with robot '
                   f'{args.robot!r}?)')
        return output.EXIT_ENVIRONMENT
    if args.orientation is not None:
        output.say('note: the planner imposes the orientation of topic goals only with its '
                   'parameter constrain_goal_orientation true (mctraj call sets it per call)')
    goal = ros_client.pose_stamped(args.frame, position, args.orientation)
    sent_monotonic = time.monotonic()
    publisher.publish(goal)
    output.say(f'goal for {args.robot} at {position} published on {topic}; waiting ...')

    def outcome():
        return ros_client.goal_outcome(statuses, args.robot, goal.header.stamp)

    if not session.spin_until(lambda: outcome() is not None,
                              max(0.0, deadline - time.monotonic())):
        output.say(f'error: no plan for {args.robot} within {args.wait:g} s (--wait)')
        return output.EXIT_ENVIRONMENT
    return _report(args, session, outcome(), trajectories, sent_monotonic)


def main(args: argparse.Namespace) -> int:
    """Run ``mctraj goal``: publish one goal, report the plan it produced."""
    return run_session(args, 'goal', lambda session, position: _goal(args, session, position))
