# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
MCAP solve logs: format, round trips, rotation, write errors, signals, recovery.

Round trips go through ``io.BytesIO`` and are checked three ways: the mcap
reader with mcap_ros2's decoder, rclpy's ``deserialize_message`` (via
``read_log``), and the independent decoder in ``cdr_decoder.py``.
"""

import errno
import io
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import cdr_decoder
import log_samples
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import mctraj_planner
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.log import cdr
from mctraj_planner.log import files as log_files
from mctraj_planner.log import schema as log_schema
from mctraj_planner.log.plan_record import record_plan
from mctraj_planner.log.reader import read_log
from mctraj_planner.log.schema import KIND_TYPES
from mctraj_planner.log.schema import message_definition
from mctraj_planner.log.schema import topic_name
from mctraj_planner.log.writer import SolveLog
import pytest
import strict_mcap
import yaml

TEST_DIR = Path(__file__).resolve().parent
KINDS = tuple(KIND_TYPES)


class FakeClock:
    """Log times 1000, 2000, ... ns, so every log_time can be asserted."""

    def __init__(self):
        self.now = 0

    def __call__(self):
        self.now += 1000
        return self.now


@pytest.fixture(scope='module')
def model():
    return log_samples.robot_model('arm')


@pytest.fixture(scope='module')
def samples(model):
    return [log_samples.solve_records(model, seed=k) for k in range(3)]


def expected_messages(samples, model=None):
    """
    (kind, message, log_time) in the order a SolveLog writes them, with FakeClock times.

    The robot description first (when ``model`` is given, as ``add_robot``
    writes it), then per solve the request, each iteration, and the results
    with the summary, which share the one time the solve ended.
    """
    from std_msgs.msg import String

    out = []
    now = 0
    if model is not None:
        now += 1000
        out.append(('robot_description', String(data=model.urdf), now))
    for sample in samples:
        now += 1000
        out.append(('request', sample['request'], now))
        for msg in sample['iterations']:
            now += 1000
            out.append(('iterations', msg, now))
        now += 1000
        out.extend((kind, sample[kind], now) for kind in
                   ('joint_trajectory', 'link_poses', 'markers', 'summary'))
    return out


def stamp_ns(msg, log_time):
    """Return the publish time the writer gives a message: its stamp, else its log time."""
    if not hasattr(msg, 'header') and not hasattr(msg, 'markers'):
        return log_time
    header = getattr(msg, 'header', None) or msg.markers[0].header
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


@pytest.fixture(scope='module')
def log_bytes(model, samples):
    """Write a closed log with three solves to memory; return its bytes."""
    stream = io.BytesIO()
    log = SolveLog.to_file(stream, clock=FakeClock())
    assert log.add_robot(model.name, model.urdf, model.settings)
    for sample in samples:
        assert log_samples.write_solve(log, sample), log.last_error
    assert log.close(), log.last_error
    assert log.last_error == '' and log.error_count == 0
    return stream.getvalue()


# --------------------------------------------------------------------------- format


def test_message_definitions_are_complete_and_rosbag2_shaped():
    for type_name in KIND_TYPES.values():
        text = message_definition(type_name)
        package, _, name = type_name.split('/')
        share = Path(log_schema._share_directory(package))
        assert text.startswith((share / 'msg' / f'{name}.msg').read_text()), type_name
        blocks = text.split('\n' + '=' * 80 + '\nMSG: ')
        names = [block.split('\n', 1)[0] for block in blocks[1:]]
        assert len(names) == len(set(names)), f'{type_name}: a dependency appears twice'
        assert all(name.count('/') == 1 for name in names), names
        # Every non-primitive field type of every block is defined in the text.
        defined = {f'{package}/{name}', *names}
        for dep_name, block in zip([f'{package}/{name}', *names], blocks):
            body = block if dep_name == f'{package}/{name}' else block.split('\n', 1)[1]
            for dep in log_schema._dependencies(body, dep_name.split('/')[0]):
                assert dep in defined, f'{type_name}: {dep} used but not defined'
    markers = message_definition('visualization_msgs/msg/MarkerArray')
    for dep in ('visualization_msgs/Marker', 'std_msgs/Header', 'builtin_interfaces/Time',
                'sensor_msgs/CompressedImage', 'visualization_msgs/UVCoordinate',
                'visualization_msgs/MeshFile', 'geometry_msgs/Pose'):
        assert f'\nMSG: {dep}\n' in markers, dep


def test_file_layout_profile_schemas_channels_and_summary(log_bytes, samples, model):
    reader = make_reader(io.BytesIO(log_bytes))
    assert reader.get_header().profile == 'ros2'
    summary = reader.get_summary()
    assert summary is not None and summary.statistics is not None
    schemas = {schema.name: schema for schema in summary.schemas.values()}
    assert set(schemas) == set(KIND_TYPES.values())
    for name, schema in schemas.items():
        assert schema.encoding == 'ros2msg'
        assert schema.data.decode() == message_definition(name)
    topics = {channel.topic: channel for channel in summary.channels.values()}
    assert set(topics) == {topic_name(kind, 'arm') for kind in KINDS}
    assert '/mctraj_planner/arm/joint_trajectory' in topics
    assert '/mctraj_planner/iterations' in topics
    for kind in KINDS:
        channel = topics[topic_name(kind, 'arm')]
        assert channel.message_encoding == 'cdr'
        assert summary.schemas[channel.schema_id].name == KIND_TYPES[kind]
        qos = yaml.safe_load(channel.metadata['offered_qos_profiles'])
        assert qos[0]['reliability'] == log_schema.TOPIC_QOS[kind]['reliability']
        assert qos[0]['durability'] == log_schema.TOPIC_QOS[kind]['durability']
        assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
    stats = summary.statistics
    assert stats.message_count == len(expected_messages(samples, model))
    assert stats.chunk_count >= len(samples)
    assert all(index.compression == 'zstd' for index in summary.chunk_indexes)
    assert all(index.message_index_offsets for index in summary.chunk_indexes)
    metadata = {record.name: record.metadata for record in reader.iter_metadata()}
    robot = metadata['mctraj_planner.robot.arm']
    assert robot['version'] == mctraj_planner.__version__
    assert robot['urdf'] == log_samples.robot_model('arm').urdf
    assert yaml.safe_load(robot['settings'])['knots'] == 51
    assert metadata['mctraj_planner']['version'] == mctraj_planner.__version__


# --------------------------------------------------------------------------- round trips


def test_roundtrip_mcap_ros2_decoder(log_bytes, samples, model):
    reader = make_reader(io.BytesIO(log_bytes), decoder_factories=[DecoderFactory()])
    got = list(reader.iter_decoded_messages(log_time_order=False))
    want = expected_messages(samples, model)
    assert len(got) == len(want)
    for i, ((kind, msg, log_time), item) in enumerate(zip(want, got)):
        assert item.channel.topic == topic_name(kind, 'arm'), i
        assert item.schema.name == KIND_TYPES[kind]
        assert item.message.log_time == log_time, (i, kind)
        assert item.message.publish_time == stamp_ns(msg, log_time)
        log_samples.assert_same(log_samples.to_plain(item.decoded_message),
                                log_samples.to_plain(msg), f'{kind}[{i}]')


def test_roundtrip_rclpy_through_read_log(log_bytes, samples):
    from rclpy.serialization import serialize_message

    log = read_log(log_bytes)
    assert not log.recovered and log.closed and log.problems == []
    assert log.robots['arm'].settings_dict()['knots'] == 51
    assert len(log.solves) == len(samples)
    for solve, sample in zip(log.solves, samples):
        assert solve.complete and solve.robot == 'arm'
        assert solve.solve_id == sample['request'].solve_id
        assert solve.request == sample['request']
        assert solve.iterations == sample['iterations']
        for kind in ('joint_trajectory', 'link_poses', 'markers', 'summary'):
            log_samples.assert_same(log_samples.to_plain(getattr(solve, kind)),
                                    log_samples.to_plain(sample[kind]), kind)
        # The stored bytes are exactly each message's CDR encoding: rclpy's
        # bytes up to the last field (rclpy's buffer is longer), padding zeroed.
        want = [sample['request'], *sample['iterations'], sample['joint_trajectory'],
                sample['link_poses'], sample['markers'], sample['summary']]
        assert [logged.kind for logged in solve.messages] == (
            ['request'] + ['iterations'] * len(sample['iterations'])
            + ['joint_trajectory', 'link_poses', 'markers', 'summary'])
        for logged, msg in zip(solve.messages, want, strict=True):
            assert logged.data == cdr.serialize(msg), logged.kind
            raw = serialize_message(msg)
            assert len(logged.data) <= len(raw) and logged.data[:4] == raw[:4]
        core = solve.plan_request()
        want = sample['core_request']
        assert core.robot == want.robot and core.knots == want.knots
        assert core.goal_position.tolist() == pytest.approx(want.goal_position.tolist())
        assert core.goal_orientation.tolist() == pytest.approx(want.goal_orientation.tolist())
        assert core.options == want.options and core.gravity == want.gravity


def test_independent_decoder_reads_every_message(log_bytes, samples, model):
    reader = make_reader(io.BytesIO(log_bytes))
    want = expected_messages(samples, model)
    count = 0
    for (kind, msg, _), (schema, channel, message) in zip(
            want, reader.iter_messages(log_time_order=False)):
        decoded = cdr_decoder.decode(schema.name, schema.data.decode(), message.data)
        log_samples.assert_same(decoded, log_samples.to_plain(msg), f'{kind}[{count}]')
        count += 1
    assert count == len(want)
    assert strict_mcap.check_log(log_bytes) == len(want)


def test_independent_decoder_rejects_damage():
    from mctraj_msgs.msg import SolveSummary

    data = cdr.serialize(SolveSummary(solve_id='abc', option_names=['tol']))
    text = message_definition('mctraj_msgs/msg/SolveSummary')
    decoded = cdr_decoder.decode('mctraj_msgs/msg/SolveSummary', text, data)
    assert decoded['solve_id'] == 'abc' and decoded['option_names'] == ['tol']
    with pytest.raises(cdr_decoder.CdrError):
        cdr_decoder.decode('mctraj_msgs/msg/SolveSummary', text, data[:-9])
    with pytest.raises(cdr_decoder.CdrError):
        cdr_decoder.decode('mctraj_msgs/msg/SolveSummary', text, b'\x01\x00' + data[2:])
    with pytest.raises(cdr_decoder.CdrError, match='1 bytes after the last field'):
        cdr_decoder.decode('mctraj_msgs/msg/SolveSummary', text, data + b'\x00')


def _various_messages(model):
    """Messages of many shapes: empty, 1-byte, strings, nested arrays, every log kind."""
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PoseArray
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool
    from std_msgs.msg import Empty
    from std_msgs.msg import String
    from trajectory_msgs.msg import JointTrajectory
    from trajectory_msgs.msg import JointTrajectoryPoint

    sample = log_samples.solve_records(model, seed=4)
    one_point = JointTrajectory(joint_names=['a', 'b'],
                                points=[JointTrajectoryPoint(positions=[1.0, 2.0])])
    return [
        ('std_msgs/msg/Empty', Empty()), ('std_msgs/msg/Bool', Bool(data=True)),
        ('std_msgs/msg/String', String(data='abc')), ('std_msgs/msg/String', String()),
        ('sensor_msgs/msg/JointState', JointState()),
        ('sensor_msgs/msg/JointState', JointState(name=['j'], position=[0.5])),
        ('geometry_msgs/msg/PoseArray', PoseArray()),
        ('builtin_interfaces/msg/Time', Time(sec=1, nanosec=2)),
        ('trajectory_msgs/msg/JointTrajectory', one_point),
        *((KIND_TYPES[kind], sample[kind]) for kind in
          ('request', 'joint_trajectory', 'link_poses', 'markers', 'summary')),
        (KIND_TYPES['iterations'], sample['iterations'][0]),
    ]


def test_exact_cdr_bytes_of_any_message_type(model):
    """cdr.serialize is the exact encoding; rclpy's raw buffer has trailing bytes."""
    from rclpy.serialization import deserialize_message
    from rclpy.serialization import serialize_message
    from rosbags.serde import SerdeError
    from rosbags.typesys import get_typestore
    from rosbags.typesys import get_types_from_msg
    from rosbags.typesys import Stores

    trailing = {}
    for type_name, msg in _various_messages(model):
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(message_definition(type_name), type_name))
        exact = cdr.serialize(msg)
        raw = serialize_message(msg)
        decoded = store.deserialize_cdr(exact, type_name)
        assert store.serialize_cdr(decoded, type_name) == exact, type_name
        assert cdr_decoder.decode(type_name, message_definition(type_name), exact) is not None
        assert cdr.serialize(deserialize_message(exact, type(msg))) == exact, type_name
        trailing[type_name] = max(trailing.get(type_name, 0), len(raw) - len(exact))
        if len(raw) - len(exact) > 3:
            with pytest.raises(SerdeError, match='size mismatch'):
                store.deserialize_cdr(raw, type_name)
    # The upstream defect the exact length removes (issue: 8 bytes per trajectory point).
    assert trailing['trajectory_msgs/msg/JointTrajectory'] >= 8
    assert trailing['std_msgs/msg/Bool'] == 3 and trailing['std_msgs/msg/Empty'] == 3


def test_record_plan_logs_core_results_and_errors(model):
    from mctraj_planner.core.types import IterationInfo

    request = log_samples.sample_request(model, 'cli-0001')
    result = log_samples.synthetic_result(model, solve_id='cli-0001')
    infos = [IterationInfo(k, 1.0 / (k + 1), 0.1, 0.1, 0.1, 0.1, 0.0, 1.0, 1.0, 1, 0.01 * k)
             for k in range(5)]
    error = MctrajError(ErrorCode.UNREACHABLE, 'goal out of reach')
    stream = io.BytesIO()
    log = SolveLog.to_file(stream)
    assert record_plan(log, request, result, model=model, iterations=infos)
    assert record_plan(log, request, error)
    assert log.close()
    first, second = read_log(stream.getvalue()).solves
    assert first.complete and first.summary.success and len(first.iterations) == 5
    assert first.request.source == 'cli' and first.request.goal.header.frame_id == 'world'
    assert len(first.joint_trajectory.points) == 21 and first.markers.markers
    assert len(first.link_poses.poses) == 21 * model.nb
    assert second.complete and not second.summary.success
    assert second.summary.error_code == int(ErrorCode.UNREACHABLE)
    assert second.joint_trajectory is None and second.summary.message == 'goal out of reach'


# --------------------------------------------------------------------------- files


def test_rotation_by_count(tmp_path, model, samples):
    with SolveLog(tmp_path / 'logs', max_solves=2, max_bytes=0) as log:
        log.add_robot(model.name, model.urdf, model.settings)
        for k in range(5):
            assert log_samples.write_solve(log, samples[k % 3]), log.last_error
    files = sorted((tmp_path / 'logs').glob('mctraj_*.mcap'))
    assert files == log.paths, 'file names do not sort in creation order'
    counts = []
    for path in files:
        result = read_log(path)
        assert result.closed and not result.recovered, result.describe()
        assert 'arm' in result.robots, f'{path.name}: robot metadata not re-added'
        counts.append(result.complete_solves)
    assert counts == [2, 2, 1]
    name = files[0].name
    assert name.startswith('mctraj_') and f'_{os.getpid()}_0000.mcap' in name


def test_rotation_by_size(tmp_path, model, samples):
    limit = 30_000
    with SolveLog(tmp_path, max_bytes=limit, max_solves=0) as log:
        for k in range(6):
            assert log_samples.write_solve(log, samples[k % 3]), log.last_error
    files = log.paths
    assert len(files) >= 2
    total = 0
    for path in files[:-1]:
        assert path.stat().st_size >= limit
        total += read_log(path).complete_solves
    total += read_log(files[-1]).complete_solves
    assert total == 6


def test_unwritable_directory_is_a_clear_startup_error(tmp_path):
    blocker = tmp_path / 'not_a_dir'
    blocker.write_text('x')
    with pytest.raises(MctrajError) as info:
        SolveLog(blocker / 'logs')
    assert info.value.code == ErrorCode.INTERNAL
    assert str(blocker / 'logs') in str(info.value)
    with pytest.raises(MctrajError) as info:
        SolveLog.to_file(blocker / 'out.mcap')
    assert str(blocker) in str(info.value)


def test_default_directory_under_ros_home(monkeypatch, tmp_path):
    monkeypatch.setenv('ROS_HOME', str(tmp_path / 'rh'))
    assert log_files.default_directory() == tmp_path / 'rh' / 'mctraj_logs'
    monkeypatch.delenv('ROS_HOME')
    assert log_files.default_directory() == Path('~/.ros/mctraj_logs').expanduser()


class FullDisk:
    """A file whose writes fail with ENOSPC once ``budget[0]`` bytes are used up."""

    def __init__(self, path, mode, budget):
        self._file = open(path, mode)
        self._budget = budget

    def write(self, data):
        if len(data) > self._budget[0]:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self._budget[0] -= len(data)
        return self._file.write(data)

    def __getattr__(self, name):
        return getattr(self._file, name)


def test_disk_full_is_recorded_not_raised(tmp_path, monkeypatch, model, samples):
    budget = [0]
    opened = []

    def open_stream(path, exclusive):
        opened.append(path)
        return FullDisk(path, 'xb' if exclusive else 'wb', budget)

    monkeypatch.setattr(log_files, 'open_stream', open_stream)
    log = SolveLog(tmp_path, max_solves=0)
    log.add_robot(model.name, model.urdf, model.settings)
    budget[0] = 10**9
    assert log_samples.write_solve(log, samples[0])
    budget[0] = 2000  # the disk fills up during the next solve
    assert not log_samples.write_solve(log, samples[1])
    assert 'No space left on device' in log.last_error
    assert str(opened[0]) in log.last_error
    errors = log.error_count
    assert not log_samples.write_solve(log, samples[2])  # still full: no file, no exception
    assert log.error_count > errors
    budget[0] = 10**9  # space again: the next solve starts a new file
    assert log_samples.write_solve(log, samples[2]), log.last_error
    assert log.close()
    first = read_log(opened[0])
    assert first.recovered and first.complete_solves == 1
    assert [s.solve_id for s in first.solves if s.complete] == [samples[0]['request'].solve_id]
    last = read_log(log.paths[-1])
    assert last.closed and last.complete_solves == 1 and 'arm' in last.robots


def test_fsync_at_solve_start_and_end_and_iterations_reach_the_os(tmp_path, monkeypatch,
                                                                  model, samples):
    """
    README crash safety: each record reaches the OS as written; fsync at a solve's start and end.

    Every ``os.fsync`` is recorded with the file it syncs; the file's size on
    disk (what another process can read) grows with each iteration record.
    """
    synced = []
    real_fsync = os.fsync

    def recording_fsync(fd):
        synced.append(os.readlink(f'/proc/self/fd/{fd}'))
        real_fsync(fd)

    monkeypatch.setattr(os, 'fsync', recording_fsync)
    sample = samples[0]
    log = SolveLog(tmp_path, max_solves=0)
    log.add_robot(model.name, model.urdf, model.settings)
    assert log.begin_solve(sample['request']), log.last_error
    path = str(log.paths[-1])
    # The new file is synced with its folder when it is made, then with the request.
    assert synced[-1] == path and synced.count(path) == 2, synced
    sizes = [os.path.getsize(path)]
    for msg in sample['iterations']:
        assert log.iteration(msg), log.last_error
        sizes.append(os.path.getsize(path))
    assert all(b > a for a, b in zip(sizes, sizes[1:])), sizes
    assert synced.count(path) == 2, 'an iteration record was fsynced'
    assert log.end_solve(sample['joint_trajectory'], sample['link_poses'], sample['markers'],
                         sample['summary']), log.last_error
    assert synced[-1] == path and synced.count(path) == 3, synced
    assert log.close(), log.last_error
    assert synced.count(path) == 4, 'closing the file syncs it once more'


def test_closed_log_refuses_quietly(model, samples):
    log = SolveLog.to_file(io.BytesIO())
    log.close()
    assert not log.begin_solve(samples[0]['request'])
    assert 'closed' in log.last_error
    assert log.close()


# --------------------------------------------------------------------------- signals


def _child(directory, *args):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(TEST_DIR), os.environ.get('PYTHONPATH', '')]))
    return subprocess.Popen([sys.executable, str(TEST_DIR / 'log_samples.py'), str(directory),
                             *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)


def _wait_for(proc, word, timeout=60.0):
    deadline = time.monotonic() + timeout
    lines = []
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line.strip())
        if line.strip() == word:
            return lines
    proc.kill()
    raise AssertionError(f'child never printed {word!r}: {lines} {proc.stderr.read()}')


def test_sigterm_closes_the_file_with_its_summary(tmp_path):
    proc = _child(tmp_path, '--pause', '0.001')
    try:
        _wait_for(proc, 'done 2')
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, proc.stderr.read()
    (path,) = tmp_path.glob('mctraj_*.mcap')
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and summary.statistics.message_count > 0
    result = read_log(path)
    assert result.closed and not result.recovered, result.describe()
    assert result.complete_solves >= 3


@pytest.mark.parametrize('held', [0, 5, 20])
def test_kill_9_mid_solve_keeps_the_request_and_the_iterations_so_far(tmp_path, held):
    """The child holds its 4th solve after ``held`` iterations; kill -9 there."""
    proc = _child(tmp_path, '--stop-after', '3', '--hold-after', str(held))
    try:
        _wait_for(proc, 'mid-solve')
        proc.kill()
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    (path,) = tmp_path.glob('mctraj_*.mcap')
    result = read_log(path)
    assert result.recovered and not result.closed
    assert any('not closed' in problem for problem in result.problems), result.problems
    records = [log_samples.solve_records(log_samples.robot_model('arm'), seed=k,
                                         iterations=20) for k in range(4)]
    ids = [sample['request'].solve_id for sample in records]
    assert [solve.solve_id for solve in result.solves] == ids[:3] + [ids[0]]
    assert [solve.complete for solve in result.solves] == [True, True, True, False]
    for solve, sample in zip(result.solves[:3], records):
        assert solve.request == sample['request'] and solve.summary == sample['summary']
        assert solve.iterations == sample['iterations']
    partial = result.solves[3]
    assert partial.request == records[0]['request']
    assert partial.iterations == records[0]['iterations'][:held]
    assert partial.summary is None and partial.joint_trajectory is None
    assert [solve.solve_id for solve in result.incomplete_solves] == [ids[0]]
    assert 'recovered 3 complete solves and 1 incomplete' in result.describe()
    assert ids[0] in result.describe() and str(path) in result.describe()


def test_interleaved_solves_of_two_robots_read_back_whole():
    """Two robots' solves open at once: records interleave, each solve reads back whole."""
    arm, acrobot = log_samples.robot_model('arm'), log_samples.robot_model('acrobot')
    first = log_samples.solve_records(arm, seed=1, solve_id='arm-1')
    second = log_samples.solve_records(acrobot, seed=2, solve_id='acrobot-1')
    stream = io.BytesIO()
    log = SolveLog.to_file(stream, clock=FakeClock())
    assert log.add_robot(arm.name, arm.urdf, arm.settings)
    assert log.add_robot(acrobot.name, acrobot.urdf, acrobot.settings)
    assert log.begin_solve(first['request']) and log.begin_solve(second['request'])
    for a, b in zip(first['iterations'], second['iterations']):
        assert log.iteration(b) and log.iteration(a)
    for sample in (second, first):
        assert log.end_solve(sample['joint_trajectory'], sample['link_poses'],
                             sample['markers'], sample['summary']), log.last_error
    assert log.close()
    data = stream.getvalue()
    result = read_log(data)
    assert result.closed and not result.problems
    assert [solve.solve_id for solve in result.solves] == ['arm-1', 'acrobot-1']
    for solve, sample in zip(result.solves, (first, second)):
        assert solve.complete and solve.request == sample['request']
        assert solve.iterations == sample['iterations']
        assert solve.joint_trajectory == sample['joint_trajectory']
        assert solve.summary == sample['summary']
    assert result.descriptions == {'arm': arm.urdf, 'acrobot': acrobot.urdf}
    assert strict_mcap.check_log(data) == 2 + sum(
        len(sample['iterations']) + 5 for sample in (first, second))


def test_rosbag2_metadata_record(tmp_path, model, samples):
    """The file carries rosbag2's metadata record, as its MCAP storage plugin writes it."""
    with SolveLog(tmp_path, max_solves=0, clock=FakeClock()) as log:
        assert log.add_robot(model.name, model.urdf, model.settings)
        for sample in samples:
            assert log_samples.write_solve(log, sample)
    (path,) = log.paths
    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        records = {record.name: record.metadata for record in reader.iter_metadata()}
        summary = reader.get_summary()
    bag = yaml.safe_load(records['rosbag2']['serialized_metadata'])
    assert bag['version'] == 9 and bag['storage_identifier'] == 'mcap'
    assert bag['ros_distro'] == os.environ.get('ROS_DISTRO', 'jazzy')
    assert bag['relative_file_paths'] == [path.name]
    stats = summary.statistics
    assert bag['message_count'] == stats.message_count
    assert bag['starting_time'] == {'nanoseconds_since_epoch': stats.message_start_time}
    assert bag['duration'] == {'nanoseconds': stats.message_end_time
                               - stats.message_start_time}
    assert bag['files'] == [{'path': path.name, 'starting_time': bag['starting_time'],
                             'duration': bag['duration'],
                             'message_count': stats.message_count}]
    channels = {channel.topic: channel for channel in summary.channels.values()}
    counts = stats.channel_message_counts
    assert len(bag['topics_with_message_count']) == len(channels)
    for entry in bag['topics_with_message_count']:
        topic = entry['topic_metadata']
        channel = channels[topic['name']]
        assert entry['message_count'] == counts[channel.id]
        assert topic['type'] == summary.schemas[channel.schema_id].name
        assert topic['serialization_format'] == 'cdr'
        assert topic['type_description_hash'] == channel.metadata['topic_type_hash']
        assert topic['offered_qos_profiles'] == yaml.safe_load(
            channel.metadata['offered_qos_profiles'])
    description = channels[topic_name('robot_description', 'arm')]
    qos = yaml.safe_load(description.metadata['offered_qos_profiles'])[0]
    assert qos['durability'] == 'transient_local' and qos['reliability'] == 'reliable'
    assert counts[description.id] == 1


# --------------------------------------------------------------------------- damage


def _solves_read(result):
    return [(solve.solve_id, solve.complete, len(solve.iterations)) for solve in result.solves]


def test_truncated_file_recovers_exactly_what_an_independent_reader_reads(
        tmp_path, log_bytes, caplog, samples):
    ids = [sample['request'].solve_id for sample in samples]
    path = tmp_path / 'cut.mcap'
    cut = log_bytes[:len(log_bytes) * 2 // 3]
    path.write_bytes(cut)
    with caplog.at_level('WARNING'):
        result = read_log(path)
    assert result.recovered and any('truncated' in p for p in result.problems)
    want = strict_mcap.expected_solves(strict_mcap.readable_messages(cut))
    assert _solves_read(result) == want
    # Every record is on its own chunk boundary, so the cut loses only the tail:
    # the first solves are whole, and the solve in the cut is there so far.
    assert [solve_id for solve_id, _, _ in want] == ids[:len(want)]
    assert all(complete for _, complete, _ in want[:-1]) and len(want) >= 2
    assert str(path) in caplog.text and 'recovered' in caplog.text


def test_garbage_costs_exactly_the_chunks_it_hits(tmp_path, log_bytes, rng):
    data = bytearray(log_bytes)
    middle = len(data) // 3
    data[middle:middle + 64] = rng.bytes(64)
    result = read_log(bytes(data))
    assert result.recovered and any('corrupt' in p for p in result.problems), result.problems
    lost = strict_mcap.messages_in_chunks(log_bytes, middle, middle + 64)
    assert lost
    want = strict_mcap.expected_solves(strict_mcap.readable_messages(log_bytes, skip=lost))
    assert _solves_read(result) == want


def test_crc_mismatch_skips_exactly_that_chunk(log_bytes, samples):
    """Corrupt the CRC of the chunk that holds solve 1's results and summary."""
    from mcap.reader import make_reader

    reader = make_reader(io.BytesIO(log_bytes))
    summary = reader.get_summary()
    summary_channel = next(channel.id for channel in summary.channels.values()
                           if channel.topic == topic_name('summary'))
    target = None
    for index in summary.chunk_indexes:
        begin = index.chunk_start_offset
        keys = strict_mcap.messages_in_chunks(log_bytes, begin, begin + 1)
        if (summary_channel, 2) in keys:
            target = index
    assert target is not None
    # Chunk record: opcode (1), length (8), start time, end time, size (8 each), CRC (4).
    crc_at = target.chunk_start_offset + 1 + 8 + 8 + 8 + 8
    data = bytearray(log_bytes)
    data[crc_at:crc_at + 4] = bytes(b ^ 0xFF for b in data[crc_at:crc_at + 4])
    result = read_log(bytes(data))
    assert any('CRC mismatch' in problem for problem in result.problems), result.problems
    assert any(f'chunk at offset {target.chunk_start_offset}' in problem
               for problem in result.problems), result.problems
    ids = [sample['request'].solve_id for sample in samples]
    assert _solves_read(result) == [(ids[0], True, 12), (ids[1], False, 12), (ids[2], True, 12)]
    damaged = result.solves[1]
    assert damaged.request == samples[1]['request']
    assert damaged.iterations == samples[1]['iterations']
    assert damaged.summary is None and damaged.joint_trajectory is None


def test_not_mcap_files_are_clear_errors(tmp_path, log_bytes):
    path = tmp_path / 'bad.mcap'
    for text, needle in ((b'', 'empty'), (b'hello world, not mcap', 'not an MCAP file'),
                         (log_bytes[:5], 'not an MCAP file')):
        path.write_bytes(text)
        with pytest.raises(MctrajError) as info:
            read_log(path)
        assert str(path) in str(info.value) and needle in str(info.value)
    with pytest.raises(MctrajError, match='cannot read'):
        read_log(tmp_path / 'missing.mcap')


@pytest.mark.ros
@pytest.mark.slow
def test_the_node_closes_its_log_on_sigterm(tmp_path, ros_context, spin_until):
    import rclpy
    from geometry_msgs.msg import Point
    from mctraj_msgs.srv import PlanTrajectory
    from mctraj_planner.core import mechanism
    from rclpy.executors import SingleThreadedExecutor

    # A namespace of this test only: other test runs on the DDS domain may run planners too.
    namespace = f'/log_test_{os.getpid()}'
    proc = subprocess.Popen(
        [sys.executable, '-m', 'mctraj_planner.ros.node', '--ros-args', '-r',
         f'__ns:={namespace}', '-p', f'log_directory:={tmp_path}', '-p', 'robots:=[arm]'],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    node = rclpy.create_node('log_sigterm_client', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        client = node.create_client(PlanTrajectory, f'{namespace}/mctraj_planner/plan')
        assert spin_until(executor, client.service_is_ready, timeout=60.0), 'no ~/plan'
        # No time limit: a loaded machine may need more than the default's 30 s for this solve.
        request = PlanTrajectory.Request(robot='arm', knots=21, timeout=3600.0)
        goal = mechanism.default_goal(log_samples.robot_model('arm'))
        request.goal.header.frame_id = 'world'
        request.goal.pose.position = Point(x=float(goal[0]), y=float(goal[1]),
                                           z=float(goal[2]))
        future = client.call_async(request)
        assert spin_until(executor, future.done, timeout=3600.0), 'no answer from ~/plan'
        response = future.result()
        assert response.success, response.message
        proc.send_signal(signal.SIGTERM)
        output, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
        executor.shutdown()
        node.destroy_node()
    (path,) = tmp_path.glob('mctraj_*.mcap')
    with open(path, 'rb') as stream:
        assert make_reader(stream).get_summary() is not None, output
    result = read_log(path)
    assert result.closed and not result.recovered, result.describe()
    (solve,) = result.solves
    assert solve.complete and solve.summary.solve_id == response.summary.solve_id
    assert solve.joint_trajectory == response.trajectory
    assert 'arm' in result.robots and solve.iterations
    topics = {message.topic for message in solve.messages}
    assert topic_name('joint_trajectory', 'arm', f'{namespace}/mctraj_planner') in topics, topics
