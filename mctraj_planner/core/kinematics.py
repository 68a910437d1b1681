# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Kinematics of the maximal-coordinate model: joint angles <-> link poses.

Forward kinematics (joint angles to the body poses the NLP works with), the
joint angles and rates of a pose trajectory, the end-effector path, the URDF
link frames of the body poses, pinocchio's forward kinematics as the
reference, and the derivatives of the body poses in the joint angles (the
chain rule of the minimal-coordinate problem, :mod:`.minimal`). Batched over
leading axes (knots); poses are ``(..., nb, 7)``, quaternions scalar first.
"""

from typing import Optional, Tuple, TYPE_CHECKING

from mctraj_planner.core import pose as pose_ops
from mctraj_planner.core import quaternion
from mctraj_planner.core.urdf import to_pinocchio_q
from mctraj_planner.errors import invalid
import numpy as np
from numpy.typing import ArrayLike
import pinocchio

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel


def forward_kinematics(model: 'MechanismModel', theta: ArrayLike) -> np.ndarray:
    """
    All body poses from joint angles (issue 3 item 6).

    ``q_child = q_parent (x) q0 (x) axis_angle(axis, theta)`` and
    ``r_child = r_parent + A(q_parent) p1 - A(q_child) p2``, joint by joint in
    topological order (docs/method.md §5).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    theta : array_like, shape (..., nj)
        Joint angles.

    Returns
    -------
    ndarray, shape (..., nb, 7)

    """
    theta = np.asarray(theta, dtype=float)
    batch = theta.shape[:-1]
    r = np.zeros(batch + (model.nb, 3))
    q = np.zeros(batch + (model.nb, 4))
    for j in range(model.nj):
        parent, child = model.joint_parent[j], model.joint_child[j]
        if parent < 0:
            q_parent = np.broadcast_to(quaternion.IDENTITY, batch + (4,))
            r_parent = np.zeros(batch + (3,))
        else:
            q_parent, r_parent = q[..., parent, :], r[..., parent, :]
        q_child = quaternion.mul(
            q_parent, quaternion.mul(model.joint_q0[j],
                                     quaternion.axis_angle(model.joint_axis[j], theta[..., j])))
        q[..., child, :] = q_child
        r[..., child, :] = (r_parent + quaternion.rotate(q_parent, model.joint_p1[j])
                            - quaternion.rotate(q_child, model.joint_p2[j]))
    return np.concatenate([r, q], axis=-1)


def relative_quaternions(model: 'MechanismModel', poses: ArrayLike) -> np.ndarray:
    """
    Return ``q_rel = q0* (x) q_parent* (x) q_child`` of every joint; (..., nj, 4).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    poses : array_like, shape (..., nb, 7)
        Body poses.

    """
    poses = np.asarray(poses, dtype=float)
    q = poses[..., 3:]
    root = np.broadcast_to(quaternion.IDENTITY, q.shape[:-2] + (1, 4))
    q_all = np.concatenate([root, q], axis=-2)
    q_parent = q_all[..., model.joint_parent + 1, :]
    q_child = q[..., model.joint_child, :]
    return quaternion.mul(quaternion.conj(model.joint_q0),
                          quaternion.mul(quaternion.conj(q_parent), q_child))


def joint_angles(model: 'MechanismModel', poses: ArrayLike,
                 reference: Optional[ArrayLike] = None) -> np.ndarray:
    """
    Joint angles from link poses (issue 3 item 6).

    ``theta = 2 atan2(a . vec(q_rel), s(q_rel))`` (see
    :func:`relative_quaternions`), wrapped into [-pi, pi), then unwrapped along
    axis 0 when poses is a trajectory.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    poses : array_like, shape (N, nb, 7) or (nb, 7)
        Body poses along a trajectory, or at one knot.
    reference : array_like, shape (nj,), optional
        Shift each joint's first angle by a multiple of 2 pi to lie nearest to
        it (e.g. ``model.start_positions``); None keeps [-pi, pi).

    Returns
    -------
    ndarray, shape (N, nj) or (nj,)

    """
    q_rel = relative_quaternions(model, poses)
    theta = 2.0 * np.arctan2(np.sum(model.joint_axis * q_rel[..., 1:], axis=-1), q_rel[..., 0])
    theta = np.mod(theta + np.pi, 2.0 * np.pi) - np.pi
    if theta.ndim > 1:
        theta = np.unwrap(theta, axis=0)
    if reference is not None:
        first = theta[0] if theta.ndim > 1 else theta
        turns = np.round((np.asarray(reference, dtype=float) - first) / (2.0 * np.pi))
        theta = theta + 2.0 * np.pi * turns
    return theta


def joint_velocities(model: 'MechanismModel', angles: ArrayLike, h: float) -> np.ndarray:
    """
    Joint rates from unwrapped joint angles at knots spaced h apart.

    Central differences at the interior knots, one-sided (first-order)
    differences at the first and last knot (``numpy.gradient``).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    angles : array_like, shape (N, nj)
        From :func:`joint_angles` (unwrapped), N >= 2.
    h : float
        Time step.

    Returns
    -------
    ndarray, shape (N, nj)

    """
    angles = np.asarray(angles, dtype=float)
    if angles.ndim != 2 or angles.shape[1] != model.nj or angles.shape[0] < 2:
        raise invalid(f'angles must be shaped (N >= 2, {model.nj}), got {angles.shape}')
    return np.gradient(angles, h, axis=0)


def end_effector_position(model: 'MechanismModel', poses: ArrayLike) -> np.ndarray:
    """
    Return the end-effector point ``r + A(q) ee_offset`` of the ee body; (..., 3).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    poses : array_like, shape (..., nb, 7)
        Body poses.

    """
    poses = np.asarray(poses, dtype=float)
    return pose_ops.transform_point(poses[..., model.ee_body, :], model.ee_offset)


def pinocchio_link_poses(model: 'MechanismModel', theta: ArrayLike,
                         data: Optional[pinocchio.Data] = None) -> np.ndarray:
    """
    Body-frame poses from pinocchio's forward kinematics (the reference).

    The one place where pinocchio placements become ``[r; q]`` poses:
    ``r = oMi * lever`` (the centre of mass), ``q = from_rotmat(oMi.rotation)``.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    theta : array_like, shape (nj,)
        Joint angles.
    data : pinocchio.Data, optional
        Workspace; a new one if None.

    Returns
    -------
    ndarray, shape (nb, 7)

    """
    data = model.pin_model.createData() if data is None else data
    pinocchio.forwardKinematics(model.pin_model, data, to_pinocchio_q(model, theta))
    out = np.empty((model.nb, 7))
    for b in range(model.nb):
        placement = data.oMi[b + 1]
        out[b, :3] = placement.act(model.pin_model.inertias[b + 1].lever)
        out[b, 3:] = quaternion.from_rotmat(placement.rotation)
    return out


def link_frame_poses(model: 'MechanismModel', poses: ArrayLike) -> np.ndarray:
    """
    Return the URDF link-frame poses of body poses; (..., nb, 7), quaternion w first.

    The core's poses are of the body frames (the link frame moved to the
    centre of mass, not rotated); the link frame's origin is the body's joint
    point ``joint_p2``.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    poses : array_like, shape (..., nb, 7)
        Body-frame poses.

    Returns
    -------
    ndarray, shape (..., nb, 7)

    """
    poses = np.array(poses, dtype=float)
    if not poses.size:
        return poses
    offsets = np.asarray(model.joint_p2)[np.argsort(model.joint_child)]
    poses[..., :3] = pose_ops.transform_point(poses, offsets)
    return poses


# --------------------------------------------------------------------------- d x / d theta


def ancestors(model: 'MechanismModel') -> np.ndarray:
    """
    Return ``anc[j, b]``: joint j moves body b (j is on b's path to the root).

    Parameters
    ----------
    model : MechanismModel
        The robot.

    Returns
    -------
    ndarray of bool, shape (nj, nb)

    """
    anc = np.zeros((model.nj, model.nb), dtype=bool)
    joint_of = {int(c): j for j, c in enumerate(model.joint_child)}
    for b in range(model.nb):
        body = b
        while body >= 0:
            j = joint_of[body]
            anc[j, b] = True
            body = int(model.joint_parent[j])
    return anc


def pose_jacobians(model: 'MechanismModel', theta: ArrayLike, anc: Optional[np.ndarray] = None
                   ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """
    Link poses and their derivatives with respect to the joint angles.

    For a joint j moving body b, with ``w_j = A(q_child(j)) a_j`` the joint
    axis and ``p_j`` the joint point in the planning frame,
    ``d r_b / d theta_j = w_j x (r_b - p_j)`` and
    ``d q_b / d theta_j = 1/2 [0; w_j] (x) q_b``; zero for other joints.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    theta : array_like, shape (K, nj)
        Joint angles at K knots.
    anc : ndarray of bool, shape (nj, nb), optional
        :func:`ancestors` of the model (computed if None).

    Returns
    -------
    x : ndarray, shape (K, nb, 7)
        Body poses (:func:`forward_kinematics`).
    dr_dtheta : ndarray, shape (K, nb, 3, nj)
    dq_dtheta : ndarray, shape (K, nb, 4, nj)
    axis_w : ndarray, shape (K, nj, 3)
        Joint axes in the planning frame.
    point_w : ndarray, shape (K, nj, 3)
        Joint points in the planning frame.

    """
    anc = ancestors(model) if anc is None else anc
    x = forward_kinematics(model, theta)
    r, q = x[..., :3], x[..., 3:]
    q_child = q[:, model.joint_child]
    axis_w = quaternion.rotate(q_child, model.joint_axis)
    point_w = r[:, model.joint_child] + quaternion.rotate(q_child, model.joint_p2)
    lever = r[:, None, :, :] - point_w[:, :, None, :]
    dr = quaternion.cross(axis_w[:, :, None, :], lever) * anc[None, :, :, None]
    dq = 0.5 * quaternion.mul(quaternion.pure(axis_w)[:, :, None, :], q[:, None, :, :])
    dq = dq * anc[None, :, :, None]
    return x, np.moveaxis(dr, 1, -1), np.moveaxis(dq, 1, -1), axis_w, point_w


def point_jacobian(model: 'MechanismModel', point: np.ndarray, body: int, axis_w: np.ndarray,
                   point_w: np.ndarray, anc: np.ndarray) -> np.ndarray:
    """
    Return ``d p / d theta`` of a point fixed to ``body``; shape (K, 3, nj).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    point : ndarray, shape (K, 3)
        The point in the planning frame.
    body : int
        The body carrying it.
    axis_w, point_w : ndarray, shape (K, nj, 3)
        From :func:`pose_jacobians`.
    anc : ndarray of bool, shape (nj, nb)
        From :func:`ancestors`.

    """
    d = quaternion.cross(axis_w, point[:, None, :] - point_w) * anc[None, :, body, None]
    return np.swapaxes(d, -1, -2)


def reach_bound(model: 'MechanismModel') -> Tuple[float, np.ndarray]:
    """Upper bound on the distance from the first joint to the end effector along the tree."""
    child_joint = {int(c): j for j, c in enumerate(model.joint_child)}
    body = model.ee_body
    point = np.asarray(model.ee_offset)
    total = 0.0
    while True:
        j = child_joint[body]
        total += float(np.linalg.norm(point - model.joint_p2[j]))
        parent = int(model.joint_parent[j])
        if parent < 0:
            return total, np.asarray(model.joint_p1[j])
        point = model.joint_p1[j]
        body = parent


def gravity_torque_bound(model: 'MechanismModel') -> np.ndarray:
    """
    Upper bound on each joint's static gravity torque over every configuration, N m; (nj,).

    ``|g| sum_b m_b d_jb`` over the bodies ``b`` that joint ``j`` moves, with
    ``d_jb`` the length of the chain of link segments from joint ``j``'s point
    to body ``b``'s centre of mass: a bound on the lever arm whatever the
    angles (the chain stretched out, perpendicular to gravity).

    Parameters
    ----------
    model : MechanismModel
        The robot (``mass``, ``joint_p1``, ``joint_p2``, ``joint_parent``,
        ``gravity``).

    Returns
    -------
    ndarray, shape (nj,)

    """
    anc = ancestors(model)  # (nj, nb): joint j moves body b
    joint_of = np.empty(model.nb, dtype=int)
    joint_of[np.asarray(model.joint_child, dtype=int)] = np.arange(model.nj)
    # From joint j's point to body b's centre of mass (b = child of j): |p2_j|; from the point
    # of body c's parent joint to its child joint k: |p1_k - p2_(joint of c)|.
    to_com = np.linalg.norm(model.joint_p2, axis=-1)
    parent = np.asarray(model.joint_parent, dtype=int)
    segment = np.where(parent >= 0, np.linalg.norm(
        model.joint_p1 - model.joint_p2[joint_of[np.maximum(parent, 0)]], axis=-1), 0.0)
    # d_jb = |p2_(joint of b)| + sum of the segments of the joints k strictly between j and b:
    # joints that move b and are moved below j (anc[j, child k] and k != j).
    below = anc[:, np.asarray(model.joint_child, dtype=int)] & ~np.eye(model.nj, dtype=bool)
    lever = to_com[joint_of][None, :] + np.einsum('jk,kb,k->jb', below, anc, segment)
    return float(np.linalg.norm(model.gravity)) * np.sum(
        np.where(anc, lever, 0.0) * model.mass[None, :], axis=-1)
