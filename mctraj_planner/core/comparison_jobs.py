# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The jobs of the paper's comparison: its three suites as plain, picklable data.

Each suite is a list of :class:`Job`, one configuration of one solve (or of
its repeats), which :func:`.comparison.run_job` runs:

``paper``
    Table I (acrobot swing-up) and Table II (arm reach, without gravity as in
    the paper and with gravity) in every formulation of :data:`FORMULATIONS`.
``robustness``
    Seeded random reachable goals for the arm under gravity (end-effector
    positions of random joint angles) and random acrobot start angles.
``scaling``
    Generated n-link chains (:func:`.chain.chain_urdf`) against the number of
    links at fixed knots and against the number of knots at fixed links, with
    the fitted exponents of time per iteration
    (:func:`.comparison_report.fit_exponent`).
"""

import dataclasses
from typing import Any, List, Optional, Sequence

from mctraj_planner.core import chain
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np

SUITES = ('paper', 'robustness', 'scaling')
# name -> (coordinates, hessian). The minimal formulation has no exact Hessian
# (core.minimal): limited memory is its best available.
FORMULATIONS = {
    'maximal_exact': ('maximal', 'exact'),
    'maximal_lbfgs': ('maximal', 'lbfgs'),
    'minimal_lbfgs': ('minimal', 'lbfgs'),
}
UNAVAILABLE = {
    'minimal_exact': 'not available: pinocchio 4.1 binds no second-order ABA/RNEA derivatives, '
                     'so minimal_lbfgs is the best available minimal formulation',
}
# The paper's problems: name -> (robot, gravity override, table).
PAPER_PROBLEMS = {
    'acrobot': ('acrobot', None, 'I'),
    'arm_nograv': ('arm', 0.0, 'II'),
    'arm': ('arm', None, 'II'),
}
DEFAULT_TIMEOUT = 300.0
# Per-solve limits of each suite in s of CPU time (Ipopt's max_cpu_time: the process's CPU
# time, so that the load of a shared machine does not decide which solves finish; the wall
# limit is request_limits.MAX_TIMEOUT). paper and robustness: above the slowest solve that
# converges (the maximal limited-memory acrobot, ~60 s), so a limit ends only solves that
# stall; scaling: its figures are per iteration, and 15 s gives the 32-link chain several. A
# full run with --jobs 2 then takes at most about 20-30 min on an idle 2-core machine.
SUITE_TIMEOUTS = {'paper': 240.0, 'robustness': 30.0, 'scaling': 15.0}
# The paper's problems as published: no terminal condition; the acrobot from the paper's guess.
PAPER_TERMINAL = 'free'
PAPER_GUESS = {'acrobot': 'paper'}
ROBUST_ARM_GOALS = 30
ROBUST_ACROBOT_STARTS = 10
ROBUST_SEED = 11
ROBUST_ARM_ANGLE = 1.2
ROBUST_ACROBOT_ANGLE = 0.5
SCALING_LINKS = (2, 4, 8, 16, 32)
SCALING_KNOTS = (51, 101, 201, 401)
SCALING_BASE_LINKS = 4
SCALING_BASE_KNOTS = 51
SCALING_DURATION = 1.0
SCALING_BEND = 1.2
SCALING_FORMULATIONS = ('maximal_exact', 'minimal_lbfgs')
# The paper suite's cross-check: each of these started from the other's optimum.
CROSS = ('maximal_exact', 'minimal_lbfgs')


@dataclasses.dataclass(frozen=True)
class Job:
    """
    One benchmark configuration: plain data, so that it pickles to a worker.

    Attributes
    ----------
    suite, problem : str
        Suite and problem label (e.g. ``'paper'``, ``'acrobot'``).
    formulation : str
        Key of :data:`FORMULATIONS`.
    robot : str
        Shipped robot name, or the name of ``urdf``.
    goal : tuple of float
        End-effector goal (3,).
    gravity : float or None
        Gravity override (m/s^2 along -z).
    start : tuple of float or None
        Start joint angles (at rest); None for the robot's start.
    knots : int
        0 for the robot's default.
    duration : float
        0 for the robot's default.
    repeat : int
        Timed solves; the figures are their medians.
    instrument : bool
        Also one solve with Ipopt's timing statistics (factorizations, split);
        with ``repeat`` 1 and no ``trace`` that one solve gives every figure.
    trace : bool
        Keep the iteration history and trajectory of the first solve (plots).
    timeout : float
        Per-solve limit, s of CPU time (Ipopt's ``max_cpu_time``; the wall
        limit is ``request_limits.MAX_TIMEOUT``).
    urdf : str or None
        URDF text of a generated robot (``ee_link`` and ``ee_offset`` with it).
    ee_link : str or None
    ee_offset : tuple of float or None
    links : int
        Number of links (scaling suite; 0 otherwise).
    terminal : str
        ``PlanRequest.terminal`` (``''``: the robot's setting).
    initial_guess : str
        ``PlanRequest.initial_guess``.
    warm_from : str
        Key of :data:`FORMULATIONS` (or ``''``): first solve the problem in that
        formulation (untimed), then start this one from its joint trajectory
        (``PlanRequest.warm_start``; across coordinates the path is carried
        over, the torques restart from gravity compensation along it). The
        cross-check of :func:`paper_jobs`: local minimum or discretisation?

    """

    suite: str
    problem: str
    formulation: str
    robot: str
    goal: tuple
    gravity: Optional[float] = None
    start: Optional[tuple] = None
    knots: int = 0
    duration: float = 0.0
    repeat: int = 1
    instrument: bool = True
    trace: bool = False
    timeout: float = DEFAULT_TIMEOUT
    urdf: Optional[str] = None
    ee_link: Optional[str] = None
    ee_offset: Optional[tuple] = None
    links: int = 0
    terminal: str = ''
    initial_guess: str = 'auto'
    warm_from: str = ''


# --------------------------------------------------------------------------- robots


def chain_model(links: int, knots: int = SCALING_BASE_KNOTS,
                duration: float = SCALING_DURATION) -> mechanism.MechanismModel:
    """Return the :class:`MechanismModel` of :func:`.chain.chain_urdf` (ee at the tip)."""
    settings = {'ee_link': f'link{links}', 'ee_offset': [0.0, 0.0, chain.CHAIN_LENGTH / links],
                'knots': int(knots), 'duration': float(duration)}
    return mechanism.MechanismModel.from_urdf(chain.chain_urdf(links), settings)


# --------------------------------------------------------------------------- jobs


def paper_jobs(problems: Sequence[str] = tuple(PAPER_PROBLEMS),
               formulations: Sequence[str] = tuple(FORMULATIONS), repeat: int = 3,
               timeout: float = SUITE_TIMEOUTS['paper'], cross: bool = True) -> List[Job]:
    """
    Jobs of the ``paper`` suite: every problem in every formulation, and the cross-check.

    As in the paper: no terminal condition (``terminal`` free) and, for the
    acrobot, the paper's initial guess (``u(t) = 5 t``); the arm keeps its
    setting (interpolation towards an inverse-kinematics goal). The
    cross-check (``cross``, when both formulations of :data:`CROSS` are
    asked for) starts each of them from the other's optimum (``Job.warm_from``,
    one untimed solve each): if the maximal solve then reaches the minimal
    cost, the costs differed by local minima; if it climbs back, by the
    discretisation or the limits.

    Parameters
    ----------
    problems : sequence of str
        Keys of :data:`PAPER_PROBLEMS`.
    formulations : sequence of str
        Keys of :data:`FORMULATIONS`.
    repeat : int
        Timed solves per job (medians).
    timeout : float
        Per-solve limit, s of CPU time.
    cross : bool
        Add the cross-check jobs (after the others).

    Returns
    -------
    list of Job

    """
    jobs = []
    crossed = []
    for name in problems:
        robot, gravity, _ = PAPER_PROBLEMS[name]
        goal = tuple(float(v) for v in mechanism.default_goal(mechanism.load_robot(robot)))
        base = Job(suite='paper', problem=name, formulation='', robot=robot, goal=goal,
                   gravity=gravity, repeat=repeat, trace=True, timeout=timeout,
                   terminal=PAPER_TERMINAL, initial_guess=PAPER_GUESS.get(robot, 'auto'))
        jobs += [dataclasses.replace(base, formulation=form) for form in formulations]
        if cross and set(CROSS) <= set(formulations):
            crossed += [dataclasses.replace(base, formulation=form, warm_from=other, repeat=1,
                                            trace=False, instrument=False, initial_guess='warm')
                        for form, other in (CROSS, CROSS[::-1])]
    return jobs + crossed


def robustness_jobs(arm_goals: int = ROBUST_ARM_GOALS,
                    acrobot_starts: int = ROBUST_ACROBOT_STARTS,
                    formulations: Sequence[str] = ('maximal_exact', 'minimal_lbfgs'),
                    seed: int = ROBUST_SEED,
                    timeout: float = SUITE_TIMEOUTS['robustness']) -> List[Job]:
    """
    Jobs of the ``robustness`` suite, drawn from one seeded generator.

    Arm under gravity: goals at the end-effector position of joint angles
    uniform in +-``ROBUST_ARM_ANGLE`` rad (so every goal is reachable).
    Acrobot: start angles uniform within ``ROBUST_ACROBOT_ANGLE`` rad of
    hanging down (both joints), goal upright.

    Parameters
    ----------
    arm_goals, acrobot_starts : int
        Numbers of draws.
    formulations : sequence of str
        Keys of :data:`FORMULATIONS`.
    seed : int
        Of ``numpy.random.default_rng``.
    timeout : float
        Per-solve limit, s of CPU time.

    Returns
    -------
    list of Job

    """
    rng = np.random.default_rng(seed)
    arm = mechanism.load_robot('arm')
    acrobot = mechanism.load_robot('acrobot')
    cases = []
    for i in range(arm_goals):
        theta = rng.uniform(-ROBUST_ARM_ANGLE, ROBUST_ARM_ANGLE, arm.nj)
        goal = kinematics.end_effector_position(arm, kinematics.forward_kinematics(arm, theta))
        cases.append((f'arm_goal_{i:02d}', 'arm', tuple(float(v) for v in goal), None))
    goal = tuple(float(v) for v in mechanism.default_goal(acrobot))
    for i in range(acrobot_starts):
        start = acrobot.start_positions + rng.uniform(-ROBUST_ACROBOT_ANGLE,
                                                      ROBUST_ACROBOT_ANGLE, acrobot.nj)
        cases.append((f'acrobot_start_{i:02d}', 'acrobot', goal,
                      tuple(float(v) for v in start)))
    return [Job(suite='robustness', problem=name, formulation=form, robot=robot, goal=goal,
                start=start, instrument=False, timeout=timeout)
            for name, robot, goal, start in cases for form in formulations]


def scaling_jobs(links: Sequence[int] = SCALING_LINKS, knots: Sequence[int] = SCALING_KNOTS,
                 base_links: int = SCALING_BASE_LINKS, base_knots: int = SCALING_BASE_KNOTS,
                 formulations: Sequence[str] = SCALING_FORMULATIONS,
                 timeout: float = SUITE_TIMEOUTS['scaling']) -> List[Job]:
    """
    Jobs of the ``scaling`` suite: links at ``base_knots``, knots at ``base_links``.

    Each chain starts upright at rest under gravity and reaches the tip
    position of a uniform bend of ``SCALING_BEND`` rad in total, in
    ``SCALING_DURATION`` s.

    Parameters
    ----------
    links, knots : sequence of int
        The two sweeps.
    base_links, base_knots : int
        The fixed value of the other variable in each sweep.
    formulations : sequence of str
        Keys of :data:`FORMULATIONS`.
    timeout : float
        Per-solve limit, s of CPU time.

    Returns
    -------
    list of Job

    """
    shapes = [(n, base_knots) for n in links] + [(base_links, k) for k in knots]
    shapes = list(dict.fromkeys(shapes))
    jobs = []
    for n, k in shapes:
        model = chain_model(n, k)
        theta = np.full(n, SCALING_BEND / n)
        goal = kinematics.end_effector_position(model, kinematics.forward_kinematics(model, theta))
        for form in formulations:
            jobs.append(Job(
                suite='scaling', problem=f'chain{n}_N{k}', formulation=form, robot=model.name,
                goal=tuple(float(v) for v in goal), knots=k, duration=SCALING_DURATION,
                urdf=model.urdf, ee_link=f'link{n}', ee_offset=(0.0, 0.0, chain.CHAIN_LENGTH / n),
                links=n, timeout=timeout))
    return jobs


def suite_jobs(suite: str, **params: Any) -> List[Job]:
    """Jobs of a named suite; ``params`` go to its ``*_jobs`` function."""
    makers = {'paper': paper_jobs, 'robustness': robustness_jobs, 'scaling': scaling_jobs}
    if suite not in makers:
        raise MctrajError(ErrorCode.INVALID_REQUEST,
                          f'unknown suite {suite!r} (one of {", ".join(SUITES)})', field='suite')
    return makers[suite](**params)
