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

Settings schema (a mapping, usually a ``config/robots/<name>.yaml``; any key not
listed here raises ``MctrajError(INVALID_REQUEST)`` naming it; defaults from
:func:`default_settings`):

``name`` (str)
    Robot name; default the URDF ``<robot name>``.
``urdf`` (str)
    The URDF file, relative to the YAML (used by :func:`load_robot` only).
``ee_link`` (str), ``ee_offset`` (3 floats, m)
    End-effector point in the URDF *link* frame of ``ee_link``, which may be a
    fixed child of a moving link. Default: the child link of the last joint,
    offset 0.
``actuated_joints`` (list of str)
    Joints with a motor. Default: every joint whose URDF effort limit is not an
    explicit 0.
``start`` (mapping joint -> rad)
    Start angles (at rest); joints not named start at 0.
``gravity`` (3 floats, m/s^2)
    Gravity in the planning frame; default ``[0, 0, -9.81]``.
``duration`` (float > 0, s), ``knots`` (int >= 3)
    Default horizon and number of knots; defaults 2.0 and 51.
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
    ``attitude`` (each >= 0); defaults 1.0, 0, 0, 0.1, 0 (docs/method.md §16-§17).
``solver`` (str)
    Name of an Ipopt option set (``config/solver/``); default ``'default'``.
``initial_guess`` (mapping)
    ``method`` (str; default ``'gravity_compensation'``) and ``torque_slope``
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

import dataclasses
import math
import pathlib
import types

from mctraj_planner.core import kinematics
from mctraj_planner.core import quaternion
from mctraj_planner.core import urdf as urdf_io
from mctraj_planner.core.types import DEFAULT_DURATION, DEFAULT_KNOTS, MAX_DURATION
from mctraj_planner.core.types import MAX_KNOTS, MIN_KNOTS
from mctraj_planner.errors import ErrorCode, invalid, MctrajError
import numpy as np
import pinocchio
import yaml

PACKAGE_NAME = 'mctraj_planner'
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
DEFAULT_GOAL_TOLERANCE = 1e-4
DEFAULT_MAX_JOINT_STEP = 0.5
DEFAULT_COST = {'ee': 1.0, 'velocity_linear': 0.0, 'velocity_angular': 0.0,
                'control': 0.1, 'attitude': 0.0}
DEFAULT_SOLVER = 'default'
DEFAULT_INITIAL_GUESS = {'method': 'gravity_compensation', 'torque_slope': 5.0}

SETTINGS_KEYS = ('name', 'urdf', 'ee_link', 'ee_offset', 'actuated_joints', 'start', 'gravity',
                 'duration', 'knots', 'goal', 'goal_angles_deg', 'goal_tolerance',
                 'max_joint_step', 'cost', 'solver', 'initial_guess', 'locked_joints',
                 'terminal')
TERMINAL_MODES = ('rest', 'free')
DEFAULT_TERMINAL = 'rest'
COST_KEYS = tuple(DEFAULT_COST)
INITIAL_GUESS_KEYS = tuple(DEFAULT_INITIAL_GUESS)


def _read_only(array, dtype=float):
    out = np.array(array, dtype=dtype)
    out.setflags(write=False)
    return out


def _freeze(value):
    """Nested read-only view of plain settings (mappings and lists)."""
    if isinstance(value, (dict, types.MappingProxyType)):
        return types.MappingProxyType({str(k): _freeze(v) for k, v in value.items()})
    if isinstance(value, (list, tuple, np.ndarray)):
        return tuple(_freeze(v) for v in value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def thaw(value):
    """
    Plain, mutable copy (dicts and lists) of frozen settings.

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


def _hashable(value):
    if isinstance(value, types.MappingProxyType):
        return tuple(sorted((k, _hashable(v)) for k, v in value.items()))
    if isinstance(value, tuple):
        return tuple(_hashable(v) for v in value)
    return value


# --------------------------------------------------------------------------- settings


def _vector(settings, key, size):
    value = np.asarray(settings[key], dtype=float)
    if value.shape != (size,) or not np.all(np.isfinite(value)):
        raise invalid(f'settings[{key!r}] must be {size} finite numbers, got {settings[key]!r}',
                      field=key, value=settings[key])
    return value


def _positive(settings, key):
    value = settings[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 \
            or not math.isfinite(value):
        raise invalid(f'settings[{key!r}] must be a positive number, got {value!r}',
                      field=key, value=value)
    return float(value)


def _check_keys(mapping, allowed, where):
    if mapping is None:
        return {}
    if not isinstance(mapping, (dict, types.MappingProxyType)):
        raise invalid(f'{where} must be a mapping, got {mapping!r}', field=where)
    for key in mapping:
        if key not in allowed:
            raise invalid(f'unknown key {key!r} in {where} (allowed: {", ".join(allowed)})',
                          field=where, key=key)
    return dict(mapping)


def _merge(base, override):
    """Recursive dict merge: mappings merge, anything else replaces."""
    out = dict(base)
    for key, value in (override or {}).items():
        if isinstance(value, (dict, types.MappingProxyType)) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = thaw(value)
    return out


def default_settings(urdf_model):
    """
    Planning settings for an arbitrary URDF (``mctraj plan --urdf FILE``).

    Gravity 9.81 m/s^2 along -z; every joint actuated within its URDF effort
    limit (a joint whose limit is an explicit 0 counts as passive); start at
    rest at the zero configuration; horizon 2 s with 51 knots; end effector at
    the origin of the last joint's child link; see the module docstring.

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
        'ee_link': urdf_io.child_link(pin_model, pin_model.njoints - 1) if names else '',
        'ee_offset': [0.0, 0.0, 0.0],
        'actuated_joints': [n for n, e in zip(names, efforts) if e != 0.0],
        'start': dict.fromkeys(names, 0.0),
        'gravity': list(DEFAULT_GRAVITY),
        'duration': DEFAULT_DURATION,
        'knots': DEFAULT_KNOTS,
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

    def __eq__(self, other):
        """Models are equal when built from the same URDF text and settings."""
        if not isinstance(other, MechanismModel):
            return NotImplemented
        return (self.name, self.urdf, self.settings) == (other.name, other.urdf, other.settings)

    def __hash__(self):
        """Hash of the name, URDF text and settings."""
        return hash((self.name, self.urdf, _hashable(self.settings)))

    def __repr__(self):
        """Short summary (the URDF text is left out)."""
        return (f'MechanismModel(name={self.name!r}, nb={self.nb}, nj={self.nj}, nu={self.nu}, '
                f'root_frame={self.root_frame!r})')

    def __reduce__(self):
        """Pickle as the URDF text and settings (the worker process rebuilds it)."""
        return (_rebuild, (self.urdf, thaw(self.settings)))

    @classmethod
    def from_urdf(cls, urdf, settings=None):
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
        robot_name, root_frame, joint_types = urdf_io.urdf_tree(text)
        given = _check_keys(settings, SETTINGS_KEYS, 'settings')
        _check_keys(given.get('cost'), COST_KEYS, "settings['cost']")
        _check_keys(given.get('initial_guess'), INITIAL_GUESS_KEYS, "settings['initial_guess']")
        locked = _check_keys(given.get('locked_joints'), tuple(joint_types), 'locked_joints')

        pin_model = urdf_io.lock_joints(urdf_io.build_pinocchio(text), locked)
        for jid in range(1, pin_model.njoints):
            if urdf_io.joint_kind(pin_model, jid) is None:
                jname = pin_model.names[jid]
                raise invalid(
                    f'joint {jname!r} is of type {joint_types.get(jname, "?")!r} '
                    f'({pin_model.joints[jid].shortname()}); only revolute and continuous '
                    f'joints are supported, or lock it with settings locked_joints: '
                    f'{{{jname}: value}}', joint=jname, type=joint_types.get(jname))
        full = _merge(default_settings(pin_model), given)
        full['locked_joints'] = locked
        return cls._assemble(text, root_frame, robot_name, pin_model, full)

    @classmethod
    def _assemble(cls, text, root_frame, robot_name, pin_model, full):
        nj = pin_model.njoints - 1
        if nj == 0:
            raise invalid('the URDF has no revolute or continuous joint')
        joint_names = tuple(pin_model.names[jid] for jid in range(1, nj + 1))
        index = {name: j for j, name in enumerate(joint_names)}
        inertias = [pin_model.inertias[jid] for jid in range(1, nj + 1)]
        levers = np.array([inertia.lever for inertia in inertias])
        link_names = tuple(urdf_io.child_link(pin_model, jid) for jid in range(1, nj + 1))
        mass = np.array([inertia.mass for inertia in inertias])
        rot_inertia = np.array([inertia.inertia for inertia in inertias])
        for b, link in enumerate(link_names):
            if not mass[b] > 0 or np.linalg.eigvalsh(rot_inertia[b]).min() <= 0:
                raise invalid(f'link {link!r} (with its fixed children) has mass {mass[b]} and '
                              'a singular inertia; every moving body needs mass and inertia',
                              link=link)

        parent = np.array([pin_model.parents[jid] - 1 for jid in range(1, nj + 1)], dtype=int)
        p1 = np.empty((nj, 3))
        q0 = np.empty((nj, 4))
        axis = np.empty((nj, 3))
        continuous = np.zeros(nj, dtype=bool)
        lower = np.full(nj, -np.inf)
        upper = np.full(nj, np.inf)
        q_neutral = pinocchio.neutral(pin_model)
        for j in range(nj):
            jid = j + 1
            placement = pin_model.jointPlacements[jid]
            p1[j] = placement.translation - (levers[parent[j]] if parent[j] >= 0 else 0.0)
            q0[j] = quaternion.from_rotmat(placement.rotation)
            joint = pin_model.joints[jid]
            jdata = joint.createData()
            joint.calc(jdata, q_neutral)
            motion = np.asarray(jdata.S).reshape(6)
            axis[j] = motion[3:] / np.linalg.norm(motion[3:])
            continuous[j] = urdf_io.joint_kind(pin_model, jid) == 'continuous'
            if not continuous[j]:
                lower[j] = pin_model.lowerPositionLimit[joint.idx_q]
                upper[j] = pin_model.upperPositionLimit[joint.idx_q]
        perp = urdf_io.perpendiculars(axis)
        velocity = np.array([pin_model.velocityLimit[pin_model.joints[jid].idx_v]
                             for jid in range(1, nj + 1)], dtype=float)
        velocity[~(velocity > 0.0)] = np.inf
        if full['terminal'] not in TERMINAL_MODES:
            raise invalid(f'settings terminal must be one of {", ".join(TERMINAL_MODES)}, got '
                          f'{full["terminal"]!r}', field='terminal', value=full['terminal'])

        actuated_names = tuple(full['actuated_joints'])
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

        start = np.zeros(nj)
        for name, value in (full['start'] or {}).items():
            if name not in index:
                raise invalid(f'start names unknown joint {name!r}', joint=name)
            start[index[name]] = float(value)
            if not lower[index[name]] <= start[index[name]] <= upper[index[name]]:
                raise invalid(f'start angle {value} of joint {name!r} is outside its limits '
                              f'[{lower[index[name]]}, {upper[index[name]]}]', joint=name)

        ee_link = full['ee_link']
        if not pin_model.existFrame(ee_link, pinocchio.FrameType.BODY):
            raise invalid(f'ee_link {ee_link!r} is not a link of the URDF', field='ee_link',
                          value=ee_link)
        frame = pin_model.frames[pin_model.getFrameId(ee_link, pinocchio.FrameType.BODY)]
        if frame.parentJoint == 0:
            raise invalid(f'ee_link {ee_link!r} does not move (it is fixed to the root)',
                          field='ee_link', value=ee_link)
        ee_body = frame.parentJoint - 1
        ee_offset = frame.placement.act(_vector(full, 'ee_offset', 3)) - levers[ee_body]

        gravity = _vector(full, 'gravity', 3)
        pin_model.gravity = pinocchio.Motion(gravity, np.zeros(3))
        for key in ('duration', 'goal_tolerance', 'max_joint_step'):
            full[key] = _positive(full, key)
        if full['duration'] > MAX_DURATION:
            raise invalid(f'settings duration must be > 0 and <= {MAX_DURATION:g} s, got '
                          f'{full["duration"]!r}', field='duration', value=full['duration'])
        knots = full['knots']
        if (isinstance(knots, bool) or not isinstance(knots, int)
                or not MIN_KNOTS <= knots <= MAX_KNOTS):
            raise invalid(f'settings knots must be an integer >= {MIN_KNOTS} and <= {MAX_KNOTS}, '
                          f'got {knots!r}', field='knots', value=knots)
        if full.get('goal') is not None:
            full['goal'] = _vector(full, 'goal', 3).tolist()
        if full.get('goal_angles_deg') is not None:
            full['goal_angles_deg'] = _vector(full, 'goal_angles_deg', nj).tolist()
        for key, weight in full['cost'].items():
            if isinstance(weight, bool) or not isinstance(weight, (int, float)) \
                    or not weight >= 0 or not math.isfinite(weight):
                raise invalid(f'cost weight {key!r} must be a number >= 0, got {weight!r}',
                              field=f'cost.{key}', value=weight)
        if not isinstance(full['solver'], str):
            raise invalid(f'settings solver must be a name, got {full["solver"]!r}')
        name = full.get('name') or robot_name

        return cls(
            name=str(name), urdf=text, root_frame=root_frame, settings=_freeze(full),
            nb=nj, nj=nj, nu=len(actuated), link_names=link_names,
            mass=_read_only(mass), inertia=_read_only(rot_inertia),
            joint_names=joint_names,
            joint_parent=_read_only(parent, int), joint_child=_read_only(np.arange(nj), int),
            joint_p1=_read_only(p1), joint_p2=_read_only(0.0 - levers), joint_q0=_read_only(q0),
            joint_axis=_read_only(axis), joint_perp=_read_only(perp),
            joint_continuous=_read_only(continuous, bool),
            actuated=_read_only(actuated, int), actuated_names=actuated_names,
            effort_limit=_read_only(effort), lower=_read_only(lower), upper=_read_only(upper),
            velocity_limit=_read_only(velocity),
            ee_body=int(ee_body), ee_offset=_read_only(ee_offset), gravity=_read_only(gravity),
            start_positions=_read_only(start), pin_model=pin_model)


def _rebuild(urdf, settings):
    return MechanismModel.from_urdf(urdf, settings)


# --------------------------------------------------------------------------- robots on disk


def config_dir():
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


def available_robots():
    """Names of the robots shipped in ``config/robots/*.yaml``; sorted tuple."""
    return tuple(sorted(path.stem for path in (config_dir() / 'robots').glob('*.yaml')))


def load_robot(name_or_path, overrides=None):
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
    try:
        settings = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise invalid(f'cannot parse {str(path)!r}: {exc}', path=str(path))
    if not isinstance(settings, dict):
        raise invalid(f'{str(path)!r} must hold a mapping of settings', path=str(path))
    settings = _merge(settings, overrides)
    if 'urdf' not in settings:
        raise invalid(f'{str(path)!r} does not name its urdf', path=str(path))
    urdf_path = (path.parent / settings['urdf']).resolve()
    settings['urdf'] = str(urdf_path)
    return MechanismModel.from_urdf(urdf_path, settings)


def default_goal(model):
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
