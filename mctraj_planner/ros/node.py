# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The ``mctraj_planner`` node: goals in, trajectories and link poses out.

Inputs per robot R: ``~/R/goal`` (``geometry_msgs/PoseStamped``) and the
service ``~/plan`` (``mctraj_msgs/srv/PlanTrajectory``); the start state comes
from the request, else from the latest ``sensor_msgs/JointState`` on
``joint_states_topic`` that names every joint of R, else from R's settings.
Outputs: ``~/R/joint_trajectory``, ``~/R/link_poses``, ``~/R/markers`` (reliable,
transient local, depth 1), ``~/iterations`` (best effort, live) and
``~/status`` (one ``PlannerStatus`` per robot, on change and at
``status_rate``). The README's "Topics and services" table has the details.

Callbacks validate and hand off: a request becomes a core ``PlanRequest``
(:mod:`.convert`) and goes to the robot's :class:`~.worker.RobotWorker`, whose
separate process solves. The service callback is a coroutine that awaits the
worker's answer, so the executor keeps spinning meanwhile. A solve's events
go out through :class:`~.solve_outputs.SolveOutputs`; ``~/status`` and
``/diagnostics`` are made in :mod:`.node_status`; :func:`main` runs the node
until a signal (:mod:`.node_run`). What is left (about 500 lines) is one
concern, the node's class, read top to bottom: its interfaces, then its
callbacks from a request to its answer, then its status.
"""

import functools
import itertools
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from mctraj_msgs.msg import PlannerStatus
from mctraj_msgs.srv import PlanTrajectory
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import clip_text
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.ros import answers
from mctraj_planner.ros import convert
from mctraj_planner.ros import node_run
from mctraj_planner.ros import node_status
from mctraj_planner.ros import parameters
from mctraj_planner.ros import qos
from mctraj_planner.ros import robots
from mctraj_planner.ros.job_queue import Job
from mctraj_planner.ros.node_log import NodeLog
from mctraj_planner.ros.plan_action import PlanActionServer
from mctraj_planner.ros.solve_outputs import SolveOutputs
from mctraj_planner.ros.worker import RobotWorker
from mctraj_planner.ros.worker_child import DEFAULT_PLANNER
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import QoSPolicyKind
from rclpy.qos_overriding_options import QoSOverridingOptions
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import String

NODE_NAME = 'mctraj_planner'
# Seconds between two /diagnostics arrays (1 Hz, as diagnostic_updater publishes).
DIAGNOSTICS_PERIOD = 1.0


class PlannerNode(Node):
    """
    The planner node; see the module docstring.

    Parameters
    ----------
    planner_spec : str or callable
        The planner each worker process builds (``'module:Class'`` or a
        picklable callable); the core's Planner by default.
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``,
        ``cli_args``, ``namespace``, ...).

    Raises
    ------
    ParameterError
        For a parameter the node cannot start with (the message names it).

    """

    def __init__(self, planner_spec=DEFAULT_PLANNER, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self._lock = threading.Lock()
        self._closing = False
        self._open_answers = 0
        self._counter = itertools.count(1)
        self._run_id = time.strftime('%Y%m%dT%H%M%S')
        self._joint_state = None
        self._config = parameters.declare_node(self)
        self._models, self._description_topics = robots.load_models(self._config)
        self._log = NodeLog(self._config, self._models, self.get_fully_qualified_name(),
                            self.get_logger())
        self._records = node_status.RobotRecords(self._config['robots'])

        self._create_interfaces()
        self.add_pre_set_parameters_callback(parameters.coerce_parameters)
        self.add_on_set_parameters_callback(parameters.check_changes)
        self.add_post_set_parameters_callback(self._on_parameters_set)

        self._planner_spec = planner_spec
        self.workers = {}
        for model in self._models.values():
            self._start_worker(model)
        described = ', '.join(f'{n} ({m.nj} joints, frame {m.root_frame!r})'
                              for n, m in self._models.items())
        waiting = ', '.join(f'{n} (waiting for {t})' for n, t in self._description_topics.items())
        where = self._log.directory if self._log.enabled else 'off'
        self.get_logger().info(f'planning for {", ".join(filter(None, (described, waiting)))}; '
                               f'MCAP logs: {where}')

    def _create_interfaces(self):
        """Create the publishers, subscriptions, service, action and timers (README table)."""
        overridable = QoSOverridingOptions(policy_kinds=(
            QoSPolicyKind.HISTORY, QoSPolicyKind.DEPTH, QoSPolicyKind.RELIABILITY,
            QoSPolicyKind.DURABILITY))
        self._service_group = ReentrantCallbackGroup()
        self._input_group = MutuallyExclusiveCallbackGroup()
        self._outputs = SolveOutputs(self, self._log, self._config, overridable)
        self._status_pub = self.create_publisher(
            PlannerStatus, '~/status', qos.profile('status'),
            qos_overriding_options=overridable)
        self._goal_subs = {
            name: self.create_subscription(
                PoseStamped, f'~/{name}/goal', functools.partial(self._on_goal, name),
                qos.profile('goal'), callback_group=self._input_group)
            for name in self._config['robots']}
        self._description_subs = {
            name: self.create_subscription(
                String, topic, functools.partial(self._on_robot_description, name),
                qos.profile('robot_description'), callback_group=self._input_group)
            for name, topic in self._description_topics.items()}
        self._joint_state_sub = self.create_subscription(
            JointState, self._config['joint_states_topic'], self._on_joint_state,
            qos.profile('joint_states'), callback_group=self._input_group)
        self._plan_srv = self.create_service(
            PlanTrajectory, '~/plan', self._on_plan, callback_group=self._service_group)
        self._plan_action = PlanActionServer(self, self._service_group)
        self._diagnostics_pub = self.create_publisher(
            DiagnosticArray, '/diagnostics', qos.profile('diagnostics'))
        self._diagnostics_timer = self.create_timer(
            DIAGNOSTICS_PERIOD, self.publish_diagnostics, callback_group=self._input_group)
        self._status_timer = self.create_timer(
            1.0 / self._config['status_rate'], self._publish_all_status,
            callback_group=self._input_group)

    def _start_worker(self, model):
        worker = RobotWorker(
            model, on_finished=self._on_finished, on_iteration=self._on_iteration,
            on_started=self._on_started, on_state=self._on_worker_state,
            queue_depth=self._config['queue_depth'],
            default_timeout=self._config['timeout'],
            watchdog_margin=self._config['watchdog_margin'],
            min_goal_interval=self._goal_interval(self._config['max_goal_rate']),
            planner_spec=self._planner_spec)
        worker.start()
        self.workers[model.name] = worker
        return worker

    def _on_robot_description(self, robot, msg):
        """Build (or rebuild, between solves) a robot from a robot_description message."""
        model = self._models.get(robot)
        if model is not None and model.urdf == msg.data:
            return
        topic = self._description_topics[robot]
        solve_id = f'{robot}-robot_description'
        try:
            model = robots.load_robot(robot, msg.data, self._config[f'robots.{robot}.settings'],
                                      robots.model_overrides(self._config))
        except MctrajError as exc:
            self.get_logger().error(f'robot_description of {robot} on {topic} refused: '
                                    f'{exc.message}')
            self._record_error(robot, solve_id, exc)
            return
        with self._lock:
            self._models[robot] = model
        self._log.add_robot(robot, model)
        if robot in self.workers:
            self.workers[robot].set_model(model)
            self.get_logger().info(f'robot_description of {robot} changed: {model.nj} joints; '
                                   'the solver process is rebuilt before the next solve')
        else:
            self._start_worker(model)
            self.get_logger().info(f'robot_description of {robot} from {topic}: {model.nj} '
                                   f'joints, frame {model.root_frame!r}')
        self._publish_status(robot)

    @property
    def models(self):
        """Return the robots' models by name (dict of MechanismModel)."""
        return dict(self._models)

    @property
    def log_directory(self):
        """Return the MCAP log folder, or None when logging is off."""
        return self._log.directory if self._log.enabled else None

    @property
    def log_paths(self):
        """Return the MCAP files written so far (list of pathlib.Path)."""
        return self._log.paths

    # ----------------------------------------------------------------------- parameters

    def _on_parameters_set(self, changes):
        for parameter in changes:
            if parameter.name in self._config:
                self._config[parameter.name] = parameter.value
        for worker in getattr(self, 'workers', {}).values():
            worker.queue_depth = int(self._config['queue_depth'])
            worker.default_timeout = float(self._config['timeout'])
            worker.watchdog_margin = float(self._config['watchdog_margin'])
            worker.min_goal_interval = self._goal_interval(self._config['max_goal_rate'])

    @staticmethod
    def _goal_interval(rate):
        return 1.0 / rate if rate > 0.0 else 0.0

    def _now(self):
        """Return the node clock's time (every stamp the node writes; use_sim_time works)."""
        return self.get_clock().now().to_msg()

    # ----------------------------------------------------------------------- inputs

    def new_solve_id(self, robot):
        """Return a new solve id for ``robot`` (unique in this node's run)."""
        return f'{robot or "unknown"}-{self._run_id}-{next(self._counter):04d}'

    def _model(self, robot):
        if robot not in self._records:
            raise MctrajError(ErrorCode.UNKNOWN_ROBOT,
                              f'unknown robot {clip_text(repr(robot))}; this planner has '
                              f'{", ".join(self._records)}', robot=robot)
        model = self._models.get(robot)
        if model is None:
            raise MctrajError(ErrorCode.BUSY, f'robot {robot!r} is {self._waiting(robot)}; '
                              'try again once it is published', robot=robot)
        return model

    def _waiting(self, robot):
        """Return why ``robot`` has no model yet, or ''."""
        if robot in self._models:
            return ''
        subscription = getattr(self, '_description_subs', {}).get(robot)
        topic = subscription.topic_name if subscription else self._description_topics[robot]
        return f'waiting for robot_description on {topic}'

    def _fill_request(self, request, model):
        """Complete a request with the node's start state, timeout and solver settings."""
        if request.start is None:
            request.start = self._joint_state_start(model)
        if request.timeout <= 0.0:
            request.timeout = float(self._config['timeout'])
        request.hessian = self._config['solver.hessian']
        request.options = dict(self._config['options'])
        return request

    def _joint_state_start(self, model):
        with self._lock:
            msg = self._joint_state
        if msg is None:
            return None
        try:
            return convert.start_from_joint_state(msg, model.joint_names, select=True,
                                                  field=self._config['joint_states_topic'])
        except MctrajError as exc:
            self.get_logger().debug(f'not starting {model.name} from joint states: '
                                    f'{exc.message}', throttle_duration_sec=5.0)
            return None

    def _on_joint_state(self, msg):
        with self._lock:
            self._joint_state = msg

    def _on_goal(self, robot, msg):
        solve_id = self.new_solve_id(robot)
        self._records.set_goal(robot, solve_id, msg.header.stamp)
        try:
            model = self._model(robot)
            position, orientation = convert.goal_from_pose_stamped(
                msg, model.root_frame, self._config['constrain_goal_orientation'])
            request = self._fill_request(PlanRequest(
                robot=robot, goal_position=position, goal_orientation=orientation,
                solve_id=solve_id), model)
            self.workers[robot].submit(Job(request=request, source='topic', context={
                'frame_id': msg.header.frame_id, 'stamp': self._now(),
                'model': model}))
        except MctrajError as exc:
            self.get_logger().warning(f'goal {solve_id} for {robot} rejected: '
                                      f'{exc.code.name}: {exc.message}')
            self._record_error(robot, solve_id, exc)
            return
        self.get_logger().info(f'goal {solve_id} for {robot}: {position.round(4).tolist()}')
        self._publish_status(robot)

    def submit_request(self, request, solve_id, source='service'):
        """
        Validate a service request or action goal and queue it; return (job, future).

        Parameters
        ----------
        request : PlanTrajectory.Request or PlanTrajectory.Goal
            The two have the same fields.
        solve_id : str
            The id the solve gets.
        source : str
            ``'service'`` or ``'action'`` (both wait in the FIFO).

        Returns
        -------
        job : Job
        finished : rclpy.task.Future
            Done with the outcome (a PlanResult or an MctrajError).

        Raises
        ------
        MctrajError
            For bad input, an unknown or waiting robot, or a full queue (``BUSY``);
            the error is already on ``~/status``.

        """
        robot = request.robot
        try:
            model = self._model(robot)
            plan_request = self._fill_request(convert.plan_request_from_service(
                request, model.root_frame, solve_id, joint_names=model.joint_names), model)
            job = Job(request=plan_request, source=source, context={
                'frame_id': request.goal.header.frame_id, 'stamp': self._now(),
                'model': model})
            finished = Future(executor=self.executor)
            # A done callback makes set_result (from the worker's thread) wake the executor.
            finished.add_done_callback(_ignore)
            job.done = functools.partial(_resolve, finished)
            self.workers[robot].submit(job)
        except MctrajError as exc:
            self.get_logger().warning(f'plan request {solve_id} ({source}) for '
                                      f'{robot!r} refused: {exc.code.name}: '
                                      f'{exc.message}')
            self._record_error(robot, solve_id, exc)
            raise
        return job, finished

    def fill_answer(self, answer, outcome, job=None, solve_id='', robot=''):
        """Fill a service response or action result (:func:`.answers.fill_answer`)."""
        return answers.fill_answer(answer, outcome, job, solve_id, robot, stamp=self._now())

    async def _on_plan(self, request, response):
        solve_id = self.new_solve_id(request.robot)
        try:
            job, finished = self.submit_request(request, solve_id)
        except MctrajError as exc:
            return self.fill_answer(response, exc, solve_id=solve_id, robot=request.robot)
        self.opened_answer(+1)
        try:
            return self.fill_answer(response, await finished, job)
        finally:
            self.opened_answer(-1)

    # ----------------------------------------------------------------------- worker events

    def _on_started(self, job):
        self._outputs.started(job)

    def _on_iteration(self, job, info):
        if self._closing:
            return
        self._outputs.iteration(job, info, self._now())

    def _on_finished(self, job, outcome):
        """Publish, log and remember one finished job (on the worker's thread)."""
        robot = job.request.robot
        started = job.started is not None
        summary = self._outputs.finished(job, outcome, self._now(), publish=not self._closing)
        if started:
            self._records.set_summary(robot, summary)
        if self._closing:
            return  # shutting down: the context (and with it rosout) may be gone
        preempted = summary.error_code == ErrorCode.CANCELLED and job.source == 'topic'
        if summary.success:
            self.get_logger().info(f'{job.solve_id} for {robot}: {summary.message} '
                                   f'({summary.wall_time:.2f} s)')
        elif preempted:
            self.get_logger().info(f'{job.solve_id} for {robot}: {summary.message}')
        else:
            error = MctrajError(summary.error_code, summary.message)
            self.get_logger().warning(f'{job.solve_id} for {robot} failed: '
                                      f'{error.code.name}: {error.message}')
            self._record_error(robot, job.solve_id, error, publish=False)

    def _on_worker_state(self, worker):
        self._publish_status(worker.robot)

    def _record_error(self, robot, solve_id, error, publish=True):
        if robot not in self._records:
            return
        self._records.set_error(robot, solve_id, error)
        if publish:
            self._publish_status(robot)

    # ----------------------------------------------------------------------- status

    def status_msg(self, robot):
        """Return the current ``PlannerStatus`` of ``robot`` (:func:`.node_status.status_msg`)."""
        worker = getattr(self, 'workers', {}).get(robot)
        waiting = self._waiting(robot)
        state = worker.state() if worker is not None and not waiting else None
        return node_status.status_msg(robot, self._now(), self._records.get(robot), waiting,
                                      state, self._log.error)

    def diagnostics_msg(self):
        """Return the ``DiagnosticArray`` of every robot (:func:`.node_status.diagnostics_msg`)."""
        stamp = self.get_clock().now().to_msg()
        now = time.monotonic()
        workers = getattr(self, 'workers', {})
        health = {robot: workers[robot].health() if robot in workers else None
                  for robot in self._records}
        return node_status.diagnostics_msg(
            self.get_fully_qualified_name(), stamp, now, self._records, health,
            {robot: self._waiting(robot) for robot in self._records},
            float(self._config['diagnostics.restart_warn_period']),
            'ok' if self._log.enabled else 'off', self._log.error)

    def publish_diagnostics(self):
        """Publish :meth:`diagnostics_msg` on ``/diagnostics`` (the 1 Hz timer)."""
        if self._closing:
            return
        try:
            self._diagnostics_pub.publish(self.diagnostics_msg())
        except Exception as exc:  # noqa: B902 - the context may be shutting down
            self.get_logger().debug(f'diagnostics not published: {exc}')

    def _publish_status(self, robot):
        if self._closing:
            return
        try:
            self._status_pub.publish(self.status_msg(robot))
        except Exception as exc:  # noqa: B902 - the context may be shutting down
            self.get_logger().debug(f'status not published: {exc}')

    def _publish_all_status(self):
        for robot in self._records:
            self._publish_status(robot)

    # ----------------------------------------------------------------------- shutdown

    def stop_workers(self):
        """Stop taking work and stop the workers: every open solve is answered ``CANCELLED``."""
        self._closing = True
        for worker in getattr(self, 'workers', {}).values():
            worker.stop()

    @property
    def open_answers(self):
        """Return the service calls and action goals that await their answer."""
        with self._lock:
            return self._open_answers

    def opened_answer(self, delta):
        """Count a service call or action goal that awaits its answer (+1) or got it (-1)."""
        with self._lock:
            self._open_answers += delta

    def destroy_node(self):
        """Stop the workers (open requests are answered), close the log, destroy the node."""
        self.stop_workers()
        log = getattr(self, '_log', None)
        if log is not None:
            log.close()
        return super().destroy_node()


def _ignore(_future):
    """Do nothing (a done callback that wakes the executor)."""


def _resolve(future, outcome):
    """Complete a service's future from the worker's thread, even during shutdown."""
    try:
        future.set_result(outcome)
    except Exception:  # noqa: B902 - the executor may already be shut down
        pass


def main(args=None, node_factory=None):
    """
    Run the planner node until SIGINT or SIGTERM; return the exit code (:func:`.node_run.run`).

    Parameters
    ----------
    args : list of str, optional
        Command-line arguments for rclpy (``--ros-args ...``); sys.argv if None.
    node_factory : callable, optional
        Returns the node to run (tests pass a planner double); PlannerNode.

    Returns
    -------
    int
        0 after a normal shutdown, 2 if a parameter or a ROS argument is invalid.

    """
    return node_run.run(node_factory or PlannerNode, NODE_NAME, args)


if __name__ == '__main__':
    sys.exit(main())
