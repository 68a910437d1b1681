# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Hostile input through a running node (issue 10 item 4), with no solve.

One in-process ``PlannerNode`` whose workers run
:class:`planner_doubles.CheckingPlanner` (the core's checks, then
``ERROR_SOLVER_FAILED`` instead of a solve) gets a few hundred generated
service requests, topic goals and parameter sets. Each service answer must
carry the code the conversion and check path of ``test_fuzz.py`` gives in this
process (the node adds nothing and loses nothing), every refusal a short
message; after the goals and parameter sets the node still answers.
"""

import os
import pathlib

from hypothesis import given
from hypothesis import HealthCheck
from hypothesis import settings
from hypothesis import strategies as st
from mctraj_planner.core.solve import Planner
from mctraj_planner.errors import ErrorCode
from node_harness import NodeHarness
from node_harness import own_context
from node_harness import start_planner_node
from planner_doubles import CheckingPlanner
from planner_doubles import NOT_SOLVED
import pytest
from test_fuzz import check_service_request
from test_fuzz import MAX_MESSAGE
from test_fuzz import parameter_values
from test_fuzz import pose_stampeds
from test_fuzz import service_requests

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[1]
NAMESPACE = f'/fuzz_test_{os.getpid()}'
NODE = f'{NAMESPACE}/mctraj_planner'
THROUGH_NODE = settings(max_examples=150, deadline=None, derandomize=True,
                        suppress_health_check=[HealthCheck.too_slow,
                                               HealthCheck.data_too_large])


class Node(NodeHarness):
    """The in-process node with checking workers, and a client node."""

    def __init__(self, context, log_dir):
        from geometry_msgs.msg import PoseStamped
        from mctraj_msgs.srv import PlanTrajectory

        node = start_planner_node(
            context, NAMESPACE, {'log_directory': str(log_dir)}, planner_spec=CheckingPlanner,
            cli_args=['--ros-args', '--params-file', str(ROOT / 'config' / 'planner.yaml')])
        super().__init__(context, node, 'fuzz_client')
        self.plan = self.client.create_client(PlanTrajectory, f'{NODE}/plan')
        self.goals = {robot: self.client.create_publisher(PoseStamped, f'{NODE}/{robot}/goal',
                                                          100)
                      for robot in ('acrobot', 'arm')}
        assert self.plan.wait_for_service(timeout_sec=60.0), 'no ~/plan service'

    def call(self, request, timeout=60.0):
        future = self.plan.call_async(request)
        self.client_executor.spin_until_future_complete(future, timeout_sec=timeout)
        assert future.done(), 'no answer from ~/plan'
        return future.result()


@pytest.fixture(scope='module')
def running(tmp_path_factory):
    with own_context() as context:
        node = Node(context, tmp_path_factory.mktemp('logs'))
        try:
            yield node
        finally:
            node.close()


@pytest.fixture(scope='module')
def planner(running):
    """Return the core planner with the node's robot models, in the test process."""
    return Planner(list(running.node.models.values()))


@THROUGH_NODE
@given(msg=service_requests())
def test_node_answers_every_request_as_the_checks_do(running, planner, msg):
    expected = check_service_request(planner, msg)
    response = running.call(msg)
    assert not response.success
    if expected == ErrorCode.OK:
        assert response.error_code == ErrorCode.SOLVER_FAILED, response.message
        assert response.message == NOT_SOLVED
    else:
        assert response.error_code == expected, response.message
        assert len(response.message) <= MAX_MESSAGE
    assert response.summary.error_code == response.error_code


def _still_serving(running):
    from mctraj_msgs.srv import PlanTrajectory
    from mctraj_planner.core import mechanism
    from test_node import pose_stamped

    for robot, model in running.node.models.items():
        goal = pose_stamped(mechanism.default_goal(model))
        response = running.call(PlanTrajectory.Request(robot=robot, goal=goal))
        assert response.error_code == ErrorCode.SOLVER_FAILED, response.message
        assert response.message == NOT_SOLVED


@THROUGH_NODE
@given(robot=st.sampled_from(['acrobot', 'arm']), msg=pose_stampeds())
def test_node_takes_hostile_topic_goals(running, robot, msg):
    running.goals[robot].publish(msg)
    running.client_executor.spin_once(timeout_sec=0.0)


def test_node_serves_after_the_hostile_goals(running):
    for robot in running.node.workers:
        worker = running.node.workers[robot]

        def idle(worker=worker):
            current, queued = worker.state()
            return not current and not queued
        deadline_spins = 0
        while not idle() and deadline_spins < 6000:
            running.client_executor.spin_once(timeout_sec=0.01)
            deadline_spins += 1
        assert idle(), f'{robot} did not become idle'
    _still_serving(running)


@THROUGH_NODE
@given(name=st.sampled_from(['timeout', 'watchdog_margin', 'queue_depth', 'max_goal_rate',
                             'constrain_goal_orientation', 'markers.max_knots',
                             'joint_trajectory.effort', 'joint_trajectory.stamp',
                             'default_knots', 'robots', 'solver.options']),
       value=parameter_values())
def test_node_takes_hostile_parameter_sets(running, name, value):
    from mctraj_planner.ros import parameters
    from rclpy.parameter import Parameter

    before = running.node.get_parameter(name).value
    try:
        parameter = Parameter(name, value=value)
    except (TypeError, ValueError):
        return  # rclpy itself cannot carry this value (a mixed or None-typed list)
    result = running.node.set_parameters([parameter])[0]
    if result.successful:
        assert not parameters.check(name, value), f'{name}={value!r} taken but refused'
        running.node.set_parameters([Parameter(name, value=before)])
    else:
        assert result.reason and len(result.reason) <= MAX_MESSAGE
        assert running.node.get_parameter(name).value == before


def test_node_serves_after_the_parameter_sets(running):
    _still_serving(running)
