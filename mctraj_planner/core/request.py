# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
A plan request resolved against its robot: every check of a request, before any solve.

:func:`prepare` checks a :class:`PlanRequest` (horizon, goal, start state,
terminal mode, initial guess, Hessian, coordinates, Ipopt options), fills in
the robot's settings where the request gives none, and returns the
:class:`Prepared` solve inputs; a bad request raises :class:`MctrajError`
naming the field. :func:`load_solver_options` reads a named Ipopt option set.
"""

import dataclasses
from typing import Optional, Tuple

from mctraj_planner.core import guess as guesses
from mctraj_planner.core import horizon
from mctraj_planner.core import ipopt_options
from mctraj_planner.core import joint_limits
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import minimal
from mctraj_planner.core import request_limits
from mctraj_planner.core.types import JointStart, PlanRequest
from mctraj_planner.errors import clip_text, invalid
import numpy as np
import yaml


def load_solver_options(name: str) -> dict:
    """
    Ipopt options of a named set: ``config/solver/default.yaml`` merged with ``<name>.yaml``.

    Each file is checked and typed by :func:`ipopt_options.check`.
    """
    folder = mechanism.config_dir() / 'solver'
    options = {}
    for stem in ('default', name):
        path = folder / f'{stem}.yaml'
        if stem != 'default' and not path.is_file():
            raise invalid(f'unknown solver option set {clip_text(name)!r} (no {path})',
                          solver=name)
        options.update(ipopt_options.check(yaml.safe_load(path.read_text()), field=str(path)))
    return options


@dataclasses.dataclass
class Prepared:
    """A validated request, resolved against the robot's settings."""

    model: mechanism.MechanismModel
    knots: int
    h: float
    theta0: np.ndarray
    dtheta0: np.ndarray
    x_start: np.ndarray
    goal: np.ndarray
    orientation: Optional[np.ndarray]
    tolerance: float
    timeout: float
    options: dict
    guess: str
    terminal: str = joint_limits.DEFAULT_TERMINAL
    velocity_scaling: float = 1.0
    theta_goal: Optional[np.ndarray] = None


def prepare(model: mechanism.MechanismModel, request: PlanRequest) -> Prepared:
    """
    Check ``request`` for ``model`` and resolve it against the robot's settings.

    ``model`` is the robot with the request's gravity already applied.

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` naming the field, before any solve.

    """
    settings = model.settings
    duration, knots, timeout = request_limits.check_horizon(request.duration, request.knots,
                                                            request.timeout)
    knots = knots or int(settings['knots'])
    duration = duration or float(settings['duration'])
    timeout = timeout or request_limits.DEFAULT_TIMEOUT
    goal, orientation = request_limits.check_goal(request.goal_position, request.goal_orientation)
    theta0, dtheta0 = start_state(model, request.start)
    joint_limits.check_start(model, theta0, dtheta0)
    terminal = joint_limits.check_terminal(request.terminal or settings['terminal'])
    scaling = joint_limits.check_velocity_scaling(request.max_velocity_scaling or 1.0)
    guess = request.initial_guess
    if guess == 'auto':
        guess = 'warm' if request.warm_start is not None else (
            settings['initial_guess']['method'])
    if guess not in guesses.INITIAL_GUESSES:
        raise invalid(f'unknown initial guess {clip_text(guess)!r} (one of auto, '
                      f'{", ".join(guesses.INITIAL_GUESSES)})', field='initial_guess')
    if guess == 'warm' and request.warm_start is None:
        raise invalid('initial guess "warm" needs a previous result', field='warm_start')
    if request.hessian not in ('exact', 'lbfgs'):
        raise invalid(f'hessian must be exact or lbfgs, got {clip_text(request.hessian)!r}',
                      field='hessian')
    if request.coordinates not in minimal.COORDINATES:
        raise invalid(f'coordinates must be maximal or minimal, got '
                      f'{clip_text(request.coordinates)!r}', field='coordinates')
    if request.coordinates == 'minimal' and request.hessian != 'lbfgs':
        raise invalid('the minimal-coordinate formulation has no exact Hessian (pinocchio '
                      'binds no second-order dynamics derivatives): use hessian lbfgs',
                      field='hessian')
    theta_goal = guesses.check_reach(model, goal, orientation, theta0)
    automatic = not (duration or knots)
    if not (duration and knots):
        duration, knots = horizon.choose_horizon(model, theta0, theta_goal, scaling, duration,
                                                 knots)
    if automatic and guess == 'warm':
        duration, knots = horizon.warm_start_horizon(request.warm_start.times, duration, knots)
    h = duration / (knots - 1)
    x_start = kinematics.forward_kinematics(model, np.stack([theta0, theta0 + h * dtheta0]))
    options = load_solver_options(settings['solver'])
    options.update(ipopt_options.check(request.options))
    return Prepared(model, knots, h, theta0, dtheta0, x_start, goal, orientation,
                    float(settings['goal_tolerance']), timeout, options, guess, terminal,
                    scaling, theta_goal)


def start_state(model: mechanism.MechanismModel,
                start: Optional[JointStart]) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return the start joint angles and rates ``(theta0, dtheta0)``, each shape (nj,).

    The robot's start positions at rest, with the joints ``start`` names
    (checked by :func:`request_limits.check_start`) set to its values.
    """
    theta0 = np.array(model.start_positions, dtype=float)
    dtheta0 = np.zeros(model.nj)
    start = request_limits.check_start(start, model.joint_names)
    if start is None:
        return theta0, dtheta0
    index = [model.joint_names.index(name) for name in start.names]
    theta0[index] = start.positions
    if start.velocities is not None:
        dtheta0[index] = start.velocities
    return theta0, dtheta0
