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
worker's answer, so the executor keeps spinning meanwhile.
"""

import functools
import itertools
import pathlib
import sys
import threading
import time

from geometry_msgs.msg import PoseStamped
from mctraj_msgs.msg import LinkTrajectory
from mctraj_msgs.msg import PlannerStatus
from mctraj_msgs.msg import SolverIteration
from mctraj_msgs.srv import PlanTrajectory
from mctraj_planner.core import ipopt_options
from mctraj_planner.core import mechanism
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.core.types import PlanResult
from mctraj_planner.errors import clip_text
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.log import writer as log_writer
from mctraj_planner.ros import convert
from mctraj_planner.ros import markers
from mctraj_planner.ros import parameters
from mctraj_planner.ros import qos
from mctraj_planner.ros.parameters import ParameterError
from mctraj_planner.ros.worker import DEFAULT_PLANNER
from mctraj_planner.ros.worker import Job
from mctraj_planner.ros.worker import RobotWorker
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSPolicyKind
from rclpy.qos_overriding_options import QoSOverridingOptions
from rclpy.task import Future
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

NODE_NAME = 'mctraj_planner'
EXIT_PARAMETERS = 2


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
        self._counter = itertools.count(1)
        self._run_id = time.strftime('%Y%m%dT%H%M%S')
        self._joint_state = None
        self._config = self._declare_parameters()
        self._models = self._load_robots()
        self._log, self._log_error = self._open_log(), ''
        self._log_lock = threading.Lock()
        self._status = {name: {'last_error': '', 'last_summary': None} for name in self._models}

        overridable = QoSOverridingOptions(policy_kinds=(
            QoSPolicyKind.HISTORY, QoSPolicyKind.DEPTH, QoSPolicyKind.RELIABILITY,
            QoSPolicyKind.DURABILITY))
        self._service_group = ReentrantCallbackGroup()
        self._input_group = MutuallyExclusiveCallbackGroup()
        self._result_pubs = {}
        for name in self._models:
            self._result_pubs[name] = {
                # A profile each: rclpy writes a publisher's qos_overrides into the
                # profile object it is given, which would carry over to the next one.
                'joint_trajectory': self.create_publisher(
                    JointTrajectory, f'~/{name}/joint_trajectory', qos.profile('result'),
                    qos_overriding_options=overridable),
                'link_poses': self.create_publisher(
                    LinkTrajectory, f'~/{name}/link_poses', qos.profile('result'),
                    qos_overriding_options=overridable),
                'markers': self.create_publisher(
                    MarkerArray, f'~/{name}/markers', qos.profile('result'),
                    qos_overriding_options=overridable),
            }
        self._iteration_pub = self.create_publisher(
            SolverIteration, '~/iterations', qos.profile('iterations'),
            qos_overriding_options=overridable)
        self._status_pub = self.create_publisher(
            PlannerStatus, '~/status', qos.profile('status'),
            qos_overriding_options=overridable)
        self._goal_subs = {
            name: self.create_subscription(
                PoseStamped, f'~/{name}/goal', functools.partial(self._on_goal, name),
                qos.profile('goal'), callback_group=self._input_group)
            for name in self._models}
        self._joint_state_sub = self.create_subscription(
            JointState, self._config['joint_states_topic'], self._on_joint_state,
            qos.profile('joint_states'), callback_group=self._input_group)
        self._plan_srv = self.create_service(
            PlanTrajectory, '~/plan', self._on_plan, callback_group=self._service_group)
        self._status_timer = self.create_timer(
            1.0 / self._config['status_rate'], self._publish_all_status,
            callback_group=self._input_group)
        self.add_pre_set_parameters_callback(parameters.coerce_parameters)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._on_parameters_set)

        self.workers = {}
        for name, model in self._models.items():
            worker = RobotWorker(
                model, on_finished=self._on_finished, on_iteration=self._on_iteration,
                on_started=self._on_started, on_state=self._on_worker_state,
                queue_depth=self._config['queue_depth'],
                default_timeout=self._config['timeout'],
                watchdog_margin=self._config['watchdog_margin'],
                min_goal_interval=self._goal_interval(self._config['max_goal_rate']),
                planner_spec=planner_spec)
            worker.start()
            self.workers[name] = worker
        robots = ', '.join(f'{n} ({m.nj} joints, frame {m.root_frame!r})'
                           for n, m in self._models.items())
        where = self._log_directory if self._log is not None else 'off'
        self.get_logger().info(f'planning for {robots}; MCAP logs: {where}')

    @property
    def models(self):
        """Return the robots' models by name (dict of MechanismModel)."""
        return dict(self._models)

    @property
    def log_directory(self):
        """Return the MCAP log folder, or None when logging is off."""
        return self._log_directory if self._log is not None else None

    @property
    def log_paths(self):
        """Return the MCAP files written so far (list of pathlib.Path)."""
        return self._log.paths if self._log is not None else []

    # ----------------------------------------------------------------------- parameters

    def _declare_parameters(self):
        """Declare every parameter of the table; return their checked values."""
        config = parameters.declare(self, parameters.SPECS)
        for name in config['robots']:
            config.update(parameters.declare(self, parameters.robot_specs(name)))
        config['solver.options'] = parameters.option_items(config['solver.options'])
        config['options'] = ipopt_options.parse(config['solver.options'], field='solver.options')
        return config

    def _load_robots(self):
        """Build every robot's model from its parameters; raise ParameterError."""
        overrides = {}
        if self._config['default_duration'] > 0.0:
            overrides['duration'] = float(self._config['default_duration'])
        if self._config['default_knots'] > 0:
            overrides['knots'] = int(self._config['default_knots'])
        models = {}
        for name in self._config['robots']:
            prefix = f'robots.{name}'
            urdf = self._config[f'{prefix}.urdf']
            description = self._config[f'{prefix}.robot_description']
            settings_path = self._config[f'{prefix}.settings']
            if urdf and description:
                raise ParameterError(f'{prefix}.robot_description', '<URDF XML>',
                                     f'set only one of {prefix}.urdf and '
                                     f'{prefix}.robot_description')
            blamed = (f'{prefix}.settings' if settings_path else
                      f'{prefix}.urdf' if urdf else f'{prefix}.robot_description')
            try:
                models[name] = self._load_robot(name, urdf or description, settings_path,
                                                overrides)
            except MctrajError as exc:
                value = urdf or settings_path or ('<URDF XML>' if description else '')
                if exc.code == ErrorCode.UNKNOWN_ROBOT and settings_path:
                    raise ParameterError(blamed, value, f'no settings file {settings_path!r}')
                if exc.code == ErrorCode.UNKNOWN_ROBOT and not (urdf or description):
                    raise ParameterError(
                        f'{prefix}.urdf', '', f'robot {name!r} is not shipped (shipped: '
                        f'{", ".join(mechanism.available_robots())}); set {prefix}.urdf or '
                        f'{prefix}.robot_description')
                raise ParameterError(blamed, value, exc.message)
        return models

    @staticmethod
    def _load_robot(name, urdf, settings_path, overrides):
        overrides = dict(overrides, name=name)
        if not urdf:
            return mechanism.load_robot(settings_path or name, overrides)
        settings = robot_settings.read_settings_file(settings_path) if settings_path else {}
        settings.pop('urdf', None)
        settings.update(overrides)
        return mechanism.MechanismModel.from_urdf(urdf, settings)

    def _on_set_parameters(self, changes):
        for parameter in changes:
            reason = parameters.check(parameter.name, parameter.value)
            if reason:
                return SetParametersResult(successful=False,
                                           reason=f'{parameter.name}: {reason}')
        return SetParametersResult(successful=True)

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

    # ----------------------------------------------------------------------- log

    def _open_log(self):
        """Open the MCAP solve log (None if disabled); raise ParameterError if unwritable."""
        directory = self._config['log_directory'] or str(log_writer.default_directory())
        self._log_directory = pathlib.Path(directory).expanduser()
        if not self._config['log.enabled']:
            return None
        try:
            log = log_writer.SolveLog(
                self._log_directory, max_bytes=self._config['log.max_bytes'],
                max_solves=self._config['log.max_solves'],
                namespace=self.get_fully_qualified_name())
            for name, model in self._models.items():
                log.add_robot(name, model.urdf, robot_settings.thaw(model.settings))
        except (OSError, MctrajError) as exc:
            reason = exc.message if isinstance(exc, MctrajError) else str(exc)
            raise ParameterError('log_directory', directory,
                                 f'cannot write MCAP logs there: {reason}')
        return log

    def _log_record(self, job, method, *args, **kwargs):
        """
        Write one record of a job's solve to the MCAP log, as it happens.

        ``method`` is a :class:`~mctraj_planner.log.writer.SolveLog` method
        name. A write failure is reported on status (``last_error``) and the
        node's log, once per distinct error; planning goes on.

        """
        if self._log is None or 'request_msg' not in job.context:
            return
        with self._log_lock:
            try:
                ok = getattr(self._log, method)(*args, **kwargs)
            except Exception as exc:  # noqa: B902 - a writer bug must not stop planning
                ok, self._log.last_error = False, f'{type(exc).__name__}: {exc}'
            if ok is False:
                text = f'MCAP log of {job.solve_id}: {self._log.last_error}'
                if text != self._log_error:
                    self.get_logger().error(text)
                self._log_error = text
            elif method == 'end_solve':
                self._log_error = ''

    # ----------------------------------------------------------------------- inputs

    def _new_solve_id(self, robot):
        return f'{robot or "unknown"}-{self._run_id}-{next(self._counter):04d}'

    def _model(self, robot):
        if robot not in self._models:
            raise MctrajError(ErrorCode.UNKNOWN_ROBOT,
                              f'unknown robot {clip_text(repr(robot))}; this planner has '
                              f'{", ".join(self._models)}', robot=robot)
        return self._models[robot]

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
        solve_id = self._new_solve_id(robot)
        try:
            model = self._model(robot)
            position, orientation = convert.goal_from_pose_stamped(
                msg, model.root_frame, self._config['constrain_goal_orientation'])
            request = self._fill_request(PlanRequest(
                robot=robot, goal_position=position, goal_orientation=orientation,
                solve_id=solve_id), model)
            self.workers[robot].submit(Job(request=request, source='topic', context={
                'frame_id': msg.header.frame_id, 'stamp': self._now()}))
        except MctrajError as exc:
            self.get_logger().warning(f'goal {solve_id} for {robot} rejected: '
                                      f'{exc.code.name}: {exc.message}')
            self._record_error(robot, solve_id, exc)
            return
        self.get_logger().info(f'goal {solve_id} for {robot}: {position.round(4).tolist()}')

    async def _on_plan(self, request, response):
        robot = request.robot
        solve_id = self._new_solve_id(robot)
        try:
            model = self._model(robot)
            plan_request = self._fill_request(convert.plan_request_from_service(
                request, model.root_frame, solve_id, joint_names=model.joint_names), model)
            job = Job(request=plan_request, source='service', context={
                'frame_id': request.goal.header.frame_id, 'stamp': self._now()})
            finished = Future(executor=self.executor)
            # A done callback makes set_result (from the worker's thread) wake the executor.
            finished.add_done_callback(_ignore)
            job.done = functools.partial(_resolve, finished)
            self.workers[robot].submit(job)
        except MctrajError as exc:
            self.get_logger().warning(f'plan request {solve_id} for {robot!r} refused: '
                                      f'{exc.code.name}: {exc.message}')
            self._record_error(robot, solve_id, exc)
            return self._error_response(response, exc, solve_id, robot)
        outcome = await finished
        outcome = job.context.get('error', outcome)
        if isinstance(outcome, MctrajError):
            return self._error_response(response, outcome, solve_id, robot)
        parts = job.context
        response.success = bool(outcome.success)
        response.error_code = int(outcome.code)
        response.message = outcome.message
        response.summary = parts['summary']
        if outcome.success:
            response.trajectory = parts['joint_trajectory']
            response.link_poses = parts['link_poses']
        return response

    def _error_response(self, response, error, solve_id, robot):
        response.success = False
        response.error_code = int(error.code)
        response.message = error.message
        response.summary = convert.summary_msg(error, solve_id=solve_id, robot=robot,
                                               stamp=self._now())
        return response

    # ----------------------------------------------------------------------- worker events

    def _on_started(self, job):
        context = job.context
        self.get_logger().info(f'solving {job.solve_id} ({job.source}) for {job.request.robot}')
        context['request_msg'] = convert.request_to_msg(
            job.request, job.source, stamp=context['stamp'], frame_id=context['frame_id'])
        received = context['stamp'].sec * 1_000_000_000 + context['stamp'].nanosec
        self._log_record(job, 'begin_solve', context['request_msg'], log_time=received)

    def _on_iteration(self, job, info):
        if self._closing:
            return
        msg = convert.iteration_msg(info, job.solve_id, job.request.robot, stamp=self._now())
        self._iteration_pub.publish(msg)
        self._log_record(job, 'iteration', msg)
        self.get_logger().debug(f'{job.solve_id} iteration {info.iteration}: objective '
                                f'{info.objective:.6g} inf_pr {info.inf_pr:.2e}',
                                throttle_duration_sec=1.0)

    def _on_finished(self, job, outcome):
        """Publish, log and remember one finished job (on the worker's thread)."""
        robot = job.request.robot
        stamp = self._now()
        try:
            parts = self._result_messages(job, outcome, stamp)
        except Exception as exc:  # noqa: B902 - a conversion bug is answered, not fatal
            error = MctrajError(ErrorCode.INTERNAL, f'the result of {job.solve_id} could not be '
                                f'converted to messages: {type(exc).__name__}: {exc}')
            parts = {'error': error, 'summary': convert.summary_msg(
                error, solve_id=job.solve_id, robot=robot, stamp=stamp)}
        summary = parts['summary']
        job.context.update(parts)
        started = job.started is not None
        self._log_record(job, 'end_solve', parts.get('joint_trajectory'),
                         parts.get('link_poses'), parts.get('markers'), summary)
        if not self._closing and summary.success:
            publishers = self._result_pubs[robot]
            publishers['joint_trajectory'].publish(parts['published_trajectory'])
            for key in ('link_poses', 'markers'):
                publishers[key].publish(parts[key])
        with self._lock:
            if started:
                self._status[robot]['last_summary'] = summary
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

    def _result_messages(self, job, outcome, stamp):
        """Return the messages of an outcome: summary and, for a plan, its results."""
        if not isinstance(outcome, PlanResult):
            return {'summary': convert.summary_msg(outcome, solve_id=job.solve_id,
                                                   robot=job.request.robot, stamp=stamp)}
        model = self._models[job.request.robot]
        parts = {'summary': convert.summary_msg(outcome, stamp=stamp)}
        if len(outcome.times):
            # The answer and the log: plan time, torques as efforts. The topic: what a
            # joint_trajectory_controller accepts (parameters joint_trajectory.*).
            parts['joint_trajectory'] = convert.result_to_joint_trajectory(outcome, stamp,
                                                                           effort=True)
            parts['published_trajectory'] = convert.result_to_joint_trajectory(
                outcome, stamp if self._config['joint_trajectory.stamp'] == 'plan_time'
                else None, effort=bool(self._config['joint_trajectory.effort']))
            parts['link_poses'] = convert.result_to_link_trajectory(
                outcome, model.root_frame, stamp, model=model)
            parts['markers'] = markers.result_to_markers(
                outcome, model, model.root_frame, stamp,
                max_knots=int(self._config['markers.max_knots']))
        return parts

    def _on_worker_state(self, worker):
        self._publish_status(worker.robot)

    def _record_error(self, robot, solve_id, error, publish=True):
        if robot not in self._status:
            return
        with self._lock:
            self._status[robot]['last_error'] = (f'{solve_id}: {error.code.name}: '
                                                 f'{error.message}')
        if publish:
            self._publish_status(robot)

    # ----------------------------------------------------------------------- status

    def status_msg(self, robot):
        """
        Return the current ``PlannerStatus`` of ``robot``.

        Parameters
        ----------
        robot : str
            A configured robot.

        Returns
        -------
        mctraj_msgs.msg.PlannerStatus

        """
        msg = PlannerStatus()
        msg.header.stamp = self._now()
        msg.robot = robot
        worker = getattr(self, 'workers', {}).get(robot)
        if worker is not None:
            current, queued = worker.state()
            msg.state = PlannerStatus.STATE_SOLVING if current else PlannerStatus.STATE_IDLE
            msg.current_solve_id = current
            msg.queue_length = queued
        with self._lock:
            status = self._status[robot]
            errors = [status['last_error'], self._log_error]
            msg.last_error = ' | '.join(e for e in errors if e)
            if status['last_summary'] is not None:
                msg.last_summary = status['last_summary']
        return msg

    def _publish_status(self, robot):
        if self._closing:
            return
        try:
            self._status_pub.publish(self.status_msg(robot))
        except Exception as exc:  # noqa: B902 - the context may be shutting down
            self.get_logger().debug(f'status not published: {exc}')

    def _publish_all_status(self):
        for robot in self._models:
            self._publish_status(robot)

    # ----------------------------------------------------------------------- shutdown

    def destroy_node(self):
        """Stop the workers (open requests are answered), close the log, destroy the node."""
        self._closing = True
        for worker in getattr(self, 'workers', {}).values():
            worker.stop()
        log = getattr(self, '_log', None)
        if log is not None:
            with self._log_lock:
                if not log.close():
                    self.get_logger().error(f'MCAP log not closed cleanly: {log.last_error}')
            self._log = None
        return super().destroy_node()


def _ignore(_future):
    """Do nothing (a done callback that wakes the executor)."""


def _resolve(future, outcome):
    """Complete a service's future from the worker's thread, even during shutdown."""
    try:
        future.set_result(outcome)
    except Exception:  # noqa: B902 - the executor may already be shut down
        pass


def main(args=None):
    """
    Run the planner node until Ctrl-C; return the exit code.

    Parameters
    ----------
    args : list of str, optional
        Command-line arguments for rclpy (``--ros-args ...``); sys.argv if None.

    Returns
    -------
    int
        0 after a normal shutdown, 2 if a parameter or a ROS argument is invalid.

    """
    try:
        rclpy.init(args=args)
    except RuntimeError as exc:  # rclpy's RCLError: unparsable --ros-args
        print(f'{NODE_NAME}: cannot start: bad ROS arguments: {exc}', file=sys.stderr)
        return EXIT_PARAMETERS
    node = None
    try:
        node = PlannerNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except ParameterError as exc:
        rclpy.logging.get_logger(NODE_NAME).fatal(f'cannot start: {exc}')
        return EXIT_PARAMETERS
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
