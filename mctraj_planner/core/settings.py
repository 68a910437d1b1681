# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Robot settings: their schema, defaults and checks, read from YAML in one place.

A robot is a URDF plus these settings (usually ``config/robots/<name>.yaml``).
:func:`read_settings_file` reads a settings file, :func:`default_settings`
gives the defaults of any URDF, :func:`check_planning` checks the planning
part, and :class:`~mctraj_planner.core.mechanism.MechanismModel` keeps the
complete settings frozen (:func:`freeze`; :func:`thaw` copies them back).
The keys in :data:`PHYSICS_KEYS` shape the physical model (the URDF's bodies,
the actuation, the end effector, gravity); every other key only shapes the
planning.

Settings schema (a mapping, usually a ``config/robots/<name>.yaml``; any key not
listed here raises ``MctrajError(INVALID_REQUEST)`` naming it; defaults from
:func:`default_settings`):

``name`` (str)
    Robot name; default the URDF ``<robot name>``.
``urdf`` (str)
    The URDF file, relative to the YAML (used by :func:`load_robot` only).
``ee_link`` (str), ``ee_offset`` (3 floats, m)
    End-effector point in the URDF *link* frame of ``ee_link``, which may be a
    fixed child of a moving link. Default: the child link of the deepest
    revolute joint that is not a gripper's (:func:`~.urdf.default_ee_link`;
    on a serial chain the last joint), offset 0. Every joint off the chain
    from the root to ``ee_link`` (a gripper's fingers, other branches) is
    locked at its start value (:func:`~.urdf.off_chain_joints`), dropped from
    ``start`` and ``actuated_joints``, and listed in the model's
    ``auto_locked``.
``actuated_joints`` (list of str)
    Joints with a motor. Default: every joint whose URDF effort limit is not an
    explicit 0.
``start`` (mapping joint -> rad)
    Start angles (at rest); joints not named start at 0 (by default a joint
    whose limits exclude 0 at the middle of its range).
``gravity`` (3 floats, m/s^2)
    Gravity in the planning frame; default ``[0, 0, -9.81]``.
``duration`` (float >= 0, s), ``knots`` (int: 0 or >= 3)
    Default horizon and number of knots of a request that gives none; 0 (the
    default) chooses them per request from the joint-space distance to the
    goal and the velocity and effort limits (:mod:`mctraj_planner.core.horizon`).
``goal`` (3 floats, m) or ``goal_angles_deg`` (nj floats, degrees)
    Default end-effector goal, given directly or as the end-effector position
    at those joint angles (see :func:`default_goal`); default none.
``goal_tolerance`` (float > 0, m)
    Half-width of the goal box per component (eq. 29, docs/method.md §15); default 1e-4.
``max_joint_step`` (float > 0, rad)
    Largest joint-angle change between knots accepted by plan validation;
    default 0.5.
``cost`` (mapping)
    Weights ``ee``, ``velocity_linear``, ``velocity_angular``, ``control``,
    ``attitude`` (each >= 0); defaults 1.0, 0.1, 0.1, 0.1, 0 (docs/method.md §16-§17),
    except that a robot whose settings give no ``control`` weight gets 0.1
    capped by its own masses and lengths (:func:`default_control_weight`: a
    heavy arm's torques would otherwise dominate its objective).
``solver`` (str)
    Name of an Ipopt option set (``config/solver/``); default ``'default'``.
``initial_guess`` (mapping)
    ``method`` (str; default ``'rest_to_rest'``) and ``torque_slope``
    (float, N m/s, for ``method: paper``; default 5.0).
``terminal`` (str)
    ``'rest'`` (default): the goal is reached at rest, every link's pose equal
    at the last two knots; ``'free'``: the final velocity is free (the paper's
    problems). A request may choose either.
``locked_joints`` (mapping joint -> value)
    Joints frozen at a value (``pinocchio.buildReducedModel``); the only way to
    accept prismatic, floating, planar or spherical joints. The value is a
    number for one-coordinate joints, else a list of the joint's pinocchio
    configuration (e.g. 7 numbers x, y, z, qx, qy, qz, qw for floating).
"""

import copy
import math
import pathlib
import types
from typing import Any, Mapping, Optional, Sequence, TYPE_CHECKING, Union

from mctraj_planner.core import kinematics
from mctraj_planner.core import urdf as urdf_io
from mctraj_planner.core.request_limits import MAX_DURATION
from mctraj_planner.core.request_limits import MAX_KNOTS, MIN_KNOTS
from mctraj_planner.errors import clip_text, invalid
import numpy as np
import pinocchio
import yaml

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
DEFAULT_GOAL_TOLERANCE = 1e-4
DEFAULT_MAX_JOINT_STEP = 0.5
# The velocity terms damp every link's motion (measured on the robot suite, issue 9: a subset of
# UR5, Panda and SO-101 goals took 185 instead of 356 iterations, each goal fewer; README "Robot
# suite"). The shipped robots' settings files give every weight themselves.
DEFAULT_COST = {'ee': 1.0, 'velocity_linear': 0.1, 'velocity_angular': 0.1,
                'control': 0.1, 'attitude': 0.0}
# The largest ratio of the control term to the end-effector term of the default weights at the
# robot's own scales, a torque G and a distance L (default_control_weight). Measured on the robot
# suite (issue 9): the shipped arm's URDF, ratio 6e4 at the plain weights (0.1 and 1), took a
# median of 72 iterations and failed one goal; capped at 100 or 200 it solved all 20, median 17
# and 22; 100 slowed UR10 and UR3, 200 left the other arms' subsets as they were (README "Any
# arm out of the box"). Arms below 200 (UR3, Kinova, Z1, the SO arms, chain5, ...) keep 0.1.
CONTROL_TERM_RATIO = 200.0
DEFAULT_SOLVER = 'default'
DEFAULT_INITIAL_GUESS = {'method': 'rest_to_rest', 'torque_slope': 5.0}

SETTINGS_KEYS = ('name', 'urdf', 'ee_link', 'ee_offset', 'actuated_joints', 'start', 'gravity',
                 'duration', 'knots', 'goal', 'goal_angles_deg', 'goal_tolerance',
                 'max_joint_step', 'cost', 'solver', 'initial_guess', 'locked_joints',
                 'terminal')
TERMINAL_MODES = ('rest', 'free')
DEFAULT_TERMINAL = 'rest'
COST_KEYS = tuple(DEFAULT_COST)
INITIAL_GUESS_KEYS = tuple(DEFAULT_INITIAL_GUESS)
# The keys that shape the physical model; the model cache keys on these and the URDF.
PHYSICS_KEYS = ('locked_joints', 'actuated_joints', 'ee_link', 'ee_offset', 'gravity')


def freeze(value: Any) -> Any:
    """Return a nested read-only view of plain settings (mappings and lists)."""
    if isinstance(value, (dict, types.MappingProxyType)):
        return types.MappingProxyType({str(k): freeze(v) for k, v in value.items()})
    if isinstance(value, (list, tuple, np.ndarray)):
        return tuple(freeze(v) for v in value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def thaw(value: Any) -> Any:
    """
    Return a plain, mutable copy (dicts and lists) of frozen settings.

    Parameters
    ----------
    value : mapping, sequence or scalar
        E.g. ``model.settings``.

    Returns
    -------
    dict, list or scalar

    """
    if isinstance(value, (dict, types.MappingProxyType)):
        return {k: thaw(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [thaw(v) for v in value]
    return value


def hashable(value: Any) -> Any:
    """Return a hashable form of frozen settings (nested tuples)."""
    if isinstance(value, types.MappingProxyType):
        return tuple(sorted((k, hashable(v)) for k, v in value.items()))
    if isinstance(value, tuple):
        return tuple(hashable(v) for v in value)
    return value


def vector(settings: Mapping, key: str, size: int) -> np.ndarray:
    """Return ``settings[key]`` as ``size`` finite floats; raise naming the key."""
    value = np.asarray(settings[key], dtype=float)
    if value.shape != (size,) or not np.all(np.isfinite(value)):
        raise invalid(f'settings[{key!r}] must be {size} finite numbers, got {settings[key]!r}',
                      field=key, value=settings[key])
    return value


def positive(settings: Mapping, key: str) -> float:
    """Return ``settings[key]`` as a positive finite float; raise naming the key."""
    value = settings[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 \
            or not math.isfinite(value):
        raise invalid(f'settings[{key!r}] must be a positive number, got {value!r}',
                      field=key, value=value)
    return float(value)


def check_keys(mapping: Optional[Mapping], allowed: Sequence[str], where: str) -> dict:
    """Return ``mapping`` as a dict (None: empty); raise for a key not in ``allowed``."""
    if mapping is None:
        return {}
    if not isinstance(mapping, (dict, types.MappingProxyType)):
        raise invalid(f'{where} must be a mapping, got {mapping!r}', field=where)
    for key in mapping:
        if key not in allowed:
            raise invalid(f'unknown key {key!r} in {where} (allowed: {", ".join(allowed)})',
                          field=where, key=key)
    return dict(mapping)


def merge(base: Mapping, override: Optional[Mapping]) -> dict:
    """Return ``base`` with ``override`` merged in: mappings merge, anything else replaces."""
    out = dict(base)
    for key, value in (override or {}).items():
        if isinstance(value, (dict, types.MappingProxyType)) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        else:
            out[key] = thaw(value)
    return out


def default_settings(urdf_model: Any) -> dict:
    """
    Return the planning settings for an arbitrary URDF (``mctraj plan --urdf FILE``).

    Gravity 9.81 m/s^2 along -z; every joint actuated within its URDF effort
    limit (a joint whose limit is an explicit 0 counts as passive); start at
    rest at the zero configuration (a joint whose limits exclude 0 at the
    middle of its range); horizon and knots chosen per request (duration and
    knots 0, :mod:`mctraj_planner.core.horizon`); end effector at the
    origin of the child link of the deepest revolute joint that is not a
    gripper's (:func:`~.urdf.default_ee_link`: the last joint of a serial
    chain); see the module docstring.

    Parameters
    ----------
    urdf_model : MechanismModel, pinocchio.Model, str or pathlib.Path
        The robot: a model, or a URDF path or XML text.

    Returns
    -------
    dict
        Plain, mutable settings (a complete instance of the schema).

    """
    pin_model = getattr(urdf_model, 'pin_model', urdf_model)
    if not isinstance(pin_model, pinocchio.Model):
        pin_model = urdf_io.build_pinocchio(urdf_io.urdf_text(urdf_model))
    names = [pin_model.names[jid] for jid in range(1, pin_model.njoints)]
    efforts = [float(pin_model.upperEffortLimit[pin_model.joints[jid].idx_v])
               for jid in range(1, pin_model.njoints)]
    return {
        'ee_link': urdf_io.default_ee_link(pin_model),
        'ee_offset': [0.0, 0.0, 0.0],
        'actuated_joints': [n for n, e in zip(names, efforts) if e != 0.0],
        'start': urdf_io.default_start(pin_model),
        'gravity': list(DEFAULT_GRAVITY),
        'duration': 0.0,
        'knots': 0,
        'goal': None,
        'goal_angles_deg': None,
        'goal_tolerance': DEFAULT_GOAL_TOLERANCE,
        'max_joint_step': DEFAULT_MAX_JOINT_STEP,
        'cost': dict(DEFAULT_COST),
        'solver': DEFAULT_SOLVER,
        'initial_guess': dict(DEFAULT_INITIAL_GUESS),
        'locked_joints': {},
        'terminal': DEFAULT_TERMINAL,
    }


def read_settings_file(path: Union[str, pathlib.Path],
                       overrides: Optional[Mapping] = None) -> dict:
    """
    Read a settings YAML file; merge ``overrides`` over it.

    Parameters
    ----------
    path : str or pathlib.Path
        The settings file.
    overrides : mapping, optional
        Settings merged over the file's (nested mappings merge key by key).

    Returns
    -------
    dict
        Plain settings as written (not yet merged with the defaults).

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` for an unreadable file, bad YAML or a file that
        does not hold a mapping.

    """
    path = pathlib.Path(path)
    try:
        settings = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise invalid(f'cannot read settings {str(path)!r}: {clip_text(exc)}', path=str(path))
    if settings is None:
        settings = {}
    if not isinstance(settings, dict):
        raise invalid(f'{str(path)!r} must hold a mapping of settings', path=str(path))
    return merge(settings, overrides)


def check_planning(full: dict, joint_names: Sequence[str], lower: np.ndarray,
                   upper: np.ndarray) -> np.ndarray:
    """
    Check the planning part of complete settings; return the start angles.

    Normalises ``full`` in place (positive numbers as floats, goals as lists).

    Parameters
    ----------
    full : dict
        Complete settings (defaults merged in).
    joint_names : sequence of str
        The model's joints, in model order.
    lower, upper : ndarray, shape (nj,)
        Joint position limits.

    Returns
    -------
    ndarray, shape (nj,)
        Start angles (joints not named start at 0).

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` naming the key and the value.

    """
    nj = len(joint_names)
    index = {name: j for j, name in enumerate(joint_names)}
    if full['terminal'] not in TERMINAL_MODES:
        raise invalid(f'settings terminal must be one of {", ".join(TERMINAL_MODES)}, got '
                      f'{full["terminal"]!r}', field='terminal', value=full['terminal'])
    start = np.zeros(nj)
    if not isinstance(full['start'] or {}, Mapping):
        raise invalid(f'settings start must map joint names to angles, got '
                      f'{clip_text(repr(full["start"]))}', field='start')
    for name, value in (full['start'] or {}).items():
        if name not in index:
            raise invalid(f'start names unknown joint {clip_text(repr(name))}', joint=name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise invalid(f'start angle of joint {name!r} must be a number, got '
                          f'{clip_text(repr(value))}', joint=name)
        start[index[name]] = float(value)
        if not lower[index[name]] <= start[index[name]] <= upper[index[name]]:
            raise invalid(f'start angle {value} of joint {name!r} is outside its limits '
                          f'[{lower[index[name]]}, {upper[index[name]]}]', joint=name)
    for key in ('goal_tolerance', 'max_joint_step'):
        full[key] = positive(full, key)
    duration = full['duration']
    if (isinstance(duration, bool) or not isinstance(duration, (int, float))
            or not 0.0 <= duration <= MAX_DURATION):
        raise invalid(f'settings duration must be 0 (from the motion) or > 0 and <= '
                      f'{MAX_DURATION:g} s, got {duration!r}', field='duration', value=duration)
    full['duration'] = float(duration)
    knots = full['knots']
    if (isinstance(knots, bool) or not isinstance(knots, int)
            or not (knots == 0 or MIN_KNOTS <= knots <= MAX_KNOTS)):
        raise invalid(f'settings knots must be 0 (from the motion) or an integer >= {MIN_KNOTS} '
                      f'and <= {MAX_KNOTS}, got {knots!r}', field='knots', value=knots)
    if full.get('goal') is not None:
        full['goal'] = vector(full, 'goal', 3).tolist()
    if full.get('goal_angles_deg') is not None:
        full['goal_angles_deg'] = vector(full, 'goal_angles_deg', nj).tolist()
    for key, weight in full['cost'].items():
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) \
                or not weight >= 0 or not math.isfinite(weight):
            raise invalid(f'cost weight {key!r} must be a number >= 0, got {weight!r}',
                          field=f'cost.{key}', value=weight)
    if not isinstance(full['solver'], str):
        raise invalid(f'settings solver must be a name, got {full["solver"]!r}')
    return start


def complete(defaults: Mapping, given: Mapping) -> dict:
    """Return the complete settings: ``given`` merged over a deep copy of ``defaults``."""
    return merge(copy.deepcopy(defaults), given)


def default_control_weight(model: 'MechanismModel', weights: Mapping) -> float:
    """
    Return the control weight of a robot whose settings give none (docs/method.md §16-§17).

    The default ``weights['control']``, capped so that at the robot's own
    scales, its largest gravity torque ``G`` (:func:`~.kinematics.gravity_torque_bound`,
    actuated joints) and its reach ``L`` (:func:`~.kinematics.reach_bound`), the
    control term ``1/2 w_u G^2`` is at most :data:`CONTROL_TERM_RATIO` times
    the end-effector term ``1/2 w_ee L^2``. On a heavy arm the plain default
    makes the torques dominate the objective so much that the optimum holds
    a low-torque pose and then swings to the goal at the attitude-step limit;
    light arms (ratio below the cap) keep the default.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    weights : mapping
        The robot's weights: ``ee``, and ``control``, the default to cap.

    Returns
    -------
    float

    """
    control = float(weights['control'])
    if model.nu == 0:
        return control
    torque = float(np.max(kinematics.gravity_torque_bound(model)[model.actuated]))
    reach = kinematics.reach_bound(model)[0]
    if not torque > 0.0:
        return control
    return float(min(control, CONTROL_TERM_RATIO * float(weights['ee']) * reach ** 2
                     / torque ** 2))
