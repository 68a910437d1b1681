# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Read solve logs back: solves grouped by their id, as ROS messages and core requests.

:func:`read_log` scans an MCAP file with :func:`.recovery.scan` (the same way
whether or not it was closed; damaged parts are skipped) and groups the
messages into solves (:mod:`.schema` lists the topics). Solves of several
robots interleave in a file, so grouping goes by ``solve_id``: a
``PlanRequest`` opens a solve, the ``SolverIteration`` messages with its id
belong to it, and its ``SolveSummary`` completes it; the ``JointTrajectory``,
``LinkTrajectory`` and ``MarkerArray`` (which carry no solve id) are written
right before their summary and go with it. A solve without a summary (the
writer was killed mid-solve) is kept and marked incomplete. Solves are listed
in the order they started. ``robot_description`` messages give
:attr:`SolveLogFile.descriptions`.

A recovered file (not closed, or damaged) has ``recovered`` True and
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

from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.log import recovery
from mctraj_planner.log.metadata import METADATA_FILE
from mctraj_planner.log.metadata import METADATA_ROBOT_PREFIX
from mctraj_planner.log.schema import KIND_TYPES
from mctraj_planner.log.schema import RESULT_KINDS
from mctraj_planner.log.schema import split_type_name
import yaml

LOG = logging.getLogger(__name__)

_TYPE_KINDS = {type_name: kind for kind, type_name in KIND_TYPES.items()}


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

    def _named(self, field):
        """Return ``field`` of the request, else of the summary, else ''."""
        source = self.request if self.request is not None else self.summary
        return getattr(source, field) if source is not None else ''

    @property
    def robot(self):
        """Return the robot name, from the request (or the summary)."""
        return self._named('robot')

    @property
    def solve_id(self):
        """Return the solve's identifier, from the request (or the summary)."""
        return self._named('solve_id')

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
    descriptions : dict
        Robot name -> URDF text of its ``robot_description`` message.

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
    descriptions: dict = dataclasses.field(default_factory=dict)

    @property
    def recovered(self):
        """Tell whether the file was not closed cleanly or had damaged parts."""
        return not self.closed or bool(self.problems)

    @property
    def complete_solves(self):
        """Count the solves whose summary was read."""
        return sum(1 for solve in self.solves if solve.complete)

    @property
    def incomplete_solves(self):
        """Return the solves without a summary (e.g. in flight when the writer was killed)."""
        return [solve for solve in self.solves if not solve.complete]

    def describe(self):
        """
        Return one line on what was recovered, naming the file.

        Returns
        -------
        str

        """
        if not self.recovered:
            return f'{self.path}: {len(self.solves)} solves, closed cleanly'
        incomplete = [solve.solve_id or f'#{solve.index}' for solve in self.incomplete_solves]
        text = (f'{self.path}: recovered {self.complete_solves} complete solves'
                + (f' and {len(incomplete)} incomplete (no summary: {", ".join(incomplete)})'
                   if incomplete else '')
                + f' from {self.messages} messages; ')
        return text + '; '.join(self.problems)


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
        ``INVALID_REQUEST`` if the type is not installed (or the name is not
        ``pkg/Type`` or ``pkg/msg/Type``, :func:`~.schema.split_type_name`).

    """
    try:
        package, namespace, name = split_type_name(type_name)
        return getattr(importlib.import_module(f'{package}.{namespace}'), name)
    except (MctrajError, ImportError, AttributeError, ValueError) as exc:
        raise MctrajError(ErrorCode.INVALID_REQUEST, f'message type {type_name} is not '
                          f'installed: {exc}', type=type_name) from exc


def _deserialize(data, type_name):
    from rclpy.serialization import deserialize_message

    return deserialize_message(data, message_class(type_name))


def _decode(result, scan, message):
    """Return (kind, topic, type name, rclpy message) of a scanned message, or None."""
    channel = scan.channels.get(message.channel_id)
    if channel is None:
        return 'unknown channel'
    schema = scan.schemas.get(channel.schema_id)
    type_name = schema.name if schema is not None else ''
    kind = _TYPE_KINDS.get(type_name, '') if channel.message_encoding == 'cdr' else ''
    result.messages += 1
    if not kind:
        result.other_messages += 1
        return None
    try:
        msg = _deserialize(message.data, type_name)
    except Exception as exc:  # noqa: B902 - rclpy raises plain exceptions on bad CDR
        LOG.debug('%s: cannot decode a %s message: %s', result.path, type_name, exc)
        return 'undecodable'
    return kind, channel.topic, type_name, msg


def _group(result, scan):
    """Turn the scanned messages into LoggedSolve objects, by solve id (module docstring)."""
    lost = {'unknown channel': 0, 'undecodable': 0}
    by_id = {}
    pending = []

    def solve_of(solve_id, request=None):
        solve = by_id.get(solve_id)
        if solve is None or (request is not None and solve.request is not None):
            solve = LoggedSolve(path=result.path, index=len(result.solves))
            result.solves.append(solve)
            by_id[solve_id] = solve
        return solve

    for message in scan.messages:
        decoded = _decode(result, scan, message)
        if isinstance(decoded, str):
            lost[decoded] += 1
            continue
        if decoded is None:
            continue
        kind, topic, type_name, msg = decoded
        logged = LoggedMessage(kind, topic, type_name, message.log_time,
                               message.publish_time, message.sequence, message.data)
        if kind == 'robot_description':
            robot = topic.rstrip('/').split('/')[-2]
            result.descriptions[robot] = msg.data
            continue
        if kind in RESULT_KINDS:
            pending.append((kind, msg, logged))
            continue
        if kind == 'request':
            solve = solve_of(msg.solve_id, request=msg)
            solve.request = msg
        else:
            solve = solve_of(msg.solve_id)
        if kind == 'summary':
            if solve.summary is not None:
                solve = LoggedSolve(path=result.path, index=len(result.solves))
                result.solves.append(solve)
            for result_kind, result_msg, result_logged in pending:
                setattr(solve, result_kind, result_msg)
                solve.messages.append(result_logged)
            pending = []
            solve.summary = msg
            by_id.pop(msg.solve_id, None)
        elif kind == 'iterations':
            solve.iterations.append(msg)
        solve.messages.append(logged)
    if lost['unknown channel']:
        result.problems.append(f'{lost["unknown channel"]} messages of channels whose '
                               'definition was lost could not be read')
    if lost['undecodable']:
        result.problems.append(f'{lost["undecodable"]} messages do not decode as their type')
    if pending:
        result.problems.append(f'{len(pending)} result messages without the summary that '
                               'should follow them')


def solve_status(solve):
    """
    Return the status word of a logged solve.

    Parameters
    ----------
    solve : LoggedSolve
        A solve read by :func:`~mctraj_planner.log.reader.read_log`.

    Returns
    -------
    str
        ``ok``, ``incomplete`` or the error code name (e.g. ``SOLVER_FAILED``).

    """
    if solve.summary is None:
        return 'incomplete'
    if solve.summary.success:
        return 'ok'
    try:
        return ErrorCode(solve.summary.error_code).name
    except ValueError:
        return f'error {solve.summary.error_code}'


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
    if data[:len(recovery.MAGIC)] != recovery.MAGIC:
        raise _unreadable(path, f'is not an MCAP file (it starts with {data[:8]!r}, not the '
                          'MCAP magic); nothing was recovered')
    scan = recovery.scan(data)
    header = scan.header
    result = SolveLogFile(path=path, size=len(data),
                          profile=header.profile if header is not None else '',
                          library=header.library if header is not None else '',
                          closed=scan.closed, problems=list(scan.problems))
    for record in scan.metadata:
        name, values = record.name, dict(record.metadata)
        result.metadata[name] = values
        if name.startswith(METADATA_ROBOT_PREFIX):
            robot = values.get('robot', name[len(METADATA_ROBOT_PREFIX):])
            result.robots[robot] = RobotRecord(robot, values.get('urdf', ''),
                                               values.get('settings', ''),
                                               values.get('version', ''))
    if result.profile != 'ros2':
        result.problems.append(f'profile is {result.profile!r}, not ros2')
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
