# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The in-process node harness shared by the node tests.

:class:`NodeHarness` spins a planner node with a ``SingleThreadedExecutor`` in
a thread of its own and gives the test a client node, spun in the test's
thread by :meth:`~NodeHarness.spin_until`; :class:`Recorder` keeps the
messages of a topic with their arrival times. :func:`spin_until` is the one
wait on a condition (never a fixed sleep): it spins an executor in slices of
50 ms until the condition holds or its cap runs out. Each test module gives
its nodes a namespace of its own process and its client node a name of its
own. :func:`own_context` and :func:`start_planner_node` are the one way a test
sets up a context and a planner node with its parameters.
"""

import contextlib
import math
import threading
import time


@contextlib.contextmanager
def own_context():
    """Yield a fresh, initialised rclpy Context of the caller's own; shut it down after."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


def start_planner_node(context, namespace, overrides, **kwargs):
    """
    Return a ``PlannerNode`` with these parameters once every worker of it is ready.

    Parameters
    ----------
    context : rclpy.context.Context
        The test's context.
    namespace : str
        A namespace of the test's process.
    overrides : dict
        Parameter name -> value, in order.
    **kwargs
        Passed on to ``PlannerNode`` (``planner_spec``, ``cli_args``).

    """
    from rclpy.parameter import Parameter

    from mctraj_planner.ros.node import PlannerNode

    node = PlannerNode(context=context, namespace=namespace, parameter_overrides=[
        Parameter(name, value=value) for name, value in overrides.items()], **kwargs)
    for worker in node.workers.values():
        assert worker.wait_ready(60.0), f'worker of {worker.robot} did not start'
    return node


def spin_until(executor, predicate, timeout):
    """
    Spin ``executor`` until ``predicate()`` holds or ``timeout`` s have passed.

    Parameters
    ----------
    executor : rclpy.executors.Executor
        Spun in slices of 50 ms, in the calling thread.
    predicate : callable
        The condition.
    timeout : float
        Cap of the wait, s (generous: it is never waited out by a passing test).

    Returns
    -------
    bool
        The last value of the predicate.

    """
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() >= deadline:
            return bool(predicate())
        executor.spin_once(timeout_sec=0.05)
    return True


class Recorder:
    """Keep every message of a topic with its arrival time (monotonic)."""

    def __init__(self, node, msg_type, topic, qos):
        self.items = []
        self.lock = threading.Lock()
        self.subscription = node.create_subscription(msg_type, topic, self._take, qos)

    def _take(self, msg):
        with self.lock:
            self.items.append((time.monotonic(), msg))

    def messages(self, since=-math.inf):
        """Return the messages that arrived after ``since``."""
        with self.lock:
            return [msg for t, msg in self.items if t > since]


class NodeHarness:
    """
    A node spun in a thread of its own, and a client node spun by the test.

    Parameters
    ----------
    context : rclpy.context.Context
        The test's context (the node's too).
    node : rclpy.node.Node
        The node under test; destroyed by :meth:`close`.
    client_name : str, optional
        The client node's name; no client node if None.

    """

    # The cap of spin_until when the test gives none, s.
    SPIN_TIMEOUT = 60.0

    def __init__(self, context, node, client_name=None):
        from rclpy.executors import SingleThreadedExecutor

        self.context = context
        self.node = node
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()
        self.client = None
        if client_name is not None:
            import rclpy

            self.client = rclpy.create_node(client_name, context=context)
            self.client_executor = SingleThreadedExecutor(context=context)
            self.client_executor.add_node(self.client)

    def spin_until(self, predicate, timeout=None):
        """Spin the client until ``predicate()`` holds; return its last value."""
        return spin_until(self.client_executor, predicate,
                          self.SPIN_TIMEOUT if timeout is None else timeout)

    def close(self):
        """Stop the node's executor, destroy the client and the node."""
        self.executor.shutdown()
        self.thread.join(10.0)
        if self.client is not None:
            self.client_executor.shutdown()
            self.client.destroy_node()
        self.node.destroy_node()
