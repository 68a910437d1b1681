# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
A plan and its solve as ROS messages: the trajectories, the summary, the iterations.

:func:`result_to_joint_trajectory` and :func:`result_to_link_trajectory`
are a ``PlanResult`` as the node publishes it; :func:`summary_msg` is the
``mctraj_msgs/SolveSummary`` of a result or of an error, and
:func:`iteration_msg` one Ipopt iteration. The requests' side is
:mod:`.convert`'s, whose time and pose helpers these use.
"""

import math

from mctraj_msgs.msg import LinkTrajectory
from mctraj_msgs.msg import SolverIteration
from mctraj_msgs.msg import SolveSummary
from mctraj_planner.core import joint_limits
from mctraj_planner.core import kinematics
from mctraj_planner.errors import MctrajError
from mctraj_planner.ros.convert import duration_from_seconds
from mctraj_planner.ros.convert import pose_to_msg
from mctraj_planner.ros.convert import stamp_from_seconds
import numpy as np
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import JointTrajectoryPoint

# SolveSummary fields copied from SolveStats as floats, and those that read nan unless finite.
SUMMARY_FLOATS = ('wall_time', 'time_callbacks', 'time_ipopt')
SUMMARY_FINITE = ('cost', 'max_violation', 'ee_error', 'fidelity')
# SolverIteration fields copied from IterationInfo as floats.
ITERATION_FLOATS = ('objective', 'inf_pr', 'inf_du', 'mu', 'd_norm', 'regularization_size',
                    'alpha_du', 'alpha_pr', 'elapsed')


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
        for name in SUMMARY_FINITE:
            setattr(msg, name, float('nan'))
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
    for name in SUMMARY_FLOATS:
        setattr(msg, name, float(getattr(stats, name)))
    for name in SUMMARY_FINITE:
        setattr(msg, name, _finite_or_nan(getattr(stats, name)))
    msg.terminal = str(getattr(outcome, 'terminal', ''))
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
    for name in ITERATION_FLOATS:
        setattr(msg, name, float(getattr(info, name)))
    msg.restoration = bool(info.restoration)
    msg.ls_trials = max(0, int(info.ls_trials))
    return msg
