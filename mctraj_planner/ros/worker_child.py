# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
A robot's solver process: the child's loop, its pipe protocol, starting and stopping it.

The child is made with the ``spawn`` start method (forking a process that has
initialised rclpy and DDS is unsafe). :func:`serve` is its whole life: build
the planner, then answer one ``('solve', job_id, PlanRequest)`` at a time
with its iterations and its result. :class:`SolverProcess` is the parent's
side: the process, its pipe and cancel event, its readiness and the restart
back-off (:func:`restart_delay`), over :func:`start_child`,
:func:`halt_child` and :func:`kill_child`.

This module imports no ROS package.
"""

import importlib
import multiprocessing
import os
import signal
import time
import traceback

from mctraj_planner.core.warm import WarmStarts
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError

DEFAULT_PLANNER = 'mctraj_planner.core.solve:Planner'
# A child that must stop gets this long to exit before it is killed.
STOP_GRACE = 2.0
# Restart delays after a child died before it was ready: 0.5 s doubling up to 10 s.
RESTART_DELAY_MIN = 0.5
RESTART_DELAY_MAX = 10.0


def _load(spec):
    """Return the object ``'module:attribute'`` names (or spec itself if callable)."""
    if callable(spec):
        return spec
    module_name, _, attribute = spec.partition(':')
    return getattr(importlib.import_module(module_name), attribute)


def serve(conn, cancel, model, planner_spec=DEFAULT_PLANNER):
    """
    Run the child's loop: build a planner for ``model`` and solve on request.

    A request with ``initial_guess: auto`` whose goal is near one this child
    solved before, for the same problem otherwise, starts from the closest such
    solve (:class:`~mctraj_planner.core.warm.WarmStarts`).

    Messages from the parent: ``('solve', job_id, PlanRequest)`` and
    ``('stop',)``. To the parent: ``('ready', pid)``, ``('fatal', text)``,
    ``('iteration', job_id, IterationInfo)``, ``('result', job_id,
    PlanResult)`` and ``('error', job_id, code, message)``.

    Parameters
    ----------
    conn : multiprocessing.connection.Connection
        The child's end of the pipe.
    cancel : multiprocessing.Event
        Set by the parent to stop the running solve (the core polls it).
    model : MechanismModel
        The robot (pickled as its URDF and settings, rebuilt here).
    planner_spec : str or callable
        ``'module:Class'`` of the planner (the core's Planner by default).

    """
    # Ctrl-C reaches the whole process group; the node decides when we stop.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        planner = _load(planner_spec)()
        planner.add_robot(model)
    except Exception as exc:  # noqa: B902 - reported to the parent, which gives up on us
        conn.send(('fatal', f'{type(exc).__name__}: {exc}'))
        return
    conn.send(('ready', os.getpid()))
    # A goal near one this child solved before starts from that solve (docs/method.md §22).
    warm_starts = WarmStarts()
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message[0] == 'stop':
            return
        _, job_id, request = message

        def on_iteration(info, job_id=job_id):
            conn.send(('iteration', job_id, info))

        try:
            result = planner.plan(warm_starts.complete(request), on_iteration=on_iteration,
                                  cancel=cancel)
            warm_starts.remember(request, result)
        except MctrajError as exc:
            conn.send(('error', job_id, int(exc.code), exc.message))
        except Exception as exc:  # noqa: B902 - any bug is answered, the child stays usable
            where = traceback.extract_tb(exc.__traceback__)[-1]
            conn.send(('error', job_id, int(ErrorCode.INTERNAL),
                       f'{type(exc).__name__} in the solver: {exc} '
                       f'({os.path.basename(where.filename)}:{where.lineno})'))
        else:
            conn.send(('result', job_id, result))


def describe_exit(exitcode):
    """
    Return how a child process ended, for messages.

    Parameters
    ----------
    exitcode : int or None
        ``multiprocessing.Process.exitcode`` (negative: killed by a signal).

    Returns
    -------
    str

    """
    if exitcode is None:
        return 'still running'
    if exitcode < 0:
        try:
            return f'killed by {signal.Signals(-exitcode).name}'
        except ValueError:
            return f'killed by signal {-exitcode}'
    return f'exit code {exitcode}'


def start_child(context, model, planner_spec, robot):
    """
    Start the solver process of one robot.

    Parameters
    ----------
    context : multiprocessing context
        A ``spawn`` context.
    model : MechanismModel
        The robot, sent to the child.
    planner_spec : str or callable
        The planner class the child builds (``'module:Class'``).
    robot : str
        The robot's name, for the process name.

    Returns
    -------
    process : multiprocessing.Process
        The started child.
    conn : multiprocessing.connection.Connection
        The parent's end of the pipe.
    cancel : multiprocessing.Event
        Set to stop the running solve (the core polls it every iteration).

    """
    parent_conn, child_conn = context.Pipe(duplex=True)
    cancel = context.Event()
    process = context.Process(
        target=serve, args=(child_conn, cancel, model, planner_spec),
        name=f'mctraj-worker-{robot}', daemon=True)
    process.start()
    child_conn.close()
    return process, parent_conn, cancel


def halt_child(process, conn, timeout):
    """Ask a child to stop, kill it if it has not within ``timeout`` s, close its pipe."""
    if process is None:
        return
    try:
        conn.send(('stop',))
    except (OSError, ValueError):
        pass
    process.join(timeout)
    if process.is_alive():
        process.kill()
        process.join(timeout)
    conn.close()


def kill_child(process, conn):
    """Kill a dead or stuck child at once and close its pipe (either may be None)."""
    if process is not None and process.is_alive():
        process.kill()
        process.join(STOP_GRACE)
    if conn is not None:
        conn.close()


def restart_delay(failures):
    """
    Return the wait, s, before a new solver process after ``failures`` failed starts.

    A child that dies before it is ready (``failures`` in a row) is restarted
    after 0.5 s, then 1, 2, 4, 8 s and 10 s from then on; a child that was
    ready (a crash during a solve, a watchdog kill) is restarted at once
    (``failures`` 0): the README's back-off.

    Parameters
    ----------
    failures : int
        Children in a row that died before they were ready (>= 0).

    Returns
    -------
    float

    """
    if failures <= 0:
        return 0.0
    # The exponent is capped so that a long crash loop cannot overflow the float.
    return min(RESTART_DELAY_MAX, RESTART_DELAY_MIN * 2.0 ** min(failures - 1, 32))


class SolverProcess:
    """
    The parent's handle on the solver process of one robot.

    Its attributes are guarded by ``lock``, the worker's own (which also
    guards the worker's jobs), and read under it: ``process``, ``conn`` and
    ``cancel`` (None between a death and the next :meth:`spawn`), ``ready``
    (the child has built its planner), ``pid``, ``fatal`` (why the child cannot
    start; ''), ``start_error`` (how the last child died before it was ready,
    while none has been ready since; ''), ``failures`` (children in a row that
    died before they were ready), ``restart_at`` (``time.monotonic()`` from
    which the next child may start), ``restarts`` and ``last_restart``
    (``time.monotonic()`` of the latest).

    Parameters
    ----------
    lock : threading.Lock
        The lock that guards this handle.
    planner_spec : str or callable
        The planner class the child builds (``'module:Class'``).
    robot : str
        The robot's name, for the process name.

    """

    def __init__(self, lock, planner_spec, robot):
        self._lock = lock
        self._planner_spec = planner_spec
        self._robot = robot
        self._context = multiprocessing.get_context('spawn')
        self.process = None
        self.conn = None
        self.cancel = None
        self.ready = False
        self.pid = None
        self.fatal = ''
        self.start_error = ''
        self.failures = 0
        self.restart_at = 0.0
        self.restarts = 0
        self.last_restart = None

    def spawn(self, model):
        """Start a new child for ``model`` (not ready until it says so)."""
        process, parent_conn, cancel = start_child(
            self._context, model, self._planner_spec, self._robot)
        with self._lock:
            self.process, self.conn, self.cancel = process, parent_conn, cancel
            self.ready = False
            self.pid = process.pid

    def halt(self, timeout):
        """Ask the child to stop; kill it if it has not within ``timeout`` s."""
        halt_child(self.process, self.conn, timeout)

    def respawn(self, model):
        """Replace the child by one for ``model``, forgetting why the old one could not start."""
        with self._lock:
            self.fatal = self.start_error = ''
        self.halt(STOP_GRACE)
        self.spawn(model)

    def mark_ready(self, pid):
        """Take the child's ``('ready', pid)``: it has built its planner."""
        with self._lock:
            self.ready, self.pid, self.failures = True, pid, 0
            self.start_error = ''

    def mark_fatal(self, reason):
        """Take the child's ``('fatal', reason)``: it cannot start, and no restart helps."""
        with self._lock:
            self.fatal = reason

    def count_death(self):
        """
        Record that the child died (lock held; before :meth:`restart`).

        Returns
        -------
        exit_text : str
            How it ended (:func:`describe_exit`).
        died_starting : bool
            It died before it was ready (and not of a fatal error):
            :attr:`start_error` now says how.

        """
        exit_text = describe_exit(self.process.exitcode)
        died_starting = not self.ready and not self.fatal
        if not self.ready:
            self.failures += 1
        if died_starting:
            self.start_error = f'pid {self.process.pid}, {exit_text}'
        return exit_text, died_starting

    def health(self):
        """Return the child's share of ``RobotWorker.health``; the lock is held."""
        alive = self.ready and self.process is not None and self.process.exitcode is None
        return {'alive': alive, 'pid': self.pid if alive else None,
                'restarts': self.restarts, 'last_restart': self.last_restart,
                'fatal': self.fatal, 'start_error': self.start_error}

    def refusal(self):
        """
        Return why a job cannot be taken now (lock held), or None if it can.

        Returns
        -------
        MctrajError or None
            ``INTERNAL``: the child cannot start (:attr:`fatal`), or it died
            before it was ready and none has been ready since
            (:meth:`not_running`).

        """
        if self.fatal:
            return MctrajError(ErrorCode.INTERNAL,
                               f'the solver process of {self._robot} cannot start: {self.fatal}')
        if self.start_error and not self.ready:
            return self.not_running()
        return None

    def not_running(self):
        """
        Return the answer of a job while the child dies before it is ready (lock held).

        Returns
        -------
        MctrajError
            ``INTERNAL`` naming the robot, how its last child ended, the failed
            starts in a row and when the next one begins.

        """
        if self.process is None:
            wait = max(0.0, self.restart_at - time.monotonic())
            retry = f'the next start is in {wait:.1f} s'
        else:
            retry = 'a new one is starting'
        return MctrajError(
            ErrorCode.INTERNAL,
            f'the solver process of {self._robot} is not running: it died before it was '
            f'ready ({self.start_error}; {self.failures} failed starts in a row) and '
            f'{retry}; requests are refused until one starts')

    def restart(self):
        """Kill a dead or stuck child; the next may start after :func:`restart_delay`."""
        kill_child(self.process, self.conn)
        with self._lock:
            self.process = self.conn = None
            self.ready = False
            now = time.monotonic()
            self.restart_at = now + restart_delay(self.failures)
            self.restarts += 1
            self.last_restart = now

    def wait_ready(self, timeout=None):
        """
        Wait until the child has built its planner.

        Parameters
        ----------
        timeout : float, optional
            Seconds; forever if None.

        Returns
        -------
        bool
            True if ready; False at the timeout or if the child cannot start.

        """
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            with self._lock:
                if self.ready:
                    return True
                if self.fatal:
                    return False
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(0.02)
