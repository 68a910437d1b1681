# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
README promises of the node not checked elsewhere (issue 13), against one real node.

The node plans the arm on 21 knots (real solves in its worker) under a
namespace of this process, with the parameters the promises are about:
``qos_overrides`` for the arm's ``joint_trajectory``, ``status_rate`` 4 Hz,
``constrain_goal_orientation`` true, ``max_goal_rate`` 0.25 Hz and
``log.enabled`` false.
"""

import math
import os
import statistics
import threading
import time

from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import quaternion
from mctraj_planner.core import urdf
from node_harness import NodeHarness
from node_harness import own_context
from node_harness import Recorder
from node_harness import start_planner_node
import numpy as np
from planner_doubles import SOLVE_TIMEOUT
from planner_doubles import SOLVE_WAIT
import pytest
from test_node import pose_stamped
from test_node import write_arm21

pytestmark = pytest.mark.ros

NAMESPACE = f'/promises_test_{os.getpid()}'
NODE = f'{NAMESPACE}/mctraj_planner'
STATUS_RATE = 4.0
# Slow enough that the burst's three goals, sent once the first goal's solve is seen to
# run, always arrive within 1 / MAX_GOAL_RATE of its start, however loaded the machine.
MAX_GOAL_RATE = 0.25
# Goals of the burst: end-effector positions of these arm angles (degrees), all reachable.
BURST_ANGLES = ([10, 40, 70, -50, 60, 20], [20, 30, 80, -60, 70, 30],
                [-10, 35, 75, -55, 65, 25], [15, 45, 85, -65, 75, 35])


def stamp_seconds(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def solve_starts(statuses):
    """Return solve id -> stamp of the first status that shows it running."""
    started = {}
    for msg in statuses:
        if msg.current_solve_id and msg.current_solve_id not in started:
            started[msg.current_solve_id] = stamp_seconds(msg)
    return started


class Promises(NodeHarness):
    """The node, its executor thread and a client node with recorders."""

    SPIN_TIMEOUT = 30.0

    def __init__(self, context, node, log_dir):
        from geometry_msgs.msg import PoseStamped
        from mctraj_msgs.msg import PlannerStatus
        from mctraj_msgs.msg import SolverIteration
        from rclpy.qos import DurabilityPolicy
        from rclpy.qos import QoSProfile
        from rclpy.qos import ReliabilityPolicy
        from trajectory_msgs.msg import JointTrajectory

        super().__init__(context, node, 'promises_client')
        self.log_dir = log_dir
        self.status = Recorder(self.client, PlannerStatus, f'{NODE}/status', QoSProfile(depth=50))
        self.iterations = Recorder(self.client, SolverIteration, f'{NODE}/iterations',
                                   QoSProfile(depth=500,
                                              reliability=ReliabilityPolicy.BEST_EFFORT))
        # The overridden publisher is volatile: a volatile subscriber matches it.
        self.trajectories = Recorder(self.client, JointTrajectory, f'{NODE}/arm/joint_trajectory',
                                     QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE,
                                                durability=DurabilityPolicy.VOLATILE))
        self.goal = self.client.create_publisher(PoseStamped, f'{NODE}/arm/goal', 10)
        assert self.spin_until(lambda: self.goal.get_subscription_count() > 0
                               and self.trajectories.subscription.get_publisher_count() > 0)

    def idle(self):
        current, queued = self.node.workers['arm'].state()
        return not current and not queued


@pytest.fixture(scope='module')
def promises(tmp_path_factory):
    folder = tmp_path_factory.mktemp('promises')
    log_dir = folder / 'logs'
    overrides = f'qos_overrides.{NODE}/arm/joint_trajectory.publisher'
    with own_context() as context:
        node = start_planner_node(context, NAMESPACE, {
            'robots': ['arm'], 'robots.arm.settings': str(write_arm21(folder)),
            'log.enabled': False, 'log_directory': str(log_dir),
            f'{overrides}.durability': 'volatile', f'{overrides}.depth': 3,
            'status_rate': STATUS_RATE, 'constrain_goal_orientation': True,
            'max_goal_rate': MAX_GOAL_RATE,
            # Plans must not fail for a slow (shared) machine: the longest time limit.
            'timeout': 3600.0})
        harness = Promises(context, node, log_dir)
        try:
            yield harness
        finally:
            harness.close()


def test_qos_overrides_change_only_the_named_publisher(promises):
    from rclpy.qos import DurabilityPolicy
    from rclpy.qos import ReliabilityPolicy

    def endpoint(topic):
        infos = promises.client.get_publishers_info_by_topic(f'{NODE}/arm/{topic}')
        return infos[0].qos_profile if infos else None

    topics = ('joint_trajectory', 'link_poses', 'markers')
    assert promises.spin_until(lambda: all(endpoint(topic) for topic in topics))
    overridden = endpoint('joint_trajectory')
    assert overridden.durability == DurabilityPolicy.VOLATILE, overridden
    assert overridden.reliability == ReliabilityPolicy.RELIABLE, overridden
    # The override must not leak into the publishers created after it (it did: rclpy
    # wrote it into the one profile object the three shared).
    for topic in topics[1:]:
        assert endpoint(topic).durability == DurabilityPolicy.TRANSIENT_LOCAL, topic


def test_status_comes_at_status_rate_while_idle(promises):
    """Idle statuses of the robot, by their stamps: the median spacing is 1 / status_rate."""
    from mctraj_msgs.msg import PlannerStatus

    assert promises.spin_until(promises.idle, SOLVE_WAIT)
    since = time.monotonic()

    def idle_statuses():
        return [m for m in promises.status.messages(since)
                if m.robot == 'arm' and m.state == PlannerStatus.STATE_IDLE]

    assert promises.spin_until(lambda: len(idle_statuses()) >= 9, 30.0)
    stamps = [stamp_seconds(m) for m in idle_statuses()]
    spacing = statistics.median(np.diff(stamps))
    print(f'status spacing: median {spacing:.3f} s at status_rate {STATUS_RATE} Hz')
    assert spacing == pytest.approx(1.0 / STATUS_RATE, rel=0.2), np.diff(stamps)


def test_topic_goal_orientation_is_imposed_and_nothing_is_logged(promises):
    import pinocchio

    model = promises.node.models['arm']
    poses = kinematics.forward_kinematics(model, np.deg2rad(model.settings['goal_angles_deg']))
    goal = kinematics.end_effector_position(model, poses)
    attitude = poses[model.ee_body, 3:]  # w, x, y, z
    since = time.monotonic()
    promises.goal.publish(pose_stamped(goal, 'world', (*attitude[1:], attitude[0])))
    assert promises.spin_until(lambda: promises.trajectories.messages(since), SOLVE_WAIT)
    final = np.array(promises.trajectories.messages(since)[-1].points[-1].positions)
    data = model.pin_model.createData()
    pinocchio.forwardKinematics(model.pin_model, data, urdf.to_pinocchio_q(model, final))
    gap = float(np.linalg.norm(pinocchio.log3(
        quaternion.rotmat(attitude).T @ data.oMi[model.ee_body + 1].rotation)))
    print(f'topic goal with constrain_goal_orientation: attitude {gap:.2e} rad off')
    assert gap <= 2.0 * math.asin(float(model.settings['goal_tolerance']))
    # log.enabled false: no log directory in use and no file written.
    assert promises.spin_until(promises.idle, 30.0)
    assert promises.node.log_directory is None
    assert not promises.log_dir.exists() or not any(promises.log_dir.iterdir())


def test_goals_faster_than_max_goal_rate_are_coalesced(promises):
    """
    A goal starts; three more at once: the middle two are dropped, the last starts later.

    The second solve starts no earlier than 1 / max_goal_rate after the first
    goal was sent (status stamps, node wall clock, against this process's
    wall clock at publishing) and its plan reaches the last goal.
    """
    model = promises.node.models['arm']
    assert promises.spin_until(promises.idle, SOLVE_WAIT)
    # A goal that started a solve less than 1 / max_goal_rate ago (another test's) would
    # hold back the first goal too: wait until the last start is older.
    last = max(solve_starts(promises.status.messages()).values(), default=0.0)
    assert promises.spin_until(lambda: time.time() > last + 1.0 / MAX_GOAL_RATE, 60.0)
    goals = [kinematics.end_effector_position(
        model, kinematics.forward_kinematics(model, np.deg2rad(angles)))
        for angles in BURST_ANGLES]
    since, sent = time.monotonic(), time.time()
    promises.goal.publish(pose_stamped(goals[0]))
    assert promises.spin_until(lambda: solve_starts(promises.status.messages(since)), 30.0)
    for goal in goals[1:]:
        promises.goal.publish(pose_stamped(goal))

    def reached_last():
        for msg in promises.trajectories.messages(since):
            final = np.array(msg.points[-1].positions)
            end = kinematics.end_effector_position(
                model, kinematics.forward_kinematics(model, final))
            if np.linalg.norm(end - goals[-1]) <= 1e-4:
                return True
        return False

    assert promises.spin_until(reached_last, SOLVE_WAIT), 'no plan to the last goal'
    assert promises.spin_until(promises.idle, 30.0)
    started = solve_starts(promises.status.messages(since))
    print(f'goal burst: solves started at {[t - sent for t in started.values()]} s')
    assert len(started) == 2, f'solves started for 4 goals: {started}'
    second = sorted(started.values())[1]
    assert second >= sent + 1.0 / MAX_GOAL_RATE, (second - sent)


class DyingPlanner:
    """A planner whose process dies while it starts (before the worker is ready)."""

    def __init__(self):
        os._exit(3)


def test_restart_back_off_schedule_is_the_readme_one():
    """0 after a child that was ready; 0.5, 1, 2, 4, 8 s, then 10 s after failed starts."""
    from mctraj_planner.ros.worker_child import restart_delay

    assert [restart_delay(n) for n in range(9)] == [0.0, 0.5, 1.0, 2.0, 4.0, 8.0,
                                                    10.0, 10.0, 10.0]
    assert restart_delay(10 ** 6) == 10.0


# Children that die at start observed by the worker test (3 restarts: 0.5 + 1 + 2 s).
DYING_RESTARTS = 3


def test_restarts_wait_the_schedule_after_children_that_die_at_start(monkeypatch):
    """
    The worker asks :func:`restart_delay` with its failure count and waits that long.

    Every restart and every spawn of a real worker is recorded (no timing is
    guessed): the failure counts asked for are exactly 1, 2, 3; each new child
    is started at ``last_restart + restart_delay(failures)`` (the worker's own
    clock reading at the restart) or later, never earlier.
    """
    from mctraj_planner.ros import worker as worker_module
    from mctraj_planner.ros import worker_child

    asked, spawns = [], []
    spawned = threading.Condition()
    real_delay, real_spawn = worker_child.restart_delay, worker_child.SolverProcess.spawn

    def recorded_delay(failures):
        asked.append(failures)
        return real_delay(failures)

    def recorded_spawn(self, model):
        with spawned:
            spawns.append((time.monotonic(), self.restart_at, self.last_restart))
            spawned.notify_all()
        real_spawn(self, model)

    monkeypatch.setattr(worker_child, 'restart_delay', recorded_delay)
    monkeypatch.setattr(worker_child.SolverProcess, 'spawn', recorded_spawn)
    worker = worker_module.RobotWorker(mechanism.load_robot('acrobot'), lambda *args: None,
                                       planner_spec=DyingPlanner)
    worker.start()
    try:
        with spawned:
            done = spawned.wait_for(lambda: len(spawns) > DYING_RESTARTS, 120.0)
        assert worker.wait_ready(0.0) is False
    finally:
        worker.stop()
    assert done, f'spawns seen: {spawns}'
    print(f'spawns after each restart, s: '
          f'{[round(t - last, 3) for t, _, last in spawns[1:DYING_RESTARTS + 1]]}')
    assert asked[:DYING_RESTARTS] == [1, 2, 3]
    for failures, (t, restart_at, last) in zip(asked, spawns[1:DYING_RESTARTS + 1]):
        assert restart_at - last == pytest.approx(real_delay(failures), abs=1e-9)
        assert t >= restart_at, (failures, t - last)


def test_requests_are_refused_at_once_while_the_worker_dies_at_start(tmp_path):
    """
    A child that dies before it is ready: waiting and new jobs get ``INTERNAL`` at once.

    Jobs submitted before the worker starts wait for its first child, which
    dies at start (``StartGatedPlanner`` while ``<gate>/die`` exists): each is
    answered ``INTERNAL`` naming the robot and the exit, and a job submitted
    then is refused the same way. The worker keeps retrying; once the file is
    gone a child starts, and the next job reaches the planner (which checks it
    and answers ``SOLVER_FAILED``: the double runs no solve).
    """
    import functools

    from mctraj_planner.core.types import PlanRequest
    from mctraj_planner.errors import ErrorCode
    from mctraj_planner.errors import MctrajError
    from mctraj_planner.ros.job_queue import Job
    from mctraj_planner.ros.worker import RobotWorker
    from planner_doubles import NOT_SOLVED
    from planner_doubles import StartGatedPlanner

    (tmp_path / 'die').touch()
    answers = {}
    answered = threading.Condition()

    def on_finished(job, outcome):
        with answered:
            answers[job.solve_id] = outcome
            answered.notify_all()

    def job(solve_id, source='service'):
        return Job(request=PlanRequest(robot='acrobot', goal_position=np.array([0.0, 0.0, 1.0]),
                                       solve_id=solve_id, timeout=SOLVE_TIMEOUT), source=source)

    worker = RobotWorker(mechanism.load_robot('acrobot'), on_finished, queue_depth=2,
                         planner_spec=functools.partial(StartGatedPlanner, str(tmp_path)))
    waiting = [job('queued-1'), job('queued-2'), job('goal-1', source='topic')]
    for each in waiting:
        worker.submit(each)
    worker.start()
    try:
        with answered:
            assert answered.wait_for(lambda: len(answers) == len(waiting), 90.0), answers
        for each in waiting:
            outcome = answers[each.solve_id]
            assert isinstance(outcome, MctrajError), (each.solve_id, outcome)
            assert outcome.code == ErrorCode.INTERNAL, outcome
            assert 'solver process of acrobot is not running' in outcome.message, outcome
            assert 'exit code 3' in outcome.message, outcome
        assert worker.health()['start_error'].endswith('exit code 3')
        with pytest.raises(MctrajError) as refused:
            worker.submit(job('new-1'))
        assert refused.value.code == ErrorCode.INTERNAL
        assert 'exit code 3' in refused.value.message, refused.value.message
        assert 'new-1' not in answers
        os.remove(tmp_path / 'die')
        assert worker.wait_ready(120.0), worker.health()
        assert worker.health()['start_error'] == ''
        worker.submit(job('after-1'))
        with answered:
            assert answered.wait_for(lambda: 'after-1' in answers, 90.0), answers
        outcome = answers['after-1']
        assert getattr(outcome, 'code', None) == ErrorCode.SOLVER_FAILED, outcome
        assert outcome.message == NOT_SOLVED
        assert worker.restarts >= 1
    finally:
        worker.stop()


def test_a_log_write_error_is_appended_to_last_error(ros_context, tmp_path, monkeypatch):
    """
    README: ``last_error`` is ``<solve id>: <CODE>: <message>``, an MCAP write error after ' | '.

    The node's workers check requests and run no solve (``CheckingPlanner``:
    a valid request ends ``SOLVER_FAILED`` once its solve started); every
    record the node writes for that solve fails as a full disk would.
    """
    from mctraj_msgs.srv import PlanTrajectory

    from mctraj_planner.errors import ErrorCode
    from planner_doubles import CheckingPlanner
    from planner_doubles import NOT_SOLVED

    disk_full = 'No space left on device (test)'
    namespace = f'{NAMESPACE}_log_error'
    node = start_planner_node(ros_context, namespace, {
        'robots': ['acrobot'], 'log_directory': str(tmp_path)}, planner_spec=CheckingPlanner)
    harness = NodeHarness(ros_context, node, 'log_error_client')
    written = []
    solve_log = node._log._log  # the node's SolveLog (behind its NodeLog)

    def failing(method):
        def write(*args, **kwargs):
            written.append(method)
            solve_log.last_error = disk_full
            return False
        return write

    try:
        for method in ('begin_solve', 'iteration', 'end_solve'):
            monkeypatch.setattr(solve_log, method, failing(method))
        service = harness.client.create_client(PlanTrajectory,
                                               f'{namespace}/mctraj_planner/plan')
        assert service.wait_for_service(timeout_sec=60.0)
        future = service.call_async(PlanTrajectory.Request(
            robot='acrobot', goal=pose_stamped((0.0, 0.0, 1.0))))
        assert harness.spin_until(future.done, SOLVE_WAIT), 'no answer'
        response = future.result()
        assert response.error_code == ErrorCode.SOLVER_FAILED, response.message
        solve_id = response.summary.solve_id
        assert 'begin_solve' in written and 'end_solve' in written
        parts = node.status_msg('acrobot').last_error.split(' | ')
        assert parts == [f'{solve_id}: SOLVER_FAILED: {NOT_SOLVED}',
                         f'MCAP log of {solve_id}: {disk_full}'], parts
    finally:
        harness.close()
