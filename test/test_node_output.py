# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
What the node publishes for a controller, and its clock (issue 17 item 4).

One ``PlannerNode`` with ``use_sim_time`` and the arm at 21 knots, spun in a
thread; the test's own node publishes ``/clock`` in-process, holding
simulated time at :data:`SIM_TIME` (far from the wall clock), then asks
``~/plan`` for the arm's default goal twice: with ``joint_trajectory.stamp``
``plan_time`` and, after setting it at run time, ``zero`` (the default). The
answer carries the plan time from the node clock and the planned torques as
efforts; ``~/arm/joint_trajectory`` carries no efforts (the default of
``joint_trajectory.effort``), accelerations at every point, a last point at
rest, and the stamp the parameter asks for. Every stamp is simulated time.
"""

import os
import pathlib
import threading

from mctraj_planner.core import mechanism
import numpy as np
from planner_doubles import SOLVE_TIMEOUT
import pytest

from test_node import write_arm21

pytestmark = [pytest.mark.ros, pytest.mark.slow]

ROOT = pathlib.Path(__file__).resolve().parents[1]
NAMESPACE = f'/node_output_test_{os.getpid()}'
NODE = f'{NAMESPACE}/mctraj_planner'
SIM_TIME = (1234, 500000000)     # sec, nanosec of the simulated clock


def _stamp(msg_stamp):
    return (msg_stamp.sec, msg_stamp.nanosec)


def test_sim_time_stamps_and_controller_output(ros_context, spin_until, tmp_path):
    from geometry_msgs.msg import PoseStamped
    from mctraj_msgs.srv import PlanTrajectory
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from trajectory_msgs.msg import JointTrajectory

    from mctraj_planner.ros.node import PlannerNode

    node = PlannerNode(
        context=ros_context, namespace=NAMESPACE,
        cli_args=['--ros-args', '--params-file', str(ROOT / 'config' / 'planner.yaml')],
        parameter_overrides=[Parameter('use_sim_time', value=True),
                             Parameter('log.enabled', value=False),
                             Parameter('robots', value=['arm']),
                             Parameter('robots.arm.settings', value=str(write_arm21(tmp_path))),
                             Parameter('joint_trajectory.stamp', value='plan_time')])
    node_executor = SingleThreadedExecutor(context=ros_context)
    node_executor.add_node(node)
    thread = threading.Thread(target=node_executor.spin, daemon=True)
    thread.start()
    client = rclpy.create_node('output_test_client', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(client)
    received = []
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    client.create_subscription(JointTrajectory, f'{NODE}/arm/joint_trajectory',
                               received.append, latched)
    clock = client.create_publisher(Clock, '/clock', 10)
    service = client.create_client(PlanTrajectory, f'{NODE}/plan')
    try:
        assert node.workers['arm'].wait_ready(60.0), 'the arm worker did not start'
        sim = Clock()
        sim.clock.sec, sim.clock.nanosec = SIM_TIME
        nanoseconds = SIM_TIME[0] * 10 ** 9 + SIM_TIME[1]

        def at_sim_time():
            clock.publish(sim)
            return node.get_clock().now().nanoseconds == nanoseconds
        assert spin_until(executor, at_sim_time, timeout=30.0), 'the node clock never read /clock'
        assert service.wait_for_service(timeout_sec=30.0)
        model = node.models['arm']
        goal = PoseStamped()
        goal.header.frame_id = 'world'
        p = goal.pose.position
        p.x, p.y, p.z = (float(v) for v in mechanism.default_goal(model))
        goal.pose.orientation.w = 1.0

        def plan():
            request = PlanTrajectory.Request(robot='arm', goal=goal, timeout=SOLVE_TIMEOUT)
            future = service.call_async(request)
            assert spin_until(executor, future.done, timeout=SOLVE_TIMEOUT), 'no answer'
            return future.result()

        first = plan()
        assert first.success, first.message
        assert _stamp(first.trajectory.header.stamp) == SIM_TIME, 'plan time = node clock'
        assert _stamp(first.summary.header.stamp) == SIM_TIME
        assert first.summary.terminal == 'rest' and np.isfinite(first.summary.fidelity)
        efforts = np.array([pt.effort for pt in first.trajectory.points])
        assert efforts.shape == (21, model.nj) and np.any(efforts != 0.0), 'answer has torques'
        assert spin_until(executor, lambda: len(received) == 1, timeout=30.0)
        published = received[0]
        assert _stamp(published.header.stamp) == SIM_TIME, 'joint_trajectory.stamp plan_time'
        assert all(len(pt.effort) == 0 for pt in published.points), 'no effort by default'
        assert all(len(pt.accelerations) == model.nj for pt in published.points)
        assert np.all(np.array(published.points[-1].velocities) == 0.0), 'ends at rest'
        np.testing.assert_array_equal([pt.positions for pt in published.points],
                                      [pt.positions for pt in first.trajectory.points])

        result = node.set_parameters([Parameter('joint_trajectory.stamp', value='zero')])[0]
        assert result.successful, result.reason
        second = plan()
        assert second.success, second.message
        assert _stamp(second.trajectory.header.stamp) == SIM_TIME
        assert spin_until(executor, lambda: len(received) == 2, timeout=30.0)
        assert _stamp(received[1].header.stamp) == (0, 0), 'zero: start now'
    finally:
        node_executor.shutdown()
        thread.join(10.0)
        executor.shutdown()
        client.destroy_node()
        node.destroy_node()
