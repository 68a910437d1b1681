# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The only place where ROS messages meet the core's types.

Every function here builds or reads messages without a node, so the log
writer, the replay and the tests use them as they are. The quaternion order
changes here and nowhere else: the core is scalar-first (w, x, y, z), ROS
messages are x, y, z, w (:func:`quaternion_to_msg`, :func:`quaternion_from_msg`
and the batched :func:`_xyzw`/:func:`_wxyz`).

Bad input raises :class:`~mctraj_planner.errors.MctrajError` with
``INVALID_REQUEST`` and a message that names the field, e.g.
``goal.pose.position.x is nan``. The checks themselves are the core's
(:mod:`mctraj_planner.core.types`, :mod:`mctraj_planner.core.ipopt_options`):
this module translates the message fields and lets their errors through.
"""

import math
import time

from builtin_interfaces.msg import Duration
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from geometry_msgs.msg import Pose
from geometry_msgs.msg import PoseStamped
from geometry_msgs.msg import Quaternion
from mctraj_msgs.msg import LinkTrajectory
from mctraj_msgs.msg import PlanRequest as PlanRequestMsg
from mctraj_msgs.msg import SolverIteration
from mctraj_msgs.msg import SolveSummary
from mctraj_planner.core import ipopt_options
from mctraj_planner.core import joint_limits
from mctraj_planner.core import kinematics
from mctraj_planner.core import types as core_types
from mctraj_planner.core.types import JointStart
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import clip_text
from mctraj_planner.errors import invalid
from mctraj_planner.errors import MctrajError
import numpy as np
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import JointTrajectoryPoint

SOURCES = ('topic', 'service', 'action', 'cli')


# --------------------------------------------------------------------------- time


def stamp_from_seconds(seconds=None):
    """
    Return a ``builtin_interfaces/Time`` for wall-clock seconds.

    Parameters
    ----------
    seconds : float, optional
        Seconds since the epoch; now if None.

    Returns
    -------
    builtin_interfaces.msg.Time

    """
    seconds = time.time() if seconds is None else float(seconds)
    sec = math.floor(seconds)
    return Time(sec=int(sec), nanosec=min(int(round((seconds - sec) * 1e9)), 999_999_999))


def duration_from_seconds(seconds):
    """
    Return a ``builtin_interfaces/Duration`` for a non-negative span.

    Parameters
    ----------
    seconds : float
        Length of the span, >= 0.

    Returns
    -------
    builtin_interfaces.msg.Duration

    """
    nanoseconds = int(round(float(seconds) * 1e9))
    return Duration(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def seconds_from_duration(duration):
    """
    Return the seconds of a ``builtin_interfaces/Duration`` or ``Time``.

    Parameters
    ----------
    duration : builtin_interfaces.msg.Duration or builtin_interfaces.msg.Time
        The span or stamp to read.

    Returns
    -------
    float

    """
    return duration.sec + duration.nanosec * 1e-9


# --------------------------------------------------------------------------- quaternions


def quaternion_to_msg(q_wxyz):
    """
    Return the ROS quaternion (x, y, z, w) of a scalar-first quaternion.

    Parameters
    ----------
    q_wxyz : array_like, shape (4,)
        Scalar-first quaternion (w, x, y, z) of the core.

    Returns
    -------
    geometry_msgs.msg.Quaternion

    """
    w, x, y, z = (float(v) for v in q_wxyz)
    return Quaternion(x=x, y=y, z=z, w=w)


def quaternion_from_msg(msg):
    """
    Return the scalar-first array (w, x, y, z) of a ROS quaternion.

    Parameters
    ----------
    msg : geometry_msgs.msg.Quaternion
        Quaternion in ROS order (x, y, z, w).

    Returns
    -------
    ndarray, shape (4,)

    """
    return np.array([msg.w, msg.x, msg.y, msg.z], dtype=float)


def _xyzw(q_wxyz):
    """Batched w,x,y,z -> x,y,z,w; (..., 4)."""
    return np.asarray(q_wxyz, dtype=float)[..., [1, 2, 3, 0]]


def _wxyz(q_xyzw):
    """Batched x,y,z,w -> w,x,y,z; (..., 4)."""
    return np.asarray(q_xyzw, dtype=float)[..., [3, 0, 1, 2]]


def pose_to_msg(x):
    """
    Return the ``geometry_msgs/Pose`` of a core pose ``[r; q]`` (q scalar first).

    Parameters
    ----------
    x : array_like, shape (7,)
        Position (m) then scalar-first unit quaternion.

    Returns
    -------
    geometry_msgs.msg.Pose

    """
    x = np.asarray(x, dtype=float)
    msg = Pose()
    msg.position = Point(x=float(x[0]), y=float(x[1]), z=float(x[2]))
    msg.orientation = quaternion_to_msg(x[3:7])
    return msg


# --------------------------------------------------------------------------- inputs


def check_frame(frame_id, planning_frame, field='goal.header.frame_id'):
    """
    Accept an empty frame or the planning frame; raise for any other.

    Parameters
    ----------
    frame_id : str
        The frame the input names.
    planning_frame : str
        The robot's planning frame.
    field : str
        Name of the field for the message.

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` naming both frames (there is no TF lookup).

    """
    if frame_id not in ('', planning_frame):
        raise invalid(f'{field} is {clip_text(frame_id)!r}, but goals must be given in the '
                      f'planning frame {planning_frame!r} (or with an empty frame_id); the '
                      'planner does no TF lookup', field=field, value=clip_text(frame_id))


def goal_from_pose_stamped(pose_stamped, planning_frame, constrain_orientation=False,
                           field='goal'):
    """
    Check a goal pose and return its position and, if imposed, orientation.

    The orientation is always checked (finite, not the zero quaternion), even
    when it is not imposed, so a malformed message never passes silently.

    Parameters
    ----------
    pose_stamped : geometry_msgs.msg.PoseStamped
        End-effector goal; ``header.frame_id`` empty or the planning frame.
    planning_frame : str
        The robot's planning frame (its URDF root link).
    constrain_orientation : bool
        Return the orientation too (else None).
    field : str
        Name of the message field, for error messages.

    Returns
    -------
    position : ndarray, shape (3,)
    orientation : ndarray, shape (4,) or None
        Unit quaternion (w, x, y, z), or None if not imposed.

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` for another frame, a non-finite value or a zero
        quaternion.

    """
    check_frame(pose_stamped.header.frame_id, planning_frame, f'{field}.header.frame_id')
    p = pose_stamped.pose.position
    position, orientation = core_types.check_goal(
        [p.x, p.y, p.z], quaternion_from_msg(pose_stamped.pose.orientation), f'{field}.pose')
    return position, (orientation if constrain_orientation else None)


def start_from_joint_state(msg, joint_names=None, select=False, field='start'):
    """
    Return the start state of a ``sensor_msgs/JointState``, or None if it is empty.

    Parameters
    ----------
    msg : sensor_msgs.msg.JointState
        Names, positions (rad) and optional velocities (rad/s).
    joint_names : sequence of str, optional
        The robot's joints. Without ``select`` every name of the message must
        be one of them (a subset is fine: the others keep their configured
        start); with ``select`` the message may name other joints too, but must
        name all of these, which are picked in this order.
    select : bool
        Pick ``joint_names`` out of a larger message (the ``joint_states`` topic).
    field : str
        Name of the message field, for error messages.

    Returns
    -------
    JointStart or None
        None when the message names no joint.

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` for mismatched sizes, repeated, unknown or missing
        names, or a non-finite value.

    """
    start = core_types.check_start(
        JointStart(names=tuple(msg.name), positions=np.array(msg.position, dtype=float),
                   velocities=np.array(msg.velocity, dtype=float)),
        None if select else joint_names, field)
    if start is None or not select or joint_names is None:
        return start
    missing = [name for name in joint_names if name not in start.names]
    if missing:
        raise invalid(f'{field} does not name joint(s) {", ".join(missing)}',
                      field=f'{field}.name', missing=missing)
    index = [start.names.index(name) for name in joint_names]
    return JointStart(names=tuple(joint_names), positions=start.positions[index],
                      velocities=None if start.velocities is None else start.velocities[index])


def joint_state_from_start(start, stamp=None):
    """
    Return the ``sensor_msgs/JointState`` of a start state (empty for None).

    Parameters
    ----------
    start : JointStart or None
        The start state; None gives a message without joints.
    stamp : builtin_interfaces.msg.Time, optional
        Header stamp; left zero if None.

    Returns
    -------
    sensor_msgs.msg.JointState

    """
    msg = JointState()
    if stamp is not None:
        msg.header.stamp = stamp
    if start is not None:
        msg.name = list(start.names)
        msg.position = np.asarray(start.positions, dtype=float).tolist()
        if start.velocities is not None:
            msg.velocity = np.asarray(start.velocities, dtype=float).tolist()
    return msg


def plan_request_from_service(request, planning_frame, solve_id='', joint_names=None,
                              **fields):
    """
    Return the core's PlanRequest for a ``PlanTrajectory`` request.

    Parameters
    ----------
    request : mctraj_msgs.srv.PlanTrajectory.Request
        The service request.
    planning_frame : str
        The robot's planning frame.
    solve_id : str
        Identifier given to the solve.
    joint_names : sequence of str, optional
        The robot's joints, to check the start state's names.
    **fields
        Further :class:`PlanRequest` fields (``hessian``, ``options``, ...).

    Returns
    -------
    PlanRequest

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` as :func:`goal_from_pose_stamped`,
        :func:`start_from_joint_state` and the core's
        :func:`~mctraj_planner.core.types.check_horizon` raise it.

    """
    position, orientation = goal_from_pose_stamped(
        request.goal, planning_frame, request.constrain_orientation)
    start = start_from_joint_state(request.start, joint_names)
    core_types.check_horizon(request.duration, request.knots, request.timeout)
    return PlanRequest(robot=request.robot, goal_position=position,
                       goal_orientation=orientation, start=start,
                       duration=float(request.duration), knots=int(request.knots),
                       timeout=float(request.timeout), terminal=str(request.terminal),
                       max_velocity_scaling=float(request.max_velocity_scaling),
                       solve_id=solve_id, **fields)


def request_to_msg(request, source, stamp=None, frame_id=''):
    """
    Return the logged form (``mctraj_msgs/PlanRequest``) of a core request.

    ``warm_start`` is not logged: a replay starts from the initial guess.

    Parameters
    ----------
    request : PlanRequest
        The core request.
    source : str
        ``'topic'``, ``'service'``, ``'action'`` or ``'cli'``.
    stamp : builtin_interfaces.msg.Time, optional
        When it was received; now if None.
    frame_id : str
        Goal frame (the planning frame, or empty).

    Returns
    -------
    mctraj_msgs.msg.PlanRequest

    """
    if source not in SOURCES:
        raise ValueError(f'source must be one of {SOURCES}, got {source!r}')
    msg = PlanRequestMsg()
    msg.header.stamp = stamp_from_seconds() if stamp is None else stamp
    msg.solve_id = request.solve_id
    msg.source = source
    msg.robot = request.robot
    msg.goal = PoseStamped()
    msg.goal.header.stamp = msg.header.stamp
    msg.goal.header.frame_id = frame_id
    position = np.asarray(request.goal_position, dtype=float)
    msg.goal.pose.position = Point(x=float(position[0]), y=float(position[1]),
                                   z=float(position[2]))
    msg.constrain_orientation = request.goal_orientation is not None
    if request.goal_orientation is not None:
        msg.goal.pose.orientation = quaternion_to_msg(request.goal_orientation)
    msg.start = joint_state_from_start(request.start)
    msg.duration = float(request.duration)
    msg.knots = int(request.knots)
    msg.timeout = float(request.timeout)
    msg.terminal = str(request.terminal)
    msg.max_velocity_scaling = float(request.max_velocity_scaling)
    msg.hessian = request.hessian
    msg.initial_guess = request.initial_guess
    msg.override_gravity = request.gravity is not None
    msg.gravity = 0.0 if request.gravity is None else float(request.gravity)
    msg.option_names = [str(name) for name in request.options]
    msg.option_values = [str(value) for value in request.options.values()]
    return msg


def msg_to_request(msg):
    """
    Return the core request of a logged ``mctraj_msgs/PlanRequest``.

    The inverse of :func:`request_to_msg` (option values are parsed back with
    :func:`~mctraj_planner.core.ipopt_options.parse_value`). The goal is not
    validated again.

    Parameters
    ----------
    msg : mctraj_msgs.msg.PlanRequest
        A logged request.

    Returns
    -------
    PlanRequest

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` if the option lists differ in length or the start
        state is malformed.

    """
    if len(msg.option_names) != len(msg.option_values):
        raise invalid(f'option_names has {len(msg.option_names)} entries but option_values '
                      f'{len(msg.option_values)}', field='option_values')
    p = msg.goal.pose.position
    orientation = None
    if msg.constrain_orientation:
        orientation = quaternion_from_msg(msg.goal.pose.orientation)
    return PlanRequest(
        robot=msg.robot, goal_position=np.array([p.x, p.y, p.z], dtype=float),
        goal_orientation=orientation, start=start_from_joint_state(msg.start),
        duration=float(msg.duration), knots=int(msg.knots), timeout=float(msg.timeout),
        terminal=msg.terminal, max_velocity_scaling=float(msg.max_velocity_scaling),
        hessian=msg.hessian or 'exact', initial_guess=msg.initial_guess or 'auto',
        gravity=float(msg.gravity) if msg.override_gravity else None,
        options={name: ipopt_options.parse_value(value)
                 for name, value in zip(msg.option_names, msg.option_values)},
        solve_id=msg.solve_id)


# --------------------------------------------------------------------------- outputs


def result_efforts(result):
    """
    Return the effort of every joint at every knot; (N, nj).

    Knot k carries the torque held on ``[t_k, t_{k+1}]``; the last knot repeats
    the last interval's torque. Unactuated joints have effort 0.

    Parameters
    ----------
    result : PlanResult
        A finished plan.

    Returns
    -------
    ndarray, shape (N, nj)

    """
    n_knots = len(result.times)
    efforts = np.zeros((n_knots, len(result.joint_names)))
    torques = np.asarray(result.torques, dtype=float).reshape(
        -1, len(result.actuated_joint_names))
    if len(torques):
        held = np.concatenate([torques, torques[-1:]], axis=0)[:n_knots]
        columns = [result.joint_names.index(name) for name in result.actuated_joint_names]
        efforts[:len(held), columns] = held
    return efforts


def result_to_joint_trajectory(result, stamp=None, frame_id='', effort=False):
    """
    Return the ``trajectory_msgs/JointTrajectory`` of a plan.

    One point per knot with ``time_from_start`` (strictly increasing from 0),
    positions (rad, tracked through their winding from the start), velocities
    (rad/s) and accelerations (rad/s^2) of the discrete trajectory
    (:func:`mctraj_planner.core.joint_limits.knot_derivatives`: central
    differences of the knot angles, the start velocity at the first knot, and
    exactly 0 at a goal reached at rest), joints in URDF names and model order.
    ``effort`` adds the planned torques (N m; see :func:`result_efforts`): a
    ``joint_trajectory_controller`` that does not command effort rejects a
    trajectory with efforts, so they are left out unless asked for.

    Parameters
    ----------
    result : PlanResult
        A finished plan.
    stamp : builtin_interfaces.msg.Time, optional
        Time zero of the trajectory; None leaves it zero ("start now", the
        controller's convention).
    frame_id : str
        Header frame (empty: joint trajectories need none).
    effort : bool
        Fill ``effort`` with the planned torques.

    Returns
    -------
    trajectory_msgs.msg.JointTrajectory

    """
    msg = JointTrajectory()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.joint_names = list(result.joint_names)
    if not len(result.times):
        return msg
    positions = np.asarray(result.joint_positions, dtype=float)
    velocities = np.asarray(result.joint_velocities, dtype=float)
    if result.joint_accelerations is not None:
        accelerations = np.asarray(result.joint_accelerations, dtype=float)
    elif len(result.times) > 1:   # a result from before accelerations were kept
        accelerations = joint_limits.knot_derivatives(
            positions, float(result.times[1] - result.times[0]), velocities[0],
            result.terminal)[1]
    else:
        accelerations = np.zeros_like(positions)
    efforts = result_efforts(result) if effort else None
    points = []
    for k, t in enumerate(np.asarray(result.times, dtype=float)):
        point = JointTrajectoryPoint()
        point.positions = positions[k].tolist()
        point.velocities = velocities[k].tolist()
        point.accelerations = accelerations[k].tolist()
        if effort:
            point.effort = efforts[k].tolist()
        point.time_from_start = duration_from_seconds(t)
        points.append(point)
    msg.points = points
    return msg


def result_to_link_trajectory(result, frame_id, stamp=None, model=None):
    """
    Return the ``mctraj_msgs/LinkTrajectory`` of a plan (knot-major poses).

    Parameters
    ----------
    result : PlanResult
        A finished plan.
    frame_id : str
        The planning frame.
    stamp : builtin_interfaces.msg.Time, optional
        Time zero of the trajectory; now if None.
    model : MechanismModel, optional
        With it the poses are those of the URDF link frames (as
        LinkTrajectory.msg specifies), else of the centre-of-mass body frames.

    Returns
    -------
    mctraj_msgs.msg.LinkTrajectory

    """
    msg = LinkTrajectory()
    msg.header.stamp = stamp_from_seconds() if stamp is None else stamp
    msg.header.frame_id = frame_id
    msg.link_names = list(result.link_names)
    msg.time_from_start = [duration_from_seconds(t) for t in np.asarray(result.times)]
    poses = np.asarray(result.link_poses, dtype=float)
    if model is not None:
        poses = kinematics.link_frame_poses(model, poses)
    msg.poses = [pose_to_msg(x) for x in poses.reshape(-1, 7)]
    return msg


def _finite_or_nan(value):
    value = float(value)
    return value if math.isfinite(value) else float('nan')


def summary_msg(outcome, solve_id='', robot='', stamp=None):
    """
    Return the ``mctraj_msgs/SolveSummary`` of a result or of an error.

    Parameters
    ----------
    outcome : PlanResult or MctrajError
        A finished solve, or the error that stopped a request (before or
        instead of a solve).
    solve_id, robot : str
        Used for an error (a result carries its own).
    stamp : builtin_interfaces.msg.Time, optional
        When the solve finished; now if None.

    Returns
    -------
    mctraj_msgs.msg.SolveSummary

    """
    msg = SolveSummary()
    msg.header.stamp = stamp_from_seconds() if stamp is None else stamp
    if isinstance(outcome, MctrajError):
        msg.solve_id = solve_id
        msg.robot = robot
        msg.error_code = int(outcome.code)
        msg.success = False
        msg.message = outcome.message
        msg.cost = msg.max_violation = msg.ee_error = msg.fidelity = float('nan')
        return msg
    stats = outcome.stats
    msg.solve_id = outcome.solve_id or solve_id
    msg.robot = outcome.robot or robot
    msg.solver_status = int(stats.solver_status)
    status_text = stats.solver_status_text
    if isinstance(status_text, bytes):
        status_text = status_text.decode(errors='replace')
    msg.solver_status_text = str(status_text)
    msg.error_code = int(outcome.code)
    msg.success = bool(outcome.success)
    msg.message = str(outcome.message)
    msg.iterations = max(0, int(stats.iterations))
    msg.wall_time = float(stats.wall_time)
    msg.time_callbacks = float(stats.time_callbacks)
    msg.time_ipopt = float(stats.time_ipopt)
    msg.cost = _finite_or_nan(stats.cost)
    msg.max_violation = _finite_or_nan(stats.max_violation)
    msg.ee_error = _finite_or_nan(stats.ee_error)
    msg.terminal = str(getattr(outcome, 'terminal', ''))
    msg.fidelity = _finite_or_nan(stats.fidelity)
    msg.n_variables = int(stats.n_variables)
    msg.n_constraints = int(stats.n_constraints)
    msg.nnz_jacobian = int(stats.nnz_jac)
    msg.nnz_hessian = int(stats.nnz_hess)
    msg.option_names = [str(name) for name in stats.options]
    msg.option_values = [str(value) for value in stats.options.values()]
    return msg


def iteration_msg(info, solve_id, robot, stamp=None):
    """
    Return the ``mctraj_msgs/SolverIteration`` of one Ipopt iteration.

    Parameters
    ----------
    info : IterationInfo
        The iteration as the core reports it.
    solve_id, robot : str
        The solve and robot it belongs to.
    stamp : builtin_interfaces.msg.Time, optional
        When it was reported; now if None.

    Returns
    -------
    mctraj_msgs.msg.SolverIteration

    """
    msg = SolverIteration()
    msg.header.stamp = stamp_from_seconds() if stamp is None else stamp
    msg.solve_id = solve_id
    msg.robot = robot
    msg.iteration = max(0, int(info.iteration))
    msg.objective = float(info.objective)
    msg.inf_pr = float(info.inf_pr)
    msg.inf_du = float(info.inf_du)
    msg.mu = float(info.mu)
    msg.d_norm = float(info.d_norm)
    msg.regularization_size = float(info.regularization_size)
    msg.alpha_du = float(info.alpha_du)
    msg.alpha_pr = float(info.alpha_pr)
    msg.restoration = bool(info.restoration)
    msg.ls_trials = max(0, int(info.ls_trials))
    msg.elapsed = float(info.elapsed)
    return msg
