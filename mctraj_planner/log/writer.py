# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
MCAP solve logs that Foxglove, rosbag2 and ``mctraj replay`` open.

Every solve is written as ROS 2 messages of their real types, one topic per
kind of record (``<ns>`` is the node's fully qualified name,
:data:`DEFAULT_NAMESPACE` = ``/mctraj_planner``, so ``mctraj replay --publish``
republishes onto the names the node itself uses):

=================================  ====================================  ==================
topic                              type                                  per solve
=================================  ====================================  ==================
``<ns>/request``                   ``mctraj_msgs/msg/PlanRequest``       1, at its start
``<ns>/iterations``                ``mctraj_msgs/msg/SolverIteration``   1 per Ipopt iter.
``<ns>/<robot>/joint_trajectory``  ``trajectory_msgs/msg/JointTrajectory``  0 or 1
``<ns>/<robot>/link_poses``        ``mctraj_msgs/msg/LinkTrajectory``    0 or 1
``<ns>/<robot>/markers``           ``visualization_msgs/msg/MarkerArray``   0 or 1
``<ns>/summary``                   ``mctraj_msgs/msg/SolveSummary``      1, at its end
=================================  ====================================  ==================

A solve is the request, then its iterations, results and summary, in this
order (:mod:`mctraj_planner.log.reader` groups them the same way). Message
``log_time`` is the time the record was written (the ``clock``), and
``publish_time`` the message's ``header.stamp`` (the first marker's for a
``MarkerArray``; ``log_time`` if the stamp is zero). ``sequence`` counts the
messages of each channel within a file from 1.

Format (``ros2`` MCAP profile, as rosbag2's MCAP storage writes it):

- schema encoding ``ros2msg``, schema name ``pkg/msg/Type``, schema data the
  complete definition built like rosbag2's ``LocalMessageDefinitionSource``:
  the type's installed ``.msg`` text verbatim, then each dependency (sorted,
  depth first, each once) after a line of 80 ``=`` and ``MSG: pkg/Type``
  (:func:`message_definition`; the files are found with ament_index_python,
  i.e. through ``AMENT_PREFIX_PATH``);
- message encoding ``cdr``, data exactly the bytes of
  ``rclpy.serialization.serialize_message`` (written raw with the low-level
  ``mcap.writer.Writer``, never re-encoded);
- channel metadata ``offered_qos_profiles`` (rosbag2's YAML, policies as
  strings as Jazzy writes them; the QoS the node offers, :data:`TOPIC_QOS`)
  and ``topic_type_hash`` (the type's ``RIHS01_`` hash from its installed
  ``.json`` type description, when there is one);
- chunked (1 MiB), zstd-compressed, chunk CRCs and data-section CRC, message
  indexes, chunk indexes, statistics, repeated schemas and channels and
  summary offsets in the summary section.

Metadata records, written once per file (again in every rotated file):
``mctraj_planner`` (``version``, ``format``, ``namespace``, ``created``,
``pid``, ``host``, ``file_index``) and, per robot, ``mctraj_planner.robot.<name>``
(``robot``, ``urdf`` text, ``settings`` as YAML text, ``version``).

Files: :class:`SolveLog` writes ``mctraj_<UTC YYYYmmddTHHMMSS>Z_<pid>_<seq>.mcap``
(sortable by time; ``seq`` counts the files of one log from 0000) in its
directory, created if missing. A new file starts at the first solve and
whenever, at the start of a solve, the current file holds ``max_solves`` solves
or ``max_bytes`` bytes (0 disables either limit), so a solve never spans two
files and a file may exceed ``max_bytes`` by one solve.
:meth:`SolveLog.to_file` writes one given file (or stream) without rotation,
for ``mctraj plan --mcap FILE``.

Crash safety: :meth:`SolveLog.begin_solve` ends the current chunk after the
request and flushes it to the operating system; :meth:`SolveLog.end_solve`
ends the chunk of the solve's records, flushes and ``fsync``s the file (the
public ``Writer.flush`` of mcap >= 1.6 ends a chunk cleanly). So after a
``kill -9`` every completed solve is on disk in whole, CRC-checked chunks, and
:func:`mctraj_planner.log.reader.read_log` recovers them from the unclosed
file. :meth:`SolveLog.close` (call it on SIGINT/SIGTERM, after the executor
stopped; not from inside a signal handler) writes the summary section and the
footer.

Errors: an unusable directory or target raises :class:`MctrajError`
(``INTERNAL``, naming the path) when the log is created. Any later write error
(disk full, I/O error) never raises into planning: the method returns False,
:attr:`SolveLog.last_error` holds a message naming the file, the file is
dropped (what was synced stays readable), and the next solve tries a new file.

rclpy is imported only inside the functions that serialise, so importing this
module stays light.
"""

import datetime
import functools
import json
import logging
import os
import pathlib
import re
import socket
import threading
import time
import types

from mcap.exceptions import McapError
from mcap.well_known import MessageEncoding
from mcap.well_known import Profile
from mcap.well_known import SchemaEncoding
from mcap.writer import __version__ as MCAP_VERSION
from mcap.writer import CompressionType
from mcap.writer import Writer
import mctraj_planner
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.ros import qos
import numpy as np
import yaml

LOG = logging.getLogger(__name__)

DEFAULT_NAMESPACE = '/mctraj_planner'
DEFAULT_MAX_BYTES = 64 * 2**20
DEFAULT_MAX_SOLVES = 500
CHUNK_SIZE = 2**20
FILE_PREFIX = 'mctraj_'
FILE_SUFFIX = '.mcap'
FORMAT = 'mctraj_planner solve log 1'
LIBRARY = f'mctraj_planner/{mctraj_planner.__version__} mcap-python/{MCAP_VERSION}'
METADATA_FILE = 'mctraj_planner'
METADATA_ROBOT_PREFIX = 'mctraj_planner.robot.'

# Record kind -> ROS type; the kinds in ROBOT_KINDS get a per-robot topic.
KIND_TYPES = {
    'request': 'mctraj_msgs/msg/PlanRequest',
    'iterations': 'mctraj_msgs/msg/SolverIteration',
    'joint_trajectory': 'trajectory_msgs/msg/JointTrajectory',
    'link_poses': 'mctraj_msgs/msg/LinkTrajectory',
    'markers': 'visualization_msgs/msg/MarkerArray',
    'summary': 'mctraj_msgs/msg/SolveSummary',
}
RESULT_KINDS = ('joint_trajectory', 'link_poses', 'markers')
ROBOT_KINDS = RESULT_KINDS

# The QoS the node offers per kind (the one table, ros/qos.py). Recorded as the
# channels' offered_qos_profiles and used by ``mctraj replay --publish``.
TOPIC_QOS = {kind: qos.policies(kind) for kind in KIND_TYPES}

_DELIMITER = '=' * 80 + '\n'
# Field types of a .msg text, as rosbag2 matches them ("pkg/Type" in "pkg/Type[] name").
_MSG_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_PRIMITIVE_TYPES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string'))
_ROS_NAME = r'[a-zA-Z][a-zA-Z0-9_]*'
_TYPE_NAME = re.compile(rf'({_ROS_NAME})/(?:({_ROS_NAME})/)?({_ROS_NAME})\Z')
_MAX_DEPTH = 50


def _internal(message, **fields):
    return MctrajError(ErrorCode.INTERNAL, message, **fields)


# --------------------------------------------------------------------------- names


def topic_name(kind, robot='', namespace=DEFAULT_NAMESPACE):
    """
    Return the topic a record kind is logged on.

    Parameters
    ----------
    kind : str
        A key of :data:`KIND_TYPES`.
    robot : str
        The robot, for the per-robot kinds (:data:`ROBOT_KINDS`).
    namespace : str
        The node's fully qualified name.

    Returns
    -------
    str
        E.g. ``/mctraj_planner/arm/joint_trajectory`` or ``/mctraj_planner/summary``.

    """
    if kind not in KIND_TYPES:
        raise ValueError(f'unknown record kind {kind!r} (one of {", ".join(KIND_TYPES)})')
    base = namespace.rstrip('/')
    if kind in ROBOT_KINDS:
        return f'{base}/{robot}/{kind}'
    return f'{base}/{kind}'


def default_directory():
    """
    Return the default log directory: ``$ROS_HOME/mctraj_logs`` (``~/.ros`` if unset).

    Returns
    -------
    pathlib.Path

    """
    ros_home = os.environ.get('ROS_HOME') or os.path.join('~', '.ros')
    return pathlib.Path(ros_home).expanduser() / 'mctraj_logs'


def _split_type(type_name):
    """Return (package, namespace, name) of ``pkg/Type`` or ``pkg/msg/Type``."""
    match = _TYPE_NAME.match(type_name)
    if match is None:
        raise _internal(f'{type_name!r} is not a ROS type name (pkg/msg/Type)', type=type_name)
    package, namespace, name = match.groups()
    return package, namespace or 'msg', name


@functools.lru_cache(maxsize=None)
def _share_directory(package):
    from ament_index_python.packages import get_package_share_directory
    from ament_index_python.packages import PackageNotFoundError

    try:
        return pathlib.Path(get_package_share_directory(package))
    except (PackageNotFoundError, ValueError) as exc:
        raise _internal(f'package {package!r} is not installed (searched AMENT_PREFIX_PATH '
                        f'{os.environ.get("AMENT_PREFIX_PATH", "")!r}): {exc}',
                        package=package) from exc


def _interface_file(type_name, suffix):
    package, namespace, name = _split_type(type_name)
    return _share_directory(package) / namespace / f'{name}{suffix}'


@functools.lru_cache(maxsize=None)
def _msg_text(type_name):
    path = _interface_file(type_name, '.msg')
    try:
        return path.read_text(encoding='utf-8')
    except OSError as exc:
        raise _internal(f'no message definition for {type_name} at {path}: {exc}',
                        type=type_name, path=str(path)) from exc


def _dependencies(text, package):
    """Sorted field types of a .msg text that are not primitive, as ``pkg/Type``."""
    found = set()
    for match in _MSG_FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in _PRIMITIVE_TYPES:
            continue
        found.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(found)


@functools.lru_cache(maxsize=None)
def message_definition(type_name):
    """
    Return the complete ``ros2msg`` definition of a type, as rosbag2 stores it.

    The type's ``.msg`` text, then every type it depends on (directly or not,
    each once, sorted per level, depth first), each preceded by a line of 80
    ``=`` and a line ``MSG: pkg/Type``.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type``.

    Returns
    -------
    str

    Raises
    ------
    MctrajError
        ``INTERNAL`` if a package or ``.msg`` file is not installed.

    """
    seen = set()

    def expand(name, depth):
        if depth <= 0:
            raise _internal(f'message definition of {type_name} nests too deep',
                            type=type_name)
        text = _msg_text(name)
        package = _split_type(name)[0]
        for dependency in _dependencies(text, package):
            if dependency not in seen:
                seen.add(dependency)
                text += f'\n{_DELIMITER}MSG: {dependency}\n' + expand(dependency, depth - 1)
        return text

    return expand(type_name, _MAX_DEPTH)


@functools.lru_cache(maxsize=None)
def type_hash(type_name):
    """
    Return the ``RIHS01_...`` hash of a type from its installed type description.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type``.

    Returns
    -------
    str
        Empty if the type has no ``.json`` description.

    """
    try:
        path = _interface_file(type_name, '.json')
        description = json.loads(path.read_text(encoding='utf-8'))
    except (MctrajError, OSError, ValueError):
        return ''
    for entry in description.get('type_hashes', ()):
        if entry.get('type_name') == type_name:
            return str(entry.get('hash_string', ''))
    return ''


def qos_profile_yaml(profile):
    """
    Return rosbag2's ``offered_qos_profiles`` YAML for one offered profile.

    Parameters
    ----------
    profile : dict
        ``history``, ``depth``, ``reliability``, ``durability`` as in
        :data:`TOPIC_QOS`; deadline, lifespan and lease are left unspecified.

    Returns
    -------
    str

    """
    unspecified = {'sec': 0, 'nsec': 0}
    entry = {
        'history': profile['history'], 'depth': int(profile['depth']),
        'reliability': profile['reliability'], 'durability': profile['durability'],
        'deadline': dict(unspecified), 'lifespan': dict(unspecified),
        'liveliness': 'automatic', 'liveliness_lease_duration': dict(unspecified),
        'avoid_ros_namespace_conventions': False,
    }
    return yaml.safe_dump([entry], sort_keys=False, default_flow_style=False)


# --------------------------------------------------------------------------- helpers


def _plain(value):
    """Plain YAML-safe copy of settings (mappings, sequences, numpy values)."""
    if isinstance(value, (dict, types.MappingProxyType)):
        return {str(key): _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item) for item in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, pathlib.PurePath):
        return str(value)
    return value


def settings_yaml(settings):
    """
    Return planning settings as YAML text (a str is taken as YAML already).

    Parameters
    ----------
    settings : mapping or str or None
        E.g. ``model.settings``.

    Returns
    -------
    str

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` if the settings hold a value YAML cannot represent.

    """
    if settings is None:
        return ''
    if isinstance(settings, str):
        return settings
    try:
        return yaml.safe_dump(_plain(settings), sort_keys=False, default_flow_style=None)
    except yaml.YAMLError as exc:
        raise MctrajError(ErrorCode.INVALID_REQUEST,
                          f'robot settings cannot be written as YAML: {exc}') from exc


def _stamp_ns(msg):
    header = getattr(msg, 'header', None)
    if header is None:
        markers = getattr(msg, 'markers', None)
        header = markers[0].header if markers else None
    if header is None:
        return 0
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _serialize(msg):
    from rclpy.serialization import serialize_message

    return serialize_message(msg)


def _open_stream(path, exclusive):
    """Open a log file for writing (a seam the tests replace to inject disk errors)."""
    return open(path, 'xb' if exclusive else 'wb')


def _fsync(stream):
    try:
        fileno = stream.fileno()
    except (AttributeError, OSError, ValueError):
        return  # an in-memory stream (io.BytesIO) has nothing to sync
    os.fsync(fileno)


def _fsync_directory(directory):
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _describe(exc):
    if isinstance(exc, OSError) and exc.strerror:
        return f'{exc.strerror} (errno {exc.errno})'
    return f'{type(exc).__name__}: {exc}'


# --------------------------------------------------------------------------- one file


class _LogFile:
    """One open MCAP file: the low-level writer plus its schema and channel ids."""

    def __init__(self, path, stream, owns_stream, namespace):
        self.path = path
        self.stream = stream
        self.owns_stream = owns_stream
        self.namespace = namespace
        self.solves = 0
        self.schemas = {}
        self.channels = {}
        self.sequences = {}
        self.writer = Writer(stream, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD,
                             enable_crcs=True, enable_data_crcs=True)
        self.writer.start(profile=Profile.ROS2, library=LIBRARY)

    @property
    def size(self):
        return self.stream.tell()

    def channel(self, kind, robot):
        topic = topic_name(kind, robot, self.namespace)
        channel_id = self.channels.get(topic)
        if channel_id is None:
            type_name = KIND_TYPES[kind]
            schema_id = self.schemas.get(type_name)
            if schema_id is None:
                schema_id = self.writer.register_schema(
                    name=type_name, encoding=SchemaEncoding.ROS2,
                    data=message_definition(type_name).encode('utf-8'))
                self.schemas[type_name] = schema_id
            metadata = {'offered_qos_profiles': qos_profile_yaml(TOPIC_QOS[kind])}
            digest = type_hash(type_name)
            if digest:
                metadata['topic_type_hash'] = digest
            channel_id = self.writer.register_channel(
                topic=topic, message_encoding=MessageEncoding.CDR, schema_id=schema_id,
                metadata=metadata)
            self.channels[topic] = channel_id
        return channel_id

    def add_message(self, channel_id, data, log_time, publish_time):
        sequence = self.sequences.get(channel_id, 0) + 1
        self.sequences[channel_id] = sequence
        self.writer.add_message(channel_id=channel_id, log_time=log_time, data=data,
                                publish_time=publish_time, sequence=sequence)

    def flush(self, sync):
        self.writer.flush()
        if sync:
            _fsync(self.stream)

    def finish(self):
        self.writer.finish()
        self.stream.flush()
        _fsync(self.stream)
        if self.owns_stream:
            self.stream.close()

    def abandon(self):
        if self.owns_stream:
            try:
                self.stream.close()
            except (OSError, ValueError):
                pass


# --------------------------------------------------------------------------- the log


class SolveLog:
    """
    The MCAP log of a planner's solves (module docstring: topics, files, safety).

    One solve at a time: :meth:`begin_solve`, any number of :meth:`iteration`,
    :meth:`end_solve`. The methods are thread-safe, take ROS messages, and
    return True when the record was written; a write error returns False and
    sets :attr:`last_error` instead of raising.

    Parameters
    ----------
    directory : str or os.PathLike
        Where the files go; created if missing.
    max_bytes : int
        Start a new file before a solve once the current one has this many
        bytes; 0 for no limit.
    max_solves : int
        Start a new file before a solve once the current one holds this many
        solves; 0 for no limit.
    clock : callable, optional
        Returns the log time in integer nanoseconds (e.g. the node's ROS
        clock); ``time.time_ns`` if None.
    namespace : str
        Prefix of the topics: the node's fully qualified name.

    Raises
    ------
    MctrajError
        ``INTERNAL`` naming the path if the directory cannot be created or
        written to.

    """

    def __init__(self, directory, max_bytes=DEFAULT_MAX_BYTES, max_solves=DEFAULT_MAX_SOLVES,
                 clock=None, namespace=DEFAULT_NAMESPACE):
        if int(max_bytes) < 0 or int(max_solves) < 0:
            raise ValueError('max_bytes and max_solves must be >= 0 (0: no limit)')
        self._setup(clock, namespace)
        self._directory = pathlib.Path(directory).expanduser()
        self._max_bytes = int(max_bytes)
        self._max_solves = int(max_solves)
        _check_directory(self._directory)

    @classmethod
    def to_file(cls, target, clock=None, namespace=DEFAULT_NAMESPACE):
        """
        Return a log that writes exactly one file (or stream), never rotating.

        Used by ``mctraj plan --mcap FILE``. The file is created (its parent
        directories too) and started at once.

        Parameters
        ----------
        target : str or os.PathLike or binary stream
            The file to (over)write, or a writable binary stream such as
            ``io.BytesIO`` (left open by :meth:`close`).
        clock : callable, optional
            As for :class:`SolveLog`.
        namespace : str
            As for :class:`SolveLog`.

        Returns
        -------
        SolveLog

        Raises
        ------
        MctrajError
            ``INTERNAL`` naming the path if the file cannot be created.

        """
        log = cls.__new__(cls)
        log._setup(clock, namespace)
        log._directory = None
        log._max_bytes = 0
        log._max_solves = 0
        log._target = target
        with log._lock:
            if not log._open_file():
                raise _internal(log.last_error, path=str(log._describe_target()))
        return log

    def _setup(self, clock, namespace):
        self._lock = threading.Lock()
        self._clock = clock or time.time_ns
        self._namespace = str(namespace) or DEFAULT_NAMESPACE
        self._target = None
        self._file = None
        self._robots = {}
        self._solve = None
        self._sequence = 0
        self._paths = []
        self._closed = False
        self._opened = False
        self.last_error = ''
        self.error_count = 0
        self.solve_count = 0

    # ------------------------------------------------------------------ properties

    @property
    def path(self):
        """Return the path of the file being written (None between files, or a stream)."""
        current = self._file
        return None if current is None else current.path

    @property
    def paths(self):
        """Return every file this log has created, oldest first (pathlib.Path)."""
        return list(self._paths)

    @property
    def directory(self):
        """Return the directory the files go to (None for a single-file log)."""
        return self._directory

    @property
    def namespace(self):
        """Return the prefix of the logged topics."""
        return self._namespace

    @property
    def closed(self):
        """Tell whether :meth:`close` ran."""
        return self._closed

    def __repr__(self):
        """Return where the log writes and how far it got."""
        where = self._directory if self._directory is not None else self._describe_target()
        return (f'SolveLog({str(where)!r}, solves={self.solve_count}, '
                f'files={len(self._paths)}, closed={self._closed})')

    def __enter__(self):
        """Return the log itself."""
        return self

    def __exit__(self, exc_type, exc, tb):
        """Close the log (summary and footer), also when an exception ends the block."""
        self.close()

    # ------------------------------------------------------------------ records

    def add_robot(self, name, urdf_text, settings):
        """
        Record a robot's URDF and planning settings in this and every later file.

        Parameters
        ----------
        name : str
            Robot name, as in requests.
        urdf_text : str
            The URDF XML.
        settings : mapping or str
            Planning settings (e.g. ``model.settings``), or their YAML text.

        Returns
        -------
        bool
            False if writing failed (see :attr:`last_error`).

        Raises
        ------
        MctrajError
            ``INVALID_REQUEST`` if the settings cannot be written as YAML.

        """
        record = {'robot': str(name), 'urdf': str(urdf_text or ''),
                  'settings': settings_yaml(settings),
                  'version': mctraj_planner.__version__}
        with self._lock:
            self._robots[str(name)] = record
            if self._file is None:
                return not self._closed
            return self._write_op('write the metadata of robot ' + repr(str(name)),
                                  lambda f: f.writer.add_metadata(
                                      METADATA_ROBOT_PREFIX + str(name), record))

    def begin_solve(self, request_msg):
        """
        Start a solve: rotate if due, then log its ``mctraj_msgs/PlanRequest``.

        A solve still open (no :meth:`end_solve`) is left incomplete.

        Parameters
        ----------
        request_msg : mctraj_msgs.msg.PlanRequest
            The request, e.g. from ``convert.request_to_msg``.

        Returns
        -------
        bool

        """
        robot = str(request_msg.robot)
        with self._lock:
            if self._closed:
                return self._error('cannot log a solve: the solve log is closed')
            if self._solve is not None:
                LOG.warning('solve log: solve %r was not ended before solve %r began',
                            self._solve[1], request_msg.solve_id)
                self._solve = None
            if self._file is not None and self._rotation_due():
                self._close_file()
            if self._file is None and not self._open_file():
                return False
            self._solve = (robot, str(request_msg.solve_id))
            self._file.solves += 1
            self.solve_count += 1
            if not self._write('request', robot, request_msg):
                return False
            return self._write_op('flush the request', lambda f: f.flush(sync=False))

    def iteration(self, msg):
        """
        Log one ``mctraj_msgs/SolverIteration`` of the running solve.

        Parameters
        ----------
        msg : mctraj_msgs.msg.SolverIteration
            One iteration (``convert.iteration_msg``).

        Returns
        -------
        bool

        """
        with self._lock:
            if self._file is None:
                return False
            robot = self._solve[0] if self._solve else str(msg.robot)
            return self._write('iterations', robot, msg)

    def end_solve(self, joint_trajectory=None, link_poses=None, markers=None, summary=None):
        """
        Log a solve's results and summary, then make the file durable (fsync).

        Parameters
        ----------
        joint_trajectory : trajectory_msgs.msg.JointTrajectory, optional
            The planned joint trajectory; None if the solve produced none.
        link_poses : mctraj_msgs.msg.LinkTrajectory, optional
            The link poses; None if the solve produced none.
        markers : visualization_msgs.msg.MarkerArray, optional
            The markers; None if the solve produced none.
        summary : mctraj_msgs.msg.SolveSummary
            Its outcome (``convert.summary_msg``); without it the solve reads
            back as incomplete.

        Returns
        -------
        bool

        """
        with self._lock:
            if self._file is None:
                self._solve = None
                return False
            if self._solve is not None:
                robot = self._solve[0]
            else:
                robot = str(summary.robot) if summary is not None else ''
            ok = True
            for kind, msg in (('joint_trajectory', joint_trajectory),
                              ('link_poses', link_poses), ('markers', markers),
                              ('summary', summary)):
                if msg is not None and self._file is not None:
                    ok = self._write(kind, robot, msg) and ok
            self._solve = None
            if self._file is None:
                return False
            return self._write_op('sync the solve', lambda f: f.flush(sync=True)) and ok

    def record_plan(self, request, outcome, model=None, iterations=(), source='cli',
                    stamp=None):
        """
        Log one whole solve from core types (for ``mctraj plan --mcap``).

        Builds the messages with :mod:`mctraj_planner.ros.convert` exactly as
        the node does, then writes them with :meth:`begin_solve`,
        :meth:`iteration` and :meth:`end_solve`.

        Parameters
        ----------
        request : mctraj_planner.core.types.PlanRequest
            What was planned.
        outcome : PlanResult or MctrajError
            The result, or the error the request raised (then only the
            request and the summary are logged).
        model : MechanismModel, optional
            The robot; needed for the markers and for URDF link-frame poses
            (without it no markers are logged and the poses are body frames).
        iterations : iterable of IterationInfo
            The iterations streamed by ``Planner.plan(on_iteration=...)``.
        source : str
            ``'cli'``, ``'service'`` or ``'topic'``.
        stamp : builtin_interfaces.msg.Time, optional
            Stamp of the result messages; now if None.

        Returns
        -------
        bool

        """
        from mctraj_planner.ros import convert
        from mctraj_planner.ros import markers

        frame = model.root_frame if model is not None else ''
        stamp = convert.stamp_from_seconds() if stamp is None else stamp
        ok = self.begin_solve(convert.request_to_msg(request, source, frame_id=frame))
        for info in iterations:
            ok = self.iteration(convert.iteration_msg(info, request.solve_id, request.robot))
        if isinstance(outcome, MctrajError):
            summary = convert.summary_msg(outcome, solve_id=request.solve_id,
                                          robot=request.robot, stamp=stamp)
            return self.end_solve(summary=summary) and ok
        marker_array = None
        if model is not None:
            marker_array = markers.result_to_markers(outcome, model, frame, stamp=stamp)
        return self.end_solve(
            convert.result_to_joint_trajectory(outcome, stamp=stamp),
            convert.result_to_link_trajectory(outcome, frame, stamp=stamp, model=model),
            marker_array, convert.summary_msg(outcome, stamp=stamp)) and ok

    def close(self):
        """
        Finish the current file (summary section, footer, fsync) and stop logging.

        Safe to call more than once.

        Returns
        -------
        bool
            False if finishing the file failed (see :attr:`last_error`).

        """
        with self._lock:
            if self._closed:
                return True
            self._closed = True
            self._solve = None
            if self._file is None:
                return True
            return self._close_file()

    # ------------------------------------------------------------------ internals

    def _error(self, message):
        self.last_error = message
        self.error_count += 1
        LOG.warning('%s', message)
        return False

    def _describe_target(self):
        target = self._target
        if isinstance(target, (str, os.PathLike)):
            return pathlib.Path(target).expanduser()
        return '<stream>'

    def _rotation_due(self):
        current = self._file
        if self._max_solves and current.solves >= self._max_solves:
            return True
        return bool(self._max_bytes and current.size >= self._max_bytes)

    def _next_path(self):
        stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%S')
        name = f'{FILE_PREFIX}{stamp}Z_{os.getpid()}_{self._sequence:04d}{FILE_SUFFIX}'
        self._sequence += 1
        return self._directory / name

    def _open_file(self):
        """Create, start and sync the next file; False (last_error set) on failure."""
        stream = None
        path = None
        owns = True
        try:
            if self._directory is None:
                if self._paths or self._opened:
                    raise OSError(f'{self._describe_target()} failed before and is not '
                                  'overwritten; later solves are not logged')
                target = self._target
                if isinstance(target, (str, os.PathLike)):
                    path = pathlib.Path(target).expanduser()
                    path.parent.mkdir(parents=True, exist_ok=True)
                    stream = _open_stream(path, exclusive=False)
                else:
                    stream, owns = target, False
            else:
                self._directory.mkdir(parents=True, exist_ok=True)
                for _ in range(100):
                    path = self._next_path()
                    try:
                        stream = _open_stream(path, exclusive=True)
                        break
                    except FileExistsError:
                        continue
                else:
                    raise FileExistsError(f'no free file name in {self._directory}')
            current = _LogFile(path, stream, owns, self._namespace)
            current.writer.add_metadata(METADATA_FILE, self._file_metadata())
            for name, record in self._robots.items():
                current.writer.add_metadata(METADATA_ROBOT_PREFIX + name, record)
            current.flush(sync=True)
            if path is not None and self._directory is not None:
                _fsync_directory(self._directory)
        except (OSError, McapError, ValueError) as exc:
            where = path if path is not None else self._describe_target()
            if stream is not None and owns:
                try:
                    stream.close()
                except (OSError, ValueError):
                    pass
            if path is not None and owns and self._directory is not None:
                try:
                    path.unlink()
                except OSError:
                    pass
            return self._error(f'solve log {where}: cannot start the file: {_describe(exc)}')
        self._file = current
        self._opened = True
        if path is not None:
            self._paths.append(path)
        return True

    def _file_metadata(self):
        return {
            'version': mctraj_planner.__version__,
            'format': FORMAT,
            'namespace': self._namespace,
            'created': datetime.datetime.now(datetime.timezone.utc).isoformat(),
            'pid': str(os.getpid()),
            'host': socket.gethostname(),
            'file_index': str(max(0, self._sequence - 1)),
        }

    def _close_file(self):
        current, self._file = self._file, None
        try:
            current.finish()
        except (OSError, McapError, ValueError) as exc:
            current.abandon()
            where = current.path or self._describe_target()
            return self._error(f'solve log {where}: cannot finish the file: {_describe(exc)}')
        return True

    def _write(self, kind, robot, msg):
        try:
            data = _serialize(msg)
        except (TypeError, ValueError, AttributeError) as exc:
            return self._error(f'solve log: cannot serialise the {kind} record '
                               f'({type(msg).__name__}): {_describe(exc)}')
        log_time = int(self._clock())
        publish_time = _stamp_ns(msg) or log_time

        def write(current):
            current.add_message(current.channel(kind, robot), data, log_time, publish_time)

        return self._write_op(f'write the {kind} record', write)

    def _write_op(self, action, operation):
        """Run ``operation(file)``; on an I/O error drop the file and record why."""
        current = self._file
        try:
            operation(current)
        except (OSError, McapError, ValueError) as exc:
            self._file = None
            current.abandon()
            where = current.path or self._describe_target()
            return self._error(f'solve log {where}: cannot {action}: {_describe(exc)}; '
                               'the next solve starts a new file')
        return True


def _check_directory(directory):
    """Create the log directory and prove it writable; raise MctrajError naming it."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _internal(f'cannot create the solve log directory {directory}: {_describe(exc)}',
                        path=str(directory)) from exc
    if not directory.is_dir():
        raise _internal(f'the solve log directory {directory} is not a directory',
                        path=str(directory))
    probe = directory / f'.{FILE_PREFIX}probe_{os.getpid()}_{threading.get_ident()}'
    try:
        with open(probe, 'wb') as stream:
            stream.write(b'\0')
            stream.flush()
    except OSError as exc:
        raise _internal(f'the solve log directory {directory} is not writable: '
                        f'{_describe(exc)}', path=str(directory)) from exc
    finally:
        try:
            probe.unlink()
        except OSError:
            pass
