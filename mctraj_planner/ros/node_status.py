# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
What the node says of each robot: the ``~/status`` and ``/diagnostics`` messages.

The node remembers, per robot, its last error, its last finished solve and
its last topic goal (:class:`RobotRecords`, under one lock of its own).
:func:`status_msg` puts one robot's record together with its worker's state
into a ``mctraj_msgs/PlannerStatus``; :func:`diagnostics_msg` makes the
``diagnostic_msgs/DiagnosticArray`` of every robot, one status each
(:func:`.diagnostics.robot_status`).
"""

import threading

from diagnostic_msgs.msg import DiagnosticArray
from mctraj_msgs.msg import PlannerStatus
from mctraj_planner.ros import diagnostics


class RobotRecords:
    """
    The last error, summary and topic goal of each configured robot.

    Parameters
    ----------
    robots : iterable of str
        The configured robots (also those that wait for a description).

    """

    def __init__(self, robots):
        self._lock = threading.Lock()
        self._records = {name: {'last_error': '', 'last_summary': None, 'last_goal': None}
                         for name in robots}

    def __contains__(self, robot):
        return robot in self._records

    def __iter__(self):
        return iter(self._records)

    def set_goal(self, robot, solve_id, stamp):
        """Remember the latest topic goal of ``robot``: its solve id and header stamp."""
        with self._lock:
            self._records[robot]['last_goal'] = (solve_id, stamp)

    def set_error(self, robot, solve_id, error):
        """Remember ``<solve id>: <CODE>: <message>`` of an MctrajError as ``last_error``."""
        with self._lock:
            self._records[robot]['last_error'] = (f'{solve_id}: {error.code.name}: '
                                                  f'{error.message}')

    def set_summary(self, robot, summary):
        """Remember the ``SolveSummary`` of the last solve of ``robot`` that started."""
        with self._lock:
            self._records[robot]['last_summary'] = summary

    def get(self, robot):
        """Return a copy of the record: ``last_error``, ``last_summary``, ``last_goal``."""
        with self._lock:
            return dict(self._records[robot])


def status_msg(robot, stamp, record, waiting='', worker_state=None, log_error=''):
    """
    Return the ``PlannerStatus`` of one robot.

    Parameters
    ----------
    robot : str
        The robot.
    stamp : builtin_interfaces.msg.Time
        The header stamp (the node's clock).
    record : dict
        :meth:`RobotRecords.get` of the robot.
    waiting : str
        Why the robot has no model yet; '' if it has one (the state is then
        the worker's).
    worker_state : tuple of (str, int), optional
        :meth:`~mctraj_planner.ros.worker.RobotWorker.state`; None if the
        robot has no worker.
    log_error : str
        The MCAP log's last write error, appended to ``last_error`` after ``' | '``.

    Returns
    -------
    mctraj_msgs.msg.PlannerStatus

    """
    msg = PlannerStatus()
    msg.header.stamp = stamp
    msg.robot = robot
    if waiting:
        msg.state, msg.state_text = PlannerStatus.STATE_WAITING, waiting
    elif worker_state is not None:
        current, queued = worker_state
        msg.state = PlannerStatus.STATE_SOLVING if current else PlannerStatus.STATE_IDLE
        msg.state_text = 'solving' if current else 'idle'
        msg.current_solve_id = current
        msg.queue_length = queued
    msg.last_error = ' | '.join(e for e in (record['last_error'], log_error) if e)
    if record['last_summary'] is not None:
        msg.last_summary = record['last_summary']
    if record['last_goal'] is not None:
        msg.last_goal_solve_id, msg.last_goal_stamp = record['last_goal']
    return msg


def diagnostics_msg(node_name, stamp, now, records, health, waiting, restart_warn_period,
                    log_state, log_error):
    """
    Return the ``DiagnosticArray`` of every robot (see :mod:`.diagnostics`).

    Parameters
    ----------
    node_name : str
        The node's fully qualified name; each status is ``'<node_name>: <robot>'``.
    stamp : builtin_interfaces.msg.Time
        The header stamp.
    now : float
        ``time.monotonic()`` now (the clock of the workers' ``last_restart``).
    records : RobotRecords
        The robots, in the order of their statuses.
    health : dict
        Robot -> :meth:`~mctraj_planner.ros.worker.RobotWorker.health`, or
        None for a robot with no worker yet.
    waiting : dict
        Robot -> why it has no model yet ('' if it has one).
    restart_warn_period : float
        Seconds a worker restart keeps the level at WARN.
    log_state : str
        ``'ok'`` or ``'off'``.
    log_error : str
        The MCAP log's last write error; '' if none.

    Returns
    -------
    diagnostic_msgs.msg.DiagnosticArray

    """
    array = DiagnosticArray()
    array.header.stamp = stamp
    for robot in records:
        record = records.get(robot)
        array.status.append(diagnostics.robot_status(
            f'{node_name}: {robot}', robot, health[robot], now,
            restart_warn_period=restart_warn_period, waiting=waiting[robot],
            last_error=record['last_error'], last_summary=record['last_summary'],
            log_state=log_state, log_error=log_error))
    return array
