# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The generated mctraj_msgs types: import, serialisation round trips, pub/sub.

rclpy and the generated modules are imported inside the tests, so collecting
this file does not load rclpy into a session that also runs core tests.
"""

import os
from pathlib import Path
import re

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]

ERROR_CONSTANTS = {
    'ERROR_OK': 0,
    'ERROR_INVALID_REQUEST': 1,
    'ERROR_UNKNOWN_ROBOT': 2,
    'ERROR_UNREACHABLE': 3,
    'ERROR_SOLVER_FAILED': 4,
    'ERROR_TIMEOUT': 5,
    'ERROR_BUSY': 6,
    'ERROR_CANCELLED': 7,
    'ERROR_INTERNAL': 8,
}


def make_link_trajectory(n_knots=3, link_names=('base', 'link1', 'link2')):
    """Build a LinkTrajectory with distinct values in every field."""
    from builtin_interfaces.msg import Duration
    from geometry_msgs.msg import Pose
    from mctraj_msgs.msg import LinkTrajectory

    msg = LinkTrajectory()
    msg.header.frame_id = 'world'
    msg.header.stamp.sec = 17
    msg.header.stamp.nanosec = 250
    msg.link_names = list(link_names)
    msg.time_from_start = [Duration(sec=k, nanosec=5 * k) for k in range(n_knots)]
    poses = []
    for k in range(n_knots):
        for i in range(len(link_names)):
            pose = Pose()
            pose.position.x = 0.1 * k
            pose.position.y = 0.01 * i
            pose.position.z = 1.0 + k + i
            pose.orientation.x = 0.5
            pose.orientation.y = -0.5
            pose.orientation.z = 0.5
            pose.orientation.w = -0.5
            poses.append(pose)
    msg.poses = poses
    return msg


def make_summary():
    """Build a SolveSummary with every field set."""
    from mctraj_msgs.msg import SolveSummary

    return SolveSummary(
        solve_id='solve-0001', robot='acrobot', solver_status=0,
        solver_status_text='Optimal Solution Found.',
        error_code=SolveSummary.ERROR_OK, success=True, message='ok', iterations=42,
        wall_time=1.25, time_callbacks=0.5, time_ipopt=0.75, cost=3.5,
        max_violation=1e-9, ee_error=2e-4, n_variables=2514, n_constraints=2391,
        nnz_jacobian=40000, nnz_hessian=30000,
        option_names=['tol', 'linear_solver'], option_values=['1e-08', 'mumps'])


def roundtrip(msg):
    """Serialise ``msg`` to CDR and back; return the copy."""
    from rclpy.serialization import deserialize_message
    from rclpy.serialization import serialize_message

    data = serialize_message(msg)
    assert isinstance(data, bytes) and data, 'serialisation produced no bytes'
    return deserialize_message(data, type(msg))


def test_generated_types_import():
    from mctraj_msgs.msg import LinkTrajectory
    from mctraj_msgs.msg import PlannerStatus
    from mctraj_msgs.msg import SolverIteration
    from mctraj_msgs.msg import SolveSummary
    from mctraj_msgs.srv import PlanTrajectory

    for cls in (LinkTrajectory, PlannerStatus, SolverIteration, SolveSummary,
                PlanTrajectory.Request, PlanTrajectory.Response):
        cls()
    for name, value in ERROR_CONSTANTS.items():
        assert getattr(PlanTrajectory.Response, name) == value, name
        assert getattr(SolveSummary, name) == value, name
    assert PlannerStatus.STATE_IDLE == 0
    assert PlannerStatus.STATE_SOLVING == 1
    fields = SolverIteration.get_fields_and_field_types()
    assert fields['iteration'] == 'uint32'
    assert fields['elapsed'] == 'double'


def test_plan_trajectory_request_roundtrip():
    from mctraj_msgs.srv import PlanTrajectory

    request = PlanTrajectory.Request()
    request.robot = 'arm'
    request.goal.header.frame_id = 'world'
    request.goal.pose.position.x = 0.3
    request.goal.pose.position.y = 0.2
    request.goal.pose.position.z = 0.5
    request.goal.pose.orientation.w = 1.0
    request.constrain_orientation = True
    request.start.name = ['shoulder', 'elbow']
    request.start.position = [0.1, -0.2]
    request.duration = 2.5
    request.knots = 51
    request.timeout = 10.0

    copy = roundtrip(request)
    assert copy == request
    assert copy.start.name == ['shoulder', 'elbow']
    assert list(copy.start.position) == [0.1, -0.2]
    assert copy.knots == 51


def test_plan_trajectory_response_roundtrip():
    from mctraj_msgs.srv import PlanTrajectory
    from trajectory_msgs.msg import JointTrajectoryPoint

    response = PlanTrajectory.Response()
    response.success = False
    response.error_code = PlanTrajectory.Response.ERROR_UNREACHABLE
    response.message = 'goal is 2.1 m from the base, reach is 2.0 m'
    response.trajectory.header.frame_id = 'world'
    response.trajectory.joint_names = ['shoulder', 'elbow']
    response.trajectory.points = [
        JointTrajectoryPoint(positions=[0.0, 0.5], velocities=[0.1, 0.2]),
        JointTrajectoryPoint(positions=[0.3, 0.7], velocities=[0.0, 0.0]),
    ]
    response.link_poses = make_link_trajectory()
    response.summary = make_summary()

    copy = roundtrip(response)
    assert copy == response
    assert copy.error_code == 3
    assert copy.summary.option_values == ['1e-08', 'mumps']
    assert len(copy.link_poses.poses) == 9


def test_link_trajectory_roundtrip():
    msg = make_link_trajectory(n_knots=4)
    copy = roundtrip(msg)
    assert copy == msg
    n_links = len(copy.link_names)
    assert len(copy.poses) == len(copy.time_from_start) * n_links
    # Knot-major layout: poses[k * n_links + i] is link i at knot k.
    assert copy.poses[2 * n_links + 1].position.z == pytest.approx(1.0 + 2 + 1)


@pytest.mark.ros
def test_link_trajectory_pub_sub(ros_context, spin_until):
    from mctraj_msgs.msg import LinkTrajectory
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy

    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    # A topic of its own, so parallel test runs on the same domain cannot mix.
    topic = f'/mctraj_test_{os.getpid()}/link_poses'
    received = []
    node = rclpy.create_node(f'mctraj_test_interfaces_{os.getpid()}', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    try:
        executor.add_node(node)
        publisher = node.create_publisher(LinkTrajectory, topic, qos)
        node.create_subscription(LinkTrajectory, topic, received.append, qos)
        assert spin_until(executor, lambda: publisher.get_subscription_count() > 0), \
            'subscription never matched the publisher'
        sent = make_link_trajectory()
        publisher.publish(sent)
        assert spin_until(executor, lambda: bool(received)), 'no LinkTrajectory received'
        assert received[0] == sent
    finally:
        executor.shutdown()
        node.destroy_node()


def fill_fields(msg, values):
    """Set ``values`` (nested dicts, as ros2 topic pub takes them) on ``msg``."""
    for name, value in values.items():
        assert name in msg.get_fields_and_field_types(), \
            f'{type(msg).__name__} has no field {name!r}'
        if isinstance(value, dict):
            fill_fields(getattr(msg, name), value)
        else:
            setattr(msg, name, value)
    return msg


def test_readme_goal_commands_fit_the_types():
    """The README's ros2 topic pub / service call lines name real fields."""
    from geometry_msgs.msg import PoseStamped
    from mctraj_msgs.srv import PlanTrajectory

    readme = (ROOT / 'README.md').read_text(encoding='utf-8')
    types = {'geometry_msgs/msg/PoseStamped': PoseStamped,
             'mctraj_msgs/srv/PlanTrajectory': PlanTrajectory.Request}
    commands = re.findall(
        r'^ros2 (?:topic pub --once|service call) \S+ (\S+) "(.*)"$', readme, re.MULTILINE)
    assert sorted(name for name, _ in commands) == sorted(types)
    for name, text in commands:
        msg = fill_fields(types[name](), yaml.safe_load(text))
        goal = msg if isinstance(msg, PoseStamped) else msg.goal
        assert goal.header.frame_id == 'world'
        assert goal.pose.orientation.w == 1.0
