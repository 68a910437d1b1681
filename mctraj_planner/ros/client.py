# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
rclpy sessions of a command-line client: a context, a node, an executor.

The ``mctraj`` verbs ``goal``, ``call``, ``demo`` and ``replay --publish``
use these; every function takes explicit parameters. rclpy is imported inside
the functions, so importing this module loads no ROS.
"""

import os
import time
from typing import Callable, List, Optional, Sequence, Tuple

from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError


def init_context(argv: Sequence[str]):
    """
    Return a new rclpy Context initialised with ``argv``.

    Parameters
    ----------
    argv : list of str
        Command-line arguments; rclpy reads those after ``--ros-args``.

    Returns
    -------
    rclpy.context.Context

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` (field ``ros_args``) if rclpy rejects the ROS
        arguments.

    """
    import rclpy
    from rclpy.context import Context

    context = Context()
    try:
        rclpy.init(args=['mctraj'] + list(argv), context=context)
    except RuntimeError as exc:  # rclpy's RCLError, e.g. UnknownROSArgsError
        raise MctrajError(ErrorCode.INVALID_REQUEST, f'bad ROS arguments: {exc}',
                          field='ros_args') from exc
    return context


class Session:
    """
    An rclpy context with one node and a single-threaded executor.

    Parameters
    ----------
    ros_argv : list of str
        ROS arguments (``['--ros-args', ...]`` or empty).
    name : str
        Suffix of the node name, ``mctraj_<name>_<pid>``.

    Raises
    ------
    MctrajError
        As :func:`init_context`.

    """

    def __init__(self, ros_argv: Sequence[str], name: str):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = init_context(ros_argv)
        self.node = rclpy.create_node(f'mctraj_{name}_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Spin until ``predicate()`` holds or ``timeout`` s passed; return whether it holds."""
        deadline = time.monotonic() + timeout
        while not predicate():
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                return bool(predicate())
            self.executor.spin_once(timeout_sec=min(0.05, remaining))
        return True

    def close(self) -> None:
        """Destroy the node and shut the context down."""
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def pose_stamped(frame_id: str, position: Sequence[float],
                 orientation: Optional[Sequence[float]] = None):
    """
    Return a goal ``geometry_msgs/PoseStamped`` stamped now.

    Parameters
    ----------
    frame_id : str
        Goal frame (empty: the planning frame).
    position : sequence of 3 float
        Goal position, m.
    orientation : sequence of 4 float, optional
        Goal attitude, scalar-first quaternion; identity if None.

    Returns
    -------
    geometry_msgs.msg.PoseStamped

    """
    from geometry_msgs.msg import PoseStamped

    from mctraj_planner.ros import convert
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = convert.stamp_from_seconds()
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in position)
    if orientation is not None:
        msg.pose.orientation = convert.quaternion_to_msg(orientation)
    else:
        msg.pose.orientation.w = 1.0
    return msg


def plan_request(robot: str, goal, orientation: bool, duration: float, knots: int,
                 timeout: float, terminal: str = '', max_velocity_scaling: float = 0.0):
    """Return a ``PlanTrajectory.Request`` for ``goal`` (a ``PoseStamped``)."""
    from mctraj_msgs.srv import PlanTrajectory

    return PlanTrajectory.Request(
        robot=robot, goal=goal, constrain_orientation=bool(orientation),
        duration=float(duration), knots=int(knots), timeout=float(timeout),
        terminal=str(terminal), max_velocity_scaling=float(max_velocity_scaling))


def parse_status_error(text: str) -> Tuple[ErrorCode, str]:
    """Split a status ``last_error`` ('<solve id>: <CODE>: <message>') into (code, message)."""
    parts = text.split(': ', 2)
    if len(parts) == 3 and parts[1] in ErrorCode.__members__:
        return ErrorCode[parts[1]], parts[2]
    return ErrorCode.INTERNAL, text


def stamp_seconds(msg) -> float:
    """Return a message's ``header.stamp`` in seconds."""
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def goal_outcome(statuses: List, robot: str, sent: float, baseline: str):
    """
    Return what the planner's status says of a goal published at ``sent``.

    Parameters
    ----------
    statuses : list of mctraj_msgs.msg.PlannerStatus
        Received so far, oldest first.
    robot : str
        Only its statuses count.
    sent : float
        Wall-clock time the goal was published, s.
    baseline : str
        The robot's ``last_error`` before the goal.

    Returns
    -------
    mctraj_msgs.msg.SolveSummary, str or None
        The first ``last_summary`` stamped at or after ``sent``, else a new
        ``last_error`` text, else None (no outcome yet).

    """
    mine = [status for status in statuses if status.robot == robot]
    for status in mine:
        if status.last_summary.header.stamp.sec and stamp_seconds(status.last_summary) >= sent:
            return status.last_summary
    for status in mine:
        if status.last_error and status.last_error != baseline:
            return status.last_error
    return None
