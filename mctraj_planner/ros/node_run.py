# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Run the planner node until SIGINT or SIGTERM, and answer its open requests first.

On either signal the node stops taking work, cancels its running solves
(each answered ``ERROR_CANCELLED`` "the planner shut down" with the
iterations and time it ran, and logged so), answers every waiting request
the same way, spins until those answers are sent, and only then shuts
rclpy down (rclpy's own handlers would end the context first, and the
callers would never get an answer). :func:`run` is the body of
:func:`mctraj_planner.ros.node.main`.
"""

import signal
import sys
import threading
import time

from mctraj_planner.errors import EXIT_USAGE
from mctraj_planner.ros.parameters import ParameterError
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

# Seconds between two looks at the stop flag of run() (SIGINT, SIGTERM).
SIGNAL_POLL = 0.1
# Most seconds run() spins at shutdown to send the answers of open requests.
SHUTDOWN_WAIT = 10.0
# Executor turns after the last open request was answered (action results go out in turns).
FLUSH_SPINS = 20


def answer_open_requests(node, executor, timeout=SHUTDOWN_WAIT):
    """
    Stop the node's workers and spin ``executor`` until every open call and goal is answered.

    Every solve is answered ``ERROR_CANCELLED`` ("the planner shut down");
    the executor then sends those answers (service responses, action
    results) before the node and the context go away.

    Parameters
    ----------
    node : mctraj_planner.ros.node.PlannerNode
        The node.
    executor : rclpy.executors.Executor
        The executor spinning the node.
    timeout : float
        Most seconds to spin for the answers.

    """
    node.stop_workers()
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        open_answers = node.open_answers
        executor.spin_once(timeout_sec=0.05)
        if not open_answers:
            break
    for _ in range(FLUSH_SPINS):  # the result responses of finished action goals
        executor.spin_once(timeout_sec=0.01)


def run(node_factory, name, args=None):
    """
    Run the node ``node_factory()`` returns until SIGINT or SIGTERM; return the exit code.

    Parameters
    ----------
    node_factory : callable
        Returns the node to run (a PlannerNode, or one with a planner double).
    name : str
        The node's name, for the messages of a failed start.
    args : list of str, optional
        Command-line arguments for rclpy (``--ros-args ...``); sys.argv if None.

    Returns
    -------
    int
        0 after a normal shutdown, 2 if a parameter or a ROS argument is invalid.

    """
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:  # rclpy's RCLError: unparsable --ros-args
        print(f'{name}: cannot start: bad ROS arguments: {exc}', file=sys.stderr)
        return EXIT_USAGE
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    node = None
    try:
        node = node_factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=SIGNAL_POLL)
        answer_open_requests(node, executor)
    except ParameterError as exc:
        rclpy.logging.get_logger(name).fatal(f'cannot start: {exc}')
        return EXIT_USAGE
    except ExternalShutdownException:
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
