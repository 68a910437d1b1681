# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The ``~/plan`` action, robot_description from a topic and ``/diagnostics`` (issue 15).

One in-process node (arm at 21 knots, acrobot) in its own context and a
namespace of this process, spun in a thread; the tests use
``rclpy.action.ActionClient`` from a client node spun in the test's thread.
Solves that must be waiting or running are parked at a known iteration by the
test planner (:mod:`planner_doubles`), so no test depends on how fast the
machine solves. The cross-process test starts ``planner_node`` itself.
"""

import functools
import os
import pathlib
import signal
import subprocess
import sys
import time

from mctraj_planner.core import mechanism
from mctraj_planner.errors import ErrorCode
import node_harness
from node_harness import NodeHarness
from planner_doubles import HeldPlanner
from planner_doubles import hold
from planner_doubles import HOLD_AT
from planner_doubles import release
from planner_doubles import SOLVE_WAIT
import pytest
from test_node import _env
from test_node import _planner_node
from test_node import pose_stamped
from test_node import write_arm21

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[1]
NAMESPACE = f'/action_test_{os.getpid()}'
NODE = f'{NAMESPACE}/mctraj_planner'
CHAIN_URDF = ROOT / 'test' / 'data' / 'chain5.urdf'


class Client:
    """A client node with an ActionClient of ``<node>/plan``, spun in the test's thread."""

    def __init__(self, context, node_name, name='test_action_client'):
        from mctraj_msgs.action import PlanTrajectory
        import rclpy
        from rclpy.action import ActionClient
        from rclpy.executors import SingleThreadedExecutor

        self.node = rclpy.create_node(name, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.action = ActionClient(self.node, PlanTrajectory, f'{node_name}/plan')
        assert self.action.wait_for_server(timeout_sec=30.0), 'no ~/plan action server'

    def spin_until(self, predicate, timeout=30.0):
        return node_harness.spin_until(self.executor, predicate, timeout)

    def send(self, robot, xyz, **fields):
        """Send a goal; return (goal handle, feedback list of (time, msg))."""
        from mctraj_msgs.action import PlanTrajectory
        feedback = []
        goal = PlanTrajectory.Goal(robot=robot, goal=pose_stamped(xyz), **fields)
        future = self.action.send_goal_async(
            goal, feedback_callback=lambda msg: feedback.append((time.monotonic(),
                                                                 msg.feedback)))
        assert self.spin_until(future.done), 'the goal was neither accepted nor rejected'
        return future.result(), feedback

    def result(self, goal_handle, timeout=SOLVE_WAIT):
        """Return (status, result, time it arrived) of an accepted goal."""
        future = goal_handle.get_result_async()
        assert self.spin_until(future.done, timeout), 'no result'
        return future.result().status, future.result().result, time.monotonic()

    def parked(self, feedback, timeout=SOLVE_WAIT):
        """Wait until a goal's feedback shows its solve parked at HOLD_AT."""
        assert self.spin_until(lambda: any(m.iteration == HOLD_AT for _, m in feedback),
                               timeout), f'the solve never reached iteration {HOLD_AT}'

    def close(self):
        # The executor first: its wait keeps the action client in use, and a destroy it
        # defers would run whenever the executor is collected, maybe after the context.
        self.executor.shutdown()
        self.action.destroy()
        self.node.destroy_node()


class Planner(NodeHarness):
    """The in-process node spun in a thread."""

    def __init__(self, context, node):
        super().__init__(context, node)


@pytest.fixture(scope='module')
def setup(tmp_path_factory):
    folder = tmp_path_factory.mktemp('action')
    gate = folder / 'gate'
    gate.mkdir()
    with node_harness.own_context() as context:
        node = node_harness.start_planner_node(
            context, NAMESPACE, {
                'log.enabled': False, 'robots.arm.settings': str(write_arm21(folder)),
                # Plans must not fail for a slow (shared) machine: the longest time limit.
                'timeout': 3600.0},
            planner_spec=functools.partial(HeldPlanner, str(gate)))
        planner = Planner(context, node)
        client = Client(context, NODE)
        try:
            yield planner.node, client, gate
        finally:
            release(gate)
            client.close()
            planner.close()


def arm_goal(node):
    return mechanism.default_goal(node.models['arm'])


# --------------------------------------------------------------------------- the action


@pytest.mark.slow
def test_feedback_arrives_before_the_result(setup):
    from action_msgs.msg import GoalStatus
    node, client, _ = setup
    handle, feedback = client.send('arm', arm_goal(node))
    assert handle.accepted
    status, result, arrived = client.result(handle)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    assert result.success and result.error_code == ErrorCode.OK
    assert len(result.trajectory.points) == 21
    assert len(result.link_poses.poses) == 21 * node.models['arm'].nb
    iterations = [m.iteration for _, m in feedback]
    assert iterations and iterations == sorted(iterations) and iterations[0] == 0
    assert iterations[-1] == result.summary.iterations
    assert all(m.solve_id == result.summary.solve_id for _, m in feedback)
    assert max(t for t, _ in feedback) <= arrived
    assert all(m.inf_pr >= 0.0 and m.mu > 0.0 for _, m in feedback)


def test_bad_goal_is_aborted_with_the_error(setup):
    from action_msgs.msg import GoalStatus
    node, client, _ = setup
    handle, feedback = client.send('arm', (float('nan'), 0.0, 0.5))
    assert handle.accepted
    status, result, _ = client.result(handle, 30.0)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == ErrorCode.INVALID_REQUEST and 'is nan' in result.message
    assert result.summary.error_code == ErrorCode.INVALID_REQUEST and not feedback
    handle, _ = client.send('r2d2', (0.0, 0.0, 1.0))
    status, result, _ = client.result(handle, 30.0)
    assert result.error_code == ErrorCode.UNKNOWN_ROBOT and "'r2d2'" in result.message


@pytest.mark.slow
def test_cancel_a_running_goal_stops_within_one_iteration(setup):
    from action_msgs.msg import GoalStatus
    node, client, gate = setup
    hold(gate)
    try:
        handle, feedback = client.send('arm', arm_goal(node))
        client.parked(feedback)
        cancel = handle.cancel_goal_async()
        assert client.spin_until(cancel.done)
        assert len(cancel.result().goals_canceling) == 1
        status, result, _ = client.result(handle, 30.0)
    finally:
        release(gate)
    assert status == GoalStatus.STATUS_CANCELED
    assert result.error_code == ErrorCode.CANCELLED and not result.success
    assert 'cancelled by the client' in result.message
    assert result.summary.iterations <= HOLD_AT + 1
    assert max(m.iteration for _, m in feedback) <= HOLD_AT + 1
    assert client.spin_until(lambda: node.workers['arm'].state() == ('', 0))


@pytest.mark.slow
def test_cancel_a_queued_goal_is_answered_at_once(setup):
    from action_msgs.msg import GoalStatus
    node, client, gate = setup
    hold(gate)
    try:
        running, feedback = client.send('arm', arm_goal(node))
        client.parked(feedback)
        queued, queued_feedback = client.send('arm', arm_goal(node))
        assert queued.accepted and node.workers['arm'].state()[1] == 1
        cancel = queued.cancel_goal_async()
        assert client.spin_until(cancel.done)
        # Answered while the first solve is still parked.
        status, result, _ = client.result(queued, 30.0)
        assert node.workers['arm'].state()[0] == running_solve(feedback)
    finally:
        release(gate)
    assert status == GoalStatus.STATUS_CANCELED and not queued_feedback
    assert result.error_code == ErrorCode.CANCELLED
    assert 'before it started (cancelled by the client)' in result.message
    status, result, _ = client.result(running)
    assert status == GoalStatus.STATUS_SUCCEEDED and result.success, result.message


def running_solve(feedback):
    return feedback[0][1].solve_id


@pytest.mark.slow
def test_goal_is_rejected_when_the_queue_is_full(setup):
    from rclpy.parameter import Parameter
    node, client, gate = setup
    assert node.set_parameters([Parameter('queue_depth', value=0)])[0].successful
    hold(gate)
    try:
        running, feedback = client.send('arm', arm_goal(node))
        client.parked(feedback)
        rejected, _ = client.send('arm', arm_goal(node))
        assert not rejected.accepted
        last_error = node.status_msg('arm').last_error
        assert 'BUSY' in last_error and running_solve(feedback) in last_error
        # The service stays, with the same semantics: BUSY answered at once.
        from mctraj_msgs.srv import PlanTrajectory
        service = client.node.create_client(PlanTrajectory, f'{NODE}/plan')
        assert service.wait_for_service(timeout_sec=60.0)
        answer = service.call_async(PlanTrajectory.Request(robot='arm',
                                                           goal=pose_stamped(arm_goal(node))))
        assert client.spin_until(answer.done)
        assert answer.result().error_code == ErrorCode.BUSY
    finally:
        release(gate)
        node.set_parameters([Parameter('queue_depth', value=2)])
    status, result, _ = client.result(running)
    assert result.success, result.message


@pytest.mark.slow
def test_action_across_processes(ros_context, tmp_path):
    from action_msgs.msg import GoalStatus

    namespace = f'{NAMESPACE}_remote'
    command = _planner_node() + [
        '--ros-args', '--params-file', str(ROOT / 'config' / 'planner.yaml'),
        '-p', 'robots:=[arm]', '-p', f'robots.arm.settings:={write_arm21(tmp_path)}',
        '-p', 'log.enabled:=false', '-p', 'timeout:=3600.0', '-r', f'__ns:={namespace}']
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, env=_env())
    client = None
    try:
        client = Client(ros_context, f'{namespace}/mctraj_planner', 'test_remote_action')
        model = mechanism.load_robot(write_arm21(tmp_path))
        handle, feedback = client.send('arm', mechanism.default_goal(model))
        assert handle.accepted
        status, result, arrived = client.result(handle)
        assert status == GoalStatus.STATUS_SUCCEEDED and result.success, result.message
        assert feedback and max(t for t, _ in feedback) <= arrived
        assert feedback[-1][1].iteration == result.summary.iterations
    finally:
        if client is not None:
            client.close()
        process.send_signal(signal.SIGINT)
        try:
            output, _ = process.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            output, _ = process.communicate()
    assert process.returncode == 0, output


@pytest.mark.slow
def test_mctraj_call_shows_progress_on_a_terminal_and_ctrl_c_cancels(setup):
    """``mctraj call`` in a pseudo-terminal: progress lines, then SIGINT cancels the goal."""
    import pty
    import select

    node, client, gate = setup
    mctraj = pathlib.Path(sys.executable).with_name('mctraj')
    hold(gate)
    controller, terminal = pty.openpty()
    process = subprocess.Popen([str(mctraj), 'call', '--robot', 'arm', '--node', NODE,
                                '--wait', '60'], stdin=terminal, stdout=terminal,
                               stderr=terminal, env=_env())
    os.close(terminal)
    seen = b''

    def read_until(needle, timeout=60.0):
        nonlocal seen
        deadline = time.monotonic() + timeout
        while needle not in seen and time.monotonic() < deadline:
            ready, _, _ = select.select([controller], [], [], 0.1)
            if ready:
                try:
                    seen += os.read(controller, 4096)
                except OSError:  # the terminal closed: the process ended
                    break
        return needle in seen

    try:
        assert read_until(f'iteration {HOLD_AT:4d}'.encode()), seen.decode(errors='replace')
        assert b'\riteration    0' in seen and b'objective' in seen and b'inf_pr' in seen
        process.send_signal(signal.SIGINT)
        assert process.wait(60) == 1
        read_until(b'CANCELLED', 5.0)
    finally:
        release(gate)
        if process.poll() is None:
            process.kill()
            process.wait()
        os.close(controller)
    text = seen.decode(errors='replace')
    assert 'cancelled (Ctrl-C)' in text and 'CANCELLED' in text, text
    assert 'cancelled by the client' in text, text
    assert client.spin_until(lambda: node.workers['arm'].state() == ('', 0))


HELD_NODE = """
import functools, sys
from planner_doubles import HeldPlanner
from mctraj_planner.ros.node import PlannerNode, main
sys.exit(main(sys.argv, lambda: PlannerNode(planner_spec=functools.partial(HeldPlanner,
                                                                           sys.argv[1]))))
"""


@pytest.mark.slow
@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT])
def test_open_requests_are_answered_when_the_node_stops(ros_context, tmp_path, signum):
    """SIGTERM/SIGINT mid-solve: every open request answered, the log holds the real solve."""
    from mctraj_msgs.msg import PlannerStatus
    from mctraj_msgs.msg import SolverIteration
    from mctraj_msgs.srv import PlanTrajectory
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy

    from mctraj_planner.log.reader import read_log
    from mctraj_planner.ros.qos import profile

    gate = tmp_path / 'gate'
    gate.mkdir()
    hold(gate)
    namespace = f'{NAMESPACE}_stop_{signum}'
    arm = write_arm21(tmp_path)
    env = _env()
    env['PYTHONPATH'] = os.pathsep.join([str(ROOT / 'test'), env.get('PYTHONPATH', '')])
    process = subprocess.Popen(
        [sys.executable, '-c', HELD_NODE, str(gate), '--ros-args', '-p', 'robots:=[arm]',
         '-p', f'robots.arm.settings:={arm}', '-p', f'log_directory:={tmp_path / "logs"}',
         '-r', f'__ns:={namespace}'], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, env=env)
    client = None
    try:
        client = Client(ros_context, f'{namespace}/mctraj_planner', 'test_stop_client')
        iterations = []
        client.node.create_subscription(
            SolverIteration, f'{namespace}/mctraj_planner/iterations', iterations.append,
            QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
        statuses = []
        client.node.create_subscription(PlannerStatus, f'{namespace}/mctraj_planner/status',
                                        statuses.append, profile('status'))
        service = client.node.create_client(PlanTrajectory, f'{namespace}/mctraj_planner/plan')
        assert service.wait_for_service(timeout_sec=30.0)
        goal = mechanism.default_goal(mechanism.load_robot(arm))
        running = service.call_async(PlanTrajectory.Request(robot='arm',
                                                            goal=pose_stamped(goal)))
        assert client.spin_until(lambda: any(m.iteration == HOLD_AT for m in iterations), 60.0)
        queued = service.call_async(PlanTrajectory.Request(robot='arm',
                                                           goal=pose_stamped(goal)))
        goal_handle, _ = client.send('arm', goal)
        assert goal_handle.accepted
        result = goal_handle.get_result_async()
        # Signal only once the node holds both waiting requests: one that arrives after the
        # signal may find the node gone, and this test is about the open ones.
        assert client.spin_until(lambda: any(s.queue_length == 2 for s in statuses), 30.0)
        process.send_signal(signum)
        assert client.spin_until(lambda: running.done() and queued.done() and result.done(),
                                 60.0), 'an open request got no answer at shutdown'
    finally:
        release(gate)
        if client is not None:
            client.close()
        try:
            output, _ = process.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            process.kill()
            output, _ = process.communicate()
    assert process.returncode == 0, output
    answers = [running.result(), queued.result(), result.result().result]
    for answer in answers:
        assert answer.error_code == ErrorCode.CANCELLED, answer.message
        assert 'the planner shut down' in answer.message
    solved = running.result().summary
    assert solved.iterations >= HOLD_AT and solved.wall_time > 0.0
    logged = {s.solve_id: s for path in (tmp_path / 'logs').glob('*.mcap')
              for s in read_log(path).solves}
    record = logged[solved.solve_id]
    assert record.summary.iterations == solved.iterations
    assert record.summary.wall_time == solved.wall_time
    assert record.summary.error_code == ErrorCode.CANCELLED


# --------------------------------------------------------------------------- robot_description


@pytest.mark.slow
def test_robot_from_a_robot_description_topic(ros_context, tmp_path):
    from mctraj_msgs.msg import PlannerStatus
    from mctraj_msgs.srv import PlanTrajectory
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from mctraj_planner.ros import qos
    from mctraj_planner.ros.node import PlannerNode

    gate = tmp_path / 'gate'
    gate.mkdir()
    settings = tmp_path / 'chain.yaml'
    settings.write_text('knots: 21\n')
    namespace = f'{NAMESPACE}_description'
    topic = f'{namespace}/robot_description'
    node = PlannerNode(
        planner_spec=functools.partial(HeldPlanner, str(gate)), context=ros_context,
        namespace=namespace, parameter_overrides=[
            Parameter('robots', value=['chain']), Parameter('log.enabled', value=False),
            Parameter('robots.chain.settings', value=str(settings)),
            Parameter('robots.chain.robot_description_topic', value=topic)])
    publisher_node = rclpy.create_node('test_description_publisher', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    executor.add_node(publisher_node)

    def spin_until(predicate, timeout=60.0):
        return node_harness.spin_until(executor, predicate, timeout)

    def call(**fields):
        future = service.call_async(PlanTrajectory.Request(
            robot='chain', goal=pose_stamped((0.2, 0.1, 0.6)), **fields))
        return future

    try:
        status = node.status_msg('chain')
        assert status.state == PlannerStatus.STATE_WAITING
        assert status.state_text == f'waiting for robot_description on {topic}'
        assert 'chain' not in node.models and 'chain' not in node.workers
        service = publisher_node.create_client(PlanTrajectory, f'{namespace}/mctraj_planner/plan')
        assert service.wait_for_service(timeout_sec=60.0)
        answer = call()
        assert spin_until(answer.done)
        assert answer.result().error_code == ErrorCode.BUSY
        assert f'waiting for robot_description on {topic}' in answer.result().message
        # Transient local, as robot_state_publisher offers it.
        publisher = publisher_node.create_publisher(String, topic,
                                                    qos.profile('robot_description'))
        urdf = CHAIN_URDF.read_text()
        publisher.publish(String(data=urdf))
        assert spin_until(lambda: 'chain' in node.workers and node.workers['chain'].pid)
        worker = node.workers['chain']
        assert node.models['chain'].nj == 5 and worker.model.nj == 5
        assert node.status_msg('chain').state == PlannerStatus.STATE_IDLE
        first_pid = worker.pid
        # A different description while a solve runs: that solve ends on the old model,
        # the process is rebuilt before the next one.
        hold(gate)
        running = call()
        assert spin_until(lambda: worker.state()[0])
        shorter = urdf_without_last_joint(urdf)
        publisher.publish(String(data=shorter))
        assert spin_until(lambda: node.models['chain'].nj == 4)
        assert worker.pid == first_pid and worker.model.nj == 5
        release(gate)
        assert spin_until(running.done, SOLVE_WAIT)
        assert running.result().error_code != ErrorCode.INTERNAL, running.result().message
        assert len(running.result().summary.solve_id) and worker.restarts == 0
        assert spin_until(lambda: worker.pid not in (None, first_pid) and worker.model.nj == 4)
        # Requests now see the 4-joint robot.
        refused = call(start=JointState(name=['joint5'], position=[0.0]))
        assert spin_until(refused.done)
        assert refused.result().error_code == ErrorCode.INVALID_REQUEST
        assert 'unknown joint(s) joint5' in refused.result().message
    finally:
        release(gate)
        executor.shutdown()
        node.destroy_node()
        publisher_node.destroy_node()


def urdf_without_last_joint(urdf):
    """Return the chain's URDF without its last moving joint and what hangs on it."""
    import xml.etree.ElementTree as ElementTree
    root = ElementTree.fromstring(urdf)
    moving = [j for j in root.findall('joint') if j.get('type') != 'fixed']
    dropped = {moving[-1].find('child').get('link')}
    root.remove(moving[-1])
    for joint in list(root.findall('joint')):
        if joint.find('parent').get('link') in dropped:
            dropped.add(joint.find('child').get('link'))
            root.remove(joint)
    for link in root.findall('link'):
        if link.get('name') in dropped:
            root.remove(link)
    return ElementTree.tostring(root, encoding='unicode')


# --------------------------------------------------------------------------- diagnostics


def test_diagnostics_show_a_worker_restart_as_warn_then_ok(ros_context):
    from diagnostic_msgs.msg import DiagnosticArray
    from diagnostic_msgs.msg import DiagnosticStatus
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from mctraj_planner.ros import qos
    from mctraj_planner.ros.node import PlannerNode

    namespace = f'{NAMESPACE}_diagnostics'
    node = PlannerNode(context=ros_context, namespace=namespace, parameter_overrides=[
        Parameter('robots', value=['acrobot']), Parameter('log.enabled', value=False),
        Parameter('diagnostics.restart_warn_period', value=2.0)])
    listener = rclpy.create_node('test_diagnostics_listener', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    executor.add_node(listener)
    name = f'{namespace}/mctraj_planner: acrobot'
    received = []
    listener.create_subscription(
        DiagnosticArray, '/diagnostics',
        lambda msg: received.extend((time.monotonic(), s) for s in msg.status if s.name == name),
        qos.profile('diagnostics'))

    def spin_until(predicate, timeout=30.0):
        return node_harness.spin_until(executor, predicate, timeout)

    def latest(since):
        mine = [s for t, s in received if t > since]
        return mine[-1] if mine else None

    def values(status):
        return {kv.key: kv.value for kv in status.values}

    try:
        worker = node.workers['acrobot']
        assert worker.wait_ready(30.0)
        start = time.monotonic()
        assert spin_until(lambda: latest(start) and latest(start).level == DiagnosticStatus.OK)
        ok = latest(start)
        assert values(ok)['worker_alive'] == 'true'
        assert values(ok)['worker_pid'] == str(worker.pid)
        assert values(ok)['restarts'] == '0' and values(ok)['log_writer'] == 'off'
        assert ok.hardware_id == 'acrobot' and ok.message == 'ok'
        os.kill(worker.pid, signal.SIGKILL)
        crashed = time.monotonic()
        assert spin_until(lambda: latest(crashed) and 'restarted' in latest(crashed).message)
        warn = latest(crashed)
        assert warn.level == DiagnosticStatus.WARN and values(warn)['restarts'] == '1'
        assert spin_until(lambda: latest(crashed).level == DiagnosticStatus.OK)
        back = latest(crashed)
        assert values(back)['worker_alive'] == 'true' and values(back)['restarts'] == '1'
        assert values(back)['worker_pid'] == str(worker.pid)
    finally:
        executor.shutdown()
        node.destroy_node()
        listener.destroy_node()


def test_diagnostic_levels():
    from diagnostic_msgs.msg import DiagnosticStatus
    from mctraj_msgs.msg import SolveSummary

    from mctraj_planner.ros.diagnostics import robot_status

    healthy = {'alive': True, 'pid': 42, 'restarts': 0, 'last_restart': None, 'fatal': '',
               'current': '', 'queue_length': 0}
    status = robot_status('n: arm', 'arm', healthy, now=100.0, last_summary=SolveSummary(
        solve_id='arm-1', wall_time=1.25, iterations=17))
    assert status.level == DiagnosticStatus.OK
    values = {kv.key: kv.value for kv in status.values}
    assert (values['last_solve_id'], values['last_solve_time'], values['last_iterations']) == (
        'arm-1', '1.250', '17')
    restarted = dict(healthy, restarts=1, last_restart=50.0)
    assert robot_status('n', 'arm', restarted, now=100.0).level == DiagnosticStatus.WARN
    assert robot_status('n', 'arm', restarted, now=105.0,
                        restart_warn_period=60.0).level == DiagnosticStatus.WARN
    assert robot_status('n', 'arm', restarted, now=105.0,
                        restart_warn_period=10.0).level == DiagnosticStatus.OK
    log_error = robot_status('n', 'arm', healthy, now=1.0, log_error='disk full')
    assert log_error.level == DiagnosticStatus.ERROR and 'disk full' in log_error.message
    assert {kv.key: kv.value for kv in log_error.values}['log_writer'] == 'error'
    fatal = robot_status('n', 'arm', dict(healthy, alive=False, fatal='bad URDF'), now=1.0)
    assert fatal.level == DiagnosticStatus.ERROR
    dying = robot_status('n', 'arm', dict(healthy, alive=False, start_error='exit code 3'),
                         now=1.0)
    assert dying.level == DiagnosticStatus.ERROR and 'exit code 3' in dying.message, dying
    waiting = robot_status('n', 'arm', None, now=1.0, waiting='waiting for robot_description')
    assert waiting.level == DiagnosticStatus.WARN and 'waiting' in waiting.message
