# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The limits and defaults of a request, defined once, and the checks that enforce them.

The node, the CLI and the message conversion call these checks
(:func:`check_horizon`, :func:`check_start`, :func:`check_goal`) and pass
their :class:`~mctraj_planner.errors.MctrajError` on; each message names the
field and states the allowed values (:data:`KNOTS_RANGE`, ...). The request
itself is :class:`~mctraj_planner.core.types.PlanRequest`.
"""

import math
import numbers
from typing import Optional, Sequence, Tuple

from mctraj_planner.core.types import JointStart
from mctraj_planner.errors import clip_text, invalid
import numpy as np
from numpy.typing import ArrayLike

# Horizon: knots N of a request (0: the robot's), and its duration (0: the robot's), s.
MIN_KNOTS = 3
MAX_KNOTS = 2001
MAX_DURATION = 60.0
# Horizon of a robot whose settings give none (a bare URDF: duration and knots 0), chosen
# per request from the motion and the limits by core/horizon.py: the guess peaks at
# AUTO_LIMIT_FRACTION of a velocity or effort limit, moves for at least AUTO_MIN_DURATION s,
# with knot intervals of about AUTO_KNOT_INTERVAL s and AUTO_MIN_KNOTS..AUTO_MAX_KNOTS knots.
AUTO_LIMIT_FRACTION = 0.8
# The effort rule leaves the inertial torques at least this fraction of each effort limit where
# gravity alone takes (nearly) AUTO_LIMIT_FRACTION of it (core/horizon.py): 1 - that fraction,
# the margin up to the full limit. Without it a pose whose gravity torque is just inside
# 0.8 x the limit asked for 18-24 s (chain5 in the robot suite, issue 9).
AUTO_EFFORT_ROOM = 0.2
AUTO_MIN_DURATION = 1.0
AUTO_KNOT_INTERVAL = 0.04
AUTO_MIN_KNOTS = 21
AUTO_MAX_KNOTS = 101
# A warm start keeps its previous plan's automatic horizon (knots and duration) when the new
# goal's own is within this relative band of it: only the same shape starts from the previous
# optimum and its multipliers (docs/method.md §22); a 2 cm goal change moves the UR5's
# automatic duration by 2-5 % and its knots by 1-3. Velocities then peak within
# 1.1 x AUTO_LIMIT_FRACTION of their limits (the limits themselves are constraints).
AUTO_WARM_HORIZON_BAND = 0.1
# Wall-time limit of a solve (0 in a request: DEFAULT_TIMEOUT), s. 30 s is 15x the slowest
# shipped solve, and below `mctraj call --wait` (60 s) minus the node's watchdog margin, so
# that a client hears about a timeout instead of giving up first.
DEFAULT_TIMEOUT = 30.0
MAX_TIMEOUT = 3600.0
# A goal quaternion shorter than this is no rotation (the zero quaternion).
MIN_QUATERNION_NORM = 1e-6

# The allowed values, as every message about them states them.
KNOTS_RANGE = f'0 (the default) or an integer >= {MIN_KNOTS} and <= {MAX_KNOTS}'
DURATION_RANGE = f'0 (the default) or > 0 and <= {MAX_DURATION:g} s'
TIMEOUT_RANGE = f'0 (the default, {DEFAULT_TIMEOUT:g} s) or > 0 and <= {MAX_TIMEOUT:g} s'


def _out_of_range(field, shown, allowed, value):
    return invalid(f'{field} {shown} is out of range: must be {allowed}', field=field,
                   value=value)


def check_knots(knots: int, field: str = 'knots') -> int:
    """
    Return the knots of a request (0: the robot's); raise if outside :data:`KNOTS_RANGE`.

    Parameters
    ----------
    knots : int
        0, or ``MIN_KNOTS`` to ``MAX_KNOTS``.
    field : str
        Name of the field, for the message.

    Returns
    -------
    int

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` naming the field, the value and :data:`KNOTS_RANGE`.

    """
    if (isinstance(knots, bool) or not isinstance(knots, numbers.Integral)
            or not (knots == 0 or MIN_KNOTS <= knots <= MAX_KNOTS)):
        raise _out_of_range(field, clip_text(knots), KNOTS_RANGE, clip_text(knots))
    return int(knots)


def _seconds(value, field, limit, allowed):
    seconds = float(value) if isinstance(value, numbers.Real) else math.nan
    if isinstance(value, bool) or not (math.isfinite(seconds) and 0.0 <= seconds <= limit):
        shown = f'{seconds:g} s' if isinstance(value, numbers.Real) else repr(clip_text(value))
        raise _out_of_range(field, shown, allowed, seconds)
    return seconds


def check_duration(duration: float, field: str = 'duration') -> float:
    """
    Return the horizon of a request in s (0: the robot's); raise outside :data:`DURATION_RANGE`.

    Parameters
    ----------
    duration : float
        0, or in (0, ``MAX_DURATION``].
    field : str
        Name of the field, for the message.

    Returns
    -------
    float

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` naming the field, the value and :data:`DURATION_RANGE`.

    """
    return _seconds(duration, field, MAX_DURATION, DURATION_RANGE)


def check_timeout(timeout: float, field: str = 'timeout') -> float:
    """
    Return the time limit of a request in s (0: the default); raise outside :data:`TIMEOUT_RANGE`.

    Parameters
    ----------
    timeout : float
        0, or in (0, ``MAX_TIMEOUT``].
    field : str
        Name of the field, for the message.

    Returns
    -------
    float

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` naming the field, the value and :data:`TIMEOUT_RANGE`.

    """
    return _seconds(timeout, field, MAX_TIMEOUT, TIMEOUT_RANGE)


def check_horizon(duration: float, knots: int, timeout: float) -> Tuple[float, int, float]:
    """
    Check the duration, knots and timeout of a request (0 means the default) in that order.

    Returns
    -------
    duration : float
    knots : int
    timeout : float

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` from :func:`check_duration`, :func:`check_knots` or
        :func:`check_timeout`.

    """
    return (check_duration(duration), check_knots(knots), check_timeout(timeout))


def check_start(start: Optional[JointStart], joint_names: Optional[Sequence[str]] = None,
                field: str = 'start') -> Optional[JointStart]:
    """
    Check a start state; return it with float arrays, or None if it names no joint.

    Parameters
    ----------
    start : JointStart or None
        Names, positions (rad) and optional velocities (rad/s; None or empty: at rest).
    joint_names : sequence of str, optional
        The robot's joints; every name of the start must be one of them (a
        subset is fine: the others keep their configured start).
    field : str
        Name of the start state, for messages (``start``, a topic name).

    Returns
    -------
    JointStart or None

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` for mismatched sizes, repeated or unknown names, or
        a non-finite value; the message names the field and the joint.

    """
    if start is None:
        return None
    names = [str(name) for name in start.names]
    positions = np.asarray(start.positions, dtype=float).ravel()
    velocities = (None if start.velocities is None or len(start.velocities) == 0
                  else np.asarray(start.velocities, dtype=float).ravel())
    n_vel = 0 if velocities is None else velocities.size
    if not names:
        if positions.size or n_vel:
            raise invalid(f'{field} has {positions.size} positions and {n_vel} velocities but '
                          'no joint names', field=f'{field}.name')
        return None
    if positions.size != len(names):
        raise invalid(f'{field} names {len(names)} joints but has {positions.size} positions',
                      field=f'{field}.position')
    if velocities is not None and velocities.size != len(names):
        raise invalid(f'{field} names {len(names)} joints but has {velocities.size} velocities '
                      '(give none or one per joint)', field=f'{field}.velocity')
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise invalid(f'{field} repeats a joint name: {clip_text(", ".join(repeated))} '
                      f'(repeated in {clip_text(names)})', field=f'{field}.name',
                      repeated=repeated)
    for label, values in (('position', positions), ('velocity', velocities)):
        if values is not None and not np.all(np.isfinite(values)):
            bad = names[int(np.flatnonzero(~np.isfinite(values))[0])]
            raise invalid(f'{field}.{label} of joint {clip_text(repr(bad))} is not finite',
                          field=f'{field}.{label}', joint=bad)
    if joint_names is not None:
        unknown = [name for name in names if name not in joint_names]
        if unknown:
            raise invalid(f'{field} names unknown joint(s) {clip_text(", ".join(unknown))} '
                          f'(the robot has {", ".join(joint_names)})', field=f'{field}.name',
                          unknown=unknown)
    return JointStart(names=tuple(names), positions=positions, velocities=velocities)


def check_goal(position: ArrayLike, orientation: Optional[ArrayLike] = None,
               field: str = 'goal') -> Tuple[np.ndarray, Optional[np.ndarray]]:
    """
    Check a goal; return its position and its orientation as a unit quaternion.

    Parameters
    ----------
    position : array_like, shape (3,)
        End-effector target, m; every value finite.
    orientation : array_like, shape (4,), optional
        Target attitude (w, x, y, z), finite and not the zero quaternion; any
        other norm is normalised.
    field : str
        Name of the goal, for messages (``goal``, ``goal.pose``).

    Returns
    -------
    position : ndarray, shape (3,)
    orientation : ndarray, shape (4,) or None

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` naming the component, e.g. ``goal.position.x is nan``.

    """
    checked = []
    for part, value, axes in (('position', position, 'xyz'), ('orientation', orientation, 'wxyz')):
        if value is None:
            checked.append(None)
            continue
        what = 'the goal position must be 3' if part == 'position' else (
            'a goal orientation must be 4 (w, x, y, z)')
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            array = np.zeros(0)
        if array.shape != (len(axes),):
            raise invalid(f'{field}.{part} is {clip_text(value)}; {what} finite numbers',
                          field=f'{field}.{part}')
        for axis, component in zip(axes, array):
            if not math.isfinite(component):
                raise invalid(f'{field}.{part}.{axis} is {component}; {what} finite numbers',
                              field=f'{field}.{part}.{axis}', value=float(component))
        checked.append(array)
    position, orientation = checked
    if orientation is not None:
        norm = float(np.linalg.norm(orientation))
        if norm < MIN_QUATERNION_NORM:
            raise invalid(f'{field}.orientation is the zero quaternion (norm {norm:.3g}); '
                          'use w: 1.0 for "no rotation"', field=f'{field}.orientation',
                          value=norm)
        orientation = orientation / norm
    return position, orientation
