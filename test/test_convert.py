# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Message conversion (mctraj_planner.ros.convert) with hand-built plans; no node.

The plans are built from joint-angle paths through the core's forward
kinematics, so every field of a PlanResult is consistent with the robot.
"""

import math

from mctraj_planner.core import kinematics
from mctraj_planner.core import quaternion
from mctraj_planner.core import urdf
from mctraj_planner.core.types import IterationInfo
from mctraj_planner.core.types import JointStart
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.core.types import PlanResult
from mctraj_planner.core.types import SolveStats
from mctraj_planner.core.types import Validation
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.ros import convert
from mctraj_planner.ros import markers
from mctraj_planner.ros import result_msgs
import numpy as np
import pytest


def fake_result(model, n_knots=7, duration=1.0, seed=0):
    """Return a PlanResult along a smooth joint path of ``model`` (no solve)."""
    rng = np.random.default_rng(seed)
    times = np.linspace(0.0, duration, n_knots)
    target = rng.uniform(-1.0, 1.0, model.nj)
    angles = model.start_positions + np.outer(times / duration, target - model.start_positions)
    poses = kinematics.forward_kinematics(model, angles)
    torques = rng.normal(size=(n_knots - 1, model.nu))
    stats = SolveStats(iterations=12, wall_time=0.5, time_build=0.1, time_callbacks=0.2,
                       time_ipopt=0.2, n_variables=100, n_constraints=90, nnz_jac=500,
                       nnz_hess=300, cost=1.25, max_violation=1e-9, ee_error=2e-5,
                       solver_status=0, solver_status_text=b'Solve_Succeeded',
                       options={'tol': 1e-8, 'max_iter': 500, 'hessian_approximation': 'exact'})
    return PlanResult(
        solve_id='s1', robot=model.name, success=True, code=ErrorCode.OK, message='ok',
        times=times, link_names=model.link_names, link_poses=poses,
        joint_names=model.joint_names, joint_positions=angles,
        joint_velocities=np.gradient(angles, times[1], axis=0),
        actuated_joint_names=model.actuated_names, torques=torques,
        joint_forces=np.zeros((n_knots - 2, model.nj, 5)),
        ee_positions=kinematics.end_effector_position(model, poses), stats=stats,
        validation=Validation(ok=True))


def pose_stamped(x=0.1, y=0.2, z=0.3, q_xyzw=(0.0, 0.0, 0.0, 1.0), frame=''):
    from geometry_msgs.msg import PoseStamped
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = q_xyzw
    return msg


def joint_state(names, positions, velocities=()):
    from sensor_msgs.msg import JointState
    return JointState(name=list(names), position=list(positions), velocity=list(velocities))


def test_quaternion_order_is_swapped_in_one_place():
    q = np.array([0.9, 0.1, -0.2, 0.3])
    msg = convert.quaternion_to_msg(q)
    assert (msg.x, msg.y, msg.z, msg.w) == (0.1, -0.2, 0.3, 0.9)
    np.testing.assert_array_equal(convert.quaternion_from_msg(msg), q)
    batch = np.arange(8.0).reshape(2, 4)
    np.testing.assert_array_equal(convert._wxyz(convert._xyzw(batch)), batch)
    pose = convert.pose_to_msg([1.0, 2.0, 3.0, *q])
    assert (pose.position.x, pose.position.z, pose.orientation.w) == (1.0, 3.0, 0.9)


def test_time_and_duration():
    d = convert.duration_from_seconds(1.25)
    assert (d.sec, d.nanosec) == (1, 250_000_000)
    assert convert.seconds_from_duration(d) == pytest.approx(1.25)
    t = convert.stamp_from_seconds(1700000000.5)
    assert (t.sec, t.nanosec) == (1700000000, 500_000_000)


def test_goal_accepts_planning_frame_and_empty():
    position, orientation = convert.goal_from_pose_stamped(pose_stamped(frame='world'), 'world')
    np.testing.assert_array_equal(position, [0.1, 0.2, 0.3])
    assert orientation is None
    _, orientation = convert.goal_from_pose_stamped(
        pose_stamped(q_xyzw=(0.0, 0.0, 0.0, 2.0)), 'world', constrain_orientation=True)
    np.testing.assert_allclose(orientation, [1.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize('kwargs, needle', [
    ({'frame': 'base_link'}, "'base_link'"),
    ({'x': math.nan}, 'goal.pose.position.x is nan'),
    ({'z': math.inf}, 'goal.pose.position.z is inf'),
    ({'q_xyzw': (0.0, math.nan, 0.0, 1.0)}, 'goal.pose.orientation.y is nan'),
    ({'q_xyzw': (0.0, 0.0, 0.0, 0.0)}, 'zero quaternion'),
])
def test_goal_rejects_bad_input(kwargs, needle):
    with pytest.raises(MctrajError) as info:
        convert.goal_from_pose_stamped(pose_stamped(**kwargs), 'world')
    assert info.value.code == ErrorCode.INVALID_REQUEST
    assert needle in info.value.message


def test_start_from_joint_state():
    assert convert.start_from_joint_state(joint_state([], [])) is None
    start = convert.start_from_joint_state(joint_state(['b', 'a'], [2.0, 1.0], [0.5, 0.0]),
                                           ['a', 'b'])
    assert start.names == ('b', 'a')
    np.testing.assert_array_equal(start.positions, [2.0, 1.0])
    np.testing.assert_array_equal(start.velocities, [0.5, 0.0])
    picked = convert.start_from_joint_state(
        joint_state(['x', 'b', 'a'], [9.0, 2.0, 1.0]), ['a', 'b'], select=True)
    assert picked.names == ('a', 'b') and picked.velocities is None
    np.testing.assert_array_equal(picked.positions, [1.0, 2.0])


@pytest.mark.parametrize('names, positions, velocities, select, needle', [
    (['a', 'b'], [1.0], [], False, 'names 2 joints but has 1 positions'),
    (['a'], [1.0], [1.0, 2.0], False, 'has 2 velocities'),
    (['a', 'a'], [1.0, 2.0], [], False, 'repeats'),
    (['a', 'zz'], [1.0, 2.0], [], False, 'unknown joint(s) zz'),
    (['a'], [math.nan], [], False, "position of joint 'a' is not finite"),
    (['a'], [1.0], [math.inf], False, "velocity of joint 'a' is not finite"),
    (['a'], [1.0], [], True, 'does not name joint(s) b'),
    ([], [1.0], [], False, 'no joint names'),
    ([], [], [1.0], False, '0 positions and 1 velocities but no joint names'),
])
def test_start_rejects_bad_input(names, positions, velocities, select, needle):
    with pytest.raises(MctrajError) as info:
        convert.start_from_joint_state(joint_state(names, positions, velocities), ['a', 'b'],
                                       select=select)
    assert info.value.code == ErrorCode.INVALID_REQUEST
    assert needle in info.value.message


def test_request_round_trip():
    request = PlanRequest(
        robot='arm', goal_position=np.array([0.3, 0.2, 0.5]),
        goal_orientation=np.array([0.0, 1.0, 0.0, 0.0]),
        start=JointStart(names=('joint1', 'joint2'), positions=np.array([0.1, 0.2]),
                         velocities=np.array([0.0, 0.3])),
        duration=1.5, knots=31, timeout=4.0, hessian='lbfgs', initial_guess='interpolation',
        gravity=0.0, options={'max_iter': 100, 'tol': 1e-7, 'mu_strategy': 'adaptive'},
        solve_id='abc')
    msg = convert.request_to_msg(request, 'service', frame_id='world')
    assert msg.source == 'service' and msg.goal.header.frame_id == 'world'
    assert msg.goal.pose.orientation.x == 1.0 and msg.goal.pose.orientation.w == 0.0
    assert msg.constrain_orientation and msg.override_gravity and msg.knots == 31
    back = convert.msg_to_request(msg)
    for field in ('robot', 'duration', 'knots', 'timeout', 'hessian', 'initial_guess',
                  'gravity', 'options', 'solve_id'):
        assert getattr(back, field) == getattr(request, field), field
    np.testing.assert_array_equal(back.goal_position, request.goal_position)
    np.testing.assert_array_equal(back.goal_orientation, request.goal_orientation)
    assert back.start.names == request.start.names
    np.testing.assert_array_equal(back.start.velocities, request.start.velocities)

    plain = convert.msg_to_request(convert.request_to_msg(
        PlanRequest(robot='acrobot', goal_position=np.zeros(3)), 'topic'))
    assert plain.goal_orientation is None and plain.start is None and plain.gravity is None
    with pytest.raises(ValueError):
        convert.request_to_msg(request, 'carrier-pigeon')


def test_service_request_to_plan_request(acrobot):
    from mctraj_msgs.srv import PlanTrajectory
    req = PlanTrajectory.Request(robot='acrobot', goal=pose_stamped(0.0, 0.0, 1.0),
                                 knots=21, duration=2.0, timeout=3.0)
    request = convert.plan_request_from_service(req, 'world', solve_id='x',
                                                joint_names=acrobot.joint_names,
                                                hessian='exact')
    assert (request.robot, request.knots, request.timeout, request.solve_id) == \
        ('acrobot', 21, 3.0, 'x')
    assert request.start is None and request.goal_orientation is None
    req.start = joint_state(['joint9'], [0.0])
    with pytest.raises(MctrajError, match='joint9'):
        convert.plan_request_from_service(req, 'world', joint_names=acrobot.joint_names)


def test_joint_trajectory(acrobot):
    result = fake_result(acrobot)
    result.joint_accelerations = np.arange(result.joint_positions.size, dtype=float).reshape(
        result.joint_positions.shape)
    msg = result_msgs.result_to_joint_trajectory(result)
    assert msg.joint_names == ['joint1', 'joint2']
    assert len(msg.points) == len(result.times)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0), 'zero stamp: start now'
    times = [convert.seconds_from_duration(p.time_from_start) for p in msg.points]
    assert times[0] == 0.0 and np.all(np.diff(times) > 0.0) and times[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(msg.points[3].positions, result.joint_positions[3])
    np.testing.assert_allclose(msg.points[3].velocities, result.joint_velocities[3])
    np.testing.assert_array_equal([p.accelerations for p in msg.points],
                                  result.joint_accelerations)
    assert all(len(p.effort) == 0 for p in msg.points), 'no effort unless asked for'
    stamp = convert.stamp_from_seconds(12.5)
    msg = result_msgs.result_to_joint_trajectory(result, stamp=stamp, effort=True)
    assert msg.header.stamp == stamp
    # joint1 is passive (effort 0); joint2 carries the torque held on [t_k, t_k+1].
    efforts = np.array([point.effort for point in msg.points])
    np.testing.assert_array_equal(efforts[:, 0], 0.0)
    np.testing.assert_allclose(efforts[:-1, 1], result.torques[:, 0])
    assert efforts[-1, 1] == result.torques[-1, 0]


def test_link_trajectory_is_knot_major_link_frames(arm):
    import pinocchio
    result = fake_result(arm)
    msg = result_msgs.result_to_link_trajectory(result, 'world', model=arm)
    n_links = len(arm.link_names)
    assert msg.header.frame_id == 'world' and msg.link_names == list(arm.link_names)
    assert len(msg.poses) == len(result.times) * n_links
    data = arm.pin_model.createData()
    for k in (0, 4):
        pinocchio.forwardKinematics(arm.pin_model, data,
                                    urdf.to_pinocchio_q(arm, result.joint_positions[k]))
        for i in range(n_links):
            pose = msg.poses[k * n_links + i]
            placement = data.oMi[i + 1]
            np.testing.assert_allclose(
                [pose.position.x, pose.position.y, pose.position.z], placement.translation,
                atol=1e-12)
            # The attitude against pinocchio's link rotation (sign-free, not the input).
            q = convert.quaternion_from_msg(pose.orientation)
            assert abs(np.linalg.norm(q) - 1.0) <= 1e-12
            np.testing.assert_allclose(quaternion.rotmat(q), placement.rotation, atol=1e-12)
    body = result_msgs.result_to_link_trajectory(result, 'world')
    assert body.poses[5].position.x == result.link_poses[0, 5, 0]


def test_markers(arm):
    from visualization_msgs.msg import Marker
    result = fake_result(arm, n_knots=21)
    msg = markers.result_to_markers(result, arm, 'world', max_knots=5)
    assert msg.markers[0].action == Marker.DELETEALL
    assert all(m.header.frame_id == 'world' for m in msg.markers)
    links = [m for m in msg.markers if m.ns == 'arm/links']
    assert [m.id for m in links] == [0, 5, 10, 15, 20]
    assert all(m.type == Marker.LINE_LIST and len(m.points) % 2 == 0 for m in links)
    path = [m for m in msg.markers if m.ns == 'arm/ee_path']
    assert len(path) == 1 and path[0].type == Marker.LINE_STRIP
    assert len(path[0].points) == 21
    assert path[0].points[-1].z == pytest.approx(result.ee_positions[-1, 2])
    # The chain ends in the end-effector point.
    assert links[-1].points[-1].x == pytest.approx(result.ee_positions[20, 0])
    # R/joints: one SPHERE_LIST per drawn knot at the link frames' origins (pinocchio's).
    import pinocchio
    joints = [m for m in msg.markers if m.ns == 'arm/joints']
    assert [m.id for m in joints] == [0, 5, 10, 15, 20]
    assert all(m.type == Marker.SPHERE_LIST for m in joints)
    data = arm.pin_model.createData()
    for marker in joints:
        pinocchio.forwardKinematics(arm.pin_model, data, urdf.to_pinocchio_q(
            arm, result.joint_positions[marker.id]))
        want = [data.oMi[i + 1].translation for i in range(len(arm.link_names))]
        np.testing.assert_allclose([[p.x, p.y, p.z] for p in marker.points], want, atol=1e-12)
    # Colours: blue at the first drawn knot to orange at the last, the same for a knot's
    # links and joints, red rising and blue falling in between.
    colours = [(m.color.r, m.color.g, m.color.b) for m in links]
    assert colours == [(m.color.r, m.color.g, m.color.b) for m in joints]
    first, last = colours[0], colours[-1]
    assert first[2] > first[1] > first[0], f'first knot not blue: {first}'
    assert last[0] > last[1] > last[2], f'last knot not orange: {last}'
    reds, blues = [c[0] for c in colours], [c[2] for c in colours]
    assert reds == sorted(reds) and blues == sorted(blues, reverse=True), colours


def test_summary_of_result_and_error(acrobot):
    msg = result_msgs.summary_msg(fake_result(acrobot))
    assert (msg.solve_id, msg.robot, msg.success, msg.error_code) == ('s1', 'acrobot', True, 0)
    assert msg.solver_status_text == 'Solve_Succeeded' and msg.iterations == 12
    assert (msg.n_variables, msg.nnz_jacobian, msg.nnz_hessian) == (100, 500, 300)
    assert dict(zip(msg.option_names, msg.option_values))['max_iter'] == '500'
    error = MctrajError(ErrorCode.UNKNOWN_ROBOT, "unknown robot 'r2d2'")
    msg = result_msgs.summary_msg(error, solve_id='s2', robot='r2d2')
    assert (msg.solve_id, msg.success, msg.error_code) == ('s2', False, 2)
    assert msg.message == "unknown robot 'r2d2'"


def test_iteration_msg():
    info = IterationInfo(iteration=3, objective=1.5, inf_pr=1e-3, inf_du=1e-2, mu=0.1,
                         d_norm=0.5, regularization_size=0.0, alpha_du=1.0, alpha_pr=0.5,
                         ls_trials=np.int64(2), elapsed=0.25)
    msg = result_msgs.iteration_msg(info, 's1', 'arm')
    assert (msg.solve_id, msg.robot, msg.iteration, msg.ls_trials) == ('s1', 'arm', 3, 2)
    assert msg.inf_pr == 1e-3 and msg.elapsed == 0.25
