# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The node's MCAP solve log: opened from the parameters, written as solves happen.

:class:`NodeLog` wraps a :class:`~mctraj_planner.log.writer.SolveLog` for the
node: it opens it in ``log_directory`` (or not, with ``log.enabled`` false),
writes each record of a solve under one lock, and turns a write failure into
one line of the node's log and of ``~/status`` (``last_error``) per distinct
error, so that planning goes on.
"""

import pathlib
import threading

from mctraj_planner.core import settings as robot_settings
from mctraj_planner.errors import MctrajError
from mctraj_planner.log import files as log_files
from mctraj_planner.log import writer as log_writer
from mctraj_planner.ros.parameters import ParameterError


class NodeLog:
    """
    The solve log of one node.

    Parameters
    ----------
    config : dict
        The node's checked parameters (``log_directory``, ``log.*``).
    models : dict
        Robot name -> MechanismModel, each recorded with its URDF and settings.
    namespace : str
        The node's fully qualified name, recorded in the files.
    logger : rclpy logger
        Where a write failure is reported.

    Raises
    ------
    ParameterError
        If ``log_directory`` cannot hold MCAP logs.

    """

    def __init__(self, config, models, namespace, logger):
        directory = config['log_directory'] or str(log_files.default_directory())
        self.directory = pathlib.Path(directory).expanduser()
        # The latest write failure ('' once a solve was logged whole again).
        self.error = ''
        self._logger = logger
        self._lock = threading.Lock()
        self._log = None
        if not config['log.enabled']:
            return
        try:
            log = log_writer.SolveLog(
                self.directory, max_bytes=config['log.max_bytes'],
                max_solves=config['log.max_solves'], namespace=namespace)
            for name, model in models.items():
                log.add_robot(name, model.urdf, robot_settings.thaw(model.settings))
        except (OSError, MctrajError) as exc:
            reason = exc.message if isinstance(exc, MctrajError) else str(exc)
            raise ParameterError('log_directory', directory,
                                 f'cannot write MCAP logs there: {reason}')
        self._log = log

    @property
    def enabled(self):
        """Return whether solves are logged (``log.enabled`` and not closed)."""
        return self._log is not None

    @property
    def paths(self):
        """Return the MCAP files written so far (list of pathlib.Path)."""
        return self._log.paths if self._log is not None else []

    def add_robot(self, name, model):
        """Record a robot's (new) URDF and settings."""
        if self._log is not None:
            with self._lock:
                self._log.add_robot(name, model.urdf, robot_settings.thaw(model.settings))

    def record(self, job, method, *args, **kwargs):
        """
        Write one record of a job's solve, as it happens.

        ``method`` is a :class:`~mctraj_planner.log.writer.SolveLog` method
        name. A write failure is reported on status (``last_error``) and the
        node's log, once per distinct error; planning goes on.

        """
        if self._log is None or 'request_msg' not in job.context:
            return
        with self._lock:
            try:
                ok = getattr(self._log, method)(*args, **kwargs)
            except Exception as exc:  # noqa: B902 - a writer bug must not stop planning
                ok, self._log.last_error = False, f'{type(exc).__name__}: {exc}'
            if ok is False:
                text = f'MCAP log of {job.solve_id}: {self._log.last_error}'
                if text != self.error:
                    self._logger.error(text)
                self.error = text
            elif method == 'end_solve':
                self.error = ''

    def close(self):
        """Close the log (a failure is reported on the node's log); then it is off."""
        if self._log is None:
            return
        with self._lock:
            if not self._log.close():
                self._logger.error(f'MCAP log not closed cleanly: {self._log.last_error}')
        self._log = None
