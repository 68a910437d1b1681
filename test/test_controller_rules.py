# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Plans a ros2_control ``joint_trajectory_controller`` accepts and a robot can follow (issue 17).

:func:`controller_rejects` re-implements the checks of
``JointTrajectoryController::validate_trajectory_msg`` (with its helper
``validate_trajectory_point_field``) in ros-controls/ros2_controllers, branch
``jazzy``, file ``joint_trajectory_controller/src/joint_trajectory_controller.cpp``,
with the controller's default parameters (``allow_partial_joints_goal``,
``allow_nonzero_velocity_at_trajectory_end`` and
``allow_integration_in_goal_trajectories`` false) and a position command
interface (no effort). It returns the reason the controller would log, or None.
:func:`limit_violations` adds the URDF checks the controller leaves to the
hardware: every point within the position limits and the velocity limits,
and the planned torques within the effort limits, beyond the solver's
tolerance (``validation.LIMIT_TOL``).

Plans (full solves, marked ``slow``; default settings, goals reached at rest):
both shipped robots to their default goals (the solves are shared with
test_fidelity through the session fixture ``default_plan``),
``test/data/chain5.urdf``, and real arms of ``example-robot-data`` planned as a
user's URDF (:mod:`mctraj_planner.core.suite`) to goals from forward kinematics
of seeded random in-limit configurations. CI plans one goal on each of five
arms (:data:`CI_ARMS`: UR5, the 7-DOF xArm whose joints range over +-2 pi and
[-0.19, 3.93], Panda, SO-101, UR10); ``pytest test/test_controller_rules.py
--all-arms -s`` plans :data:`FULL_GOALS` goals on every suite arm (z1 and UR3
too) and prints each plan's figures. The iteration counts and times of the
suite are ``mctraj bench --suite robots``.
"""

import math
import pathlib

from mctraj_planner.core import mechanism
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.core import suite
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.core.validation import LIMIT_TOL
from mctraj_planner.ros import result_msgs
import numpy as np
from planner_doubles import SOLVE_TIMEOUT
import pytest

DATA = pathlib.Path(__file__).parent / 'data'
FLOAT_EPSILON = float(np.finfo(np.float32).eps)   # std::numeric_limits<float>::epsilon()
GOAL_SEED = 17
# No wall-clock bound on a solve: the machine's speed must not decide a test.
# The real arms CI plans (one goal each); ``--all-arms`` plans every suite arm, FULL_GOALS each.
CI_ARMS = ('ur5', 'xarm7', 'panda', 'so101', 'ur10')
FULL_GOALS = 3


def _seconds(duration):
    return duration.sec + 1e-9 * duration.nanosec


def controller_rejects(msg, controller_joints, now=None, effort_interface=False):
    """
    Return why ``validate_trajectory_msg`` (jazzy) rejects ``msg``, or None if it accepts it.

    Parameters
    ----------
    msg : trajectory_msgs.msg.JointTrajectory
        The trajectory.
    controller_joints : sequence of str
        The controller's ``joints`` parameter.
    now : float, optional
        The controller's clock (s), for a trajectory with a non-zero stamp.
    effort_interface : bool
        Whether the controller commands effort.

    """
    names = list(msg.joint_names)
    if len(names) != len(controller_joints):       # allow_partial_joints_goal false
        return "Joints on incoming trajectory don't match the controller joints."
    if not names:
        return 'Empty joint names on incoming trajectory.'
    if not msg.points:
        return 'Empty trajectory received.'
    for name in names:
        if name not in controller_joints:
            return f"Incoming joint {name} doesn't match the controller's joints."
    last = msg.points[-1]                           # allow_nonzero_velocity_at_trajectory_end
    for i, velocity in enumerate(last.velocities):
        if math.fabs(velocity) > FLOAT_EPSILON:
            return f'Velocity of last trajectory point of joint {names[i]} is not zero: ' \
                   f'{velocity:.15f}'
    start = _seconds(msg.header.stamp)
    if start != 0.0 and now is not None and start + _seconds(last.time_from_start) < now:
        return 'Received trajectory with non-zero start time that ends in the past'
    previous = 0.0
    for i, point in enumerate(msg.points):
        t = _seconds(point.time_from_start)
        if i > 0 and t <= previous:
            return f'Time between points {i - 1} and {i} is not strictly increasing'
        previous = t
        for field, allow_empty in (('positions', False), ('velocities', True),
                                   ('accelerations', True)):
            values = getattr(point, field)
            if not (allow_empty and len(values) == 0) and len(values) != len(names):
                return (f'Mismatch between joint_names size ({len(names)}) and {field} '
                        f'({len(values)}) at point #{i}.')
        if not effort_interface and len(point.effort):
            return ('Trajectories with effort fields are only supported for controllers '
                    "using the 'effort' command interface.")
    return None


def limit_violations(msg, model, result):
    """Return lines for every URDF position, velocity or effort limit the plan leaves."""
    out = []
    index = [list(msg.joint_names).index(name) for name in model.joint_names]
    positions = np.array([p.positions for p in msg.points])[:, index]
    velocities = np.array([p.velocities for p in msg.points])[:, index]
    for j, name in enumerate(model.joint_names):
        low, high = model.lower[j], model.upper[j]
        if np.any(positions[:, j] < low - LIMIT_TOL) or np.any(positions[:, j] > high + LIMIT_TOL):
            out.append(f'{name} position {positions[:, j].min():.4f}..{positions[:, j].max():.4f}'
                       f' outside [{low:.4f}, {high:.4f}]')
        if np.any(np.abs(velocities[:, j]) > model.velocity_limit[j] + LIMIT_TOL):
            out.append(f'{name} velocity {np.abs(velocities[:, j]).max():.4f} above '
                       f'{model.velocity_limit[j]:.4f}')
    torques = np.abs(np.asarray(result.torques))
    limit = np.asarray(model.effort_limit)
    if torques.size and np.any(torques > limit * (1.0 + LIMIT_TOL)):
        out.append(f'torques {torques.max(axis=0)} above the effort limits {limit}')
    return out


def test_the_rules_reject_what_the_controller_rejects(acrobot):
    """The re-implemented checks fail on each defect the issue names (they can fail)."""
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    def point(t, v=0.0, effort=False):
        p = JointTrajectoryPoint(positions=[0.0, 0.0], velocities=[v, v],
                                 accelerations=[0.0, 0.0],
                                 time_from_start=Duration(sec=int(t), nanosec=int(t % 1 * 1e9)))
        if effort:
            p.effort = [0.0, 1.0]
        return p

    joints = list(acrobot.joint_names)
    good = JointTrajectory(joint_names=joints, points=[point(0.0), point(0.5)])
    assert controller_rejects(good, joints) is None
    cases = {
        'effort': JointTrajectory(joint_names=joints,
                                  points=[point(0.0), point(0.5, effort=True)]),
        'not zero': JointTrajectory(joint_names=joints, points=[point(0.0), point(0.5, 1e-6)]),
        'strictly increasing': JointTrajectory(joint_names=joints,
                                               points=[point(0.0), point(0.0)]),
        "don't match": JointTrajectory(joint_names=joints[:1], points=[point(0.0)]),
        'Empty trajectory': JointTrajectory(joint_names=joints, points=[]),
    }
    for expected, msg in cases.items():
        reason = controller_rejects(msg, joints)
        assert reason is not None and expected in reason, f'{expected!r}: got {reason!r}'
    short = point(0.5)
    short.accelerations = [0.0]
    assert 'accelerations (1)' in controller_rejects(
        JointTrajectory(joint_names=joints, points=[point(0.0), short]), joints)


@pytest.fixture(scope='module')
def planner():
    return Planner()


def pytest_generate_tests(metafunc):
    """Parametrise ``arm_goal``: the CI subset, or every suite arm's goals (``--all-arms``)."""
    if 'arm_goal' in metafunc.fixturenames:
        if metafunc.config.getoption('--all-arms'):
            cases = [(name, k) for name in suite.ARMS for k in range(FULL_GOALS)]
        else:
            cases = [(name, 0) for name in CI_ARMS]
        metafunc.parametrize('arm_goal', cases, ids=[f'{name}-{k}' for name, k in cases])


def _chain5():
    settings = robot_settings.default_settings(DATA / 'chain5.urdf')
    settings['ee_link'] = 'tool'
    return mechanism.MechanismModel.from_urdf(DATA / 'chain5.urdf', settings)


def check_plan(name, model, result):
    """Every check of this module on one plan: the controller's and the URDF limits."""
    s, v = result.stats, result.validation
    print(f'{name}: {result.code.name}, {s.iterations} iterations, {s.wall_time:.2f} s, '
          f'fidelity {s.fidelity:.4f}, final speed {v.final_speed:.2e} rad/s, excess '
          f'position {v.position_excess:.1e} velocity {v.velocity_excess:.1e} effort '
          f'{v.effort_excess:.1e}')
    assert result.success, f'{name}: {result.code.name}: {result.message}'
    assert result.terminal == 'rest' and v.final_speed * (result.times[1]) <= LIMIT_TOL
    msg = result_msgs.result_to_joint_trajectory(result)
    reason = controller_rejects(msg, list(model.joint_names))
    assert reason is None, f'{name}: the controller rejects the plan: {reason}'
    assert _seconds(msg.header.stamp) == 0.0, 'header.stamp zero: start now'
    assert all(len(p.accelerations) == model.nj for p in msg.points)
    assert np.all(np.array(msg.points[-1].velocities) == 0.0)
    assert limit_violations(msg, model, result) == []
    with_effort = result_msgs.result_to_joint_trajectory(result, effort=True)
    assert 'effort' in controller_rejects(with_effort, list(model.joint_names))
    assert controller_rejects(with_effort, list(model.joint_names), effort_interface=True) is None


@pytest.mark.slow
@pytest.mark.parametrize('robot', ['acrobot', 'arm'])
def test_default_plans_of_the_shipped_robots_pass(default_plan, robot):
    """The request a user sends without options (shared with test_fidelity: solved once)."""
    check_plan(robot, *default_plan(robot))


@pytest.mark.slow
def test_chain5_plan_passes(planner):
    model = _chain5()
    planner.add_robot(model)
    goal = suite.random_goals(model, 1, seed=GOAL_SEED)[0]
    check_plan('chain5', model, planner.plan(PlanRequest(
        robot=model.name, goal_position=goal, solve_id='chain5', timeout=SOLVE_TIMEOUT)))


@pytest.mark.slow
def test_real_arm_plans_pass(planner, arm_goal):
    """A real arm of example-robot-data as a user's URDF, to a seeded in-limit FK goal."""
    name, k = arm_goal
    model = suite.load_arm(name)
    planner.add_robot(model)
    goal = suite.random_goals(model, FULL_GOALS, seed=GOAL_SEED)[k]
    check_plan(f'{name} goal {k}', model, planner.plan(PlanRequest(
        robot=name, goal_position=goal, solve_id=f'{name}-{k}', timeout=SOLVE_TIMEOUT)))
