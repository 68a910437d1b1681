# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The MCAP solve log: records written as they happen, exact CDR bytes, durable solves.

The topics and types are :mod:`mctraj_planner.log.schema`'s. Calls, all
thread-safe, each returning True when its record was written:

- :meth:`SolveLog.add_robot` once per robot: a metadata record and a
  ``<ns>/<robot>/robot_description`` message (``std_msgs/msg/String``, the
  URDF, transient local as robot_state_publisher offers it) in this and every
  later file;
- :meth:`SolveLog.begin_solve` when a solve starts, with its request;
- :meth:`SolveLog.iteration` for each Ipopt iteration, as it is reported;
- :meth:`SolveLog.end_solve` with the results and the summary.

Solves of several robots may be open at once: their records interleave in the
file (the solve id is in every solve message, the reader groups by it).

Times: each method takes the record's ``log_time`` (integer ns) and by
default reads the ``clock`` at the call, so a record is stamped when it
happened: the request when received (the node passes that time), each
iteration when reported, the results when the solve ended. ``publish_time``
is the message's ``header.stamp`` (the first marker's for a ``MarkerArray``),
``log_time`` where there is none or it is zero. ``sequence`` counts the
messages of each channel within a file from 1.

Format: the ``ros2`` MCAP profile as rosbag2's MCAP storage writes it, each
message exactly its CDR bytes (:func:`.cdr.serialize`: no trailing byte,
padding zeroed); the schemas, channels, chunks, summary and rosbag2 metadata
are :mod:`.mcap_file`'s, the ``mctraj_planner`` metadata records :mod:`.metadata`'s.

Durability. Every record is handed to the operating system as it is written
(the chunk is ended, :meth:`mcap.writer.Writer.flush`), so a ``kill -9``
loses nothing written: the request and the iterations so far of a solve in
flight are on disk in whole, CRC-checked chunks, and
:func:`mctraj_planner.log.reader.read_log` reads that solve back as
incomplete. At solve boundaries (:meth:`SolveLog.begin_solve`,
:meth:`SolveLog.end_solve`) the file is also ``fsync``ed, against power loss.
:meth:`SolveLog.close` (call it on SIGINT/SIGTERM, after the executor stopped;
not from inside a signal handler) writes the summary section and the footer.

Files: :class:`SolveLog` writes ``mctraj_<UTC YYYYmmddTHHMMSS>Z_<pid>_<seq>.mcap``
(sortable by time; ``seq`` counts the files of one log from 0000) in its
directory, created if missing. A new file starts at the first solve and, when
no solve is open, at the start of a solve once the current file holds
``max_solves`` solves or ``max_bytes`` bytes (0 disables either limit), so a
solve never spans two files. :meth:`SolveLog.to_file` writes one given file
(or stream) without rotation, for ``mctraj plan --mcap FILE``
(:func:`.plan_record.record_plan` logs a core solve into it). File names and
the directory checks are :mod:`.files`'s, the metadata records
:mod:`.metadata`'s.

Errors: an unusable directory or target raises :class:`MctrajError`
(``INTERNAL``, naming the path) when the log is created. Any later write error
(disk full, I/O error) never raises into planning: the method returns False,
:attr:`SolveLog.last_error` holds a message naming the file, the file is
dropped (what was written stays readable), and the next solve tries a new
file.

One concern, read top to bottom (about 500 lines): :class:`SolveLog`, its
records, then its files.
"""

import logging
import os
import pathlib
import threading
import time

from mcap.exceptions import McapError
from mctraj_planner.log import cdr
from mctraj_planner.log import files
from mctraj_planner.log import metadata
from mctraj_planner.log.mcap_file import LogFile
from mctraj_planner.log.mcap_file import stamp_ns
from mctraj_planner.log.schema import DEFAULT_NAMESPACE

LOG = logging.getLogger(__name__)

DEFAULT_MAX_BYTES = 64 * 2**20
DEFAULT_MAX_SOLVES = 500


# --------------------------------------------------------------------------- the log


class SolveLog:
    """
    The MCAP log of a planner's solves (module docstring: topics, files, safety).

    Per solve: :meth:`begin_solve`, any number of :meth:`iteration`,
    :meth:`end_solve`; solves may overlap. The methods are thread-safe, take ROS messages, and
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
        files.check_directory(self._directory)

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
                raise files.internal(log.last_error, path=str(log._describe_target()))
        return log

    def _setup(self, clock, namespace):
        self._lock = threading.Lock()
        self._clock = clock or time.time_ns
        self._namespace = str(namespace) or DEFAULT_NAMESPACE
        self._target = None
        self._file = None
        self._robots = {}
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
    def clock(self):
        """Return the callable that reads the log time, integer ns."""
        return self._clock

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

    def add_robot(self, name, urdf_text, settings, log_time=None):
        """
        Record a robot in this and every later file: metadata and ``robot_description``.

        Parameters
        ----------
        name : str
            Robot name, as in requests.
        urdf_text : str
            The URDF XML.
        settings : mapping or str
            Planning settings (e.g. ``model.settings``), or their YAML text.
        log_time : int, optional
            Nanoseconds; the clock now if None.

        Returns
        -------
        bool
            False if writing failed (see :attr:`last_error`).

        Raises
        ------
        MctrajError
            ``INVALID_REQUEST`` if the settings cannot be written as YAML.

        """
        record = metadata.robot_record(name, urdf_text, settings)
        with self._lock:
            self._robots[str(name)] = record
            if self._file is None:
                return not self._closed
            ok = self._write_op('write the metadata of robot ' + repr(str(name)),
                                lambda f: f.writer.add_metadata(
                                    metadata.METADATA_ROBOT_PREFIX + str(name), record))
            return ok and self._write_description(str(name), log_time)

    def begin_solve(self, request_msg, log_time=None):
        """
        Start a solve: rotate if due and no solve is open, log its request, fsync.

        Parameters
        ----------
        request_msg : mctraj_msgs.msg.PlanRequest
            The request, e.g. from ``convert.request_to_msg``.
        log_time : int, optional
            When the request was received, ns; the clock now if None.

        Returns
        -------
        bool

        """
        robot = str(request_msg.robot)
        solve_id = str(request_msg.solve_id)
        with self._lock:
            if self._closed:
                return self._error('cannot log a solve: the solve log is closed')
            current = self._file
            if current is not None and not current.open_solves and self._rotation_due():
                self._close_file()
            if self._file is None and not self._open_file():
                return False
            if solve_id in self._file.open_solves:
                LOG.warning('solve log: solve %r began again before it ended', solve_id)
            self._file.open_solves[solve_id] = robot
            self._file.solves += 1
            self.solve_count += 1
            return (self._write('request', robot, request_msg, log_time)
                    and self._write_op('sync the request', lambda f: f.flush(sync=True)))

    def iteration(self, msg, log_time=None):
        """
        Log one ``mctraj_msgs/SolverIteration`` of an open solve, handed to the OS at once.

        Parameters
        ----------
        msg : mctraj_msgs.msg.SolverIteration
            One iteration (``result_msgs.iteration_msg``); ``solve_id`` names the solve.
        log_time : int, optional
            When Ipopt reported it, ns; the clock now if None.

        Returns
        -------
        bool
            False also if its solve is not open in the current file.

        """
        with self._lock:
            current = self._file
            if current is None or str(msg.solve_id) not in current.open_solves:
                return False
            return (self._write('iterations', current.open_solves[str(msg.solve_id)], msg,
                                log_time)
                    and self._write_op('hand the iteration to the OS',
                                       lambda f: f.flush(sync=False)))

    def end_solve(self, joint_trajectory=None, link_poses=None, markers=None, summary=None,
                  log_time=None):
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
            Its outcome (``result_msgs.summary_msg``); its ``solve_id`` names the
            solve (without it, the one open solve is meant). Without a summary
            the solve reads back as incomplete.
        log_time : int, optional
            When the solve ended, ns; the clock now if None.

        Returns
        -------
        bool
            False also if the solve is not open in the current file.

        """
        with self._lock:
            current = self._file
            if current is None:
                return False
            if summary is not None:
                solve_id = str(summary.solve_id)
            elif len(current.open_solves) == 1:
                solve_id = next(iter(current.open_solves))
            else:
                return self._error('solve log: end_solve without a summary while '
                                   f'{len(current.open_solves)} solves are open')
            if solve_id not in current.open_solves:
                return self._error(f'solve log: solve {solve_id!r} is not open in the '
                                   'current file; its results are not logged')
            robot = current.open_solves.pop(solve_id)
            log_time = int(self._clock()) if log_time is None else int(log_time)
            for kind, msg in (('joint_trajectory', joint_trajectory),
                              ('link_poses', link_poses), ('markers', markers),
                              ('summary', summary)):
                if msg is not None and not self._write(kind, robot, msg, log_time):
                    return False
            return self._write_op('sync the solve', lambda f: f.flush(sync=True))

    def close(self):
        """
        Finish the current file (rosbag2 metadata, summary section, footer, fsync).

        Safe to call more than once. Solves still open stay incomplete.

        Returns
        -------
        bool
            False if finishing the file failed (see :attr:`last_error`).

        """
        with self._lock:
            if self._closed:
                return True
            self._closed = True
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
        name = files.file_name(self._sequence)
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
                    stream = files.open_stream(path, exclusive=False)
                else:
                    stream, owns = target, False
            else:
                self._directory.mkdir(parents=True, exist_ok=True)
                for _ in range(100):
                    path = self._next_path()
                    try:
                        stream = files.open_stream(path, exclusive=True)
                        break
                    except FileExistsError:
                        continue
                else:
                    raise FileExistsError(f'no free file name in {self._directory}')
            current = LogFile(path, stream, owns, self._namespace)
            current.writer.add_metadata(metadata.METADATA_FILE, metadata.file_metadata(
                self._namespace, max(0, self._sequence - 1)))
            for name, record in self._robots.items():
                current.writer.add_metadata(metadata.METADATA_ROBOT_PREFIX + name, record)
            current.flush(sync=True)
            if path is not None and self._directory is not None:
                files.fsync_directory(self._directory)
        except (OSError, McapError, ValueError) as exc:
            return self._start_failed(exc, path, stream, owns)
        self._file = current
        self._opened = True
        if path is not None:
            self._paths.append(path)
        written = [self._write_description(name) for name in self._robots]
        return all(written)

    def _start_failed(self, exc, path, stream, owns):
        """Give up a file :meth:`_open_file` could not start: close it, remove it, say why."""
        where = path if path is not None else (
            self._directory if self._directory is not None else self._describe_target())
        if isinstance(exc, FileExistsError) and path is None:
            exc = OSError(exc.errno, 'the path exists and is not a directory')
        files.discard(stream if owns else None,
                      path if owns and self._directory is not None else None)
        return self._error(f'solve log {where}: cannot start the file: {files.describe(exc)}')

    def _close_file(self):
        current, self._file = self._file, None
        try:
            current.finish()
        except (OSError, McapError, ValueError) as exc:
            current.abandon()
            where = current.path or self._describe_target()
            return self._error(f'solve log {where}: cannot finish the file: {files.describe(exc)}')
        return True

    def _write_description(self, name, log_time=None):
        """Log a robot's URDF on ``<ns>/<robot>/robot_description`` (std_msgs/String)."""
        from std_msgs.msg import String

        current = self._file
        if current is None or name in current.descriptions:
            return current is not None
        current.descriptions.add(name)
        return self._write('robot_description', name,
                           String(data=self._robots[name]['urdf']), log_time)

    def _write(self, kind, robot, msg, log_time=None):
        try:
            data = cdr.serialize(msg)
        except (TypeError, ValueError, AttributeError) as exc:
            return self._error(f'solve log: cannot serialise the {kind} record '
                               f'({type(msg).__name__}): {files.describe(exc)}')
        log_time = int(self._clock()) if log_time is None else int(log_time)
        publish_time = stamp_ns(msg) or log_time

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
            return self._error(f'solve log {where}: cannot {action}: {files.describe(exc)}; '
                               'the next solve starts a new file')
        return True
