# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
rclpy sessions of a command-line client: a context, a node, an executor.

The ``mctraj`` verbs ``goal``, ``call``, ``demo`` and ``replay --publish``
use these; every function takes explicit parameters. rclpy is imported inside
the functions, so importing this module loads no ROS.
"""

import os
import signal
import threading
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
                 timeout: float, terminal: str = '', max_velocity_scaling: float = 0.0,
                 action: bool = False):
    """Return a ``PlanTrajectory.Request`` (a ``PlanTrajectory.Goal`` with ``action``)."""
    from mctraj_msgs.action import PlanTrajectory as PlanAction
    from mctraj_msgs.srv import PlanTrajectory

    kind = PlanAction.Goal if action else PlanTrajectory.Request
    return kind(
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


def same_stamp(a, b) -> bool:
    """Return whether two ``builtin_interfaces/Time`` are the same instant."""
    return (a.sec, a.nanosec) == (b.sec, b.nanosec)


def goal_outcome(statuses: List, robot: str, goal_stamp):
    """
    Return what the planner's status says of the goal sent with ``goal_stamp``.

    The planner reports, per robot, the solve id it gave the latest goal with
    that goal's own ``header.stamp`` (``last_goal_solve_id``,
    ``last_goal_stamp``); the outcome is the ``last_summary`` or ``last_error``
    of that solve id. Only equality of the client's own stamp is used, so
    planner and client need not share a clock.

    Parameters
    ----------
    statuses : list of mctraj_msgs.msg.PlannerStatus
        Received so far, oldest first.
    robot : str
        Only its statuses count.
    goal_stamp : builtin_interfaces.msg.Time
        The ``header.stamp`` of the goal as published.

    Returns
    -------
    mctraj_msgs.msg.SolveSummary, str or None
        The solve's summary, else its ``last_error`` text, else None (no
        outcome yet).

    """
    mine = [status for status in statuses if status.robot == robot]
    solve_ids = {status.last_goal_solve_id for status in mine
                 if status.last_goal_solve_id and same_stamp(status.last_goal_stamp, goal_stamp)}
    if not solve_ids:
        return None
    (solve_id,) = solve_ids
    for status in mine:
        if status.last_summary.solve_id == solve_id:
            return status.last_summary
    for status in mine:
        for error in status.last_error.split(' | '):
            if error.startswith(f'{solve_id}: '):
                return error
    return None


class NoAnswer(Exception):
    """The planner's action server is not there, or did not answer in time."""


def plan_action(session: Session, action_name: str, goal, wait: float,
                on_feedback: Optional[Callable] = None):
    """
    Plan through the ``PlanTrajectory`` action; ``Ctrl-C`` cancels the goal.

    Parameters
    ----------
    session : Session
        The client's node and executor.
    action_name : str
        E.g. ``/mctraj_planner/plan``.
    goal : mctraj_msgs.action.PlanTrajectory.Goal
        The goal (the service request's fields).
    wait : float
        Seconds to wait for the server and for the result.
    on_feedback : callable, optional
        ``on_feedback(feedback)`` with every ``PlanTrajectory.Feedback``.

    Returns
    -------
    result : mctraj_msgs.action.PlanTrajectory.Result
        The result; ``ERROR_CANCELLED`` after ``Ctrl-C``.
    cancelled : bool
        Whether ``Ctrl-C`` cancelled the goal.

    Raises
    ------
    MctrajError
        ``BUSY`` if the planner rejected the goal (its queue is full or the
        robot waits for its description).
    NoAnswer
        No action server, or no result within ``wait``.

    """
    from mctraj_msgs.action import PlanTrajectory
    from rclpy.action import ActionClient

    client = ActionClient(session.node, PlanTrajectory, action_name)
    deadline = time.monotonic() + wait
    if not client.wait_for_server(timeout_sec=wait):
        raise NoAnswer(f'no action server {action_name} after {wait:g} s')
    callback = (lambda msg: on_feedback(msg.feedback)) if on_feedback else None
    sent = client.send_goal_async(goal, feedback_callback=callback)
    cancelled = False
    try:
        if not session.spin_until(sent.done, max(0.0, deadline - time.monotonic())):
            raise NoAnswer(f'{action_name} did not take the goal within {wait:g} s')
        handle = sent.result()
        if not handle.accepted:
            raise MctrajError(ErrorCode.BUSY, f'{action_name} rejected the goal: the robot '
                              "is busy or not ready (see the planner's status)")
        result = handle.get_result_async()
        with _SigintFlag() as interrupted:
            try:
                answered = session.spin_until(lambda: result.done() or interrupted.is_set(),
                                              max(0.0, deadline - time.monotonic()))
            except KeyboardInterrupt:
                interrupted.set()
            if interrupted.is_set() and not result.done():
                cancelled = True
                handle.cancel_goal_async()
                answered = session.spin_until(result.done, CANCEL_WAIT)
        if not answered:
            raise NoAnswer(f'{action_name} gave no result within {wait:g} s')
        return result.result().result, cancelled
    finally:
        client.destroy()


# Seconds to wait for the result of a goal cancelled by Ctrl-C.
CANCEL_WAIT = 10.0


class _SigintFlag:
    """
    Turn ``SIGINT`` into an event while the block runs (main thread only).

    A ``KeyboardInterrupt`` raised wherever rclpy's executor happens to be was
    seen, once in a full test run, to leave a goal uncancelled until its
    timeout; a flag that the spin loop polls is handled at a known point. Off
    the main thread no handler is installed (Python allows none there).
    """

    def __enter__(self) -> threading.Event:
        self.event = threading.Event()
        self.previous = None
        if threading.current_thread() is threading.main_thread():
            self.previous = signal.signal(signal.SIGINT, lambda *_: self.event.set())
        return self.event

    def __exit__(self, *exc) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
