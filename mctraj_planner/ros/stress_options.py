# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
What a stress run does (:class:`StressOptions`) and the fixed figures of every run.

The scenarios, their order and their targets; the caps of the run's waits;
the knots and timeout of the node the run starts. :mod:`.stress` runs them.
"""

import dataclasses
import pathlib
from typing import Tuple

SCENARIOS = ('storm', 'concurrency', 'soak', 'faults')
# The node answers a service request and a parameter get within this during a storm, s.
LATENCY_TARGET = 0.2
# Solves at each end of the soak whose times are compared.
DRIFT_WINDOW = 50
# Caps of the waits (generous: the machine may be loaded), s.
START_WAIT = 90.0
CALL_WAIT = 180.0
PLAN_WAIT = 240.0
STOP_WAIT = 60.0
# A frame the node does not have (the refused probes and storm goals name it).
NO_FRAME = 'stress_no_such_frame'
# Knots of the node's topic goals (its default_knots parameter) and of the fault solves.
STORM_KNOTS = 21
LONG_KNOTS = 51
# The node's timeout parameter (requests that give none), s: the cheap solves take a second
# on an idle machine and must not run out of time on a loaded one (30 s did, once in 300 at
# load 30); the timeout rows give their own.
NODE_TIMEOUT = 300.0


@dataclasses.dataclass
class StressOptions:
    """
    What a stress run does.

    Attributes
    ----------
    only : tuple of str
        Scenarios to run (a subset of :data:`SCENARIOS`), run in that order.
    storm : int
        Goals of the storm's burst.
    spread, spread_time : int, float
        Goals sent after the burst, evenly over ``spread_time`` s.
    duration : float
        Seconds the concurrent clients call.
    clients : int
        Concurrent service clients.
    solves : int
        Consecutive solves of the soak.
    vary_goals : bool
        Soak: each reachable goal at a random fraction of its robot's motion
        (:meth:`Problems.random_goal`) instead of the cycle's fixed one.
    domain_id : int
        ROS domain of the node and of the run's clients.
    workdir : pathlib.Path
        Folder for the node's output and logs.
    seed : int
        Seed of the goals.

    """

    workdir: pathlib.Path
    only: Tuple[str, ...] = SCENARIOS
    storm: int = 500
    spread: int = 50
    spread_time: float = 10.0
    duration: float = 120.0
    clients: int = 4
    solves: int = 300
    vary_goals: bool = False
    domain_id: int = 0
    seed: int = 10


def quick_options(workdir: pathlib.Path, domain_id: int = 0) -> StressOptions:
    """Return the short run of the test command (every scenario, small counts)."""
    return StressOptions(workdir=pathlib.Path(workdir), storm=50, spread=5, spread_time=1.0,
                         duration=3.0, clients=4, solves=20, domain_id=domain_id)
