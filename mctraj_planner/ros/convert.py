# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The only place where ROS messages meet the core's types.

Every function here builds or reads messages without a node, so the log
writer, the replay and the tests use them as they are. This module has the
time stamps, poses, goals, start states and requests; a plan's results, its
summary and its iterations as messages are :mod:`.result_msgs`'s. The quaternion order
changes here and nowhere else: the core is scalar-first (w, x, y, z), ROS
messages are x, y, z, w (:func:`quaternion_to_msg`, :func:`quaternion_from_msg`
and the batched :func:`_xyzw`/:func:`_wxyz`).

Bad input raises :class:`~mctraj_planner.errors.MctrajError` with
``INVALID_REQUEST`` and a message that names the field, e.g.
``goal.pose.position.x is nan``. The checks themselves are the core's
(:mod:`mctraj_planner.core.request_limits`, :mod:`mctraj_planner.core.ipopt_options`):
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
from mctraj_msgs.msg import PlanRequest as PlanRequestMsg
from mctraj_planner.core import ipopt_options
from mctraj_planner.core import request_limits
from mctraj_planner.core.types import JointStart
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import clip_text
from mctraj_planner.errors import invalid
import numpy as np
from sensor_msgs.msg import JointState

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
    position, orientation = request_limits.check_goal(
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
    start = request_limits.check_start(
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
        :func:`~mctraj_planner.core.request_limits.check_horizon` raise it.

    """
    position, orientation = goal_from_pose_stamped(
        request.goal, planning_frame, request.constrain_orientation)
    start = start_from_joint_state(request.start, joint_names)
    request_limits.check_horizon(request.duration, request.knots, request.timeout)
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
