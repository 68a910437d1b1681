# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The planner node (issue 5): in-process over DDS, plus one test across processes.

The module fixture starts one ``PlannerNode`` in its own rclpy context, spun by
a ``SingleThreadedExecutor`` in a thread, with the shipped ``planner.yaml``
and the arm at 21 knots (a plumbing-sized NLP); the tests talk to it from a
client node spun in the test's thread. Real solves are marked ``slow``. The
worker tests at the end use test doubles of the planner, but only for what a
real solve cannot do on demand (hang in native code) or to make scheduling
deterministic; every other test solves for real.
"""

import functools
import math
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import ErrorCode
from node_harness import NodeHarness
from node_harness import own_context
from node_harness import Recorder
from node_harness import start_planner_node
import numpy as np
from planner_doubles import HeldPlanner
from planner_doubles import hold
from planner_doubles import HOLD_AT
from planner_doubles import release
from planner_doubles import SOLVE_TIMEOUT
from planner_doubles import SOLVE_WAIT
import pytest
import yaml

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[1]
# Every node of this module runs under a namespace of its own process, so that concurrent test
# runs on the same DDS domain cannot mix in.
NAMESPACE = f'/node_test_{os.getpid()}'
NODE = f'{NAMESPACE}/mctraj_planner'
# A goal of the arm other than its default, reachable by construction.
ARM_ANGLES_B = np.deg2rad([20.0, 30.0, 80.0, -60.0, 70.0, 30.0])


# --------------------------------------------------------------------------- harness


def write_arm21(folder):
    """Write the shipped arm's settings with 21 knots; return the YAML path."""
    settings = yaml.safe_load((mechanism.config_dir() / 'robots' / 'arm.yaml').read_text())
    settings['urdf'] = str(mechanism.config_dir() / 'robots' / 'arm.urdf')
    settings['knots'] = 21
    path = pathlib.Path(folder) / 'arm21.yaml'
    path.write_text(yaml.safe_dump(settings))
    return path


class Harness(NodeHarness):
    """The in-process node, its executor thread and a client node."""

    def __init__(self, context, node, log_dir):
        from geometry_msgs.msg import PoseStamped
        from mctraj_msgs.msg import PlannerStatus
        from mctraj_msgs.msg import SolverIteration
        from mctraj_msgs.srv import PlanTrajectory
        from rclpy.qos import DurabilityPolicy
        from rclpy.qos import QoSProfile
        from rclpy.qos import ReliabilityPolicy
        from trajectory_msgs.msg import JointTrajectory

        super().__init__(context, node, 'test_client')
        self.log_dir = log_dir
        self.result_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.plan = self.client.create_client(PlanTrajectory, f'{NODE}/plan')
        self.iterations = Recorder(self.client, SolverIteration, f'{NODE}/iterations',
                                   QoSProfile(depth=200,
                                              reliability=ReliabilityPolicy.BEST_EFFORT))
        self.status = Recorder(self.client, PlannerStatus, f'{NODE}/status',
                               QoSProfile(depth=50))
        self.trajectories = {robot: Recorder(self.client, JointTrajectory,
                                             f'{NODE}/{robot}/joint_trajectory',
                                             self.result_qos)
                             for robot in ('acrobot', 'arm')}
        self.goals = {robot: self.client.create_publisher(PoseStamped, f'{NODE}/{robot}/goal',
                                                          10)
                      for robot in ('acrobot', 'arm')}
        assert self.plan.wait_for_service(timeout_sec=60.0), 'no ~/plan service'
        assert self.spin_until(lambda: all(p.get_subscription_count() > 0
                                           for p in self.goals.values()))

    def call_async(self, request):
        return self.plan.call_async(request)

    def call(self, request, timeout=SOLVE_WAIT):
        future = self.call_async(request)
        assert self.spin_until(future.done, timeout), 'no answer from ~/plan'
        return future.result()

    def publish_goal(self, robot, xyz, frame='world', q_xyzw=(0.0, 0.0, 0.0, 1.0)):
        self.goals[robot].publish(pose_stamped(xyz, frame, q_xyzw))
        return time.monotonic()

    def parked(self, since, robot, timeout=SOLVE_WAIT):
        """Return the solve id of a solve of robot parked at HOLD_AT (after ``since``)."""
        def found():
            return [m.solve_id for m in self.iterations.messages(since)
                    if m.robot == robot and m.iteration == HOLD_AT]
        assert self.spin_until(found, timeout), f'no solve of {robot} reached {HOLD_AT}'
        return found()[0]

    def wait_idle(self, robot, timeout=SOLVE_WAIT):
        def idle():
            current, queued = self.node.workers[robot].state()
            return not current and not queued
        assert self.spin_until(idle, timeout), f'{robot} did not become idle'


def pose_stamped(xyz, frame='world', q_xyzw=(0.0, 0.0, 0.0, 1.0)):
    from geometry_msgs.msg import PoseStamped
    msg = PoseStamped()
    msg.header.frame_id = frame
    p = msg.pose.position
    p.x, p.y, p.z = (float(v) for v in xyz)
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in q_xyzw)
    return msg


def plan_request(robot, xyz, **fields):
    from mctraj_msgs.srv import PlanTrajectory
    return PlanTrajectory.Request(robot=robot, goal=pose_stamped(xyz), **fields)


@pytest.fixture(scope='module')
def arm21(tmp_path_factory):
    return write_arm21(tmp_path_factory.mktemp('robots'))


@pytest.fixture(scope='module')
def harness(tmp_path_factory, arm21):
    log_dir = tmp_path_factory.mktemp('logs')
    gate = tmp_path_factory.mktemp('gate')
    with own_context() as context:
        node = start_planner_node(
            context, NAMESPACE, {'log_directory': str(log_dir), 'robots.arm.settings': str(arm21),
                                 # Plans must not fail for a slow (shared) machine.
                                 'timeout': SOLVE_TIMEOUT},
            planner_spec=functools.partial(HeldPlanner, str(gate)),
            cli_args=['--ros-args', '--params-file', str(ROOT / 'config' / 'planner.yaml')])
        harness = Harness(context, node, log_dir)
        harness.gate = gate
        try:
            yield harness
        finally:
            harness.close()


@pytest.fixture(scope='module')
def core_planner(harness):
    """Return the core's own Planner with the node's robot models, in the test process."""
    from mctraj_planner.core.solve import Planner
    planner = Planner()
    for model in harness.node.models.values():
        planner.add_robot(model)
    return planner


def default_goal(harness, robot):
    return mechanism.default_goal(harness.node.models[robot])


def ee_of_last_point(model, trajectory):
    angles = np.array(trajectory.points[-1].positions)
    poses = kinematics.forward_kinematics(model, angles)
    return kinematics.end_effector_position(model, poses)


# --------------------------------------------------------------------------- parameters


def test_yaml_holds_the_declared_defaults(ros_context):
    from rclpy.parameter import Parameter

    from mctraj_planner.ros.node import PlannerNode

    node = PlannerNode(context=ros_context, namespace=f'{NAMESPACE}_defaults',
                       parameter_overrides=[Parameter('log.enabled', value=False)])
    try:
        shipped = yaml.safe_load((ROOT / 'config' / 'planner.yaml').read_text())
        params = shipped['/**']['ros__parameters']

        def flat(prefix, mapping):
            for key, value in mapping.items():
                name = f'{prefix}{key}'
                if isinstance(value, dict):
                    yield from flat(f'{name}.', value)
                else:
                    yield name, value

        for name, value in flat('', params):
            declared = node.get_parameter(name).value
            if name == 'solver.options':
                assert [v for v in value if v] == list(declared), name
            elif name == 'log.enabled':
                assert value is True
            else:
                assert declared == value or list(declared) == value, (name, declared, value)
        descriptor = node.describe_parameter('default_knots')
        assert descriptor.read_only and 'NLP' in descriptor.description
        assert node.describe_parameter('solver.hessian').additional_constraints.startswith(
            'Must be one of')
        assert not node.describe_parameter('timeout').read_only
        assert {w.robot for w in node.workers.values()} == {'acrobot', 'arm'}
    finally:
        node.destroy_node()


@pytest.mark.parametrize('name, value, needle', [
    ('timeout', -1.0, 'timeout'),
    ('queue_depth', -3, 'queue_depth'),
    ('solver.hessian', 'newton', 'must be one of: exact, lbfgs'),
    ('solver.options', ['tol=fast'], 'tol takes a real number'),
    ('solver.options', ['no_such_option=3'], 'Ipopt rejects no_such_option'),
    ('solver.options', ['tol'], 'NAME=VALUE'),
    ('default_knots', 2, 'default_knots'),
    ('robots', ['r2d2'], "robot 'r2d2' is not shipped"),
    ('robots.arm.urdf', '/nonexistent/arm.urdf', 'cannot read URDF'),
    ('robots.arm.settings', '/nonexistent/arm.yaml', 'robots.arm.settings'),
    ('log_directory', '/proc/mctraj_logs', 'log_directory'),
])
def test_invalid_parameters_refuse_to_start(ros_context, name, value, needle):
    from rclpy.parameter import Parameter

    from mctraj_planner.ros.node import PlannerNode
    from mctraj_planner.ros.parameters import ParameterError

    with pytest.raises(ParameterError) as info:
        PlannerNode(context=ros_context, namespace=f'{NAMESPACE}_bad',
                    parameter_overrides=[Parameter(name, value=value)])
    assert needle in str(info.value)
    assert info.value.name.startswith(name.split('.')[0])


def test_robot_from_a_robot_description(ros_context):
    from rclpy.parameter import Parameter

    from mctraj_planner.ros.node import PlannerNode

    urdf = (ROOT / 'test' / 'data' / 'chain5.urdf').read_text()
    node = PlannerNode(context=ros_context, namespace=f'{NAMESPACE}_chain', parameter_overrides=[
        Parameter('robots', value=['chain']), Parameter('log.enabled', value=False),
        Parameter('robots.chain.robot_description', value=urdf)])
    try:
        model = node.models['chain']
        assert model.name == 'chain' and model.nj == 5 and model.root_frame == 'world'
        assert list(node.workers) == ['chain'] and node.workers['chain'].wait_ready(30.0)
        topics = dict(node.get_publisher_names_and_types_by_node(node.get_name(),
                                                                 node.get_namespace()))
        assert f'{NAMESPACE}_chain/mctraj_planner/chain/joint_trajectory' in topics
    finally:
        node.destroy_node()


def test_endpoints_offer_the_qos_table(harness):
    """Every topic of the node is offered (or read) with the QoS of ros/qos.py."""
    from mctraj_planner.ros import qos
    from rclpy.qos import DurabilityPolicy
    from rclpy.qos import ReliabilityPolicy

    expected = {f'{NODE}/{robot}/{name}': 'result' for robot in ('acrobot', 'arm')
                for name in ('joint_trajectory', 'link_poses', 'markers')}
    expected.update({f'{NODE}/iterations': 'iterations', f'{NODE}/status': 'status'})
    node = harness.client
    for topic, kind in expected.items():
        infos = [i for i in node.get_publishers_info_by_topic(topic)
                 if i.node_name == 'mctraj_planner']
        assert len(infos) == 1, topic
        offered, table = infos[0].qos_profile, qos.QOS[kind]
        assert offered.reliability == ReliabilityPolicy[table['reliability'].upper()], topic
        assert offered.durability == DurabilityPolicy[table['durability'].upper()], topic
    for topic, kind in ((f'{NODE}/arm/goal', 'goal'), (f'{NAMESPACE}/joint_states',
                                                       'joint_states')):
        infos = [i for i in node.get_subscriptions_info_by_topic(topic)
                 if i.node_name == 'mctraj_planner']
        assert len(infos) == 1, topic
        table = qos.QOS[kind]
        assert infos[0].qos_profile.reliability == ReliabilityPolicy[
            table['reliability'].upper()], topic


def test_integers_are_taken_for_real_parameters(ros_context, harness):
    """``-p timeout:=5`` (an integer) is 5.0, at start-up and at run time."""
    from rclpy.parameter import Parameter

    from mctraj_planner.ros.node import PlannerNode

    node = PlannerNode(context=ros_context, namespace=f'{NAMESPACE}_integers',
                       parameter_overrides=[Parameter('log.enabled', value=False),
                                            Parameter('robots', value=['acrobot']),
                                            Parameter('timeout', value=5),
                                            Parameter('max_goal_rate', value=0)])
    try:
        assert node.get_parameter('timeout').value == 5.0
        assert node.get_parameter('timeout').type_ == Parameter.Type.DOUBLE
        assert node.workers['acrobot'].default_timeout == 5.0
        assert node.workers['acrobot'].min_goal_interval == 0.0
    finally:
        node.destroy_node()
    result = harness.node.set_parameters([Parameter('timeout', value=7)])[0]
    try:
        assert result.successful, result.reason
        assert harness.node.get_parameter('timeout').value == 7.0
        assert harness.node.workers['arm'].default_timeout == 7.0
    finally:
        harness.node.set_parameters([Parameter('timeout', value=SOLVE_TIMEOUT)])


def test_parameter_table_gives_descriptors_and_checks():
    from mctraj_planner.core.request_limits import MAX_TIMEOUT
    from mctraj_planner.ros import parameters

    timeout = parameters.spec_for('timeout')
    descriptor = timeout.descriptor()
    assert descriptor.floating_point_range[0].to_value == MAX_TIMEOUT
    assert descriptor.additional_constraints == f'Must be in (0, {MAX_TIMEOUT:g}].'
    assert parameters.check('timeout', 0.0) == f'must be in (0, {MAX_TIMEOUT:g}]'
    assert parameters.check('timeout', 5) == ''
    assert parameters.check('timeout', True).startswith('must be a double')
    assert parameters.check('default_knots', 0) == ''
    assert parameters.check('default_knots', 2) == 'must be 0 or in [3, 2001]'
    assert parameters.check('robots.arm.urdf', 3).startswith('must be a string')
    assert parameters.spec_for('robots.arm.settings').read_only
    assert parameters.check('no.such.parameter', object()) == ''
    names = [spec.name for spec in parameters.SPECS]
    assert len(names) == len(set(names))


def test_runtime_parameters_are_validated(harness):
    from rclpy.parameter import Parameter
    node = harness.node
    bad = node.set_parameters([Parameter('timeout', value=-2.0)])[0]
    assert not bad.successful
    read_only = node.set_parameters([Parameter('default_knots', value=31)])[0]
    assert not read_only.successful
    ok = node.set_parameters([Parameter('watchdog_margin', value=6.0)])[0]
    assert ok.successful and node.workers['arm'].watchdog_margin == 6.0
    node.set_parameters([Parameter('watchdog_margin', value=5.0)])


# --------------------------------------------------------------------------- solves


@pytest.mark.slow
@pytest.mark.parametrize('robot', ['acrobot', 'arm'])
def test_service_plan_matches_the_core(harness, core_planner, robot):
    goal = default_goal(harness, robot)
    before = time.monotonic()
    response = harness.call(plan_request(robot, goal))
    answered = time.monotonic()
    assert response.success, response.message
    assert response.error_code == 0
    summary = response.summary
    model = harness.node.models[robot]
    assert response.trajectory.joint_names == list(model.joint_names)
    assert len(response.trajectory.points) == model.settings['knots']
    assert len(response.link_poses.poses) == model.settings['knots'] * model.nb
    assert response.link_poses.header.frame_id == 'world'

    # The core's own result for the same request (the node's timeout, no start).
    own = core_planner.plan(PlanRequest(robot=robot, goal_position=goal, timeout=SOLVE_TIMEOUT,
                                        solve_id='core'))
    assert own.success
    assert abs(summary.iterations - own.stats.iterations) <= 2
    assert summary.cost == pytest.approx(own.stats.cost, rel=1e-6)
    positions = np.array([p.positions for p in response.trajectory.points])
    np.testing.assert_allclose(positions, own.joint_positions, atol=1e-5)
    efforts = np.array([p.effort for p in response.trajectory.points])
    actuated = [model.joint_names.index(n) for n in model.actuated_names]
    np.testing.assert_allclose(efforts[:-1, actuated], own.torques, atol=1e-5)
    passive = [j for j in range(model.nj) if j not in actuated]
    assert np.all(efforts[:, passive] == 0.0)
    assert np.linalg.norm(ee_of_last_point(model, response.trajectory) - goal) <= 1e-4

    # Iterations of this solve arrived live, before the answer.
    mine = [(t, m) for t, m in harness.iterations.items
            if t > before and m.solve_id == summary.solve_id]
    assert mine, 'no iterations were published'
    assert min(t for t, _ in mine) < answered
    assert len(mine) >= 0.5 * summary.iterations
    assert all(m.robot == robot for _, m in mine)


@pytest.mark.slow
def test_topic_goal_reaches_the_goal(harness):
    from rclpy.qos import DurabilityPolicy
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from trajectory_msgs.msg import JointTrajectory
    from visualization_msgs.msg import MarkerArray

    model = harness.node.models['arm']
    goal = default_goal(harness, 'arm')
    sent = harness.publish_goal('arm', goal)
    assert harness.spin_until(lambda: harness.trajectories['arm'].messages(sent), SOLVE_WAIT)
    trajectory = harness.trajectories['arm'].messages(sent)[-1]
    assert trajectory.joint_names == list(model.joint_names)
    assert len(trajectory.points) == 21
    error = np.linalg.norm(ee_of_last_point(model, trajectory) - goal)
    assert error <= 1e-4, f'end effector misses the goal by {error:.3g} m'
    harness.wait_idle('arm')
    status = harness.node.status_msg('arm')
    assert status.last_summary.success and status.last_summary.ee_error <= 1e-4

    # A late subscriber still gets the plan (transient local), and the markers.
    late = Recorder(harness.client, JointTrajectory, f'{NODE}/arm/joint_trajectory',
                    harness.result_qos)
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    markers = Recorder(harness.client, MarkerArray, f'{NODE}/arm/markers', qos)
    assert harness.spin_until(lambda: late.messages() and markers.messages())
    assert late.messages()[-1].header.stamp == trajectory.header.stamp
    namespaces = {m.ns for m in markers.messages()[-1].markers}
    assert {'arm/links', 'arm/ee_path'} <= namespaces


@pytest.mark.slow
def test_new_goal_preempts_the_running_goal(harness):
    model = harness.node.models['arm']
    goal_a = default_goal(harness, 'arm') * np.array([1.0, -1.0, 1.0])
    goal_b = kinematics.end_effector_position(
        model, kinematics.forward_kinematics(model, ARM_ANGLES_B))
    hold(harness.gate)
    try:
        sent_a = harness.publish_goal('arm', goal_a)
        solve_a = harness.parked(sent_a, 'arm')
        sent_b = harness.publish_goal('arm', goal_b)

        def cancelled():
            return [s.last_summary for s in harness.status.messages(sent_a)
                    if s.robot == 'arm' and s.last_summary.solve_id == solve_a]
        assert harness.spin_until(cancelled, 30.0), 'the parked goal was not preempted'
    finally:
        release(harness.gate)
    summary_a = cancelled()[-1]
    assert summary_a.error_code == ErrorCode.CANCELLED
    assert 'preempted by goal' in summary_a.message
    assert summary_a.iterations <= HOLD_AT + 1
    assert harness.spin_until(lambda: harness.trajectories['arm'].messages(sent_b), SOLVE_WAIT)
    trajectory = harness.trajectories['arm'].messages(sent_b)[-1]
    assert np.linalg.norm(ee_of_last_point(model, trajectory) - goal_b) <= 1e-4
    harness.wait_idle('arm')


@pytest.mark.slow
def test_service_calls_queue_then_busy_and_are_not_preempted(harness):
    from rclpy.parameter import Parameter
    node = harness.node
    assert node.set_parameters([Parameter('queue_depth', value=1)])[0].successful
    hold(harness.gate)
    try:
        goal = default_goal(harness, 'arm')
        since = time.monotonic()
        first = harness.call_async(plan_request('arm', goal))
        running = harness.parked(since, 'arm')
        second = harness.call_async(plan_request('arm', goal))
        assert harness.spin_until(lambda: node.workers['arm'].state()[1] == 1, 60.0)
        status = node.status_msg('arm')
        assert status.state == status.STATE_SOLVING and status.queue_length == 1
        assert status.current_solve_id == running
        third = harness.call(plan_request('arm', goal), timeout=60.0)
        assert not third.success and third.error_code == ErrorCode.BUSY
        assert 'queue_depth 1' in third.message and running in third.message
        assert not first.done(), 'BUSY must be answered at once, while the first solve runs'
        # A topic goal waits behind service calls and does not cancel them.
        sent = harness.publish_goal('arm', goal)
        assert harness.spin_until(lambda: node.workers['arm'].state()[1] == 2, 60.0)
        release(harness.gate)
        assert harness.spin_until(lambda: first.done() and second.done(), SOLVE_WAIT)
        assert first.result().success, first.result().message
        assert second.result().success, second.result().message
        assert first.result().summary.solve_id == running
        assert harness.spin_until(lambda: harness.trajectories['arm'].messages(sent), SOLVE_WAIT)
        harness.wait_idle('arm')
    finally:
        release(harness.gate)
        node.set_parameters([Parameter('queue_depth', value=2)])


def _held_until_past_its_limit(harness, timeout):
    """
    Send an arm request with ``timeout``, hold it at HOLD_AT until that limit has passed.

    Returns the response and whether the solve was parked at all: on a machine
    too slow to set up and reach HOLD_AT within the limit, the core answers
    ``TIMEOUT`` before that (which the caller checks and then retries longer).
    """
    def parked_ids():
        return [m.solve_id for m in harness.iterations.messages(sent)
                if m.robot == 'arm' and m.iteration == HOLD_AT]

    hold(harness.gate)
    try:
        sent = time.monotonic()
        future = harness.call_async(plan_request('arm', default_goal(harness, 'arm'),
                                                 timeout=timeout))
        assert harness.spin_until(lambda: parked_ids() or future.done(), SOLVE_WAIT)
        was_parked = bool(parked_ids())
        if was_parked:
            # The solve began before its iteration came in: its deadline has passed after this.
            parked = time.monotonic()
            assert harness.spin_until(lambda: time.monotonic() > parked + timeout, 2 * timeout)
    finally:
        release(harness.gate)
    assert harness.spin_until(future.done, SOLVE_WAIT), 'no answer from ~/plan'
    return future.result(), was_parked


@pytest.mark.slow
def test_timeout_is_reported(harness):
    """
    A time limit ends the arm's solve, which needs far more than HOLD_AT iterations.

    The solve is parked at HOLD_AT until its limit has passed (it began before
    this test saw the parked iteration), so it cannot succeed first however fast
    the machine is. The set-up counts against the limit too (issue 10 defect 2):
    a machine that cannot set up and reach HOLD_AT within 5 s gets its own
    TIMEOUT before that, and the test then asks again with 4x the limit, so
    no machine speed decides the outcome.
    """
    for timeout in (5.0, 20.0, 80.0, 320.0):
        response, was_parked = _held_until_past_its_limit(harness, timeout)
        assert not response.success
        assert response.error_code == ErrorCode.TIMEOUT, response.message
        if was_parked:
            break
        print(f'not at iteration {HOLD_AT} within {timeout:g} s: {response.message}')
        assert response.summary.iterations < HOLD_AT, response.message
    else:
        pytest.fail('the arm never reached HOLD_AT within its time limit')
    assert f'time limit of {timeout:g} s' in response.message
    assert response.summary.error_code == ErrorCode.TIMEOUT
    assert response.summary.iterations == HOLD_AT
    assert response.summary.wall_time >= timeout


@pytest.mark.slow
def test_timeout_bounds_the_set_up_of_a_big_request(harness):
    """
    Issue 10 defect 2: 2001 knots in 2 s runs out in its set-up, and the worker stays.

    Building the structure and the guess count against the timeout and stop
    between their steps, so the core answers ``TIMEOUT`` itself, naming the
    phase (also in the log), and the watchdog never kills the worker. The
    answer comes at the deadline or, when the core foresees that its next step
    cannot end in time, before it; its figure is in the README.
    """
    from mctraj_planner.log.reader import read_log
    from rclpy.parameter import Parameter
    worker = harness.node.workers['arm']
    pid, restarts = worker.pid, worker.restarts
    # A step begun just in time (the first factorization of 2001 knots) may end past the
    # deadline by seconds on a loaded machine: the watchdog's margin must not judge that.
    margin = worker.watchdog_margin
    assert harness.node.set_parameters([Parameter('watchdog_margin', value=600.0)])[0].successful
    try:
        sent = time.monotonic()
        response = harness.call(plan_request('arm', default_goal(harness, 'arm'), knots=2001,
                                             timeout=2.0))
        elapsed = time.monotonic() - sent
    finally:
        harness.node.set_parameters([Parameter('watchdog_margin', value=margin)])
    assert response.error_code == ErrorCode.TIMEOUT, response.message
    phases = ('checking the request', 'building the problem structure (2001 knots)',
              'computing the initial guess', 'setting up Ipopt')
    assert (any(f'timeout while {phase}' in response.message for phase in phases)
            or 'stopped at its time limit of 2 s' in response.message), response.message
    if 'left for a step of about' not in response.message:
        # It ran to the deadline; otherwise it stopped early, having measured that its
        # next step could not end in time (on a fast machine the set-up gets further).
        assert elapsed >= 2.0, response.message
    assert worker.pid == pid and worker.restarts == restarts, 'the watchdog killed the worker'
    solves = [solve for path in harness.node.log_paths for solve in read_log(path).solves]
    mine = [s for s in solves if s.solve_id == response.summary.solve_id]
    assert len(mine) == 1 and mine[0].summary.message == response.message
    # No time limit on the next one: a loaded machine may need more than the default's 30 s.
    again = harness.call(plan_request('arm', default_goal(harness, 'arm'), timeout=3600.0),
                         timeout=3600.0)
    assert again.success, again.message


@pytest.mark.slow
def test_solver_crash_is_answered_and_the_worker_restarts(harness):
    worker = harness.node.workers['arm']
    pid = worker.pid
    hold(harness.gate)
    try:
        sent = time.monotonic()
        future = harness.call_async(plan_request('arm', default_goal(harness, 'arm')))
        harness.parked(sent, 'arm')
        os.kill(pid, signal.SIGSEGV)
        assert harness.spin_until(future.done, 30.0)
    finally:
        release(harness.gate)
    response = future.result()
    assert not response.success and response.error_code == ErrorCode.INTERNAL
    assert 'SIGSEGV' in response.message and 'restarted' in response.message
    assert 'SIGSEGV' in harness.node.status_msg('arm').last_error
    assert worker.wait_ready(30.0) and worker.pid != pid
    # No time limit: a loaded machine may need more than the default's 30 s for this solve.
    again = harness.call(plan_request('arm', default_goal(harness, 'arm'), timeout=3600.0),
                         timeout=3600.0)
    assert again.success, again.message


# --------------------------------------------------------------------------- bad input


def _start(names, positions, velocities=()):
    from sensor_msgs.msg import JointState
    return JointState(name=list(names), position=list(positions), velocity=list(velocities))


BAD_SERVICE_INPUTS = [
    ('nan', 'arm', {'xyz': (math.nan, 0.2, 0.5)}, ErrorCode.INVALID_REQUEST,
     'goal.pose.position.x is nan'),
    ('inf', 'arm', {'xyz': (0.3, 0.2, math.inf)}, ErrorCode.INVALID_REQUEST, 'is inf'),
    ('zero-quaternion', 'arm', {'q_xyzw': (0.0, 0.0, 0.0, 0.0)}, ErrorCode.INVALID_REQUEST,
     'zero quaternion'),
    ('nan-quaternion', 'arm', {'q_xyzw': (math.nan, 0.0, 0.0, 1.0)},
     ErrorCode.INVALID_REQUEST, 'orientation.x is nan'),
    ('frame', 'arm', {'frame': 'base_link'}, ErrorCode.INVALID_REQUEST,
     "'base_link', but goals must be given in the planning frame 'world'"),
    ('robot', 'r2d2', {}, ErrorCode.UNKNOWN_ROBOT, "unknown robot 'r2d2'"),
    ('unreachable', 'arm', {'xyz': (3.0, 0.0, 0.5)}, ErrorCode.UNREACHABLE, 'reach'),
    ('unreachable-acrobot', 'acrobot', {'xyz': (0.0, 0.5, 0.5)}, ErrorCode.UNREACHABLE,
     'outside the workspace'),
    ('knots-low', 'arm', {'knots': 2}, ErrorCode.INVALID_REQUEST, 'knots 2 is out of range'),
    ('knots-high', 'arm', {'knots': 5000}, ErrorCode.INVALID_REQUEST, 'knots 5000'),
    ('duration-negative', 'arm', {'duration': -1.0}, ErrorCode.INVALID_REQUEST, 'duration'),
    ('duration-long', 'arm', {'duration': 100.0}, ErrorCode.INVALID_REQUEST, 'duration 100'),
    ('timeout-nan', 'arm', {'timeout': math.nan}, ErrorCode.INVALID_REQUEST, 'timeout'),
    ('timeout-huge', 'arm', {'timeout': 1e300}, ErrorCode.INVALID_REQUEST, '<= 3600'),
    ('start-names', 'arm', {'start': (['joint1', 'jointX'], [0.0, 0.0])},
     ErrorCode.INVALID_REQUEST, 'unknown joint(s) jointX'),
    ('start-sizes', 'arm', {'start': (['joint1', 'joint2'], [0.0])},
     ErrorCode.INVALID_REQUEST, 'names 2 joints but has 1 positions'),
    ('start-velocities', 'acrobot', {'start': (['joint1'], [0.0], [1.0, 2.0])},
     ErrorCode.INVALID_REQUEST, 'velocities'),
    ('start-nan', 'acrobot', {'start': (['joint1'], [math.nan])}, ErrorCode.INVALID_REQUEST,
     'not finite'),
]


@pytest.mark.parametrize('case, robot, change, code, needle', BAD_SERVICE_INPUTS,
                         ids=[case[0] for case in BAD_SERVICE_INPUTS])
def test_bad_service_input_gets_a_clear_answer(harness, case, robot, change, code, needle):
    xyz = change.get('xyz', (0.3, 0.2, 0.5))
    request = plan_request(robot, xyz)
    request.goal = pose_stamped(xyz, change.get('frame', 'world'),
                                change.get('q_xyzw', (0.0, 0.0, 0.0, 1.0)))
    for field in ('knots', 'duration', 'timeout'):
        if field in change:
            setattr(request, field, change[field])
    if 'start' in change:
        request.start = _start(*change['start'])
    response = harness.call(request, timeout=120.0)
    assert not response.success
    assert response.error_code == code, response.message
    assert needle in response.message
    assert response.summary.error_code == code and response.summary.message == response.message
    # Refused before any solve: no iteration, no solver time.
    assert response.summary.iterations == 0 and response.summary.wall_time == 0.0
    if robot in harness.node.models:
        assert needle in harness.node.status_msg(robot).last_error


def test_bad_topic_goals_are_reported_on_status(harness):
    traj_count = len(harness.trajectories['arm'].messages())
    cases = [({'xyz': (math.nan, 0.0, 0.5)}, 'is nan'),
             ({'xyz': (0.3, 0.2, 0.5), 'q_xyzw': (0.0, 0.0, 0.0, 0.0)}, 'zero quaternion'),
             ({'xyz': (0.3, 0.2, 0.5), 'frame': 'tool0'}, "'tool0'"),
             ({'xyz': (5.0, 0.0, 0.0)}, 'UNREACHABLE')]
    for kwargs, needle in cases:
        sent = harness.publish_goal('arm', **kwargs)

        def reported(needle=needle, sent=sent):
            return any(needle in s.last_error for s in harness.status.messages(sent)
                       if s.robot == 'arm')
        assert harness.spin_until(reported, SOLVE_WAIT), f'no status reports {needle!r}'
    harness.wait_idle('arm')
    assert len(harness.trajectories['arm'].messages()) == traj_count
    # The node is still up and answering.
    assert harness.plan.service_is_ready()
    since = time.monotonic()
    assert harness.spin_until(lambda: harness.status.messages(since), 30.0)


def test_start_state_from_joint_states(harness):
    from sensor_msgs.msg import JointState
    node = harness.node
    model = node.models['acrobot']
    publisher = harness.client.create_publisher(JointState, f'{NAMESPACE}/joint_states', 10)
    assert harness.spin_until(lambda: publisher.get_subscription_count() > 0)
    # Naming every joint of the acrobot (and another robot's): used as the start.
    msg = JointState(name=['other', 'joint2', 'joint1'], position=[9.0, 0.25, -3.0],
                     velocity=[0.0, 0.5, 0.1])
    publisher.publish(msg)

    def start_of(request_model):
        request = PlanRequest(robot=request_model.name, goal_position=np.zeros(3))
        return node._fill_request(request, request_model).start

    assert harness.spin_until(lambda: start_of(model) is not None)
    start = start_of(model)
    assert start.names == ('joint1', 'joint2')
    np.testing.assert_array_equal(start.positions, [-3.0, 0.25])
    np.testing.assert_array_equal(start.velocities, [0.1, 0.5])
    # It does not name every arm joint: the arm keeps its configured start.
    assert start_of(node.models['arm']) is None
    # The request's own start wins.
    explicit = PlanRequest(robot='acrobot', goal_position=np.zeros(3), start=start)
    assert node._fill_request(explicit, model).start is start
    publisher.publish(JointState())
    assert harness.spin_until(lambda: start_of(model) is None, 60.0)
    harness.client.destroy_publisher(publisher)


@pytest.mark.slow
def test_solves_are_logged(harness):
    from mctraj_planner.log.reader import read_log
    response = harness.call(plan_request('arm', default_goal(harness, 'arm')))
    assert response.success, response.message
    paths = harness.node.log_paths
    assert paths and all(pathlib.Path(p).parent == harness.log_dir for p in paths)
    solves = [solve for path in paths for solve in read_log(path).solves]
    mine = [s for s in solves if s.solve_id == response.summary.solve_id]
    assert len(mine) == 1 and mine[0].complete
    # Ipopt reports iterations 0..n (plus any restoration-phase calls).
    assert len(mine[0].iterations) >= response.summary.iterations + 1
    assert mine[0].iterations[-1].iteration == response.summary.iterations
    assert mine[0].joint_trajectory.points[-1].positions == \
        response.trajectory.points[-1].positions
    assert all(s.request.solve_id == s.summary.solve_id for s in solves if s.summary)


@pytest.mark.slow
def test_a_solve_is_on_disk_as_it_happens(harness):
    """
    A parked solve's request and iterations are in the file while it runs.

    What is on disk then is what a ``kill -9`` of the node would leave (every
    record is handed to the OS when written): the reader shows that solve
    incomplete, with iterations 0..HOLD_AT. After the release, the iteration
    log times span the park, so they are the times Ipopt reported them.
    """
    import strict_mcap
    from mctraj_planner.log.reader import read_log

    def logged(solve_id):
        for path in harness.node.log_paths:
            for solve in read_log(path).solves:
                if solve.solve_id == solve_id:
                    return solve
        return None

    hold(harness.gate)
    try:
        since = time.monotonic()
        future = harness.call_async(plan_request('arm', default_goal(harness, 'arm')))
        solve_id = harness.parked(since, 'arm')

        def on_disk():
            solve = logged(solve_id)
            return solve is not None and len(solve.iterations) == HOLD_AT + 1

        assert harness.spin_until(on_disk, 30.0), 'the parked solve is not on disk'
        parked_at = time.monotonic()  # iteration HOLD_AT was logged before this
        partial = logged(solve_id)
        assert not partial.complete and partial.request.solve_id == solve_id
        assert [msg.iteration for msg in partial.iterations] == list(range(HOLD_AT + 1))
        assert partial.summary is None and partial.joint_trajectory is None
        for path in harness.node.log_paths:
            assert strict_mcap.check_log(path) > 0
        parked_for = time.monotonic() - parked_at  # iteration HOLD_AT + 1 comes after this
    finally:
        release(harness.gate)
    assert harness.spin_until(future.done, SOLVE_WAIT), 'no answer from ~/plan'
    assert future.result().success, future.result().message
    harness.wait_idle('arm')
    solve = logged(solve_id)
    assert solve.complete
    times = [m.log_time for m in solve.messages]
    kinds = [m.kind for m in solve.messages]
    assert kinds[0] == 'request' and kinds[-1] == 'summary'
    iteration_times = [t for t, kind in zip(times, kinds) if kind == 'iterations']
    assert times[0] <= iteration_times[0] and iteration_times[-1] <= times[-1]
    assert iteration_times == sorted(iteration_times)
    # The park sits between iteration HOLD_AT and the next one, in the log times too.
    gap = (iteration_times[HOLD_AT + 1] - iteration_times[HOLD_AT]) * 1e-9
    assert gap >= parked_for
    assert (iteration_times[-1] - iteration_times[0]) * 1e-9 >= parked_for


# --------------------------------------------------------------------------- processes


def _env():
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', '73')
    return env


def _planner_node():
    script = pathlib.Path(sys.executable).with_name('planner_node')
    return [str(script)] if script.exists() else [sys.executable, '-m',
                                                  'mctraj_planner.ros.node']


@pytest.mark.parametrize('argument, needle', [
    ('timeout:=-1.0', "parameter 'timeout' = -1.0 is invalid"),
    ('robots:=[arm, arm]', 'names a robot twice'),
    ('robots.arm.robot_description:=<!-- a: b\n -->\n<robot/>', 'bad ROS arguments'),
    ('robots:=[]', "parameter 'robots' = [] is invalid: must list one or more robot names"),
    ('queue_depth:=1.5', "parameter 'queue_depth' = 1.5 is invalid: must be an integer"),
])
def test_node_process_refuses_bad_parameters(argument, needle):
    run = subprocess.run(_planner_node() + ['--ros-args', '-p', argument, '-r',
                                            f'__ns:={NAMESPACE}_refused'],
                         capture_output=True, text=True, timeout=60, env=_env())
    assert run.returncode == 2, run.stderr
    assert needle in run.stderr
    assert 'Traceback' not in run.stderr, run.stderr
    assert run.stderr.count('cannot start') == 1, run.stderr


@pytest.mark.slow
def test_node_in_a_separate_process(ros_context, tmp_path, spin_until):
    import rclpy
    from mctraj_msgs.srv import PlanTrajectory
    from rclpy.executors import SingleThreadedExecutor

    arm = write_arm21(tmp_path)
    command = _planner_node() + [
        '--ros-args', '--params-file', str(ROOT / 'config' / 'planner.yaml'),
        '-p', 'robots:=[arm]', '-p', f'robots.arm.settings:={arm}',
        '-p', f'log_directory:={tmp_path / "logs"}', '-p', f'timeout:={SOLVE_TIMEOUT}',
        '-r', f'__ns:={NAMESPACE}_remote']
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, env=_env())
    client_node = rclpy.create_node('test_remote_client', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(client_node)
    try:
        service = f'{NAMESPACE}_remote/mctraj_planner/plan'
        client = client_node.create_client(PlanTrajectory, service)
        assert client.wait_for_service(timeout_sec=30.0), 'the node process offers no ~/plan'
        model = mechanism.load_robot(arm)
        future = client.call_async(plan_request('arm', mechanism.default_goal(model)))
        assert spin_until(executor, future.done, SOLVE_WAIT)
        response = future.result()
        assert response.success, response.message
        assert len(response.trajectory.points) == 21
        refused = client.call_async(plan_request('acrobot', (0.0, 0.0, 1.0)))
        assert spin_until(executor, refused.done, 30.0)
        assert refused.result().error_code == ErrorCode.UNKNOWN_ROBOT
    finally:
        process.send_signal(signal.SIGINT)
        try:
            output, _ = process.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            output, _ = process.communicate()
        executor.shutdown()
        client_node.destroy_node()
    assert process.returncode == 0, output
    assert list((tmp_path / 'logs').glob('*.mcap'))


# --------------------------------------------------------------------------- worker plumbing


class StuckPlanner:
    """Test double: a planner whose solve hangs (as native code may), except 'quick'."""

    def add_robot(self, model):
        self.model = model

    def plan(self, request, on_iteration=None, cancel=None):
        if request.solve_id != 'quick':
            time.sleep(120.0)  # ignores cancel and timeout, like a hang inside Ipopt
        return 'done'


class StepPlanner:
    """
    Test double: 'iterates' every 20 ms, honouring cancel like the core.

    A solve takes 30 steps, and goes on for as long as ``<gate>/hold`` exists
    (``planner_doubles.hold``), so a test can keep it running for certain.
    """

    def __init__(self, gate=None):
        self.hold_file = None if gate is None else pathlib.Path(gate) / 'hold'

    def add_robot(self, model):
        self.model = model

    def plan(self, request, on_iteration=None, cancel=None):
        step = 0
        while step < 30 or (self.hold_file is not None and self.hold_file.exists()):
            if cancel is not None and cancel.is_set():
                return ('cancelled', request.solve_id)
            time.sleep(0.02)
            step += 1
        return ('done', request.solve_id)


class _Outcomes:

    def __init__(self):
        self.items = []
        self.event = threading.Condition()

    def __call__(self, job, outcome):
        with self.event:
            self.items.append((job.solve_id, outcome))
            self.event.notify_all()

    def wait(self, count, timeout=30.0):
        with self.event:
            return self.event.wait_for(lambda: len(self.items) >= count, timeout)


def _job(solve_id, source, timeout=0.0):
    from mctraj_planner.ros.job_queue import Job
    return Job(request=PlanRequest(robot='acrobot', goal_position=np.zeros(3),
                                   timeout=timeout, solve_id=solve_id), source=source)


def test_watchdog_kills_a_hung_solver_and_restarts_it():
    from mctraj_planner.ros.worker import RobotWorker
    outcomes = _Outcomes()
    worker = RobotWorker(mechanism.load_robot('acrobot'), outcomes, watchdog_margin=0.3,
                         planner_spec=StuckPlanner)
    worker.start()
    try:
        assert worker.wait_ready(30.0)
        first_pid = worker.pid
        started = time.monotonic()
        worker.submit(_job('hung', 'service', timeout=0.2))
        assert outcomes.wait(1)
        elapsed = time.monotonic() - started
        solve_id, error = outcomes.items[0]
        assert solve_id == 'hung' and error.code == ErrorCode.TIMEOUT
        assert 'killed and restarted' in error.message
        assert elapsed >= 0.5  # its 0.2 s timeout plus the 0.3 s margin
        worker.submit(_job('quick', 'service'))
        assert outcomes.wait(2)
        assert outcomes.items[1] == ('quick', 'done')
        assert worker.pid != first_pid and worker.restarts == 1
    finally:
        worker.stop()


def test_latest_goal_wins_and_service_jobs_keep_their_place(tmp_path):
    """s1 and g4 are held running (gate) while the jobs that race them are sent."""
    from mctraj_planner.ros.worker import RobotWorker
    outcomes = _Outcomes()
    worker = RobotWorker(mechanism.load_robot('acrobot'), outcomes, queue_depth=1,
                         planner_spec=functools.partial(StepPlanner, str(tmp_path)))
    worker.start()
    try:
        assert worker.wait_ready(30.0)
        hold(tmp_path)
        worker.submit(_job('s1', 'service'))
        assert harness_wait(lambda: worker.state()[0] == 's1')
        for name in ('g1', 'g2', 'g3'):
            worker.submit(_job(name, 'topic'))
        worker.submit(_job('s2', 'service'))
        with pytest.raises(Exception) as info:
            worker.submit(_job('s3', 'service'))
        assert info.value.code == ErrorCode.BUSY
        release(tmp_path)
        assert outcomes.wait(5)
        order = [(solve_id, getattr(outcome, 'code', outcome)) for solve_id, outcome in
                 outcomes.items]
        assert order[0][0] == 'g1' and order[0][1] == ErrorCode.CANCELLED
        assert order[1][0] == 'g2' and order[1][1] == ErrorCode.CANCELLED
        # s1 ran to its end (not preempted); then g3 (it arrived before s2), then s2.
        assert [solve_id for solve_id, _ in order[2:]] == ['s1', 'g3', 's2']
        assert order[2][1] == ('done', 's1')
        hold(tmp_path)
        worker.submit(_job('g4', 'topic'))
        assert harness_wait(lambda: worker.state()[0] == 'g4')
        worker.submit(_job('g5', 'topic'))
        assert outcomes.wait(6)
        release(tmp_path)
        assert outcomes.wait(7)
        assert outcomes.items[5] == ('g4', ('cancelled', 'g4'))
        assert outcomes.items[6] == ('g5', ('done', 'g5'))
    finally:
        release(tmp_path)
        worker.stop()


def test_worker_survives_a_huge_timeout():
    """A timeout beyond what a selector can wait must not end the supervisor."""
    from mctraj_planner.ros.worker import RobotWorker
    outcomes = _Outcomes()
    worker = RobotWorker(mechanism.load_robot('acrobot'), outcomes, planner_spec=StepPlanner)
    worker.start()
    try:
        assert worker.wait_ready(30.0)
        worker.submit(_job('long', 'service', timeout=1e300))
        worker.submit(_job('next', 'service'))
        assert outcomes.wait(2), 'the supervisor died on a huge timeout'
        assert outcomes.items == [('long', ('done', 'long')), ('next', ('done', 'next'))]
    finally:
        worker.stop()


def harness_wait(predicate, timeout=60.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


def test_readme_examples_name_real_fields_and_topics():
    """The multi-line ros2 service call and the echo lines of the README fit the node."""
    import re

    from mctraj_msgs.srv import PlanTrajectory

    readme = (ROOT / 'README.md').read_text(encoding='utf-8')
    calls = re.findall(r'^ros2 service call (\S+) (\S+) \\\n  "(.*)"$', readme, re.MULTILINE)
    assert calls, 'no multi-line ros2 service call in the README'
    for service, type_name, text in calls:
        assert (service, type_name) == ('/mctraj_planner/plan', 'mctraj_msgs/srv/PlanTrajectory')

        def fill(msg, values):
            for name, value in values.items():
                assert name in msg.get_fields_and_field_types(), name
                if isinstance(value, dict):
                    fill(getattr(msg, name), value)
                else:
                    setattr(msg, name, value)
            return msg

        request = fill(PlanTrajectory.Request(), yaml.safe_load(text))
        assert request.goal.header.frame_id == 'world' and request.constrain_orientation
    echoes = re.findall(r'^ros2 topic echo (?:--\S+ \S+ )?(\S+)$', readme, re.MULTILINE)
    assert set(echoes) == {'/mctraj_planner/arm/joint_trajectory',
                           '/mctraj_planner/iterations', '/mctraj_planner/status'}


def test_worker_survives_a_failing_callback():
    from mctraj_planner.ros.worker import RobotWorker
    outcomes = _Outcomes()
    calls = []

    def on_finished(job, outcome):
        calls.append(job.solve_id)
        if len(calls) == 1:
            raise RuntimeError('a bug in the caller')
        outcomes(job, outcome)

    worker = RobotWorker(mechanism.load_robot('acrobot'), on_finished, planner_spec=StuckPlanner)
    worker.start()
    try:
        assert worker.wait_ready(30.0)
        answered = []
        first = _job('quick', 'service')
        first.done = answered.append
        worker.submit(first)
        assert harness_wait(lambda: answered), 'done() must run even if on_finished fails'
        worker.submit(_job('quick', 'service'))
        assert outcomes.wait(1), 'the supervisor stopped after a callback failed'
        assert answered == ['done'] and calls == ['quick', 'quick']
    finally:
        worker.stop()
