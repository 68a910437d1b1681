# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The planner's ``/diagnostics`` statuses: one ``diagnostic_msgs/DiagnosticStatus`` per robot.

The node publishes a ``DiagnosticArray`` of them at 1 Hz (as
diagnostic_updater does). Levels an operator expects:

- ERROR: the solver process cannot start (its model or planner fails to
  build), its last one died before it was ready and none has started since
  (``start_error``: requests are refused while it retries), or the MCAP log
  could not be written (``log_error``);
- WARN: the robot waits for its ``robot_description``, its solver process is
  not up (being replaced), or it was restarted (a crash or a stuck solve
  killed by the watchdog) less than ``restart_warn_period`` seconds ago;
- OK otherwise.

The values are plain text, as DiagnosticStatus wants them: ``worker_alive``,
``worker_pid``, ``restarts``, ``queue_length``, ``current_solve_id``,
``last_error``, ``last_solve_id``, ``last_solve_time`` (s), ``last_iterations``,
``log_writer``.
"""

import math

from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_msgs.msg import KeyValue

# Seconds a worker restart keeps the robot's status at WARN, by default.
DEFAULT_RESTART_WARN_PERIOD = 60.0


def robot_status(name, robot, health, now, restart_warn_period=DEFAULT_RESTART_WARN_PERIOD,
                 waiting='', last_error='', last_summary=None, log_state='ok', log_error=''):
    """
    Return the ``DiagnosticStatus`` of one robot.

    Parameters
    ----------
    name : str
        Status name, e.g. ``'/mctraj_planner: arm'``.
    robot : str
        The robot (also the ``hardware_id``).
    health : dict or None
        :meth:`~mctraj_planner.ros.worker.RobotWorker.health`; None before the
        robot has a worker (waiting for its description).
    now : float
        ``time.monotonic()`` now (the clock of ``health['last_restart']``).
    restart_warn_period : float
        Seconds a restart keeps the level at WARN.
    waiting : str
        Why the robot has no model yet (e.g. ``waiting for robot_description on
        /robot_description``); '' if it has one.
    last_error : str
        The status topic's ``last_error`` of the robot.
    last_summary : mctraj_msgs.msg.SolveSummary, optional
        The last finished solve.
    log_state : str
        ``ok``, ``off`` or ``error``.
    log_error : str
        The log writer's last error; '' if none.

    Returns
    -------
    diagnostic_msgs.msg.DiagnosticStatus

    """
    health = dict(health or {})
    level, problems = _level(health, now, restart_warn_period, waiting, log_error)
    status = DiagnosticStatus(level=level, name=name, hardware_id=robot,
                              message='; '.join(problems) or 'ok')
    values = _values(health, last_error, last_summary, log_state, log_error)
    status.values = [KeyValue(key=key, value=value) for key, value in values.items()]
    return status


def _level(health, now, restart_warn_period, waiting, log_error):
    """Return the level of a robot's status and its problems (errors first, then warnings)."""
    level, problems = DiagnosticStatus.OK, []
    if health.get('fatal'):
        level = DiagnosticStatus.ERROR
        problems.append(f'solver process cannot start: {health["fatal"]}')
    elif health.get('start_error') and not health.get('alive'):
        level = DiagnosticStatus.ERROR
        problems.append(f'solver process died before it was ready ({health["start_error"]}); '
                        'retrying, requests refused')
    if log_error:
        level = DiagnosticStatus.ERROR
        problems.append(f'log write error: {log_error}')
    warnings = []
    if waiting:
        warnings.append(waiting)
    elif not health.get('alive') and not health.get('fatal') and not health.get('start_error'):
        warnings.append('solver process starting')
    last_restart = health.get('last_restart')
    if last_restart is not None and now - last_restart < restart_warn_period:
        warnings.append(f'solver process restarted {now - last_restart:.0f} s ago '
                        f'({health.get("restarts", 0)} restarts)')
    if warnings and level == DiagnosticStatus.OK:
        level = DiagnosticStatus.WARN
    problems.extend(warnings)
    return level, problems


def _values(health, last_error, last_summary, log_state, log_error):
    """Return the key-value pairs of a robot's status (every value a string)."""
    values = {
        'worker_alive': str(bool(health.get('alive'))).lower(),
        'worker_pid': '' if health.get('pid') is None else str(health['pid']),
        'restarts': str(int(health.get('restarts', 0))),
        'queue_length': str(int(health.get('queue_length', 0))),
        'current_solve_id': str(health.get('current', '')),
        'last_error': last_error,
        'last_solve_id': '', 'last_solve_time': '', 'last_iterations': '',
        'log_writer': log_state if not log_error else 'error',
    }
    if last_summary is not None and last_summary.solve_id:
        wall = float(last_summary.wall_time)
        values['last_solve_id'] = last_summary.solve_id
        values['last_solve_time'] = f'{wall:.3f}' if math.isfinite(wall) else ''
        values['last_iterations'] = str(int(last_summary.iterations))
    return values
