# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The ROS side of a stress run: the clients and subscriptions that drive and watch a node.

:class:`Harness` has its own rclpy context (the run's domain id), one node per
concurrent service client plus one that watches ``~/status``,
``~/iterations``, ``~/<robot>/joint_trajectory`` and ``/diagnostics``, all spun
by a multi-threaded executor in a background thread. Callers in any thread
send service calls (:meth:`Harness.call`, which returns an :class:`Answer`
with monotonic send and answer times) and parameter gets, and wait on what the
subscriptions saw through :meth:`Harness.wait_for` (a condition, never a sleep).
"""

import dataclasses
import os
import threading
import time
from typing import Callable, Dict, List, Optional

from mctraj_planner.ros import qos


@dataclasses.dataclass
class Answer:
    """
    One service call as the client saw it.

    Attributes
    ----------
    sent, answered : float
        ``time.monotonic()`` of the call and of its answer (None: no answer
        within the wait; the call hangs).
    response : PlanTrajectory.Response or None
    label : str
        What was asked (the scenario's name for the request).

    """

    sent: float
    answered: Optional[float]
    response: object = None
    label: str = ''

    @property
    def latency(self) -> Optional[float]:
        """Return seconds from call to answer, or None."""
        return None if self.answered is None else self.answered - self.sent

    @property
    def code(self) -> Optional[int]:
        """Return the answer's error code, or None."""
        return None if self.response is None else int(self.response.error_code)

    @property
    def solve_id(self) -> str:
        """Return the solve id the planner gave the call ('' without an answer)."""
        return '' if self.response is None else self.response.summary.solve_id


def _wait_future(future, timeout: float) -> bool:
    event = threading.Event()
    future.add_done_callback(lambda _future: event.set())
    return event.wait(timeout)


class Harness:
    """
    Clients and watchers of one planner node.

    Parameters
    ----------
    fqn : str
        The node's fully qualified name, e.g. ``/mctraj_stress_12/mctraj_planner``.
    domain_id : int
        ROS domain of the node.
    robots : list of str
        Robots whose ``joint_trajectory`` is watched.
    clients : int
        Service clients that may call at the same time (one node each).

    """

    def __init__(self, fqn: str, domain_id: int, robots: List[str], clients: int):
        import rclpy
        from rclpy.callback_groups import ReentrantCallbackGroup
        from rclpy.context import Context
        from rclpy.executors import MultiThreadedExecutor

        from diagnostic_msgs.msg import DiagnosticArray
        from mctraj_msgs.msg import PlannerStatus
        from mctraj_msgs.msg import SolverIteration
        from mctraj_msgs.srv import PlanTrajectory
        from rcl_interfaces.srv import GetParameters
        from trajectory_msgs.msg import JointTrajectory

        self.fqn = fqn
        # The run stays on this machine, as the node it started does.
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        self.context = Context()
        rclpy.init(args=[], context=self.context, domain_id=int(domain_id))
        self._group = ReentrantCallbackGroup()
        self._changed = threading.Condition()
        self.statuses: List = []
        self.trajectories: Dict[str, List] = {robot: [] for robot in robots}
        self.iterations: Dict[str, Dict[str, object]] = {}
        self.diagnostics: Dict[str, Dict[str, object]] = {}
        tag = f'{os.getpid()}'
        self.node = rclpy.create_node(f'mctraj_stress_{tag}', context=self.context)
        self.nodes = [self.node] + [
            rclpy.create_node(f'mctraj_stress_{tag}_client{i}', context=self.context)
            for i in range(clients)]
        self.plan_clients = [node.create_client(PlanTrajectory, f'{fqn}/plan',
                                                callback_group=self._group)
                             for node in self.nodes[1:]]
        self.parameter_client = self.node.create_client(
            GetParameters, f'{fqn}/get_parameters', callback_group=self._group)
        self.node.create_subscription(PlannerStatus, f'{fqn}/status', self._on_status,
                                      qos.profile('status'), callback_group=self._group)
        self.node.create_subscription(SolverIteration, f'{fqn}/iterations',
                                      self._on_iteration, qos.profile('iterations'),
                                      callback_group=self._group)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                      qos.profile('diagnostics'), callback_group=self._group)
        for robot in robots:
            self.node.create_subscription(
                JointTrajectory, f'{fqn}/{robot}/joint_trajectory',
                lambda msg, robot=robot: self._on_trajectory(robot, msg),
                qos.profile('joint_trajectory'), callback_group=self._group)
        self.executor = MultiThreadedExecutor(num_threads=4, context=self.context)
        for node in self.nodes:
            self.executor.add_node(node)
        self._thread = threading.Thread(target=self.executor.spin, name='stress-executor',
                                        daemon=True)
        self._thread.start()

    # ----------------------------------------------------------------------- callbacks

    def _notify(self):
        with self._changed:
            self._changed.notify_all()

    def _on_status(self, msg):
        with self._changed:
            self.statuses.append((time.monotonic(), msg))
            self._changed.notify_all()

    def _on_iteration(self, msg):
        with self._changed:
            seen = self.iterations.setdefault(msg.solve_id, {
                'robot': msg.robot, 'first': time.monotonic(), 'count': 0})
            seen['count'] += 1
            seen['last_iteration'] = int(msg.iteration)
            self._changed.notify_all()

    def _on_trajectory(self, robot, msg):
        final = [float(a) for a in msg.points[-1].positions] if msg.points else []
        with self._changed:
            self.trajectories[robot].append((time.monotonic(), msg.joint_names, final))
            self._changed.notify_all()

    def _on_diagnostics(self, msg):
        prefix = f'{self.fqn}: '
        with self._changed:
            for status in msg.status:
                if status.name.startswith(prefix):
                    values = {kv.key: kv.value for kv in status.values}
                    values['received'] = time.monotonic()
                    self.diagnostics[status.name[len(prefix):]] = values
            self._changed.notify_all()

    # ----------------------------------------------------------------------- waiting

    def wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """
        Wait until ``predicate()`` holds (it is re-checked at every message).

        Parameters
        ----------
        predicate : callable
            Called with the harness's lock held; reads the recorded messages.
        timeout : float
            Cap, s.

        Returns
        -------
        bool
            Whether it holds.

        """
        deadline = time.monotonic() + timeout
        with self._changed:
            while not predicate():
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    return bool(predicate())
                # Wake up now and then as well: a predicate may look at the clock or /proc.
                self._changed.wait(min(remaining, 0.5))
            return True

    def wait_for_service(self, timeout: float) -> bool:
        """Wait until the node's ``~/plan`` and ``~/get_parameters`` answer."""
        deadline = time.monotonic() + timeout
        for client in self.plan_clients + [self.parameter_client]:
            if not client.wait_for_service(timeout_sec=max(0.0, deadline - time.monotonic())):
                return False
        return True

    # ----------------------------------------------------------------------- calls

    def call(self, request, client: int = 0, wait: float = 120.0, label: str = '') -> Answer:
        """
        Call ``~/plan`` with ``request`` through service client ``client``.

        Parameters
        ----------
        request : PlanTrajectory.Request
            What to plan.
        client : int
            Index of the client (each may be used by one thread at a time).
        wait : float
            Seconds after which the call counts as hanging.
        label : str
            Kept in the answer.

        Returns
        -------
        Answer

        """
        plan_client = self.plan_clients[client]
        sent = time.monotonic()
        future = plan_client.call_async(request)
        if not _wait_future(future, wait):
            plan_client.remove_pending_request(future)
            return Answer(sent, None, None, label)
        return Answer(sent, time.monotonic(), future.result(), label)

    def get_parameter(self, name: str, wait: float = 30.0) -> Optional[float]:
        """Return seconds one ``~/get_parameters`` of ``name`` took, or None (no answer)."""
        from rcl_interfaces.srv import GetParameters

        sent = time.monotonic()
        future = self.parameter_client.call_async(GetParameters.Request(names=[name]))
        if not _wait_future(future, wait) or not future.result().values:
            return None
        return time.monotonic() - sent

    def goal_publisher(self, robot: str, depth: int):
        """Return a publisher on the node's ``~/<robot>/goal`` with a queue of ``depth``."""
        from geometry_msgs.msg import PoseStamped

        profile = qos.profile('goal')
        profile.depth = int(depth)
        return self.node.create_publisher(PoseStamped, f'{self.fqn}/{robot}/goal', profile)

    def close(self) -> None:
        """Stop the executor, destroy the nodes, shut the context down."""
        import rclpy

        self.executor.shutdown()
        self._thread.join(10.0)
        for node in self.nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=self.context)
