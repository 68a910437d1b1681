# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The time limit of one request, over every phase of it.

A request's ``timeout`` bounds the whole request, not only Ipopt: checking it
(inverse kinematics for the reach check), building the problem structure
(sparsity of a problem the size of the request), the initial guess (a forward
simulation or one static solve per knot) and the solve itself. A
:class:`Deadline` is made when :meth:`~mctraj_planner.core.solve.Planner.plan`
starts; each phase calls :meth:`Deadline.check` between its steps (the
structure between the pieces it registers, the guess every
:data:`CHECK_EVERY` knots), so set-up is interruptible with a granularity of one
step whatever the request's size. Ipopt gets the time that is left as
``max_wall_time``; it starts only if that is more than its first iteration
took per structural nonzero on the planner's previous solve (times this
problem's nonzeros), and its iteration callback stops the solve at the
deadline, or before it when the iteration just run took longer than the time
that is left (the next one would end past it). A cancel (the worker's event)
is honoured at the same points.
"""

import time
from typing import Callable, Optional, Protocol

from mctraj_planner.errors import ErrorCode, MctrajError

# Knots between two checks inside a per-knot loop of the set-up.
CHECK_EVERY = 64


class CancelEvent(Protocol):
    """What a request's cancel is: a ``threading.Event``, a ``multiprocessing.Event``."""

    def is_set(self) -> bool:
        """Tell whether the request is cancelled."""


class Deadline:
    """
    The end of a request's time, and its cancel event, checked between steps.

    Parameters
    ----------
    timeout : float
        Seconds the request may take, from now.
    cancel : CancelEvent, optional
        ``cancel.is_set()`` stops the request at the next check.
    start : float, optional
        When the request started, on ``clock``; now if None.
    clock : callable
        Monotonic seconds (``time.perf_counter``, as the Ipopt callback's).

    """

    def __init__(self, timeout: float, cancel: Optional[CancelEvent] = None,
                 start: Optional[float] = None,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.timeout = float(timeout)
        self.cancel = cancel
        self.clock = clock
        self.start = clock() if start is None else float(start)
        self.at = self.start + self.timeout
        self.phase = ''

    def remaining(self) -> float:
        """Return the seconds left (negative once the deadline has passed)."""
        return self.at - self.clock()

    def expired(self) -> bool:
        """Tell whether the deadline has passed."""
        return self.clock() > self.at

    def cancelled(self) -> bool:
        """Tell whether the cancel event is set."""
        return self.cancel is not None and bool(self.cancel.is_set())

    def check(self, phase: str, needed: float = 0.0) -> None:
        """
        Raise if the request is out of time or cancelled, naming ``phase``.

        Parameters
        ----------
        phase : str
            What the request is doing, e.g. ``'building the problem structure'``;
            kept in :attr:`phase` as the latest phase checked.
        needed : float
            Seconds the next step is expected to take: less than that left is
            out of time too (the step could not end in time).

        Raises
        ------
        MctrajError
            ``TIMEOUT`` (after the deadline) or ``CANCELLED`` (cancel set),
            with a message naming the phase and the time it had run.

        """
        self.phase = phase
        if self.cancelled():
            raise MctrajError(ErrorCode.CANCELLED,
                              f'request cancelled while {phase}, before any solve',
                              phase=phase)
        left = self.remaining()
        if left < 0.0 or left < needed:
            elapsed = self.clock() - self.start
            why = (f'{elapsed:.2f} s in, {left:.2f} s left for a step of about {needed:.2g} s'
                   if needed > 0.0 and left >= 0.0 else f'after {elapsed:.2f} s')
            raise MctrajError(
                ErrorCode.TIMEOUT,
                f'the request ran out of its {self.timeout:g} s timeout while {phase} '
                f'({why}), before any solve; a longer timeout or fewer knots would let it '
                'finish', phase=phase, timeout=self.timeout, elapsed=elapsed)


def check(deadline: Optional[Deadline], phase: str) -> None:
    """Check a deadline (:meth:`Deadline.check`); nothing without one (a problem built alone)."""
    if deadline is not None:
        deadline.check(phase)
