# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The ROS commands of ``mctraj``: ``goal``, ``call`` and ``demo``.

Each handler takes the parsed arguments of :mod:`mctraj_planner.cli` and
returns the exit code: 0 ok; 1 the solve ran but failed (solver failure,
timeout, cancelled, internal error); 2 bad input (invalid request, unknown
robot, unreachable goal, a bad parameter); 3 environment (no planner, no
answer in time, planner busy). rclpy is imported inside the handlers only.
With ``--json`` exactly one JSON object goes to stdout; everything for humans
goes to stderr.
"""

import json
import math
import os
import sys
import threading
import time

from mctraj_planner.cli import EXIT_ENVIRONMENT
from mctraj_planner.cli import EXIT_FAILED
from mctraj_planner.cli import EXIT_OK
from mctraj_planner.cli import EXIT_USAGE
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError

# Error code of an answer -> exit code.
EXIT_CODES = {
    ErrorCode.OK: EXIT_OK,
    ErrorCode.INVALID_REQUEST: EXIT_USAGE,
    ErrorCode.UNKNOWN_ROBOT: EXIT_USAGE,
    ErrorCode.UNREACHABLE: EXIT_USAGE,
    ErrorCode.SOLVER_FAILED: EXIT_FAILED,
    ErrorCode.TIMEOUT: EXIT_FAILED,
    ErrorCode.BUSY: EXIT_ENVIRONMENT,
    ErrorCode.CANCELLED: EXIT_FAILED,
    ErrorCode.INTERNAL: EXIT_FAILED,
}
# What the demo plans: robot -> what the motion is called.
DEMO_TASKS = (('acrobot', 'swing-up'), ('arm', 'reach'))


def _say(text):
    print(text, file=sys.stderr)


def _emit_json(obj):
    print(json.dumps(obj, sort_keys=True))


def _number(value):
    value = float(value)
    return value if math.isfinite(value) else None


def _code_name(code):
    try:
        return ErrorCode(code).name
    except ValueError:
        return str(code)


def summary_dict(summary, trajectory=None):
    """
    Return a JSON-ready dict of a ``SolveSummary`` (and its trajectory).

    Parameters
    ----------
    summary : mctraj_msgs.msg.SolveSummary
        The outcome of a solve.
    trajectory : trajectory_msgs.msg.JointTrajectory, optional
        Its plan; adds the number of points, the duration and the final angles.

    Returns
    -------
    dict

    """
    out = {
        'robot': summary.robot, 'solve_id': summary.solve_id, 'success': summary.success,
        'error_code': int(summary.error_code), 'error': _code_name(summary.error_code),
        'message': summary.message, 'iterations': int(summary.iterations),
        'wall_time': _number(summary.wall_time),
        'time_callbacks': _number(summary.time_callbacks),
        'time_ipopt': _number(summary.time_ipopt), 'cost': _number(summary.cost),
        'max_violation': _number(summary.max_violation),
        'ee_error': _number(summary.ee_error), 'solver_status': int(summary.solver_status),
        'solver_status_text': summary.solver_status_text,
        'n_variables': int(summary.n_variables), 'n_constraints': int(summary.n_constraints),
    }
    if trajectory is not None and trajectory.points:
        last = trajectory.points[-1]
        out['points'] = len(trajectory.points)
        out['duration'] = last.time_from_start.sec + last.time_from_start.nanosec * 1e-9
        out['final_positions'] = dict(zip(trajectory.joint_names, last.positions))
    return out


def summary_line(summary):
    """
    Return one human line of a ``SolveSummary``.

    Parameters
    ----------
    summary : mctraj_msgs.msg.SolveSummary
        The outcome of a solve.

    Returns
    -------
    str

    """
    if summary.success:
        return (f'{summary.robot}: OK in {summary.iterations} iterations, '
                f'{summary.wall_time:.2f} s, cost {summary.cost:.6g}, end-effector error '
                f'{summary.ee_error:.2e} m')
    return f'{summary.robot}: {_code_name(summary.error_code)}: {summary.message}'


def _goal_position(args):
    """Return args.goal, else the shipped robot's default goal; None if neither."""
    if args.goal is not None:
        return [float(v) for v in args.goal]
    from mctraj_planner.core import mechanism
    try:
        goal = mechanism.default_goal(mechanism.load_robot(args.robot))
    except MctrajError:
        return None
    return None if goal is None else goal.tolist()


def _pose_stamped(args, position):
    from geometry_msgs.msg import PoseStamped

    from mctraj_planner.ros import convert
    msg = PoseStamped()
    msg.header.frame_id = args.frame
    msg.header.stamp = convert.stamp_from_seconds()
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = position
    if args.orientation is not None:
        msg.pose.orientation = convert.quaternion_to_msg(args.orientation)
    else:
        msg.pose.orientation.w = 1.0
    return msg


def init_context(argv):
    """
    Return a new rclpy Context initialised with ``argv``.

    Parameters
    ----------
    argv : list of str
        Command-line arguments; rclpy reads those after ``--ros-args``.

    Returns
    -------
    rclpy.context.Context

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` (field ``ros_args``) if rclpy rejects the ROS
        arguments.

    """
    import rclpy
    from rclpy.context import Context

    context = Context()
    try:
        rclpy.init(args=['mctraj'] + list(argv), context=context)
    except RuntimeError as exc:  # rclpy's RCLError, e.g. UnknownROSArgsError
        raise MctrajError(ErrorCode.INVALID_REQUEST, f'bad ROS arguments: {exc}',
                          field='ros_args') from exc
    return context


class _Session:
    """An rclpy context with one node and an executor, for one command."""

    def __init__(self, args, name):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = init_context(getattr(args, 'ros_argv', None) or [])
        self.node = rclpy.create_node(f'mctraj_{name}_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate, timeout):
        deadline = time.monotonic() + timeout
        while not predicate():
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                return bool(predicate())
            self.executor.spin_once(timeout_sec=min(0.05, remaining))
        return True

    def close(self):
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _start_session(args, name):
    """Return a _Session, or None after saying why the ROS arguments are bad."""
    try:
        return _Session(args, name)
    except MctrajError as exc:
        _say(f'error: {exc.message}')
        return None


def _no_goal(args):
    _say(f'error: --xyz is required for robot {args.robot!r} (it has no shipped default goal)')
    return EXIT_USAGE


def run_call(args):
    """
    Call ``<node>/plan`` once and print the summary (``mctraj call``).

    Parameters
    ----------
    args : argparse.Namespace
        ``robot``, ``goal``, ``orientation``, ``duration``, ``knots``,
        ``timeout``, ``frame``, ``node``, ``wait``, ``json``, ``ros_argv``.

    Returns
    -------
    int
        The exit code.

    """
    position = _goal_position(args)
    if position is None:
        return _no_goal(args)
    from mctraj_msgs.srv import PlanTrajectory
    from rclpy.executors import ExternalShutdownException

    session = _start_session(args, 'call')
    if session is None:
        return EXIT_USAGE
    try:
        service = f'{args.node.rstrip("/")}/plan'
        client = session.node.create_client(PlanTrajectory, service)
        start = time.monotonic()
        if not client.wait_for_service(timeout_sec=args.wait):
            _say(f'error: no service {service} after {args.wait:g} s (is planner_node running, '
                 'with the same ROS_DOMAIN_ID and discovery range?)')
            return EXIT_ENVIRONMENT
        request = PlanTrajectory.Request(
            robot=args.robot, goal=_pose_stamped(args, position),
            constrain_orientation=args.orientation is not None,
            duration=float(args.duration), knots=int(args.knots), timeout=float(args.timeout))
        _say(f'calling {service} for {args.robot} at {position} ...')
        future = client.call_async(request)
        remaining = max(0.0, args.wait - (time.monotonic() - start))
        if not session.spin_until(future.done, remaining):
            _say(f'error: {service} gave no answer within {args.wait:g} s (--wait)')
            return EXIT_ENVIRONMENT
        response = future.result()
        summary = response.summary
        _say(summary_line(summary))
        if args.json:
            _emit_json(summary_dict(summary, response.trajectory))
        return EXIT_CODES.get(ErrorCode(response.error_code), EXIT_FAILED)
    except (KeyboardInterrupt, ExternalShutdownException):
        return EXIT_FAILED
    finally:
        session.close()


def _parse_error(text):
    """Split a status ``last_error`` ('<solve id>: <CODE>: <message>') into (code, message)."""
    parts = text.split(': ', 2)
    if len(parts) == 3 and parts[1] in ErrorCode.__members__:
        return ErrorCode[parts[1]], parts[2]
    return ErrorCode.INTERNAL, text


def run_goal(args):
    """
    Publish a goal on ``<node>/<robot>/goal`` and wait for the plan (``mctraj goal``).

    The outcome is read from ``<node>/status``: the first status of the robot
    whose ``last_summary`` is newer than the goal (stamps are wall clock, so
    planner and CLI should share a clock), or a new ``last_error`` if the goal
    was refused. If another client plans for the same robot meanwhile, the
    report may be of that solve.

    Parameters
    ----------
    args : argparse.Namespace
        As for :func:`run_call`.

    Returns
    -------
    int
        The exit code.

    """
    position = _goal_position(args)
    if position is None:
        return _no_goal(args)
    from geometry_msgs.msg import PoseStamped
    from mctraj_msgs.msg import PlannerStatus
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import DurabilityPolicy
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from trajectory_msgs.msg import JointTrajectory

    session = _start_session(args, 'goal')
    if session is None:
        return EXIT_USAGE
    try:
        base = args.node.rstrip('/')
        topic = f'{base}/{args.robot}/goal'
        statuses, trajectories = [], []
        session.node.create_subscription(
            PlannerStatus, f'{base}/status',
            lambda msg: statuses.append(msg) if msg.robot == args.robot else None,
            QoSProfile(depth=20))
        session.node.create_subscription(
            JointTrajectory, f'{base}/{args.robot}/joint_trajectory', trajectories.append,
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL))
        publisher = session.node.create_publisher(PoseStamped, topic, QoSProfile(depth=1))
        deadline = time.monotonic() + args.wait
        if not session.spin_until(lambda: publisher.get_subscription_count() > 0
                                  and statuses, args.wait):
            _say(f'error: no planner subscribes to {topic} or publishes {base}/status after '
                 f'{args.wait:g} s (is planner_node running, with robot {args.robot!r}?)')
            return EXIT_ENVIRONMENT
        baseline = statuses[-1].last_error
        if args.orientation is not None:
            _say('note: the planner imposes the orientation of topic goals only with its '
                 'parameter constrain_goal_orientation true (mctraj call sets it per call)')
        sent = time.time()
        publisher.publish(_pose_stamped(args, position))
        _say(f'goal for {args.robot} at {position} published on {topic}; waiting ...')

        def stamp(msg):
            return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9

        def outcome():
            for status in statuses:
                if status.last_summary.header.stamp.sec and stamp(status.last_summary) >= sent:
                    return status.last_summary
            for status in statuses:
                if status.last_error and status.last_error != baseline:
                    return status.last_error
            return None

        if not session.spin_until(lambda: outcome() is not None,
                                  max(0.0, deadline - time.monotonic())):
            _say(f'error: no plan for {args.robot} within {args.wait:g} s (--wait)')
            return EXIT_ENVIRONMENT
        result = outcome()
        if isinstance(result, str):
            code, message = _parse_error(result)
            _say(f'{args.robot}: goal refused: {code.name}: {message}')
            if args.json:
                _emit_json({'robot': args.robot, 'success': False, 'error_code': int(code),
                            'error': code.name, 'message': message})
            return EXIT_CODES.get(code, EXIT_FAILED)
        trajectory = None
        if result.success:
            session.spin_until(lambda: any(stamp(t) >= sent for t in trajectories), 10.0)
            fresh = [t for t in trajectories if stamp(t) >= sent]
            trajectory = fresh[-1] if fresh else None
        _say(summary_line(result))
        if args.json:
            _emit_json(summary_dict(result, trajectory))
        return EXIT_CODES.get(ErrorCode(result.error_code), EXIT_FAILED)
    except (KeyboardInterrupt, ExternalShutdownException):
        return EXIT_FAILED
    finally:
        session.close()


def run_demo(args):
    """
    Run the README's main job (``mctraj demo``).

    Starts the planner node in this process (parameters from ``--params-file``,
    default the shipped ``config/planner.yaml``), plans the acrobot swing-up
    and an arm reach (each robot's default goal) through its ``~/plan``
    service, prints a summary of each and where the MCAP log went.

    Parameters
    ----------
    args : argparse.Namespace
        ``params_file``, ``json``, ``ros_argv``.

    Returns
    -------
    int
        0 if every plan succeeded, 1 if one failed, 2 for bad parameters, 3 if
        the node did not answer.

    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.executors import SingleThreadedExecutor

    from mctraj_msgs.srv import PlanTrajectory
    from mctraj_planner.core import mechanism
    from mctraj_planner.ros.node import ParameterError
    from mctraj_planner.ros.node import PlannerNode

    params_file = args.params_file or str(mechanism.config_dir() / 'planner.yaml')
    ros_argv = list(getattr(args, 'ros_argv', None) or [])
    node_args = ['--ros-args', '--params-file', params_file]
    if '--ros-args' in ros_argv:
        node_args += ros_argv[ros_argv.index('--ros-args') + 1:]
    context = init_context([])
    node = client_node = executor = thread = None
    results = []
    try:
        try:
            node = PlannerNode(context=context, cli_args=node_args)
        except ParameterError as exc:
            _say(f'error: {exc}')
            return EXIT_USAGE
        except RuntimeError as exc:  # rclpy's RCLError: unparsable --ros-args
            _say(f'error: bad ROS arguments: {exc}')
            return EXIT_USAGE
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        thread = threading.Thread(target=executor.spin, name='planner', daemon=True)
        thread.start()
        client_node = rclpy.create_node(f'mctraj_demo_{os.getpid()}', context=context)
        client_executor = SingleThreadedExecutor(context=context)
        client_executor.add_node(client_node)
        service = f'{node.get_fully_qualified_name()}/plan'
        client = client_node.create_client(PlanTrajectory, service)
        if not client.wait_for_service(timeout_sec=30.0):
            _say(f'error: the in-process planner offers no {service}')
            return EXIT_ENVIRONMENT
        _say(f'planner started ({service}); parameters from {params_file}')
        for robot, task in DEMO_TASKS:
            model = node.models.get(robot)
            goal = None if model is None else mechanism.default_goal(model)
            if goal is None:
                _say(f'{robot}: skipped (not configured, or no default goal)')
                continue
            _say(f'{robot} {task}: planning to {goal.round(4).tolist()} ...')
            request = PlanTrajectory.Request(robot=robot)
            request.goal.header.frame_id = model.root_frame
            request.goal.pose.position.x, request.goal.pose.position.y, \
                request.goal.pose.position.z = (float(v) for v in goal)
            request.goal.pose.orientation.w = 1.0
            future = client.call_async(request)
            client_executor.spin_until_future_complete(future, timeout_sec=300.0)
            if not future.done():
                _say(f'error: no answer for {robot} within 300 s')
                return EXIT_ENVIRONMENT
            response = future.result()
            entry = summary_dict(response.summary, response.trajectory)
            entry['task'] = task
            results.append(entry)
            status = 'OK' if response.success else _code_name(response.error_code)
            _say(f'  {robot} {task}: {status}, {response.summary.iterations} iterations, '
                 f'{response.summary.wall_time:.2f} s, end-effector error '
                 f'{response.summary.ee_error:.2e} m'
                 + ('' if response.success else f' ({response.message})'))
        log_directory = node.log_directory
        log_files = [str(path) for path in node.log_paths]
    except (KeyboardInterrupt, ExternalShutdownException):
        return EXIT_FAILED
    finally:
        if executor is not None:
            executor.shutdown()
        if thread is not None:
            thread.join(10.0)
        if client_node is not None:
            client_node.destroy_node()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    if log_directory is None:
        _say('MCAP log: off (log.enabled is false)')
    else:
        _say(f'MCAP log: {", ".join(log_files) or "(no file)"} '
             f'(replay: mctraj replay {log_files[-1] if log_files else log_directory})')
    ok = bool(results) and all(entry['success'] for entry in results)
    if args.json:
        _emit_json({'success': ok, 'solves': results,
                    'log_directory': None if log_directory is None else str(log_directory),
                    'log_files': log_files})
    return EXIT_OK if ok else EXIT_FAILED
