# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Read solve logs back: solves as ROS messages and core requests, with recovery.

:func:`read_log` scans an MCAP file from its start, record by record, the same
way whether or not it was closed: every chunk is CRC-checked and decompressed
on its own, schemas and channels are taken from wherever they appear (inside
chunks or in the summary section), and messages are grouped into solves in file
order (:mod:`mctraj_planner.log.writer` describes the topics): a
``PlanRequest`` opens a solve, its ``SolverIteration`` messages (same
``solve_id``) and the ``JointTrajectory``, ``LinkTrajectory`` and
``MarkerArray`` that follow belong to it, and its ``SolveSummary`` completes it.
A solve without a summary is kept but marked incomplete.

Recovery. A file without a footer (the writer was killed) or with damaged
bytes is read as far as its records are intact: a record cut off by the end
of the file ends the scan; a chunk that fails its CRC or does not decompress
is skipped; after bytes that are not a record the scan resynchronises on the
next intact (CRC-checked) chunk. The result then has ``recovered`` True and
``problems`` listing what was lost, and a warning is logged naming the file
and how many solves were recovered. A file that is not MCAP at all (empty,
wrong magic, unreadable) raises :class:`MctrajError` naming it.

Messages are decoded with ``rclpy.serialization.deserialize_message`` into the
generated classes (imported lazily, by type name); a request turns into the
core's :class:`~mctraj_planner.core.types.PlanRequest` with
:meth:`LoggedSolve.plan_request` (``convert.msg_to_request``).
"""

import dataclasses
import importlib
import logging
import os
import pathlib
import struct
import zlib

from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.log.writer import KIND_TYPES
from mctraj_planner.log.writer import METADATA_FILE
from mctraj_planner.log.writer import METADATA_ROBOT_PREFIX
from mctraj_planner.log.writer import RESULT_KINDS
import yaml

LOG = logging.getLogger(__name__)

MAGIC = b'\x89MCAP0\r\n'
OP_HEADER = 0x01
OP_FOOTER = 0x02
OP_SCHEMA = 0x03
OP_CHANNEL = 0x04
OP_MESSAGE = 0x05
OP_CHUNK = 0x06
OP_METADATA = 0x0C
OP_DATA_END = 0x0F
OP_NAMES = {
    0x01: 'header', 0x02: 'footer', 0x03: 'schema', 0x04: 'channel', 0x05: 'message',
    0x06: 'chunk', 0x07: 'message index', 0x08: 'chunk index', 0x09: 'attachment',
    0x0A: 'attachment index', 0x0B: 'statistics', 0x0C: 'metadata', 0x0D: 'metadata index',
    0x0E: 'summary offset', 0x0F: 'data end',
}
_RECORD_HEAD = struct.Struct('<BQ')
_TYPE_KINDS = {type_name: kind for kind, type_name in KIND_TYPES.items()}


class _Corrupt(ValueError):
    """A record body that does not parse."""


def _unreadable(path, message, **fields):
    return MctrajError(ErrorCode.INVALID_REQUEST, f'{path}: {message}', path=str(path),
                       **fields)


# --------------------------------------------------------------------------- results


@dataclasses.dataclass
class LoggedMessage:
    """
    One logged message, raw.

    Attributes
    ----------
    kind : str
        Record kind (a key of ``writer.KIND_TYPES``), or ``''`` for another type.
    topic, type_name : str
        Channel topic and ROS type (``pkg/msg/Type``).
    log_time, publish_time : int
        Nanoseconds, as written.
    sequence : int
        Per-channel counter of the writer.
    data : bytes
        The CDR bytes, exactly as written.

    """

    kind: str
    topic: str
    type_name: str
    log_time: int
    publish_time: int
    sequence: int
    data: bytes


@dataclasses.dataclass
class LoggedSolve:
    """
    One solve read back from a log; the messages are rclpy message objects.

    Attributes
    ----------
    path : str
        The file it came from.
    index : int
        Its position among the solves of that file, from 0.
    request : mctraj_msgs.msg.PlanRequest or None
    iterations : list of mctraj_msgs.msg.SolverIteration
    joint_trajectory : trajectory_msgs.msg.JointTrajectory or None
    link_poses : mctraj_msgs.msg.LinkTrajectory or None
    markers : visualization_msgs.msg.MarkerArray or None
    summary : mctraj_msgs.msg.SolveSummary or None
        None for an incomplete solve.
    messages : list of LoggedMessage
        Every message of the solve in file order (for republishing).

    """

    path: str
    index: int
    request: object = None
    iterations: list = dataclasses.field(default_factory=list)
    joint_trajectory: object = None
    link_poses: object = None
    markers: object = None
    summary: object = None
    messages: list = dataclasses.field(default_factory=list)

    @property
    def robot(self):
        """Return the robot name, from the request (or the summary)."""
        if self.request is not None:
            return self.request.robot
        return self.summary.robot if self.summary is not None else ''

    @property
    def solve_id(self):
        """Return the solve's identifier."""
        if self.request is not None:
            return self.request.solve_id
        return self.summary.solve_id if self.summary is not None else ''

    @property
    def complete(self):
        """Tell whether the solve's summary was logged."""
        return self.summary is not None

    @property
    def start_time(self):
        """Return the log time of its first message, ns."""
        return self.messages[0].log_time if self.messages else 0

    @property
    def end_time(self):
        """Return the log time of its last message, ns."""
        return self.messages[-1].log_time if self.messages else 0

    def plan_request(self):
        """
        Return the core request of this solve (``convert.msg_to_request``).

        Returns
        -------
        mctraj_planner.core.types.PlanRequest

        Raises
        ------
        MctrajError
            ``INVALID_REQUEST`` if no request was logged or it is malformed.

        """
        from mctraj_planner.ros.convert import msg_to_request

        if self.request is None:
            raise MctrajError(ErrorCode.INVALID_REQUEST,
                              f'{self.path}: solve {self.index} has no logged request',
                              path=self.path, solve=self.index)
        return msg_to_request(self.request)


@dataclasses.dataclass
class RobotRecord:
    """
    A robot as logged in the file's metadata.

    Attributes
    ----------
    name, urdf, settings, version : str
        Robot name, URDF text, planning settings as YAML text, package version.

    """

    name: str
    urdf: str
    settings: str
    version: str

    def settings_dict(self):
        """Return the settings parsed from YAML (an empty dict if none)."""
        return yaml.safe_load(self.settings) or {} if self.settings else {}


@dataclasses.dataclass
class SolveLogFile:
    """
    What :func:`read_log` recovered from one file.

    Attributes
    ----------
    path : str
    size : int
        Bytes in the file.
    solves : list of LoggedSolve
    robots : dict
        Robot name -> RobotRecord (the last record of each robot).
    metadata : dict
        Metadata record name -> dict of str (the last record of each name).
    profile, library : str
        From the MCAP header.
    closed : bool
        The file ends with its footer and magic (it was closed cleanly).
    problems : list of str
        What could not be read; empty for an intact closed file.
    messages : int
        Messages read.
    other_messages : int
        Messages of types that are not solve records (left out of the solves).

    """

    path: str
    size: int = 0
    solves: list = dataclasses.field(default_factory=list)
    robots: dict = dataclasses.field(default_factory=dict)
    metadata: dict = dataclasses.field(default_factory=dict)
    profile: str = ''
    library: str = ''
    closed: bool = False
    problems: list = dataclasses.field(default_factory=list)
    messages: int = 0
    other_messages: int = 0

    @property
    def recovered(self):
        """Tell whether the file was not closed cleanly or had damaged parts."""
        return not self.closed or bool(self.problems)

    @property
    def complete_solves(self):
        """Count the solves whose summary was read."""
        return sum(1 for solve in self.solves if solve.complete)

    def describe(self):
        """
        Return one line on what was recovered, naming the file.

        Returns
        -------
        str

        """
        if not self.recovered:
            return f'{self.path}: {len(self.solves)} solves, closed cleanly'
        incomplete = len(self.solves) - self.complete_solves
        text = (f'{self.path}: recovered {self.complete_solves} complete solves'
                + (f' and {incomplete} incomplete (no summary)' if incomplete else '')
                + f' from {self.messages} messages; ')
        return text + '; '.join(self.problems)


# --------------------------------------------------------------------------- parsing


class _Cursor:
    """Bounds-checked little-endian reads over a bytes-like body."""

    def __init__(self, data):
        self.data = data
        self.pos = 0

    def take(self, n):
        end = self.pos + n
        if n < 0 or end > len(self.data):
            raise _Corrupt(f'field of {n} bytes overruns the record ({len(self.data)} bytes)')
        chunk = self.data[self.pos:end]
        self.pos = end
        return chunk

    def unpack(self, fmt):
        size = struct.calcsize(fmt)
        return struct.unpack(fmt, self.take(size))

    def u16(self):
        return self.unpack('<H')[0]

    def u32(self):
        return self.unpack('<I')[0]

    def u64(self):
        return self.unpack('<Q')[0]

    def string(self):
        try:
            return bytes(self.take(self.u32())).decode('utf-8')
        except UnicodeDecodeError as exc:
            raise _Corrupt(f'string is not UTF-8: {exc}') from exc

    def string_map(self):
        end = self.pos + self.u32()
        if end > len(self.data):
            raise _Corrupt('map overruns the record')
        out = {}
        while self.pos < end:
            key = self.string()
            out[key] = self.string()
        return out


def _parse_chunk(body):
    """Return (records bytes, compression) of a chunk body, checked against its CRC."""
    cur = _Cursor(body)
    cur.u64()
    cur.u64()
    size = cur.u64()
    crc = cur.u32()
    compression = cur.string()
    compressed = bytes(cur.take(cur.u64()))
    if compression == '':
        records = compressed
    elif compression == 'zstd':
        import zstandard

        try:
            records = zstandard.ZstdDecompressor().decompress(compressed, max_output_size=size)
        except zstandard.ZstdError as exc:
            raise _Corrupt(f'zstd data does not decompress: {exc}') from exc
    elif compression == 'lz4':
        import lz4.frame

        try:
            records = lz4.frame.decompress(compressed)
        except RuntimeError as exc:
            raise _Corrupt(f'lz4 data does not decompress: {exc}') from exc
    else:
        raise _Corrupt(f'unknown compression {compression!r}')
    if len(records) != size:
        raise _Corrupt(f'decompressed to {len(records)} bytes, expected {size}')
    if crc and zlib.crc32(records) != crc:
        raise _Corrupt('CRC mismatch')
    return records, crc != 0


class _Scan:
    """Collects schemas, channels, messages and metadata from the records of one file."""

    def __init__(self, path):
        self.path = path
        self.schemas = {}
        self.channels = {}
        self.messages = []
        self.metadata = []
        self.header = ('', '')
        self.problems = []
        self.lost_chunks = 0

    def record(self, opcode, body, in_chunk=False):
        if opcode == OP_MESSAGE:
            cur = _Cursor(body)
            channel_id, sequence, log_time, publish_time = cur.unpack('<HIQQ')
            self.messages.append((channel_id, sequence, log_time, publish_time,
                                  bytes(body[cur.pos:])))
        elif opcode == OP_SCHEMA:
            cur = _Cursor(body)
            schema_id = cur.u16()
            name = cur.string()
            encoding = cur.string()
            data = bytes(cur.take(cur.u32()))
            self.schemas[schema_id] = (name, encoding, data)
        elif opcode == OP_CHANNEL:
            cur = _Cursor(body)
            channel_id = cur.u16()
            schema_id = cur.u16()
            topic = cur.string()
            encoding = cur.string()
            metadata = cur.string_map()
            self.channels[channel_id] = (topic, encoding, schema_id, metadata)
        elif in_chunk:
            return  # chunks hold only schemas, channels and messages
        elif opcode == OP_HEADER:
            cur = _Cursor(body)
            self.header = (cur.string(), cur.string())
        elif opcode == OP_METADATA:
            cur = _Cursor(body)
            name = cur.string()
            self.metadata.append((name, cur.string_map()))
        elif opcode == OP_CHUNK:
            self.chunk(body)

    def chunk(self, body):
        records, _ = _parse_chunk(body)
        pos = 0
        while pos < len(records):
            if len(records) - pos < _RECORD_HEAD.size:
                raise _Corrupt('chunk ends inside a record header')
            opcode, length = _RECORD_HEAD.unpack_from(records, pos)
            start = pos + _RECORD_HEAD.size
            if start + length > len(records):
                raise _Corrupt('chunk ends inside a record')
            self.record(opcode, memoryview(records)[start:start + length], in_chunk=True)
            pos = start + length


def _plausible_chunk(data, pos):
    """Tell whether an intact, CRC-checked chunk record starts at ``pos``."""
    if len(data) - pos < _RECORD_HEAD.size:
        return False
    opcode, length = _RECORD_HEAD.unpack_from(data, pos)
    start = pos + _RECORD_HEAD.size
    if opcode != OP_CHUNK or start + length > len(data) or length < 40:
        return False
    try:
        _, checked = _parse_chunk(memoryview(data)[start:start + length])
    except (_Corrupt, struct.error):
        return False
    return checked


def _resync(data, pos):
    """Return the offset of the next intact chunk after ``pos``, or None."""
    needle = bytes([OP_CHUNK])
    pos = data.find(needle, pos + 1)
    while pos != -1:
        if _plausible_chunk(data, pos):
            return pos
        pos = data.find(needle, pos + 1)
    return None


def _scan(path, data):
    """Scan the records of a whole file; returns (_Scan, closed)."""
    scan = _Scan(path)
    pos = len(MAGIC)
    closed = False
    while pos < len(data):
        remaining = len(data) - pos
        if remaining < _RECORD_HEAD.size:
            scan.problems.append(f'truncated: the last {remaining} bytes are a cut-off record '
                                 'header')
            break
        opcode, length = _RECORD_HEAD.unpack_from(data, pos)
        start = pos + _RECORD_HEAD.size
        name = OP_NAMES.get(opcode)
        if name is None and opcode < 0x80:
            target = _resync(data, pos)
            skipped = (target if target is not None else len(data)) - pos
            scan.problems.append(f'corrupt: {skipped} bytes at offset {pos} are not MCAP '
                                 f'records (opcode 0x{opcode:02x}); '
                                 + ('resumed at the next intact chunk' if target is not None
                                    else 'nothing after them could be read'))
            if target is None:
                break
            pos = target
            continue
        if start + length > len(data):
            target = _resync(data, pos)
            if target is None:
                scan.problems.append(
                    f'truncated: the {name or "private"} record at offset {pos} is cut off '
                    f'({len(data) - start} of {length} bytes present)')
                break
            scan.problems.append(f'corrupt: the {name or "private"} record at offset {pos} '
                                 f'claims {length} bytes; resumed at the next intact chunk '
                                 f'at offset {target}')
            pos = target
            continue
        try:
            scan.record(opcode, memoryview(data)[start:start + length])
        except (_Corrupt, struct.error) as exc:
            if opcode == OP_CHUNK:
                scan.lost_chunks += 1
                scan.problems.append(f'corrupt: the chunk at offset {pos} is damaged ({exc}); '
                                     'its messages are lost')
            else:
                scan.problems.append(f'corrupt: the {name or "private"} record at offset '
                                     f'{pos} does not parse ({exc})')
        pos = start + length
        if opcode == OP_FOOTER:
            tail = bytes(data[pos:])
            if tail == MAGIC:
                closed = True
            else:
                scan.problems.append(f'corrupt: {len(tail)} bytes after the footer instead '
                                     'of the closing magic')
            break
    else:
        scan.problems.append('not closed: no summary section or footer (the writer stopped '
                             'without close(), e.g. killed)')
    return scan, closed


# --------------------------------------------------------------------------- decoding


def message_class(type_name):
    """
    Return the generated rclpy class of a ROS type name.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type``.

    Returns
    -------
    type

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` if the type is not installed.

    """
    package, _, name = type_name.rpartition('/')
    module_name = package.replace('/', '.')
    try:
        return getattr(importlib.import_module(module_name), name)
    except (ImportError, AttributeError, ValueError) as exc:
        raise MctrajError(ErrorCode.INVALID_REQUEST, f'message type {type_name} is not '
                          f'installed: {exc}', type=type_name) from exc


def _deserialize(data, type_name):
    from rclpy.serialization import deserialize_message

    return deserialize_message(data, message_class(type_name))


def _group(result, scan):
    """Turn the scanned messages into LoggedSolve objects."""
    unknown_channels = 0
    undecodable = 0
    solve = None

    def close_current():
        nonlocal solve
        if solve is not None:
            result.solves.append(solve)
        solve = None

    for channel_id, sequence, log_time, publish_time, data in scan.messages:
        channel = scan.channels.get(channel_id)
        if channel is None:
            unknown_channels += 1
            continue
        topic, encoding, schema_id, _ = channel
        schema = scan.schemas.get(schema_id)
        type_name = schema[0] if schema else ''
        kind = _TYPE_KINDS.get(type_name, '') if encoding == 'cdr' else ''
        result.messages += 1
        if not kind:
            result.other_messages += 1
            continue
        try:
            msg = _deserialize(data, type_name)
        except Exception as exc:  # rclpy raises plain exceptions on bad CDR
            undecodable += 1
            LOG.debug('%s: cannot decode a %s message: %s', result.path, type_name, exc)
            continue
        logged = LoggedMessage(kind, topic, type_name, log_time, publish_time, sequence, data)
        if kind == 'request':
            close_current()
            solve = LoggedSolve(path=result.path, index=len(result.solves), request=msg)
        elif solve is None or (kind == 'summary' and solve.summary is not None):
            close_current()
            solve = LoggedSolve(path=result.path, index=len(result.solves))
        if kind == 'iterations':
            solve.iterations.append(msg)
        elif kind in RESULT_KINDS:
            setattr(solve, kind, msg)
        elif kind == 'summary':
            solve.summary = msg
        solve.messages.append(logged)
        if kind == 'summary':
            close_current()
    close_current()
    if unknown_channels:
        result.problems.append(f'{unknown_channels} messages of channels whose definition was '
                               'lost could not be read')
    if undecodable:
        result.problems.append(f'{undecodable} messages do not decode as their type')


def read_log(source):
    """
    Read the solves of one log file, recovering what it can from a damaged one.

    Parameters
    ----------
    source : str or os.PathLike or bytes or binary stream
        The file, its bytes, or a stream positioned at its start.

    Returns
    -------
    SolveLogFile
        ``recovered`` is True (and a warning is logged) if the file was not
        closed or had damaged parts; ``problems`` says what was lost.

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` naming the file if it cannot be read or is not MCAP.

    """
    if isinstance(source, (bytes, bytearray, memoryview)):
        path, data = '<bytes>', bytes(source)
    elif isinstance(source, (str, os.PathLike)):
        path = str(pathlib.Path(source))
        try:
            data = pathlib.Path(source).read_bytes()
        except OSError as exc:
            raise _unreadable(path, f'cannot read the file: {exc.strerror or exc}') from exc
    else:
        path = str(getattr(source, 'name', '<stream>'))
        data = source.read()
    if not data:
        raise _unreadable(path, 'is empty (0 bytes), not an MCAP file; nothing was recovered')
    if data[:len(MAGIC)] != MAGIC:
        raise _unreadable(path, f'is not an MCAP file (it starts with {data[:8]!r}, not the '
                          'MCAP magic); nothing was recovered')
    scan, closed = _scan(path, data)
    result = SolveLogFile(path=path, size=len(data), profile=scan.header[0],
                          library=scan.header[1], closed=closed, problems=list(scan.problems))
    for name, values in scan.metadata:
        result.metadata[name] = values
        if name.startswith(METADATA_ROBOT_PREFIX):
            robot = values.get('robot', name[len(METADATA_ROBOT_PREFIX):])
            result.robots[robot] = RobotRecord(robot, values.get('urdf', ''),
                                               values.get('settings', ''),
                                               values.get('version', ''))
    if scan.header[0] != 'ros2':
        result.problems.append(f'profile is {scan.header[0]!r}, not ros2')
    _group(result, scan)
    if METADATA_FILE not in result.metadata and not result.solves:
        result.problems.append('no mctraj_planner records found')
    if result.recovered:
        LOG.warning('%s', result.describe())
    return result


def iter_solves(sources):
    """
    Yield the solves of several logs, file by file in the order given.

    Parameters
    ----------
    sources : iterable of str or os.PathLike
        Log files.

    Yields
    ------
    LoggedSolve

    Raises
    ------
    MctrajError
        As :func:`read_log`.

    """
    for source in sources:
        yield from read_log(source).solves
