# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The solve worker: one separate process per robot, supervised by one thread.

Solves never run in the node's process. Each robot gets a child process made
with the ``spawn`` start method (forking a process that has initialised rclpy
and DDS is unsafe), which builds a :class:`~mctraj_planner.core.solve.Planner`
for that robot and serves one solve at a time over a pipe. A native crash in
Ipopt or MUMPS (a segfault, an abort) therefore kills only that child: the
supervisor sees the process sentinel, answers the solve in flight with
``INTERNAL`` and starts a new child. A solve that outlives its timeout by
more than a margin (the core stops itself at the timeout, so this means it is
stuck in native code) is answered ``TIMEOUT`` and its child is killed and
restarted the same way.

Scheduling per robot is :class:`~.job_queue.JobQueue`'s, under one lock;
a new topic goal also cancels a running topic-goal solve (through a
``multiprocessing.Event`` the core polls every iteration) once it may start;
service solves are never cancelled by a goal. The child's side (its loop,
the pipe protocol, starting and stopping it) is :mod:`.worker_child`'s; the
parent's handle on the child, its readiness and the restart back-off, is
:class:`~.worker_child.SolverProcess`.

This module imports no ROS package; the node passes callbacks. It is one
concern, read top to bottom (about 500 lines): the worker's calls, then its
supervisor thread.
"""

import itertools
import logging
from multiprocessing import connection
import os
import threading
import time

from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.ros.job_queue import JobQueue
from mctraj_planner.ros.worker_child import DEFAULT_PLANNER, SolverProcess, STOP_GRACE

LOG = logging.getLogger(__name__)

# The answer of every job the planner had when it stopped.
SHUTDOWN = 'the planner shut down'
# Longest single wait of the supervisor, s: a longer one (a huge request timeout) would
# overflow the selector's C timeout; waking up early is harmless, the loop recomputes.
_MAX_WAIT = 3600.0


class RobotWorker:
    """
    The solve process of one robot and the thread that supervises it.

    Parameters
    ----------
    model : MechanismModel
        The robot; sent to the child process.
    on_finished : callable
        ``on_finished(job, outcome)`` with a PlanResult or an MctrajError, for
        every job submitted (also those refused later, superseded or stopped
        at shutdown), on the supervisor thread.
    on_iteration : callable, optional
        ``on_iteration(job, info)`` per Ipopt iteration, on the supervisor thread.
    on_started : callable, optional
        ``on_started(job)`` when a job is handed to the child, on the
        supervisor thread (before its first iteration).
    on_state : callable, optional
        ``on_state(worker)`` whenever running job or queue change.
    queue_depth : int
        Service requests that may wait behind the running solve.
    default_timeout : float
        Timeout (s) of requests that give none (the core's own default).
    watchdog_margin : float
        Seconds past a solve's timeout before its child is killed.
    min_goal_interval : float
        Least seconds between two topic goals starting (goals in between are
        coalesced: the latest wins).
    planner_spec : str or callable
        The planner class the child builds (``'module:Class'``); the core's.

    """

    def __init__(self, model, on_finished, on_iteration=None, on_started=None, on_state=None,
                 queue_depth=2, default_timeout=30.0, watchdog_margin=5.0,
                 min_goal_interval=0.0, planner_spec=DEFAULT_PLANNER):
        self.model = model
        self.robot = model.name
        self.default_timeout = float(default_timeout)
        self.watchdog_margin = float(watchdog_margin)
        self._on_finished = on_finished
        self._on_iteration = on_iteration
        self._on_started = on_started
        self._on_state = on_state
        self._lock = threading.Lock()
        self._child = SolverProcess(self._lock, planner_spec, self.robot)
        self._jobs = JobQueue(self.robot, queue_depth, min_goal_interval)
        self._current = None
        self._job_ids = itertools.count(1)
        self._current_job_id = 0
        self._stopping = False
        self._next_model = None
        self._stop_deadline = None
        self._wake_r, self._wake_w = os.pipe()
        self._thread = threading.Thread(target=self._supervise, name=f'worker-{self.robot}',
                                        daemon=True)

    # ----------------------------------------------------------------------- public

    @property
    def queue_depth(self):
        """Service requests that may wait behind the running solve."""
        return self._jobs.queue_depth

    @queue_depth.setter
    def queue_depth(self, value):
        self._jobs.queue_depth = int(value)

    @property
    def min_goal_interval(self):
        """Least seconds between two topic goals starting."""
        return self._jobs.min_goal_interval

    @min_goal_interval.setter
    def min_goal_interval(self, value):
        self._jobs.min_goal_interval = float(value)

    def start(self):
        """Start the child process and the supervisor thread."""
        self._child.spawn(self.model)
        self._thread.start()

    def wait_ready(self, timeout=None):
        """Wait until the child has built its planner (:meth:`.SolverProcess.wait_ready`)."""
        return self._child.wait_ready(timeout)

    @property
    def restarts(self):
        """Return how many times the child was replaced (a crash, a watchdog kill)."""
        return self._child.restarts

    @property
    def pid(self):
        """Return the process id of the current child, or None."""
        with self._lock:
            return self._child.pid if self._child.ready else None

    def health(self):
        """
        Return what an operator watches (for ``/diagnostics``).

        Returns
        -------
        dict
            ``alive`` (the child is up and has built its planner), ``pid`` (or
            None), ``restarts``, ``last_restart`` (``time.monotonic()`` of the
            latest restart, or None), ``fatal`` (why the child cannot start;
            '' if it can), ``start_error`` (how the last child died before it
            was ready, while none has been ready since; '' otherwise),
            ``current`` (running solve id; '') and ``queue_length``.

        """
        with self._lock:
            return {
                **self._child.health(),
                'current': self._current.solve_id if self._current is not None else '',
                'queue_length': len(self._jobs),
            }

    def state(self):
        """
        Return ``(current_solve_id, queue_length)``.

        Returns
        -------
        current : str
            Solve id of the running job; empty when idle.
        queue_length : int
            Jobs waiting (service requests plus a waiting topic goal).

        """
        with self._lock:
            current = self._current.solve_id if self._current is not None else ''
            return current, len(self._jobs)

    def submit(self, job):
        """
        Hand a job over; it is answered through ``on_finished`` later.

        Parameters
        ----------
        job : Job
            A ``'topic'`` job replaces a waiting goal and preempts a running
            topic goal; any other source waits in the queue.

        Raises
        ------
        MctrajError
            ``BUSY`` if a service job finds the queue full, ``INTERNAL`` if the
            worker cannot run (its child failed to start, for good or since it
            last was ready: :meth:`.SolverProcess.not_running`), and ``CANCELLED``
            if the worker is stopping. The job is not taken then.

        """
        superseded = None
        with self._lock:
            if self._stopping:
                raise MctrajError(ErrorCode.CANCELLED, SHUTDOWN)
            refusal = self._child.refusal()
            if refusal is not None:
                raise refusal
            superseded = self._jobs.add(job, self._current)
        if superseded is not None:
            self._finish(superseded, MctrajError(
                ErrorCode.CANCELLED, f'goal {superseded.solve_id} was superseded by goal '
                f'{job.solve_id} before it started'), current=False)
        self._wake()
        self._notify_state()

    def cancel(self, job, reason):
        """
        Cancel a job: a waiting one is answered ``CANCELLED`` at once, a running one stops.

        A running solve stops within one iteration (the core polls the cancel
        event) and is answered through ``on_finished`` as usual, its message
        ending in ``(reason)``.

        Parameters
        ----------
        job : Job
            A job submitted to this worker.
        reason : str
            Why, for the answer's message.

        Returns
        -------
        bool
            False if the job was no longer waiting or running.

        """
        with self._lock:
            if self._current is job:
                if not job.cancel_reason:
                    job.cancel_reason = reason
                    self._child.cancel.set()
                return True
            if not self._jobs.remove(job):
                return False
        self._finish(job, MctrajError(
            ErrorCode.CANCELLED, f'{job.solve_id} was cancelled before it started ({reason})'),
            current=False)
        self._wake()
        return True

    def set_model(self, model):
        """
        Plan with ``model`` from the next solve on (its process is rebuilt between solves).

        Parameters
        ----------
        model : MechanismModel
            The robot's new model (e.g. from a new robot_description).

        """
        with self._lock:
            self._next_model = model
        self._wake()

    def stop(self, timeout=STOP_GRACE):
        """
        Stop the child and the supervisor; answer every open job ``CANCELLED``.

        A running solve is cancelled and gets ``timeout`` seconds to come back,
        so that its answer (``CANCELLED``, "the planner shut down") carries
        the iterations and time it really ran; waiting jobs are answered the
        same way without a solve.

        Parameters
        ----------
        timeout : float
            Seconds the running solve, then the child, get before they are killed.

        """
        with self._lock:
            if self._stopping:
                return
            self._stopping = True
            self._stop_deadline = time.monotonic() + timeout
            if self._current is not None and not self._current.cancel_reason:
                self._current.cancel_reason = SHUTDOWN
            if self._child.cancel is not None:
                self._child.cancel.set()
        self._wake()
        if self._thread.is_alive():
            self._thread.join(timeout + 1.0)
        self._child.halt(timeout)
        with self._lock:
            jobs = [job for job in (self._current, *self._jobs.drain()) if job is not None]
            self._current = None
        for job in jobs:
            self._finish(job, MctrajError(ErrorCode.CANCELLED, SHUTDOWN), current=False)
        for fd in (self._wake_r, self._wake_w):
            try:
                os.close(fd)
            except OSError:
                pass

    # ----------------------------------------------------------------------- supervisor

    def _wake(self):
        try:
            os.write(self._wake_w, b'.')
        except OSError:
            pass

    def _call(self, callback, *args):
        """Run a caller's callback; a failure is logged, never ends the supervisor."""
        if callback is None:
            return
        try:
            callback(*args)
        except Exception as exc:  # noqa: B902 - the supervisor must outlive callback bugs
            LOG.error('worker %s: %s failed: %s: %s', self.robot,
                      getattr(callback, '__name__', 'callback'), type(exc).__name__, exc)

    def _notify_state(self):
        self._call(self._on_state, self)

    def _finish(self, job, outcome, current=True):
        if current:
            with self._lock:
                if self._current is job:
                    self._current = None
        self._call(self._on_finished, job, outcome)
        self._call(job.done, outcome)
        self._notify_state()

    def _dispatch(self):
        """Start the next job or preempt a topic goal; returns seconds until a goal is due."""
        now = time.monotonic()
        started = None
        with self._lock:
            if self._stopping or not self._child.ready:
                return None
            goal = self._jobs.goal
            goal_wait = self._jobs.goal_wait(now)
            if self._current is not None:
                running = self._current
                if (goal is not None and goal_wait == 0.0 and running.source == 'topic'
                        and not running.cancel_reason):
                    running.cancel_reason = f'preempted by goal {goal.solve_id}'
                    self._child.cancel.set()
                # Wake up when a coalesced goal falls due; else the pipe wakes us.
                return goal_wait or None
            job = self._jobs.take(now)
            if job is None:
                return goal_wait
            self._child.cancel.clear()
            self._current = started = job
            job.started = now
            self._current_job_id = next(self._job_ids)
            try:
                self._child.conn.send(('solve', self._current_job_id, job.request))
            except (OSError, ValueError):
                pass  # the sentinel reports the dead child next
        self._call(self._on_started, started)
        self._notify_state()
        return 0.0

    def _watchdog(self):
        """Return seconds to the running job's deadline, or kill a stuck child."""
        with self._lock:
            job = self._current
            if job is None or job.started is None:
                return None
            limit = (job.request.timeout or self.default_timeout) + self.watchdog_margin
            overrun = time.monotonic() - job.started - limit
        if overrun < 0.0:
            return -overrun
        self._child.restart()
        self._finish(job, MctrajError(
            ErrorCode.TIMEOUT, f'solve {job.solve_id} of {self.robot} ran '
            f'{limit:.1f} s, past its timeout of {job.request.timeout or self.default_timeout:g} '
            f's plus the {self.watchdog_margin:g} s margin; its solver process was killed '
            'and restarted'))
        return None

    def _handle(self, message):
        kind = message[0]
        if kind == 'ready':
            self._child.mark_ready(message[1])
            self._notify_state()
            return
        if kind == 'fatal':
            self._child.mark_fatal(message[1])
            return
        job_id = message[1]
        with self._lock:
            job = self._current if job_id == self._current_job_id else None
        if job is None:
            return
        if kind == 'iteration':
            self._call(self._on_iteration, job, message[2])
        elif kind == 'result':
            result = message[2]
            if job.cancel_reason and getattr(result, 'code', None) == ErrorCode.CANCELLED:
                result.message = f'{result.message} ({job.cancel_reason})'
            self._finish(job, result)
        elif kind == 'error':
            code, text = ErrorCode(message[2]), message[3]
            if code == ErrorCode.CANCELLED and job.cancel_reason:
                text = f'{text} ({job.cancel_reason})'
            self._finish(job, MctrajError(code, text))

    def _child_died(self):
        process = self._child.process
        with self._lock:
            job = self._current
            exit_text, died_starting = self._child.count_death()
        self._child.restart()
        if died_starting:
            # Nothing waits for a child that cannot start: the queue is answered now.
            with self._lock:
                refusals = [(waiting, self._child.not_running())
                            for waiting in self._jobs.drain()]
            for waiting, refusal in refusals:
                self._finish(waiting, refusal, current=False)
        if job is not None:
            self._finish(job, MctrajError(
                ErrorCode.INTERNAL, f'the solver process of {self.robot} (pid {process.pid}) '
                f'died during solve {job.solve_id} ({exit_text}); it was restarted, the '
                'request was not completed'))

    def _fail_open_jobs(self):
        """After a fatal start-up error, answer everything that waits."""
        with self._lock:
            refusals = [(job, self._child.refusal()) for job in self._jobs.drain()]
        for job, refusal in refusals:
            self._finish(job, refusal, current=False)

    def _swap_model(self):
        """Rebuild the child with the model of :meth:`set_model` (no solve is running)."""
        with self._lock:
            self.model, self._next_model = self._next_model, None
        self._child.respawn(self.model)

    def _supervise(self):
        child = self._child
        while True:
            with self._lock:
                if self._stopping and (self._current is None or child.process is None
                                       or time.monotonic() >= self._stop_deadline):
                    return
                if self._stopping:
                    swap = False
                elif self._next_model is not None and self._current is None:
                    swap = True
                else:
                    swap = False
            if swap:
                self._swap_model()
            with self._lock:
                fatal = child.fatal
                need_spawn = child.process is None and time.monotonic() >= child.restart_at
                spawn_wait = max(0.0, child.restart_at - time.monotonic())
            if fatal:
                self._fail_open_jobs()
                self._wait([self._wake_r], None)
                continue
            if need_spawn:
                child.spawn(self.model)
            waits = [self._dispatch(), self._watchdog()]
            if child.process is None:
                waits.append(spawn_wait)
                handles = [self._wake_r]
            else:
                handles = [child.conn, child.process.sentinel, self._wake_r]
            if self._stopping:
                waits.append(max(0.0, self._stop_deadline - time.monotonic()))
            pending = [w for w in waits if w is not None]
            ready = self._wait(handles, min(pending) if pending else None)
            if child.process is None:
                continue
            if child.conn in ready:
                try:
                    while child.conn.poll():
                        self._handle(child.conn.recv())
                except (EOFError, OSError):
                    pass
            if child.process is not None and child.process.sentinel in ready:
                child.process.join(0.1)
                if child.process.exitcode is not None:
                    self._child_died()

    def _wait(self, handles, timeout):
        if timeout is not None:
            timeout = min(timeout, _MAX_WAIT)
        ready = connection.wait(handles, timeout)
        if self._wake_r in ready:
            try:
                os.read(self._wake_r, 4096)
            except OSError:
                pass
        return ready
