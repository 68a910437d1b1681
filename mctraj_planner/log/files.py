# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Where a solve log's files go: the directory, the file names, opening and syncing them.

:func:`default_directory` is ``$ROS_HOME/mctraj_logs``; :func:`check_directory`
creates a log directory and proves it writable; :func:`file_name` names a
log's next file (sortable by time); :func:`open_stream` is the one place a
file is opened (the tests replace it to inject disk errors), :func:`discard`
closes and removes one that could not be started. Errors name the path
(:func:`internal`, :func:`describe`).
"""

import datetime
import os
import pathlib
import threading

from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError

FILE_PREFIX = 'mctraj_'
FILE_SUFFIX = '.mcap'


def internal(message, **fields):
    """Return an ``INTERNAL`` :class:`MctrajError` (a log that cannot be written)."""
    return MctrajError(ErrorCode.INTERNAL, message, **fields)


def default_directory():
    """
    Return the default log directory: ``$ROS_HOME/mctraj_logs`` (``~/.ros`` if unset).

    Returns
    -------
    pathlib.Path

    """
    ros_home = os.environ.get('ROS_HOME') or os.path.join('~', '.ros')
    return pathlib.Path(ros_home).expanduser() / 'mctraj_logs'


def file_name(sequence):
    """
    Return the name of a log's next file: ``mctraj_<UTC YYYYmmddTHHMMSS>Z_<pid>_<seq>.mcap``.

    Parameters
    ----------
    sequence : int
        The file's number within its log, from 0.

    Returns
    -------
    str

    """
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%S')
    return f'{FILE_PREFIX}{stamp}Z_{os.getpid()}_{sequence:04d}{FILE_SUFFIX}'


def open_stream(path, exclusive):
    """Open a log file for writing (a seam the tests replace to inject disk errors)."""
    return open(path, 'xb' if exclusive else 'wb')


def discard(stream, path):
    """Close a file that could not be started and remove it (either may be None; best effort)."""
    if stream is not None:
        try:
            stream.close()
        except (OSError, ValueError):
            pass
    if path is not None:
        try:
            path.unlink()
        except OSError:
            pass


def fsync_directory(directory):
    """Make a new file's directory entry durable (errors are ignored: best effort)."""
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


def describe(exc):
    """Return an I/O error as text: its strerror and errno, else its type and message."""
    if isinstance(exc, OSError) and exc.strerror:
        return f'{exc.strerror} (errno {exc.errno})'
    return f'{type(exc).__name__}: {exc}'


def check_directory(directory):
    """Create the log directory and prove it writable; raise MctrajError naming it."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise internal(f'cannot create the solve log directory {directory}: {describe(exc)}',
                       path=str(directory)) from exc
    if not directory.is_dir():
        raise internal(f'the solve log directory {directory} is not a directory',
                       path=str(directory))
    probe = directory / f'.{FILE_PREFIX}probe_{os.getpid()}_{threading.get_ident()}'
    try:
        with open(probe, 'wb') as stream:
            stream.write(b'\0')
            stream.flush()
    except OSError as exc:
        raise internal(f'the solve log directory {directory} is not writable: '
                       f'{describe(exc)}', path=str(directory)) from exc
    finally:
        try:
            probe.unlink()
        except OSError:
            pass
