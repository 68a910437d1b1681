# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Minimal-coordinate reference with pinocchio: ODE simulation, energy, IK.

The maximal-coordinate code is checked against these (issue 3 item 5) and the
solver uses :func:`inverse_kinematics` for its initial guess and reach check.
Dynamics are pinocchio's articulated-body algorithm (ABA) in joint
coordinates, integrated with classic fourth-order Runge-Kutta; joint angles
convert to pinocchio configurations only through
:func:`urdf.to_pinocchio_q`.
"""

from typing import Optional, Tuple, TYPE_CHECKING

from mctraj_planner.core import quaternion
from mctraj_planner.core import urdf
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np
from numpy.typing import ArrayLike
import pinocchio

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel

STEP_COUNT_TOLERANCE = 1e-9
IK_TOLERANCE = 1e-10
IK_MAX_ITERATIONS = 200
IK_DAMPING = 1e-6
IK_MAX_STEP = 0.5


def _set_gravity(model):
    model.pin_model.gravity = pinocchio.Motion(np.asarray(model.gravity), np.zeros(3))


def _torque_function(model, torques):
    """``t -> tau`` (nj,) from constant (nu,) torques or a callable ``t -> (nu,)``."""
    def full(u):
        u = np.asarray(u, dtype=float)
        if u.shape != (model.nu,):
            raise MctrajError(ErrorCode.INVALID_REQUEST,
                              f'torques must be shaped ({model.nu},), got {u.shape}')
        tau = np.zeros(model.nj)
        tau[model.actuated] = u
        return tau

    if callable(torques):
        return lambda t: full(torques(t))
    constant = full(torques)
    return lambda t: constant


def simulate_minimal(model: 'MechanismModel', theta0: ArrayLike, dtheta0: ArrayLike,
                     torques: ArrayLike, duration: float,
                     h: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Integrate the joint-space dynamics (pinocchio ABA) with classic RK4.

    Parameters
    ----------
    model : MechanismModel
        The robot.
        Its ``gravity`` is used (set on ``model.pin_model``).
    theta0, dtheta0 : array_like, shape (nj,)
        Initial joint angles and rates.
    torques : array_like, shape (nu,), or callable
        Constant actuated-joint torques, or ``t -> ndarray (nu,)`` (evaluated at
        the RK4 stage times); unactuated joints get zero torque.
    duration : float
        Must be an integer multiple of h.
    h : float
        Step size.

    Returns
    -------
    times : ndarray, shape (M,)
        ``k h`` for k = 0..M-1, ``M = duration / h + 1``.
    theta, dtheta : ndarray, shape (M, nj)

    """
    steps = int(round(duration / h))
    if steps < 1 or abs(steps * h - duration) > STEP_COUNT_TOLERANCE * max(1.0, duration):
        raise MctrajError(ErrorCode.INVALID_REQUEST,
                          f'duration {duration} is not a positive multiple of h = {h}')
    _set_gravity(model)
    pin_model = model.pin_model
    data = pin_model.createData()
    tau_of = _torque_function(model, torques)

    def rate(t, theta, dtheta):
        q = urdf.to_pinocchio_q(model, theta)
        return dtheta, np.array(pinocchio.aba(pin_model, data, q, dtheta, tau_of(t)))

    times = np.arange(steps + 1) * h
    theta = np.empty((steps + 1, model.nj))
    dtheta = np.empty((steps + 1, model.nj))
    theta[0] = np.asarray(theta0, dtype=float)
    dtheta[0] = np.asarray(dtheta0, dtype=float)
    for k in range(steps):
        t, x, v = times[k], theta[k], dtheta[k]
        k1x, k1v = rate(t, x, v)
        k2x, k2v = rate(t + h / 2, x + h / 2 * k1x, v + h / 2 * k1v)
        k3x, k3v = rate(t + h / 2, x + h / 2 * k2x, v + h / 2 * k2v)
        k4x, k4v = rate(t + h, x + h * k3x, v + h * k3v)
        theta[k + 1] = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        dtheta[k + 1] = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return times, theta, dtheta


def energy_minimal(model: 'MechanismModel', theta: ArrayLike, dtheta: ArrayLike) -> np.ndarray:
    """
    Total mechanical energy (kinetic + potential) from pinocchio.

    The potential is ``-sum_b m_b g . c_b`` with the model's gravity vector
    (``sum m g z`` for gravity along -z, eq. 31 with docs/method.md §7).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    theta, dtheta : array_like, shape (..., nj)
        Joint angles and rates.

    Returns
    -------
    ndarray, shape (...)

    """
    _set_gravity(model)
    pin_model = model.pin_model
    data = pin_model.createData()
    theta = np.asarray(theta, dtype=float)
    dtheta = np.broadcast_to(np.asarray(dtheta, dtype=float), theta.shape)
    q = urdf.to_pinocchio_q(model, theta).reshape(-1, pin_model.nq)
    v = dtheta.reshape(-1, model.nj)
    out = np.array([pinocchio.computeKineticEnergy(pin_model, data, qk, vk)
                    + pinocchio.computePotentialEnergy(pin_model, data, qk)
                    for qk, vk in zip(q, v)])
    return out.reshape(theta.shape[:-1])


def static_torques(model: 'MechanismModel', theta: ArrayLike) -> np.ndarray:
    """
    Joint torques holding the robot at rest against gravity (RNEA, v = a = 0).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    theta : array_like, shape (nj,)
        Joint angles.

    Returns
    -------
    ndarray, shape (nj,)
        For every joint, actuated or not.

    """
    _set_gravity(model)
    data = model.pin_model.createData()
    q = urdf.to_pinocchio_q(model, theta)
    return np.array(pinocchio.computeGeneralizedGravity(model.pin_model, data, q))


def _ee_error_and_jacobian(model, data, theta, target, target_rotation):
    pin_model = model.pin_model
    q = urdf.to_pinocchio_q(model, theta)
    jid = model.ee_body + 1
    pinocchio.computeJointJacobians(pin_model, data, q)
    placement = data.oMi[jid]
    point = placement.act(pin_model.inertias[jid].lever + model.ee_offset)
    jac = pinocchio.getJointJacobian(pin_model, data, jid,
                                     pinocchio.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    lever = point - placement.translation
    jac_point = jac[:3] - quaternion.skew(lever) @ jac[3:]
    error = point - target
    if target_rotation is None:
        return error, jac_point
    rotation_error = pinocchio.log3(target_rotation.T @ placement.rotation)
    jac_rotation = placement.rotation.T @ jac[3:]
    return np.concatenate([error, rotation_error]), np.vstack([jac_point, jac_rotation])


def inverse_kinematics(model: 'MechanismModel', target: ArrayLike, q_init: ArrayLike,
                       orientation: Optional[ArrayLike] = None, tol: float = IK_TOLERANCE,
                       max_iter: int = IK_MAX_ITERATIONS, damping: float = IK_DAMPING,
                       max_step: float = IK_MAX_STEP) -> Tuple[np.ndarray, float]:
    """
    End-effector inverse kinematics by damped least squares.

    Iterates ``dtheta = -J^T (J J^T + damping I)^-1 e`` on pinocchio's joint
    Jacobian, with the step norm capped at ``max_step`` and the angles clipped
    to the position limits.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    target : array_like, shape (3,)
        End-effector position in the planning frame.
    q_init : array_like, shape (nj,)
        Start joint angles.
    orientation : array_like, shape (4,), optional
        Target attitude (scalar first) of the end-effector *body* frame (the
        frame of ``poses[..., ee_body, 3:]``); None leaves it free.
    tol : float
        Stop when the error norm (metres, plus radians with an orientation) is
        below it.
    max_iter : int
        Iteration limit.
    damping : float
        Levenberg-Marquardt damping added to ``J J^T``.
    max_step : float
        Largest joint step norm per iteration (rad).

    Returns
    -------
    theta : ndarray, shape (nj,)
        The last iterate (check the residual: an unreachable target stops at
        the closest point found).
    residual : float
        Norm of the final error.

    """
    target = np.asarray(target, dtype=float)
    target_rotation = None if orientation is None else quaternion.rotmat(
        np.asarray(orientation, dtype=float) / np.linalg.norm(orientation))
    data = model.pin_model.createData()
    theta = np.clip(np.array(q_init, dtype=float), model.lower, model.upper)
    error, jac = _ee_error_and_jacobian(model, data, theta, target, target_rotation)
    for _ in range(max_iter):
        if np.linalg.norm(error) < tol:
            break
        step = -jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(error.size), error)
        norm = np.linalg.norm(step)
        if norm > max_step:
            step *= max_step / norm
        theta = np.clip(theta + step, model.lower, model.upper)
        error, jac = _ee_error_and_jacobian(model, data, theta, target, target_rotation)
    return theta, float(np.linalg.norm(error))
