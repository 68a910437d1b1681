# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The jobs of one robot's worker, and the order they run in.

:class:`JobQueue` is the scheduling rule of a :class:`~.worker.RobotWorker`:

- service requests wait in a FIFO of ``queue_depth`` (a full queue answers
  ``BUSY`` at once);
- topic goals keep only the latest: a new goal replaces a waiting one, and
  starts at most once per ``min_goal_interval``;
- the waiting request that arrived first runs next.

It holds no lock and runs nothing: the worker calls it under its own lock.
This module imports no ROS package.
"""

import collections
import dataclasses
import time
from typing import Any, Callable, List, Optional

from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError


@dataclasses.dataclass(eq=False)
class Job:
    """
    One request for a worker.

    Attributes
    ----------
    request : PlanRequest
        What to plan; ``request.solve_id`` names the job.
    source : str
        ``'topic'`` (latest wins, may be preempted) or ``'service'`` (queued).
    done : callable or None
        ``done(outcome)``, called once after the worker's ``on_finished``.
    context : object
        Anything the caller wants back (e.g. the received message).
    received, started : float
        ``time.monotonic()`` when it was submitted and dispatched.
    cancel_reason : str
        Why a cancel was requested; empty if none.

    """

    request: PlanRequest
    source: str
    done: Optional[Callable[[Any], None]] = None
    context: Any = None
    received: float = dataclasses.field(default_factory=time.monotonic)
    started: Optional[float] = None
    cancel_reason: str = ''

    @property
    def solve_id(self):
        """Return the request's solve id."""
        return self.request.solve_id


class JobQueue:
    """
    The jobs waiting for one robot: a FIFO of service requests and the latest topic goal.

    Parameters
    ----------
    robot : str
        The robot's name, for messages.
    queue_depth : int
        Service requests that may wait behind the running solve.
    min_goal_interval : float
        Least seconds between two topic goals starting.

    """

    def __init__(self, robot, queue_depth=2, min_goal_interval=0.0):
        self.robot = robot
        self.queue_depth = int(queue_depth)
        self.min_goal_interval = float(min_goal_interval)
        self._services = collections.deque()
        self._goal = None
        self._last_goal_start = -float('inf')

    def __len__(self):
        """Jobs waiting: service requests plus a waiting topic goal."""
        return len(self._services) + (self._goal is not None)

    @property
    def goal(self) -> Optional[Job]:
        """Return the waiting topic goal, or None."""
        return self._goal

    def add(self, job: Job, running: Optional[Job]) -> Optional[Job]:
        """
        Queue a job; return the goal it supersedes (None if none).

        Parameters
        ----------
        job : Job
            A ``'topic'`` job replaces the waiting goal; any other waits in the FIFO.
        running : Job or None
            The job running now (a service job waits behind it).

        Raises
        ------
        MctrajError
            ``BUSY`` if a service job finds the FIFO full; it is not queued then.

        """
        if job.source == 'topic':
            superseded, self._goal = self._goal, job
            return superseded
        busy = running is not None or self._services
        if busy and len(self._services) >= self.queue_depth:
            name = running.solve_id if running else 'a solve'
            raise MctrajError(
                ErrorCode.BUSY,
                f'{self.robot} is busy with {name} and {len(self._services)} '
                f'request(s) wait (queue_depth {self.queue_depth}); try again later',
                queue_length=len(self._services))
        self._services.append(job)
        return None

    def remove(self, job: Job) -> bool:
        """Take a waiting job out; False if it was not waiting."""
        if job in self._services:
            self._services.remove(job)
        elif self._goal is job:
            self._goal = None
        else:
            return False
        return True

    def drain(self) -> List[Job]:
        """Take every waiting job out (service requests first, then the goal)."""
        jobs = [job for job in (*self._services, self._goal) if job is not None]
        self._services.clear()
        self._goal = None
        return jobs

    def goal_wait(self, now: float) -> Optional[float]:
        """Seconds until the waiting goal may start (0.0: now); None without a goal."""
        if self._goal is None:
            return None
        return max(0.0, self._last_goal_start + self.min_goal_interval - now)

    def take(self, now: float) -> Optional[Job]:
        """
        Take the job to run next, or None.

        The earlier received of the FIFO's head and the waiting goal, if that
        goal may start at ``now``.
        """
        candidates = []
        if self._services:
            candidates.append(self._services[0])
        if self._goal is not None and self.goal_wait(now) == 0.0:
            candidates.append(self._goal)
        if not candidates:
            return None
        job = min(candidates, key=lambda j: j.received)
        if job is self._goal:
            self._goal = None
            self._last_goal_start = now
        else:
            self._services.popleft()
        return job
