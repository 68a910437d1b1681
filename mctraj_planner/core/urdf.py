# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
URDF to pinocchio: parsing, checks of the tree, locked joints, configurations.

The first half of building a :class:`~mctraj_planner.core.mechanism.MechanismModel`
(which assembles the model's arrays from what these functions return): the
URDF text from a path or XML, its tree (one root link, one parent per link),
the pinocchio model with locked joints frozen, the revolute/continuous
classification of pinocchio's joint models, the bodies and joint frames read
from it (:func:`bodies`, :func:`joint_frames`), and the map between joint
angles and pinocchio configurations (continuous joints as cos, sin).
"""

import math
import pathlib
import re
from typing import Dict, Mapping, Optional, Tuple, TYPE_CHECKING, Union
import xml.etree.ElementTree as ElementTree

from mctraj_planner.core import quaternion
from mctraj_planner.errors import invalid
import numpy as np
from numpy.typing import ArrayLike
import pinocchio

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel

# pinocchio joint models accepted as revolute (bounded) or continuous (nq = 2: cos, sin).
_REVOLUTE_MODELS = frozenset(
    ['JointModelRX', 'JointModelRY', 'JointModelRZ', 'JointModelRevoluteUnaligned'])
_CONTINUOUS_MODELS = frozenset(
    ['JointModelRUBX', 'JointModelRUBY', 'JointModelRUBZ',
     'JointModelRevoluteUnboundedUnaligned'])


def urdf_text(urdf: Union[str, pathlib.Path]) -> str:
    """Return the XML text of ``urdf`` (a path or the XML itself)."""
    if isinstance(urdf, pathlib.Path) or not str(urdf).lstrip().startswith('<'):
        path = pathlib.Path(urdf)
        try:
            return path.read_text()
        except OSError as exc:
            raise invalid(f'cannot read URDF file {str(path)!r}: {exc}', path=str(path))
    return str(urdf)


def urdf_tree(text: str) -> Tuple[str, str, Dict[str, str]]:
    """Robot name, root link and ``{joint: type}`` from the URDF XML."""
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as exc:
        raise invalid(f'the URDF is not valid XML: {exc}')
    if root.tag != 'robot':
        raise invalid(f'the URDF root element is <{root.tag}>, expected <robot>')
    links = [link.get('name') for link in root.findall('link')]
    joint_types = {}
    children = set()
    for joint in root.findall('joint'):
        joint_types[joint.get('name')] = joint.get('type')
        child = joint.find('child')
        if child is not None:
            if child.get('link') in children:
                raise invalid(f'link {child.get("link")!r} has two parent joints '
                              '(the URDF is not a tree)', link=child.get('link'))
            children.add(child.get('link'))
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise invalid(f'the URDF must have exactly one root link, found {roots}', roots=roots)
    return root.get('name', ''), roots[0], joint_types


def build_pinocchio(text: str) -> pinocchio.Model:
    try:
        return pinocchio.buildModelFromXML(text)
    except (ValueError, RuntimeError) as exc:
        raise invalid(f'pinocchio cannot parse the URDF: {exc}')


def joint_kind(pin_model: pinocchio.Model, jid: int) -> Optional[str]:
    """``'revolute'``, ``'continuous'`` or None (any other joint model)."""
    short = pin_model.joints[jid].shortname()
    if short in _REVOLUTE_MODELS:
        return 'revolute'
    if short in _CONTINUOUS_MODELS:
        return 'continuous'
    return None


def child_link(pin_model: pinocchio.Model, jid: int) -> str:
    """Name of the URDF link attached to pinocchio joint ``jid`` (its BODY frame)."""
    joint_frame = pin_model.getFrameId(pin_model.names[jid], pinocchio.FrameType.JOINT)
    for frame in pin_model.frames:
        if (frame.type == pinocchio.FrameType.BODY and frame.parentJoint == jid
                and frame.parentFrame == joint_frame):
            return frame.name
    raise invalid(f'joint {pin_model.names[jid]!r} has no child link in pinocchio')


def unclash_locked(text: str, locked: Mapping) -> Tuple[str, dict]:
    """
    Rename locked joints that share a link's name, in the XML and in ``locked``.

    pinocchio's ``buildReducedModel`` refuses to lock a joint whose name is
    also a link's (SO-100's ``gripper``: "Several frames match"). A locked
    joint leaves the model, so its name does not matter after the reduction:
    it is renamed ``<name>__locked`` before pinocchio reads the URDF.

    Parameters
    ----------
    text : str
        URDF XML.
    locked : mapping
        joint -> lock value.

    Returns
    -------
    text : str
        The XML (unchanged unless a locked joint was renamed).
    locked : dict
        The lock values under the names of the returned XML.

    """
    root = ElementTree.fromstring(text)
    links = {link.get('name') for link in root.findall('link')}
    clash = [name for name in locked if name in links]
    if not clash:
        return text, dict(locked)
    for joint in root.iter('joint'):
        if joint.get('name') in clash:
            joint.set('name', joint.get('name') + '__locked')
    for mimic in root.iter('mimic'):
        if mimic.get('joint') in clash:
            mimic.set('joint', mimic.get('joint') + '__locked')
    renamed = {(name + '__locked' if name in clash else name): v for name, v in locked.items()}
    return ElementTree.tostring(root, encoding='unicode'), renamed


def lock_joints(pin_model: pinocchio.Model, locked: Mapping) -> pinocchio.Model:
    """Reduce the model by freezing ``locked`` ({joint: value}) joints."""
    if not locked:
        return pin_model
    q_ref = pinocchio.neutral(pin_model)
    ids = []
    for name, value in locked.items():
        jid = pin_model.getJointId(name) if pin_model.existJointName(name) else 0
        if jid <= 0 or jid >= pin_model.njoints:
            raise invalid(f'locked joint {name!r} is not a joint of the URDF', joint=name)
        joint = pin_model.joints[jid]
        values = np.atleast_1d(np.asarray(value, dtype=float))
        if values.size == 1 and joint.nq == 2 and joint_kind(pin_model, jid) == 'continuous':
            values = np.array([math.cos(values[0]), math.sin(values[0])])
        if values.size != joint.nq or not np.all(np.isfinite(values)):
            raise invalid(f'locked joint {name!r} needs {joint.nq} finite value(s), '
                          f'got {value!r}', joint=name, value=value)
        q_ref[joint.idx_q:joint.idx_q + joint.nq] = values
        ids.append(jid)
    return pinocchio.buildReducedModel(pin_model, ids, q_ref)


# A joint whose name says it belongs to a gripper never carries the end effector.
GRIPPER_NAME = re.compile(r'finger|gripper|jaw|claw', re.IGNORECASE)


def _moving(pin_model, jid):
    """Whether joint ``jid`` may carry the default end effector (revolute, not a gripper's)."""
    return joint_kind(pin_model, jid) is not None and not GRIPPER_NAME.search(pin_model.names[jid])


def default_ee_link(pin_model: pinocchio.Model) -> str:
    """
    Return the default end-effector link: the deepest revolute joint's child, off grippers.

    Depth counts the revolute and continuous joints from the root that are
    not named like a gripper's (:data:`GRIPPER_NAME`); ties
    go to the first joint in pinocchio's order. On a serial chain this is the
    child link of the last joint; on a Panda the flange link ``panda_link7``,
    not a prismatic finger; on an arm with a revolute gripper joint the link
    the gripper is mounted on.

    Parameters
    ----------
    pin_model : pinocchio.Model
        The URDF's model (locked joints already removed or not).

    Returns
    -------
    str
        A link name, or ``''`` for a model without joints.

    """
    depth = [0] * pin_model.njoints
    best, best_depth = 0, 0
    for jid in range(1, pin_model.njoints):
        depth[jid] = depth[pin_model.parents[jid]] + int(_moving(pin_model, jid))
        if depth[jid] > best_depth and _moving(pin_model, jid):
            best, best_depth = jid, depth[jid]
    if best == 0:
        return child_link(pin_model, pin_model.njoints - 1) if pin_model.njoints > 1 else ''
    return child_link(pin_model, best)


def off_chain_joints(pin_model: pinocchio.Model, ee_link: str,
                     start: Optional[Mapping] = None) -> Dict[str, object]:
    """
    Return the joints off the chain from the root to ``ee_link``, with their lock values.

    Those joints (a gripper's fingers, any other branch of the tree) do not
    move the end effector, so the planner locks them at their start value
    (issue 9): ``start[name]`` if given, else 0 clipped into the joint's
    position limits; a joint of several coordinates (planar, floating, ...)
    at pinocchio's neutral configuration. A joint on the chain is never
    locked here, so a prismatic one there still gets the clear error.

    Parameters
    ----------
    pin_model : pinocchio.Model
        The URDF's model (explicitly locked joints already removed).
    ee_link : str
        The end-effector link; an unknown link or one fixed to the root locks
        nothing (the model build reports them).
    start : mapping, optional
        The settings' start angles, joint -> value.

    Returns
    -------
    dict
        joint name -> lock value (a float, or a list for multi-coordinate joints).

    """
    if not pin_model.existFrame(ee_link, pinocchio.FrameType.BODY):
        return {}
    jid = pin_model.frames[pin_model.getFrameId(ee_link, pinocchio.FrameType.BODY)].parentJoint
    if jid == 0:
        return {}  # an end effector on the root does not move: the model build says so
    chain = set()
    while jid > 0:
        chain.add(jid)
        jid = pin_model.parents[jid]
    start = start or {}
    neutral = pinocchio.neutral(pin_model)
    out = {}
    for jid in range(1, pin_model.njoints):
        if jid in chain:
            continue
        name, joint = pin_model.names[jid], pin_model.joints[jid]
        value = start.get(name)
        if joint.nq == 1 or (joint.nq == 2 and joint_kind(pin_model, jid) == 'continuous'):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                value = 0.0
            if joint.nq == 1:
                value = float(np.clip(value, pin_model.lowerPositionLimit[joint.idx_q],
                                      pin_model.upperPositionLimit[joint.idx_q]))
            out[name] = float(value)
        else:
            out[name] = neutral[joint.idx_q:joint.idx_q + joint.nq].tolist()
    return out


def default_start(pin_model: pinocchio.Model) -> Dict[str, float]:
    """
    Return the default start: 0, or mid-range for a joint whose limits exclude 0.

    Parameters
    ----------
    pin_model : pinocchio.Model
        The model.

    Returns
    -------
    dict
        joint name -> angle, rad.

    """
    out = {}
    for jid in range(1, pin_model.njoints):
        joint = pin_model.joints[jid]
        value = 0.0
        if joint.nq == 1:
            lo = pin_model.lowerPositionLimit[joint.idx_q]
            hi = pin_model.upperPositionLimit[joint.idx_q]
            if np.isfinite(lo) and np.isfinite(hi) and lo < hi and not lo <= 0.0 <= hi:
                value = float(0.5 * (lo + hi))
        out[pin_model.names[jid]] = value
    return out


def to_pinocchio_q(model: Union['MechanismModel', pinocchio.Model],
                   theta: ArrayLike) -> np.ndarray:
    """
    Joint angles to a pinocchio configuration (continuous joints as cos, sin).

    Parameters
    ----------
    model : MechanismModel or pinocchio.Model
        A pinocchio model whose joints are all revolute or continuous.
    theta : array_like, shape (..., nj)
        Joint angles.

    Returns
    -------
    ndarray, shape (..., nq)

    """
    pin_model = getattr(model, 'pin_model', model)
    theta = np.asarray(theta, dtype=float)
    out = np.zeros(theta.shape[:-1] + (pin_model.nq,))
    for jid in range(1, pin_model.njoints):
        joint = pin_model.joints[jid]
        if joint.nq == 1:
            out[..., joint.idx_q] = theta[..., joint.idx_v]
        else:
            out[..., joint.idx_q] = np.cos(theta[..., joint.idx_v])
            out[..., joint.idx_q + 1] = np.sin(theta[..., joint.idx_v])
    return out


def from_pinocchio_q(model: Union['MechanismModel', pinocchio.Model],
                     q: ArrayLike) -> np.ndarray:
    """
    Inverse of :func:`to_pinocchio_q`; continuous angles in (-pi, pi].

    Parameters
    ----------
    model : MechanismModel or pinocchio.Model
        The robot.
    q : array_like, shape (..., nq)
        Pinocchio configurations.

    Returns
    -------
    ndarray, shape (..., nj)

    """
    pin_model = getattr(model, 'pin_model', model)
    q = np.asarray(q, dtype=float)
    out = np.zeros(q.shape[:-1] + (pin_model.nv,))
    for jid in range(1, pin_model.njoints):
        joint = pin_model.joints[jid]
        if joint.nq == 1:
            out[..., joint.idx_v] = q[..., joint.idx_q]
        else:
            out[..., joint.idx_v] = np.arctan2(q[..., joint.idx_q + 1], q[..., joint.idx_q])
    return out


def bodies(pin_model: pinocchio.Model
           ) -> Tuple[Tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]:
    """
    Return the moving bodies of a pinocchio model, one per joint in its order.

    Parameters
    ----------
    pin_model : pinocchio.Model
        Revolute and continuous joints only (fixed children merged).

    Returns
    -------
    link_names : tuple of str
        Each body's link.
    mass : ndarray, shape (nb,)
    inertia : ndarray, shape (nb, 3, 3)
        About the centre of mass, in the link frame.
    levers : ndarray, shape (nb, 3)
        The centre of mass in the link frame.

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` naming a link without mass or with a singular inertia.

    """
    nj = pin_model.njoints - 1
    inertias = [pin_model.inertias[jid] for jid in range(1, nj + 1)]
    levers = np.array([inertia.lever for inertia in inertias])
    link_names = tuple(child_link(pin_model, jid) for jid in range(1, nj + 1))
    mass = np.array([inertia.mass for inertia in inertias])
    rot_inertia = np.array([inertia.inertia for inertia in inertias])
    for b, link in enumerate(link_names):
        if not mass[b] > 0 or np.linalg.eigvalsh(rot_inertia[b]).min() <= 0:
            raise invalid(f'link {link!r} (with its fixed children) has mass {mass[b]} and '
                          'a singular inertia; every moving body needs mass and inertia',
                          link=link)
    return link_names, mass, rot_inertia, levers


def joint_frames(pin_model: pinocchio.Model, levers: np.ndarray) -> Dict[str, np.ndarray]:
    """
    Return every joint's frame, axis and limits in the model's body frames.

    The conventions are :class:`~mctraj_planner.core.mechanism.MechanismModel`'s
    (docs/method.md §5): body frames at the centre of mass, not rotated.

    Parameters
    ----------
    pin_model : pinocchio.Model
        Revolute and continuous joints only.
    levers : ndarray, shape (nj, 3)
        Each body's centre of mass in its link frame (:func:`bodies`).

    Returns
    -------
    dict
        ``parent`` (nj,) int (-1: the root), ``p1`` (nj, 3), ``q0`` (nj, 4),
        ``axis`` (nj, 3) unit, ``perp`` (nj, 2, 3) (:func:`perpendiculars`),
        ``continuous`` (nj,) bool, ``lower``, ``upper`` (nj,) rad (infinite for
        a continuous joint) and ``velocity`` (nj,) rad/s (inf where the URDF
        gives none).

    """
    nj = pin_model.njoints - 1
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
        continuous[j] = joint_kind(pin_model, jid) == 'continuous'
        if not continuous[j]:
            lower[j] = pin_model.lowerPositionLimit[joint.idx_q]
            upper[j] = pin_model.upperPositionLimit[joint.idx_q]
    velocity = np.array([pin_model.velocityLimit[pin_model.joints[jid].idx_v]
                         for jid in range(1, nj + 1)], dtype=float)
    velocity[~(velocity > 0.0)] = np.inf
    return {'parent': parent, 'p1': p1, 'q0': q0, 'axis': axis, 'perp': perpendiculars(axis),
            'continuous': continuous, 'lower': lower, 'upper': upper, 'velocity': velocity}


def perpendiculars(axis: np.ndarray) -> np.ndarray:
    """
    Two unit vectors orthonormal to each axis; (nj, 2, 3), right-handed with it.

    For a coordinate axis ``e_k`` they are ``(e_{k+1}, e_{k+2})`` (cyclic).
    """
    k = np.argmax(np.abs(axis), axis=-1)
    seed = np.eye(3)[(k + 1) % 3]
    perp1 = seed - np.sum(seed * axis, axis=-1, keepdims=True) * axis
    perp1 /= np.linalg.norm(perp1, axis=-1, keepdims=True)
    perp2 = np.cross(axis, perp1)
    return np.stack([perp1, perp2], axis=-2)
