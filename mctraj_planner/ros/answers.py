# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The messages of a finished solve: what the node publishes, logs and answers.

:func:`result_messages` turns a worker's outcome (a ``PlanResult`` or an
:class:`MctrajError`) into the summary and, for a plan, its trajectories and
markers; :func:`fill_answer` fills a ``~/plan`` service response or action
result with them.
"""

from mctraj_planner.core.types import PlanResult
from mctraj_planner.errors import MctrajError
from mctraj_planner.ros import markers
from mctraj_planner.ros import result_msgs


def result_messages(job, outcome, stamp, config):
    """
    Return the messages of an outcome: its summary and, for a plan, its results.

    Parameters
    ----------
    job : Job
        The finished job (``context['model']`` is the robot it planned for).
    outcome : PlanResult or MctrajError
        What the worker answered.
    stamp : builtin_interfaces.msg.Time
        The node clock's time now.
    config : dict
        The node's parameters (``joint_trajectory.*``, ``markers.max_knots``).

    Returns
    -------
    dict
        ``summary``; for a plan with knots also ``joint_trajectory`` (plan
        time, torques as efforts: the answer and the log),
        ``published_trajectory`` (what a joint_trajectory_controller accepts),
        ``link_poses`` and ``markers``.

    """
    if not isinstance(outcome, PlanResult):
        return {'summary': result_msgs.summary_msg(outcome, solve_id=job.solve_id,
                                                   robot=job.request.robot, stamp=stamp)}
    model = job.context['model']
    parts = {'summary': result_msgs.summary_msg(outcome, stamp=stamp)}
    if len(outcome.times):
        parts['joint_trajectory'] = result_msgs.result_to_joint_trajectory(outcome, stamp,
                                                                           effort=True)
        parts['published_trajectory'] = result_msgs.result_to_joint_trajectory(
            outcome, stamp if config['joint_trajectory.stamp'] == 'plan_time'
            else None, effort=bool(config['joint_trajectory.effort']))
        parts['link_poses'] = result_msgs.result_to_link_trajectory(
            outcome, model.root_frame, stamp, model=model)
        parts['markers'] = markers.result_to_markers(
            outcome, model, model.root_frame, stamp,
            max_knots=int(config['markers.max_knots']))
    return parts


def fill_answer(answer, outcome, job=None, solve_id='', robot='', stamp=None):
    """
    Fill a service response or an action result with the outcome of a request.

    Parameters
    ----------
    answer : PlanTrajectory.Response or PlanTrajectory.Result
        The two have the same fields.
    outcome : PlanResult or MctrajError
        What the worker answered (or why the request was refused).
    job : Job, optional
        The job, after the worker answered it (its messages are in its context).
    solve_id, robot : str
        For an error without a job.
    stamp : builtin_interfaces.msg.Time, optional
        The summary's stamp for an error without messages.

    Returns
    -------
    The filled ``answer``.

    """
    if job is not None:
        outcome = job.context.get('error', outcome)
        solve_id, robot = job.solve_id, job.request.robot
    if isinstance(outcome, MctrajError):
        answer.success = False
        answer.error_code = int(outcome.code)
        answer.message = outcome.message
        answer.summary = result_msgs.summary_msg(outcome, solve_id=solve_id, robot=robot,
                                                 stamp=stamp)
        return answer
    parts = job.context
    answer.success = bool(outcome.success)
    answer.error_code = int(outcome.code)
    answer.message = outcome.message
    answer.summary = parts['summary']
    if outcome.success:
        answer.trajectory = parts['joint_trajectory']
        answer.link_poses = parts['link_poses']
    return answer
