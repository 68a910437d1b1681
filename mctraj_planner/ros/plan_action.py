# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The planner's action ``~/plan`` (``mctraj_msgs/action/PlanTrajectory``).

Beside the service of the same name and request: the goal is the service's
request, the result its response, and every Ipopt iteration of the solve is
sent as feedback. The goal callback validates the goal and hands it to the
robot's worker at once, so a goal that would be ``BUSY`` (the robot's queue is
full, or the robot still waits for its robot_description) is *rejected* at goal
time; a goal with bad input is accepted and then aborted with the error in its
result (a rejection could not say why). Cancel works for a goal that waits
(answered at once) and for a running one (the solve stops within one Ipopt
iteration); the result of a cancelled goal says ``ERROR_CANCELLED``. The
execute callback is a coroutine that awaits the worker's answer, so the
executor keeps spinning, as it does for the service.

The model is ros2/examples (jazzy) ``rclpy/actions/minimal_action_server``:
the goal and cancel callbacks decide, the work is elsewhere.
"""

from mctraj_msgs.action import PlanTrajectory
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from rclpy.action import ActionServer
from rclpy.action import CancelResponse
from rclpy.action import GoalResponse


class PlanActionServer:
    """
    The ``~/plan`` action of a :class:`~mctraj_planner.ros.node.PlannerNode`.

    Parameters
    ----------
    node : PlannerNode
        Validates and queues goals (``submit_request``), fills results
        (``fill_answer``) and forwards iterations (:meth:`feedback`).
    callback_group : rclpy.callback_groups.CallbackGroup
        A reentrant group, so that a waiting execute does not block the others.

    """

    def __init__(self, node, callback_group):
        self._node = node
        # id(goal message) -> (job, future) or (MctrajError, solve_id), from the goal
        # callback until the goal is done; rclpy hands the same message object to the goal
        # callback and to the goal handle.
        self._goals = {}
        self.server = ActionServer(
            node, PlanTrajectory, '~/plan', execute_callback=self._execute,
            goal_callback=self._on_goal, handle_accepted_callback=self._on_accepted,
            cancel_callback=self._on_cancel, callback_group=callback_group)

    def _on_goal(self, goal):
        solve_id = self._node.new_solve_id(goal.robot)
        try:
            self._goals[id(goal)] = self._node.submit_request(goal, solve_id, source='action')
        except MctrajError as exc:
            if exc.code == ErrorCode.BUSY:
                return GoalResponse.REJECT
            self._goals[id(goal)] = (exc, solve_id)
        return GoalResponse.ACCEPT

    def _on_accepted(self, goal_handle):
        job, _ = self._goals[id(goal_handle.request)]
        if not isinstance(job, MctrajError):
            job.context['goal_handle'] = goal_handle
        goal_handle.execute()

    def _on_cancel(self, goal_handle):
        entry = self._goals.get(id(goal_handle.request))
        if entry is None or isinstance(entry[0], MctrajError):
            return CancelResponse.REJECT
        job = entry[0]
        if not self._node.workers[job.request.robot].cancel(job, 'cancelled by the client'):
            return CancelResponse.REJECT
        return CancelResponse.ACCEPT

    async def _execute(self, goal_handle):
        job, finished = self._goals[id(goal_handle.request)]
        result = PlanTrajectory.Result()
        try:
            if isinstance(job, MctrajError):
                goal_handle.abort()
                return self._node.fill_answer(result, job, solve_id=finished,
                                              robot=goal_handle.request.robot)
            self._node.opened_answer(+1)
            try:
                self._node.fill_answer(result, await finished, job)
            finally:
                self._node.opened_answer(-1)
        finally:
            self._goals.pop(id(goal_handle.request), None)
        if result.success:
            goal_handle.succeed()
        elif result.error_code == ErrorCode.CANCELLED and goal_handle.is_cancel_requested:
            goal_handle.canceled()
        else:
            goal_handle.abort()
        return result

    @staticmethod
    def feedback(job, info):
        """
        Publish one Ipopt iteration of an action job as the goal's feedback.

        Called on the worker's thread.

        Parameters
        ----------
        job : Job
            A job; only those of an accepted goal have a ``goal_handle``.
        info : IterationInfo
            The iteration.

        """
        goal_handle = job.context.get('goal_handle') if job.context else None
        if goal_handle is None:
            return
        goal_handle.publish_feedback(PlanTrajectory.Feedback(
            solve_id=job.solve_id, iteration=max(0, int(info.iteration)),
            objective=float(info.objective), inf_pr=float(info.inf_pr),
            inf_du=float(info.inf_du), mu=float(info.mu), elapsed=float(info.elapsed)))

    def destroy(self):
        """Destroy the action server."""
        self.server.destroy()
