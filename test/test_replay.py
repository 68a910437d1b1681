# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
``mctraj replay``: listing, --json, --plots, --publish, --resolve and bad files.

The logs are written by the tests themselves: synthetic solves (log_samples)
for everything but ``--resolve``, which needs a real solve of the arm on 21
knots so that re-running it can reproduce it.
"""

import io
import json
import os
from pathlib import Path
import subprocess
import sys

import log_samples
from mctraj_planner.cli import main
from mctraj_planner.log.plan_record import record_plan
from mctraj_planner.log.reader import read_log
from mctraj_planner.log.schema import topic_name
from mctraj_planner.log.writer import SolveLog
import numpy as np
import pytest
import strict_mcap
from test_cli import check_summary_keys

TEST_DIR = Path(__file__).resolve().parent
ROOT = TEST_DIR.parent
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'
TICK_NS = 10_000_000  # 10 ms between logged messages
# A topic prefix of this test run only, so that nodes of concurrent test runs on the same
# DDS domain never mix with the replayed topics.
NAMESPACE = f'/replay_test_{os.getpid()}/mctraj_planner'


class TickClock:
    """Log times 10 ms apart, so --publish has a known timing to reproduce."""

    def __init__(self):
        self.now = 1_800_000_000_000_000_000

    def __call__(self):
        self.now += TICK_NS
        return self.now


@pytest.fixture(scope='module')
def samples():
    model = log_samples.robot_model('arm')
    return [log_samples.solve_records(model, seed=k, iterations=8) for k in range(3)]


@pytest.fixture(scope='module')
def log_dir(tmp_path_factory, samples):
    """Two rotated files (2 + 1 solves) of synthetic arm solves."""
    directory = tmp_path_factory.mktemp('replay_logs')
    model = log_samples.robot_model('arm')
    with SolveLog(directory, max_solves=2, clock=TickClock(), namespace=NAMESPACE) as log:
        log.add_robot(model.name, model.urdf, model.settings)
        for sample in samples:
            assert log_samples.write_solve(log, sample), log.last_error
    return directory


def log_files(directory):
    return sorted(str(path) for path in Path(directory).glob('mctraj_*.mcap'))


def run_json(capsys, *argv):
    code = main(['replay', *argv, '--json'])
    captured = capsys.readouterr()
    lines = captured.out.strip().splitlines()
    assert len(lines) == 1, f'--json must print one line: {captured.out!r}'
    report = json.loads(lines[0])
    assert report['exit_code'] == code
    return code, report, captured.err


# --------------------------------------------------------------------------- listing


def test_listing_json(capsys, log_dir, samples):
    files = log_files(log_dir)
    code, report, _ = run_json(capsys, *files)
    assert code == 0
    assert [entry['solves'] for entry in report['files']] == [2, 1]
    assert all(entry['closed'] and not entry['recovered'] for entry in report['files'])
    assert [row['solve_id'] for row in report['solves']] == [
        sample['request'].solve_id for sample in samples]
    for row, sample in zip(report['solves'], samples):
        summary = sample['summary']
        goal = sample['request'].goal.pose.position
        check_summary_keys(row)
        assert row['robot'] == 'arm' and row['status'] == 'ok' and row['success'] is True
        assert row['iterations'] == summary.iterations
        assert row['wall_time_s'] == pytest.approx(summary.wall_time)
        assert row['cost'] == pytest.approx(summary.cost)
        assert row['goal'] == pytest.approx([goal.x, goal.y, goal.z])
        assert row['time'].startswith('2027-01-15T')


def test_listing_text_goes_to_stderr(capsys, log_dir, samples):
    code = main(['replay', *log_files(log_dir)])
    captured = capsys.readouterr()
    assert code == 0 and captured.out == ''
    for sample in samples:
        assert sample['request'].solve_id in captured.err
    assert '(closed)' in captured.err and 'cost' in captured.err


def test_plots(tmp_path, capsys, log_dir):
    code, report, _ = run_json(capsys, *log_files(log_dir), '--plots', str(tmp_path / 'png'))
    assert code == 0
    assert len(report['plots']) == 9
    for kind in ('convergence', 'torques', 'ee_path'):
        paths = sorted((tmp_path / 'png').glob(f'*_{kind}.png'))
        assert len(paths) == 3, kind
        for path in paths:
            assert path.read_bytes()[:8] == PNG_MAGIC and path.stat().st_size > 5000


# --------------------------------------------------------------------------- bad input


def test_truncated_corrupt_and_missing_files(tmp_path, capsys, log_dir, samples):
    good, second = log_files(log_dir)
    data = Path(good).read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:int(len(data) * 0.8)])
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'definitely not an mcap file\n' * 10)
    code, report, err = run_json(capsys, str(cut), str(junk), second,
                                 str(tmp_path / 'missing.mcap'))
    assert code == 3
    cut_entry, junk_entry, second_entry, missing_entry = report['files']
    assert cut_entry['recovered']
    assert any('truncated' in problem for problem in cut_entry['problems'])
    # Exactly what an independent reader (mcap's own) reads from the cut file.
    want = strict_mcap.expected_solves(strict_mcap.readable_messages(cut.read_bytes()))
    assert [(row['solve_id'], row['status'] != 'incomplete', row['iterations'])
            for row in report['solves'] if row['file'] == str(cut)] == [
        (solve_id, complete, iterations if not complete else samples[k]['summary'].iterations)
        for k, (solve_id, complete, iterations) in enumerate(want)]
    assert cut_entry['complete_solves'] == sum(complete for _, complete, _ in want) >= 1
    assert cut_entry['incomplete'] == [solve_id for solve_id, complete, _ in want
                                       if not complete]
    assert 'not an MCAP file' in junk_entry['error'] and str(junk) in junk_entry['error']
    assert second_entry['closed'] and second_entry['solves'] == 1
    assert 'cannot read' in missing_entry['error']
    assert f'error: {cut}: recovered {cut_entry["complete_solves"]} complete solves' in err
    assert str(junk) in err
    # What could be read is still listed.
    assert {row['file'] for row in report['solves']} == {str(cut), second}


def test_usage_errors(capsys, log_dir):
    files = log_files(log_dir)
    assert main(['replay', *files, '--rate', '0']) == 2
    assert '--rate' in capsys.readouterr().err
    assert main(['replay', *files, '--iter-tol', '-1']) == 2
    assert main(['replay', *files, '--discovery-wait', '-1']) == 2
    assert '--discovery-wait' in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(['replay'])
    assert info.value.code == 2
    capsys.readouterr()
    assert main(['replay', *files, '--publish', '--ros-args', '--no-such-ros-arg']) == 2
    assert 'bad ROS arguments' in capsys.readouterr().err


# --------------------------------------------------------------------------- --publish


@pytest.mark.ros
def test_publish_is_observed_by_a_subscriber(ros_context, spin_until, log_dir, samples):
    import rclpy
    from mctraj_msgs.msg import LinkTrajectory
    from mctraj_msgs.msg import PlanRequest
    from mctraj_msgs.msg import SolverIteration
    from mctraj_msgs.msg import SolveSummary
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from trajectory_msgs.msg import JointTrajectory
    from visualization_msgs.msg import MarkerArray

    node = rclpy.create_node('replay_listener', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    received = {'summary': [], 'iterations': [], 'joint_trajectory': []}
    latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    checked = [
        node.create_subscription(SolveSummary, topic_name('summary', namespace=NAMESPACE),
                                 lambda msg: received['summary'].append(msg), latched),
        node.create_subscription(JointTrajectory,
                                 topic_name('joint_trajectory', 'arm', NAMESPACE),
                                 lambda msg: received['joint_trajectory'].append(msg), latched),
        node.create_subscription(
            SolverIteration, topic_name('iterations', namespace=NAMESPACE),
            lambda msg, info: received['iterations'].append(
                (info['source_timestamp'] * 1e-9, msg)),
            QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)),
        node.create_subscription(LinkTrajectory, topic_name('link_poses', 'arm', NAMESPACE),
                                 lambda msg: None, latched),
        node.create_subscription(MarkerArray, topic_name('markers', 'arm', NAMESPACE),
                                 lambda msg: None, latched),
    ]
    env = dict(os.environ)
    proc = subprocess.Popen(
        [sys.executable, '-m', 'mctraj_planner', 'replay', *log_files(log_dir), '--publish',
         '--rate', '2', '--discovery-wait', '300', '--json'], stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, env=env, cwd=str(ROOT))
    # The replay starts once every topic it publishes has a subscriber (it sees its
    # side of each match). A best-effort message sent before the subscriber's side
    # has matched that publisher is lost, so the last subscription (the request's,
    # not checked) is made only once every checked subscription has matched: then
    # both sides of every checked topic are matched before the first message.
    out = err = ''
    try:
        matched = spin_until(executor, lambda: all(sub.get_publisher_count() for sub in checked)
                             or proc.poll() is not None, timeout=180.0)
        node.create_subscription(PlanRequest, topic_name('request', namespace=NAMESPACE),
                                 lambda msg: None, QoSProfile(depth=10))
        # Topics arrive on their own readers, in no order between them: wait for all.
        expected = {'summary': len(samples), 'joint_trajectory': len(samples),
                    'iterations': sum(len(sample['iterations']) for sample in samples)}
        done = spin_until(executor, lambda: proc.poll() is not None and all(
            len(received[key]) >= count for key, count in expected.items()), timeout=180.0)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
        executor.shutdown()
        node.destroy_node()
    assert matched and done, f'received {[(k, len(v)) for k, v in received.items()]}; {out}; {err}'
    assert proc.returncode == 0, err
    report = json.loads(out)
    n_messages = sum(len(s['iterations']) + 5 for s in samples)
    assert report['published']['messages'] == n_messages
    assert received['summary'] == [sample['summary'] for sample in samples]
    assert received['joint_trajectory'] == [sample['joint_trajectory'] for sample in samples]
    iterations = [msg for _, msg in received['iterations']]
    assert iterations == [msg for sample in samples for msg in sample['iterations']]
    # Logged 10 ms apart, replayed at --rate 2: each at least 5 ms after the one before,
    # however loaded the machine. The publisher's own write times (DDS source
    # timestamps), not when this test's executor got round to the callbacks.
    stamps = np.array([t for t, _ in received['iterations'][:8]])
    assert np.all(np.diff(stamps) >= TICK_NS * 1e-9 / 2 * 0.99), np.diff(stamps)
    assert report['published']['duration'] >= (n_messages - 3) * TICK_NS * 1e-9 / 2 * 0.8


# --------------------------------------------------------------------------- --resolve


@pytest.fixture(scope='module')
def real_solve(tmp_path_factory):
    """Solve the arm on 21 knots for real and log it as ``mctraj plan --mcap`` does."""
    from mctraj_planner.core import mechanism
    from mctraj_planner.core import settings as robot_settings
    from mctraj_planner.core.solve import Planner
    from mctraj_planner.core.types import PlanRequest

    model = log_samples.robot_model('arm')
    request = PlanRequest(robot='arm', goal_position=mechanism.default_goal(model), knots=21,
                          solve_id='arm-real-0001', timeout=3600.0)
    infos = []
    result = Planner().plan(request, on_iteration=infos.append)
    assert result.success, result.message
    path = tmp_path_factory.mktemp('real') / 'real.mcap'
    log = SolveLog.to_file(path)
    log.add_robot(model.name, model.urdf, robot_settings.thaw(model.settings))
    assert record_plan(log, request, result, model=model, iterations=infos), log.last_error
    assert log.close()
    (solve,) = read_log(path).solves
    records = {kind: getattr(solve, kind) for kind in
               ('request', 'iterations', 'joint_trajectory', 'link_poses', 'markers',
                'summary')}
    assert len(records['iterations']) == len(infos) and solve.markers.markers
    return model, result, path, records


def write_single(path, model, records):
    from mctraj_planner.core import settings as robot_settings

    log = SolveLog.to_file(path)
    log.add_robot(model.name, model.urdf, robot_settings.thaw(model.settings))
    assert log_samples.write_solve(log, records), log.last_error
    assert log.close()


@pytest.mark.slow
def test_resolve_reproduces_a_logged_solve(tmp_path, capsys, real_solve):
    model, result, path, records = real_solve
    assert read_log(path).solves[0].plan_request().knots == 21
    code, report, err = run_json(capsys, str(path), '--resolve')
    assert code == 0, err
    (row,) = report['resolve']
    assert row['ok'] and row['compared'], row['reasons']
    assert row['logged_status'] == row['new_status'] == 'ok'
    assert row['iteration_diff'] == 0
    assert row['max_traj_diff'] <= 1e-9
    assert row['cost_rel_diff'] <= 1e-9


@pytest.mark.slow
def test_resolve_flags_a_regression(tmp_path, capsys, real_solve):
    model, result, _, records = real_solve
    tampered = dict(records)
    summary = log_samples.canonical(records['summary'])
    summary.cost = summary.cost * 1.05
    summary.iterations = summary.iterations + 40
    tampered['summary'] = summary
    trajectory = log_samples.canonical(records['joint_trajectory'])
    positions = list(trajectory.points[10].positions)
    positions[0] += 0.1
    trajectory.points[10].positions = positions
    tampered['joint_trajectory'] = trajectory
    path = tmp_path / 'tampered.mcap'
    write_single(path, model, tampered)
    code, report, err = run_json(capsys, str(path), '--resolve')
    assert code == 1
    (row,) = report['resolve']
    assert not row['ok']
    reasons = ' '.join(row['reasons'])
    assert 'cost' in reasons and 'iterations' in reasons and 'joint-angle' in reasons
    assert row['max_traj_diff'] == pytest.approx(0.1, rel=1e-6)
    # Looser tolerances accept it.
    code, report, err = run_json(capsys, str(path), '--resolve', '--cost-rtol', '0.1',
                                 '--iter-tol', '50', '--traj-atol', '0.2')
    assert code == 0, report['resolve']


@pytest.mark.slow
def test_resolve_exits_1_on_a_status_change_alone(tmp_path, capsys, real_solve):
    """Only the status differs (logged as failed, re-solves ok): exit 1 and say so."""
    from mctraj_planner.errors import ErrorCode

    model, _, _, records = real_solve
    tampered = dict(records)
    summary = log_samples.canonical(records['summary'])
    summary.success = False
    summary.error_code = int(ErrorCode.SOLVER_FAILED)
    tampered['summary'] = summary
    path = tmp_path / 'status.mcap'
    write_single(path, model, tampered)
    code, report, _ = run_json(capsys, str(path), '--resolve', '--cost-rtol', '1',
                               '--iter-tol', '1000', '--traj-atol', '10')
    assert code == 1
    (row,) = report['resolve']
    assert not row['ok'] and row['reasons'] == ['status SOLVER_FAILED -> ok']


def test_iteration_log_times_span_the_solve(real_solve):
    """Log each iteration of ``plan --mcap`` when Ipopt reported it, not at the end."""
    _, result, path, records = real_solve
    (solve,) = read_log(path).solves
    times = [m.log_time for m in solve.messages]
    kinds = [m.kind for m in solve.messages]
    iteration_times = [t for t, kind in zip(times, kinds) if kind == 'iterations']
    assert times == sorted(times)
    elapsed = [msg.elapsed for msg in records['iterations']]
    assert [t - times[0] for t in iteration_times] == [int(e * 1e9) for e in elapsed]
    span = (times[-1] - times[0]) * 1e-9
    assert span == pytest.approx(result.stats.wall_time, abs=1e-6)
    assert (iteration_times[-1] - iteration_times[0]) * 1e-9 >= 0.5 * result.stats.wall_time


def test_an_unclosed_file_alone_exits_3_and_lists_its_incomplete_solve(
        tmp_path, capsys, samples):
    """A file cut off mid-solve (writer killed): listed, the partial solve named, exit 3."""
    stream = io.BytesIO()
    log = SolveLog.to_file(stream, clock=TickClock(), namespace=NAMESPACE)
    model = log_samples.robot_model('arm')
    assert log.add_robot(model.name, model.urdf, model.settings)
    assert log_samples.write_solve(log, samples[0])
    assert log.begin_solve(samples[1]['request'])
    for msg in samples[1]['iterations'][:3]:
        assert log.iteration(msg)
    path = tmp_path / 'unclosed.mcap'
    path.write_bytes(stream.getvalue())  # as a kill -9 leaves it: no summary section
    code, report, err = run_json(capsys, str(path))
    assert code == 3
    (entry,) = report['files']
    assert not entry['closed'] and entry['recovered'] and entry['error'] is None
    assert entry['solves'] == 2 and entry['complete_solves'] == 1
    assert [(row['solve_id'], row['status'], row['iterations']) for row in report['solves']] == [
        (samples[0]['request'].solve_id, 'ok', samples[0]['summary'].iterations),
        (samples[1]['request'].solve_id, 'incomplete', 3)]
    assert f'1 incomplete (no summary: {samples[1]["request"].solve_id})' in err
    assert 'not closed' in err


def test_publish_schedule_keeps_the_logged_pace_and_caps_pauses_between_solves():
    from mctraj_planner.log.reader import LoggedMessage
    from mctraj_planner.log.reader import LoggedSolve
    from mctraj_planner.ros import republish

    def solve(start_ns, offsets_ms):
        messages = [LoggedMessage('iterations', '/t', 'x/msg/Y', start_ns + int(ms * 1e6), 0,
                                  k, b'') for k, ms in enumerate(offsets_ms)]
        return LoggedSolve(path='p', index=0, messages=messages)

    hour = 3600 * 10**9
    solves = [solve(0, [0, 10, 30]), solve(hour, [0, 5]), solve(hour + 10**8, [0])]
    plan = republish.schedule(solves, rate=2.0)
    got = [round(offset, 9) for offset, _ in plan]
    gap = republish.MAX_SOLVE_GAP
    # Within a solve: logged spacing / rate. Between solves: the pause / rate, at most the cap.
    assert got == pytest.approx([0.0, 0.005, 0.015, 0.015 + gap, 0.0175 + gap,
                                 0.0175 + gap + (0.1 - 0.005) / 2])


def test_resolve_models_take_the_logged_robot_name(tmp_path):
    """A logged robot is rebuilt under its logged name, not its URDF's <robot name>."""
    from mctraj_planner.log import compare

    urdf = (Path(__file__).resolve().parent / 'data' / 'chain5.urdf').read_text()
    path = tmp_path / 'chain.mcap'
    log = SolveLog.to_file(path)
    assert log.add_robot('chain', urdf, {})
    assert log.close()
    models, notes = compare._logged_models([read_log(path)])
    assert not notes and list(models) == ['chain'] and models['chain'].name == 'chain'
