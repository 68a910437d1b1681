# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Where the events of a solve go: the node's result topics, ``~/iterations``, the MCAP log.

:class:`SolveOutputs` owns the publishers of ``~/R/joint_trajectory``,
``~/R/link_poses``, ``~/R/markers`` (one set per robot) and ``~/iterations``,
and writes each solve's records into the node's log as its worker reports
them: :meth:`~SolveOutputs.started`, :meth:`~SolveOutputs.iteration` (also the
action's feedback) and :meth:`~SolveOutputs.finished`. What the node remembers
and logs of a finished solve stays the node's.
"""

from mctraj_msgs.msg import LinkTrajectory
from mctraj_msgs.msg import SolverIteration
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.ros import answers
from mctraj_planner.ros import convert
from mctraj_planner.ros import qos
from mctraj_planner.ros import result_msgs
from mctraj_planner.ros.plan_action import PlanActionServer
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray


class SolveOutputs:
    """
    The result and iteration publishers of a node, and its solve log records.

    Parameters
    ----------
    node : rclpy.node.Node
        The planner node (its publishers, clock and logger).
    log : NodeLog
        The node's MCAP solve log.
    config : dict
        The node's parameters (``robots``, ``joint_trajectory.*``, ``markers.*``).
    overridable : rclpy.qos_overriding_options.QoSOverridingOptions
        The QoS policies users may override on each publisher.

    """

    def __init__(self, node, log, config, overridable):
        self._node, self._log, self._config = node, log, config
        self._result_pubs = {}
        for name in config['robots']:
            self._result_pubs[name] = {
                # A profile each: rclpy writes a publisher's qos_overrides into the
                # profile object it is given, which would carry over to the next one.
                'joint_trajectory': node.create_publisher(
                    JointTrajectory, f'~/{name}/joint_trajectory', qos.profile('result'),
                    qos_overriding_options=overridable),
                'link_poses': node.create_publisher(
                    LinkTrajectory, f'~/{name}/link_poses', qos.profile('result'),
                    qos_overriding_options=overridable),
                'markers': node.create_publisher(
                    MarkerArray, f'~/{name}/markers', qos.profile('result'),
                    qos_overriding_options=overridable),
            }
        self._iteration_pub = node.create_publisher(
            SolverIteration, '~/iterations', qos.profile('iterations'),
            qos_overriding_options=overridable)

    def started(self, job):
        """Log the request of a job its worker has begun (``begin_solve`` at its receipt time)."""
        context = job.context
        self._node.get_logger().info(f'solving {job.solve_id} ({job.source}) for '
                                     f'{job.request.robot}')
        context['request_msg'] = convert.request_to_msg(
            job.request, job.source, stamp=context['stamp'], frame_id=context['frame_id'])
        received = context['stamp'].sec * 1_000_000_000 + context['stamp'].nanosec
        self._log.record(job, 'begin_solve', context['request_msg'], log_time=received)

    def iteration(self, job, info, stamp):
        """Publish and log one Ipopt iteration; an action goal also gets it as feedback."""
        msg = result_msgs.iteration_msg(info, job.solve_id, job.request.robot, stamp=stamp)
        self._iteration_pub.publish(msg)
        self._log.record(job, 'iteration', msg)
        logger = self._node.get_logger()
        if job.source == 'action':
            try:
                PlanActionServer.feedback(job, info)
            except Exception as exc:  # noqa: B902 - a goal handle gone at shutdown
                logger.debug(f'no feedback for {job.solve_id}: {exc}')
        logger.debug(f'{job.solve_id} iteration {info.iteration}: objective '
                     f'{info.objective:.6g} inf_pr {info.inf_pr:.2e}', throttle_duration_sec=1.0)

    def finished(self, job, outcome, stamp, publish=True):
        """
        Log a finished job and publish its plan; return its ``SolveSummary``.

        The job's messages (:func:`.answers.result_messages`) go into
        ``job.context``; a plan that cannot be converted to messages is
        answered ``INTERNAL``.

        Parameters
        ----------
        job : Job
            The finished job.
        outcome : PlanResult or MctrajError
            What its worker answered.
        stamp : builtin_interfaces.msg.Time
            The node clock's time now.
        publish : bool
            False at shutdown: a successful plan is logged but not published.

        Returns
        -------
        mctraj_msgs.msg.SolveSummary

        """
        robot = job.request.robot
        try:
            parts = answers.result_messages(job, outcome, stamp, self._config)
        except Exception as exc:  # noqa: B902 - a conversion bug is answered, not fatal
            error = MctrajError(ErrorCode.INTERNAL, f'the result of {job.solve_id} could not be '
                                f'converted to messages: {type(exc).__name__}: {exc}')
            parts = {'error': error, 'summary': result_msgs.summary_msg(
                error, solve_id=job.solve_id, robot=robot, stamp=stamp)}
        summary = parts['summary']
        job.context.update(parts)
        self._log.record(job, 'end_solve', parts.get('joint_trajectory'),
                         parts.get('link_poses'), parts.get('markers'), summary)
        if publish and summary.success:
            publishers = self._result_pubs[robot]
            publishers['joint_trajectory'].publish(parts['published_trajectory'])
            for key in ('link_poses', 'markers'):
                publishers[key].publish(parts[key])
        return summary
