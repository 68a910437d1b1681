# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The maximal-coordinate mechanism model, built from a URDF through pinocchio.

A robot is a URDF plus planning settings. :meth:`MechanismModel.from_urdf`
parses the URDF with pinocchio: one body per moving (revolute or continuous)
joint, fixed-joint children merged into their parent (pinocchio does this,
including their inertia), and the joint graph in pinocchio's topological
order. The frozen model holds read-only arrays and never changes after
construction (a model/data split, as in pinocchio).

Frames and conventions (Jackson, section II; docs/method.md §5 generalised):

- The planning frame is the URDF root link (``root_frame``, ``world`` for the
  shipped robots). A link pose ``x = [r; q]`` (see :mod:`.pose`) is the pose of
  its *body frame*: the link's URDF frame (= pinocchio joint frame) translated
  to the centre of mass, not rotated to principal axes.
- Joint j connects body ``joint_parent[j]`` (-1 for the root) to body
  ``joint_child[j]``. ``joint_p1`` is the joint point in the parent body frame
  (in the planning frame for a root parent), ``joint_p2`` the joint point in
  the child body frame (minus the centre-of-mass lever). ``joint_q0`` is the
  joint frame's orientation in the parent body frame (the URDF origin rpy),
  ``joint_axis`` the unit axis in the joint frame (which equals the child body
  frame's orientation at zero angle), and ``joint_perp`` two unit vectors
  orthonormal to it, ``(perp1, perp2, axis)`` right-handed. The joint
  constraint reads ``q_child = q_parent (x) q0 (x) axis_angle(axis, theta)``
  and ``r_parent + A(q_parent) p1 = r_child + A(q_child) p2``; its rotation rows
  are ``perp . vec(q0* (x) q_parent* (x) q_child) = 0`` (eq. 22, docs/method.md §5).

Settings (the schema, defaults and checks) are in :mod:`.settings`; the
model keeps them, frozen, as :attr:`MechanismModel.settings`. The physical
part of a model (what the URDF, the locked and actuated joints, the end
effector and gravity determine) is cached per process under exactly those
inputs, so that a model whose planning settings alone differ (a cost weight,
the horizon) is made without reading the URDF again.
"""

import dataclasses
import pathlib
import threading
import types
from typing import Callable, Mapping, Optional, Tuple, Union

from mctraj_planner.core import kinematics
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.core import urdf as urdf_io
from mctraj_planner.core.lru import LRU
from mctraj_planner.errors import clip_text, ErrorCode, invalid, MctrajError
import numpy as np
import pinocchio

PACKAGE_NAME = 'mctraj_planner'
# Parsed URDFs and physical models kept per process (see _physics); the least used go first.
PHYSICS_CACHE_SIZE = 64


def _read_only(array, dtype=float):
    out = np.array(array, dtype=dtype)
    out.setflags(write=False)
    return out


# --------------------------------------------------------------------------- the model


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class MechanismModel:
    """
    Maximal-coordinate model of a tree of rigid bodies and revolute joints.

    Build it with :meth:`from_urdf` or :func:`load_robot`. All arrays are
    read-only; sizes: nb bodies, nj joints (nb == nj), nu actuated joints.

    Attributes
    ----------
    name, urdf, root_frame : str
        Robot name, URDF XML text, URDF root link (the planning frame).
    settings : mapping
        Complete, read-only settings (module docstring); :func:`thaw` copies.
    nb, nj, nu : int
    link_names : tuple of str, (nb,)
        URDF child link of each joint; body b belongs to joint b.
    mass : ndarray, shape (nb,)
    inertia : ndarray, shape (nb, 3, 3)
        About the centre of mass, in the body frame (fixed children merged).
    joint_names : tuple of str, (nj,)
        In pinocchio (topological) order.
    joint_parent, joint_child : ndarray of int, shape (nj,)
        Body indices; parent -1 is the root (r = 0, q = identity).
    joint_p1, joint_p2 : ndarray, shape (nj, 3)
        Joint point in the parent body frame (planning frame for the root) and
        in the child body frame.
    joint_q0 : ndarray, shape (nj, 4)
        Joint frame orientation in the parent body frame (URDF origin rpy).
    joint_axis : ndarray, shape (nj, 3)
        Unit axis in the joint (= child body) frame.
    joint_perp : ndarray, shape (nj, 2, 3)
        Two unit vectors orthonormal to the axis, ``(perp1, perp2, axis)``
        right-handed.
    joint_continuous : ndarray of bool, shape (nj,)
    actuated : ndarray of int, shape (nu,)
        Joint indices with a motor; ``actuated_names`` their names.
    effort_limit : ndarray, shape (nu,)
        URDF effort limits; a limit that is 0 or absent becomes inf.
    lower, upper : ndarray, shape (nj,)
        Position limits; -inf/inf for continuous joints.
    velocity_limit : ndarray, shape (nj,)
        URDF velocity limits, rad/s; a limit that is 0 or absent becomes inf.
    ee_body : int
    ee_offset : ndarray, shape (3,)
        End-effector point in the ee body's (centre-of-mass) frame.
    gravity : ndarray, shape (3,)
    start_positions : ndarray, shape (nj,)
    pin_model : pinocchio.Model
        The (reduced) pinocchio model, gravity set to ``gravity``; excluded from
        equality, hash and repr. Treat as read-only.
    auto_locked : tuple of str
        Joints off the chain from the root to ``ee_link`` (a gripper's, other
        branches), locked at their start value without being asked
        (:func:`~.urdf.off_chain_joints`; they are also in
        ``settings['locked_joints']``).

    """

    name: str
    urdf: str
    root_frame: str
    settings: types.MappingProxyType
    nb: int
    nj: int
    nu: int
    link_names: tuple
    mass: np.ndarray
    inertia: np.ndarray
    joint_names: tuple
    joint_parent: np.ndarray
    joint_child: np.ndarray
    joint_p1: np.ndarray
    joint_p2: np.ndarray
    joint_q0: np.ndarray
    joint_axis: np.ndarray
    joint_perp: np.ndarray
    joint_continuous: np.ndarray
    actuated: np.ndarray
    actuated_names: tuple
    effort_limit: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity_limit: np.ndarray
    ee_body: int
    ee_offset: np.ndarray
    gravity: np.ndarray
    start_positions: np.ndarray
    pin_model: pinocchio.Model = dataclasses.field(compare=False, hash=False, repr=False)
    auto_locked: tuple = ()

    def __eq__(self, other: object) -> bool:
        """Models are equal when built from the same URDF text and settings."""
        if not isinstance(other, MechanismModel):
            return NotImplemented
        return (self.name, self.urdf, self.settings) == (other.name, other.urdf, other.settings)

    def __hash__(self) -> int:
        """Hash of the name, URDF text and settings."""
        return hash((self.name, self.urdf, robot_settings.hashable(self.settings)))

    def __repr__(self) -> str:
        """Short summary (the URDF text is left out)."""
        return (f'MechanismModel(name={self.name!r}, nb={self.nb}, nj={self.nj}, nu={self.nu}, '
                f'root_frame={self.root_frame!r})')

    def __reduce__(self) -> Tuple[Callable[[str, dict], 'MechanismModel'], Tuple[str, dict]]:
        """Pickle as the URDF text and settings (the worker process rebuilds it)."""
        return (_rebuild, (self.urdf, robot_settings.thaw(self.settings)))

    @classmethod
    def from_urdf(cls, urdf: Union[str, pathlib.Path],
                  settings: Optional[Mapping] = None) -> 'MechanismModel':
        """
        Build the model from a URDF and planning settings.

        Parameters
        ----------
        urdf : str or pathlib.Path
            A file path or the XML text itself (as ``robot_description``).
        settings : mapping, optional
            Planning settings (module docstring); missing keys take the
            :func:`default_settings` of the URDF.

        Returns
        -------
        MechanismModel

        Raises
        ------
        MctrajError
            ``INVALID_REQUEST`` for an unreadable or non-tree URDF, a joint that
            is neither revolute nor continuous and not locked, a massless body,
            an unknown settings key, joint or link name, or a bad value.

        """
        text = urdf_io.urdf_text(urdf)
        given = robot_settings.check_keys(settings, robot_settings.SETTINGS_KEYS, 'settings')
        robot_settings.check_keys(given.get('cost'), robot_settings.COST_KEYS,
                                  "settings['cost']")
        robot_settings.check_keys(given.get('initial_guess'), robot_settings.INITIAL_GUESS_KEYS,
                                  "settings['initial_guess']")
        physics = _physics(text, {key: given[key] for key in robot_settings.PHYSICS_KEYS
                                  if key in given}, given.get('start'))
        full = robot_settings.complete(physics.defaults, given)
        full['locked_joints'] = robot_settings.thaw(physics.locked)
        arrays = physics.arrays
        _drop_locked(full, arrays['auto_locked'])
        start = robot_settings.check_planning(full, arrays['joint_names'], arrays['lower'],
                                              arrays['upper'])
        name = full.get('name') or physics.robot_name
        model = cls(name=str(name), urdf=text, settings=robot_settings.freeze(full),
                    start_positions=_read_only(start), **arrays)
        if 'control' in (given.get('cost') or {}):
            return model
        # A heavy robot's default control weight is capped by its own scales.
        full['cost']['control'] = robot_settings.default_control_weight(model, full['cost'])
        return dataclasses.replace(model, settings=robot_settings.freeze(full))


@dataclasses.dataclass(frozen=True)
class _Urdf:
    """A parsed URDF with its locked joints: pinocchio model (gravity unset) and defaults."""

    robot_name: str
    root_frame: str
    locked: dict
    pin_model: pinocchio.Model
    defaults: dict


@dataclasses.dataclass(frozen=True)
class _Physics:
    """What a URDF and the settings' PHYSICS_KEYS determine: built once, shared by models."""

    robot_name: str
    locked: types.MappingProxyType
    defaults: dict
    arrays: dict


_CACHE = LRU(PHYSICS_CACHE_SIZE)
_CACHE_LOCK = threading.Lock()


def _cached(key, build):
    """Return ``_CACHE[key]``, building it with ``build()`` on a miss (least used go)."""
    with _CACHE_LOCK:
        if key in _CACHE:
            return _CACHE[key]
    value = build()
    with _CACHE_LOCK:
        _CACHE[key] = value
    return value


def _physics(text, given, start=None):
    """
    Return the physical model of a URDF text under the given physics settings (cached).

    ``given`` holds the :data:`~.settings.PHYSICS_KEYS` the settings set. The
    cache keys on the URDF text and those keys completed with the URDF's
    defaults, so settings that differ in their planning part alone share one
    pinocchio model and one set of arrays, whether they spell the defaults out
    or not. Joints off the chain to the end effector are locked at their
    ``start`` value (:func:`~.urdf.off_chain_joints`).
    """
    locked = dict(given.get('locked_joints') or {})
    # Unchecked: a joint that the chain leaves out may be of any kind (cached apart).
    explicit = _cached(('unchecked', text, robot_settings.hashable(robot_settings.freeze(locked))),
                       lambda: _parse(text, locked, check=False))
    ee_link = given.get('ee_link') or explicit.defaults['ee_link']
    auto = urdf_io.off_chain_joints(explicit.pin_model, ee_link,
                                    start if isinstance(start, Mapping) else None)
    locked.update(auto)
    parsed = _cached(('urdf', text, robot_settings.hashable(robot_settings.freeze(locked))),
                     lambda: _parse(text, locked))
    full = robot_settings.complete(parsed.defaults, dict(given, ee_link=ee_link))
    full['locked_joints'] = parsed.locked
    physics = {key: full[key] for key in robot_settings.PHYSICS_KEYS}
    _drop_locked(full, auto)
    return _cached(('physics', text, robot_settings.hashable(robot_settings.freeze(physics))),
                   lambda: _build_physics(parsed, full, tuple(auto)))


def _drop_locked(settings, auto):
    """Drop the automatically locked joints from ``start`` and ``actuated_joints`` in place."""
    if isinstance(settings.get('start'), dict):
        for name in auto:
            settings['start'].pop(name, None)
    if isinstance(settings.get('actuated_joints'), list):
        settings['actuated_joints'] = [n for n in settings['actuated_joints'] if n not in auto]


def _parse(text, locked, check=True):
    """Parse the URDF, lock the ``locked`` joints and (``check``) check the others' kinds."""
    robot_name, root_frame, joint_types = urdf_io.urdf_tree(text)
    locked = robot_settings.check_keys(locked, tuple(joint_types), 'locked_joints')
    unclashed, renamed = urdf_io.unclash_locked(text, locked)
    pin_model = urdf_io.lock_joints(urdf_io.build_pinocchio(unclashed), renamed)
    for jid in range(1, pin_model.njoints if check else 1):
        if urdf_io.joint_kind(pin_model, jid) is None:
            jname = pin_model.names[jid]
            raise invalid(
                f'joint {jname!r} is of type {joint_types.get(jname, "?")!r} '
                f'({pin_model.joints[jid].shortname()}); only revolute and continuous '
                f'joints are supported, or lock it with settings locked_joints: '
                f'{{{jname}: value}}', joint=jname, type=joint_types.get(jname))
    return _Urdf(robot_name=robot_name, root_frame=root_frame, locked=locked,
                 pin_model=pin_model, defaults=robot_settings.default_settings(pin_model))


def _build_physics(parsed, full, auto_locked=()):
    """
    Build the model's read-only arrays from a parsed URDF; see :func:`_physics`.

    In pinocchio's joint order: the bodies and the joints (:func:`.urdf.bodies`,
    :func:`.urdf.joint_frames`), then the actuation and the end effector that
    the settings name (:func:`_actuation`, :func:`_end_effector`), and gravity.
    """
    pin_model = parsed.pin_model.copy()
    nj = pin_model.njoints - 1
    if nj == 0:
        raise invalid('the URDF has no revolute or continuous joint')
    joint_names = tuple(pin_model.names[jid] for jid in range(1, nj + 1))
    link_names, mass, rot_inertia, levers = urdf_io.bodies(pin_model)
    joints = urdf_io.joint_frames(pin_model, levers)
    actuated_names, actuated, effort = _actuation(pin_model, full, joint_names)
    ee_body, ee_offset = _end_effector(pin_model, full, levers)
    gravity = robot_settings.vector(full, 'gravity', 3)
    pin_model.gravity = pinocchio.Motion(gravity, np.zeros(3))
    arrays = {
        'root_frame': parsed.root_frame, 'nb': nj, 'nj': nj, 'nu': len(actuated),
        'link_names': link_names, 'mass': _read_only(mass), 'inertia': _read_only(rot_inertia),
        'joint_names': joint_names, 'joint_parent': _read_only(joints['parent'], int),
        'joint_child': _read_only(np.arange(nj), int), 'joint_p1': _read_only(joints['p1']),
        'joint_p2': _read_only(0.0 - levers), 'joint_q0': _read_only(joints['q0']),
        'joint_axis': _read_only(joints['axis']), 'joint_perp': _read_only(joints['perp']),
        'joint_continuous': _read_only(joints['continuous'], bool),
        'actuated': _read_only(actuated, int),
        'actuated_names': actuated_names, 'effort_limit': _read_only(effort),
        'lower': _read_only(joints['lower']), 'upper': _read_only(joints['upper']),
        'velocity_limit': _read_only(joints['velocity']), 'ee_body': int(ee_body),
        'ee_offset': _read_only(ee_offset), 'gravity': _read_only(gravity),
        'pin_model': pin_model}
    arrays['auto_locked'] = tuple(auto_locked)
    return _Physics(robot_name=parsed.robot_name, locked=robot_settings.freeze(parsed.locked),
                    defaults=parsed.defaults, arrays=arrays)


def _actuation(pin_model, full, joint_names):
    """Return the settings' actuated joints, their indices, their effort limits (inf: none)."""
    if isinstance(full['actuated_joints'], str) or not isinstance(
            full['actuated_joints'], (list, tuple)):
        raise invalid(f'actuated_joints must be a list of joint names, got '
                      f'{clip_text(repr(full["actuated_joints"]))}', field='actuated_joints')
    actuated_names = tuple(full['actuated_joints'])
    index = {name: j for j, name in enumerate(joint_names)}
    for name in actuated_names:
        if name not in index:
            raise invalid(f'actuated joint {name!r} is not a revolute/continuous joint of '
                          f'the URDF (joints: {", ".join(joint_names)})', joint=name)
    if len(set(actuated_names)) != len(actuated_names):
        raise invalid(f'actuated_joints repeats a joint: {list(actuated_names)}')
    actuated = np.array([index[name] for name in actuated_names], dtype=int)
    effort = np.array([pin_model.upperEffortLimit[pin_model.joints[int(j) + 1].idx_v]
                       for j in actuated], dtype=float)
    effort[effort == 0.0] = np.inf
    return actuated_names, actuated, effort


def _end_effector(pin_model, full, levers):
    """Return the body of the settings' ``ee_link`` and the offset in its body frame."""
    ee_link = full['ee_link']
    if not pin_model.existFrame(ee_link, pinocchio.FrameType.BODY):
        raise invalid(f'ee_link {ee_link!r} is not a link of the URDF', field='ee_link',
                      value=ee_link)
    frame = pin_model.frames[pin_model.getFrameId(ee_link, pinocchio.FrameType.BODY)]
    if frame.parentJoint == 0:
        raise invalid(f'ee_link {ee_link!r} does not move (it is fixed to the root)',
                      field='ee_link', value=ee_link)
    ee_body = frame.parentJoint - 1
    ee_offset = frame.placement.act(robot_settings.vector(full, 'ee_offset', 3)) - levers[ee_body]
    return ee_body, ee_offset


def _rebuild(urdf, settings):
    return MechanismModel.from_urdf(urdf, settings)


# --------------------------------------------------------------------------- robots on disk


def config_dir() -> pathlib.Path:
    """
    Find the package's ``config/`` folder: installed share first, else the source tree.

    Returns
    -------
    pathlib.Path

    """
    try:
        from ament_index_python.packages import get_package_share_directory
        from ament_index_python.packages import PackageNotFoundError
    except ImportError:
        pass
    else:
        try:
            share = pathlib.Path(get_package_share_directory(PACKAGE_NAME)) / 'config'
            if (share / 'robots').is_dir():
                return share
        except (PackageNotFoundError, ValueError, OSError):
            pass
    return pathlib.Path(__file__).resolve().parents[2] / 'config'


def available_robots() -> Tuple[str, ...]:
    """Names of the robots shipped in ``config/robots/*.yaml``; sorted tuple."""
    return tuple(sorted(path.stem for path in (config_dir() / 'robots').glob('*.yaml')))


def load_robot(name_or_path: Union[str, pathlib.Path],
               overrides: Optional[Mapping] = None) -> MechanismModel:
    """
    Load a robot: its YAML settings and the URDF the YAML names.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        ``'acrobot'``, ``'arm'`` (any ``config/robots/<name>.yaml``) or a path to
        a settings YAML, whose ``urdf`` key is relative to the YAML.
    overrides : mapping, optional
        Settings merged over the YAML's (nested mappings merge key by key),
        e.g. ``{'gravity': [0, 0, 0]}``.

    Returns
    -------
    MechanismModel

    Raises
    ------
    MctrajError
        ``UNKNOWN_ROBOT`` if no such robot, ``INVALID_REQUEST`` for bad content.

    """
    text = str(name_or_path)
    if text.endswith(('.yaml', '.yml')) or '/' in text:
        path = pathlib.Path(text)
    else:
        path = config_dir() / 'robots' / f'{text}.yaml'
    if not path.is_file():
        raise MctrajError(ErrorCode.UNKNOWN_ROBOT,
                          f'unknown robot {text!r} (known: {", ".join(available_robots())})',
                          robot=text)
    settings = robot_settings.read_settings_file(path, overrides)
    if 'urdf' not in settings:
        raise invalid(f'{str(path)!r} does not name its urdf', path=str(path))
    urdf_path = (path.parent / settings['urdf']).resolve()
    settings['urdf'] = str(urdf_path)
    return MechanismModel.from_urdf(urdf_path, settings)


def default_goal(model: MechanismModel) -> Optional[np.ndarray]:
    """
    Return the settings' default end-effector goal, or None.

    ``goal`` if given, else the end-effector position at ``goal_angles_deg``.

    Parameters
    ----------
    model : MechanismModel
        The robot.

    Returns
    -------
    ndarray, shape (3,), or None

    """
    if model.settings.get('goal') is not None:
        return np.array(model.settings['goal'], dtype=float)
    if model.settings.get('goal_angles_deg') is not None:
        angles = np.deg2rad(np.array(model.settings['goal_angles_deg'], dtype=float))
        poses = kinematics.forward_kinematics(model, angles)
        return kinematics.end_effector_position(model, poses)
    return None
