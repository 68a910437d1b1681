# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
A planner for node tests that can park a real solve at a known iteration.

:class:`HeldPlanner` is the core's :class:`~mctraj_planner.core.solve.Planner`
(the same solves, iterations and results) plus a gate: while the file
``<gate>/hold`` exists, a solve that reaches iteration :data:`HOLD_AT` reports
that iteration (so the node publishes it) and then waits, until the file is
removed or the solve is cancelled (a cancelled solve then stops at once, as the
core stops within one iteration). A test that needs a solve "still running"
creates the file, waits for the iteration message, acts, and removes the file;
no test depends on how fast the machine solves.

The worker builds the planner in its child process, so the node gets
``planner_spec=functools.partial(HeldPlanner, gate)`` (picklable).
:class:`CheckingPlanner` checks requests and solves none;
:class:`StartGatedPlanner` also makes its process die at start while a file
says so.

:data:`SOLVE_TIMEOUT` and :data:`SOLVE_WAIT` are the time limits of every test
that runs a real solve to its end.
"""

import os
import pathlib
import time

from mctraj_planner.core.solve import Planner
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError

HOLD_AT = 2
# The time limit of a real solve in a test: no wall-clock bound, so that the machine's speed
# (or load) never decides a test.
SOLVE_TIMEOUT = 3600.0
# The longest wait for a full solve's answer: only a cap (a 2-core machine at load 20 takes
# 90 s and more for the acrobot's default solve); a passing test never waits it out.
SOLVE_WAIT = 600.0
# How often a parked solve looks at its gate and its cancel event, s.
_POLL = 0.005


class HeldPlanner(Planner):
    """
    The core planner, parked at iteration :data:`HOLD_AT` while ``<gate>/hold`` exists.

    Parameters
    ----------
    gate : str
        A folder of the test's own.

    """

    def __init__(self, gate):
        super().__init__()
        self.hold_file = pathlib.Path(gate) / 'hold'

    def plan(self, request, on_iteration=None, cancel=None):
        """Plan as the core does; park at iteration HOLD_AT while the gate says so."""
        def parked(info):
            if on_iteration is not None:
                on_iteration(info)
            if info.iteration == HOLD_AT and self.hold_file.exists():
                while self.hold_file.exists() and not (cancel is not None and cancel.is_set()):
                    time.sleep(_POLL)

        return super().plan(request, on_iteration=parked, cancel=cancel)


def hold(gate):
    """Make solves park at iteration HOLD_AT (in the folder ``gate``)."""
    (pathlib.Path(gate) / 'hold').touch()


def release(gate):
    """Let parked solves go on, and new ones run through."""
    try:
        os.remove(pathlib.Path(gate) / 'hold')
    except FileNotFoundError:
        pass


NOT_SOLVED = 'not solved: the checking double runs no solve'


class CheckingPlanner(Planner):
    """
    The core planner's checks of a request, and no solve.

    A request the core refuses is refused as the core refuses it; one it
    accepts ends ``ERROR_SOLVER_FAILED`` with :data:`NOT_SOLVED`. For tests that
    send many requests through the node without solving any.
    """

    def plan(self, request, on_iteration=None, cancel=None):
        """Check ``request`` as the core does; raise ``SOLVER_FAILED`` if it passes."""
        self.validate(request)
        raise MctrajError(ErrorCode.SOLVER_FAILED, NOT_SOLVED)


class StartGatedPlanner(CheckingPlanner):
    """
    :class:`CheckingPlanner` whose process dies while it starts as long as ``<gate>/die`` exists.

    The worker builds it in its child: the child exits with code 3 before it
    is ready while the file is there, and starts normally once it is gone.

    Parameters
    ----------
    gate : str
        A folder of the test's own.

    """

    def __init__(self, gate):
        if (pathlib.Path(gate) / 'die').exists():
            os._exit(3)
        super().__init__()
