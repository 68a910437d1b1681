# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
How closely a plan's torques reproduce its motion under continuous rigid-body dynamics.

An independent check of whole plans (issue 13 item 2, issue 17 item 6): the
planner's dynamics are the discrete Euler-Lagrange equations of every link in
maximal coordinates (eq. 25/41); this module uses none of that code. It takes
the plan's joint trajectory (angles tracked through their winding, the knot
velocities and accelerations of :func:`joint_limits.knot_derivatives`) and
runs pinocchio's recursive Newton-Euler algorithm (RNEA, minimal
coordinates, continuous time) at every interior knot k = 1..N-2, where the
DEL equation holds. The torque it needs is compared with the planned one at
that knot, ``(u_{k-1} + u_k) / 2`` (the DEL's ``h/2 (F_{k-1} + F_k)``, note
13); a passive joint's planned torque is 0, so whatever RNEA needs there is
error.

The *fidelity figure* is ``RMS(tau_rnea - tau_plan) / RMS(tau_plan)`` over
those knots and all joints (the denominator over the actuated joints). The
variational integrator is second-order accurate and the knot derivatives are
central differences, so the figure falls as ``h^2``: halving h divides it by
about four. It measures the discretisation, not a solver error: a converged
plan satisfies its own discrete dynamics to ``constr_viol_tol``.
"""

import dataclasses
from typing import TYPE_CHECKING

from mctraj_planner.core import joint_limits
from mctraj_planner.core import urdf
import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel
import pinocchio


@dataclasses.dataclass
class Fidelity:
    """
    The fidelity figure of a plan and its parts.

    Attributes
    ----------
    figure : float
        ``rms_error / rms_torque`` (nan for a plan of fewer than 3 knots or
        all-zero planned torques).
    rms_error : float
        RMS of ``tau_rnea - tau_plan`` over the interior knots and all joints, N m.
    rms_torque : float
        RMS of the planned torques over the interior knots and actuated joints, N m.
    max_error : ndarray, shape (nj,)
        Largest ``|tau_rnea - tau_plan|`` per joint, N m.
    tau_rnea, tau_plan : ndarray, shape (N-2, nj)
        Both torques at the interior knots.

    """

    figure: float
    rms_error: float
    rms_torque: float
    max_error: np.ndarray
    tau_rnea: np.ndarray
    tau_plan: np.ndarray


def rnea_torques(model: 'MechanismModel', theta: np.ndarray, velocities: np.ndarray,
                 accelerations: np.ndarray) -> np.ndarray:
    """
    Joint torques that continuous rigid-body dynamics need; (K, nj).

    Parameters
    ----------
    model : MechanismModel
        The robot (its ``pin_model``, gravity set to ``model.gravity``).
    theta, velocities, accelerations : ndarray, shape (K, nj)
        Joint angles, rates and accelerations.

    """
    pin_model = model.pin_model
    pin_model.gravity = pinocchio.Motion(np.asarray(model.gravity, dtype=float), np.zeros(3))
    data = pin_model.createData()
    q = urdf.to_pinocchio_q(model, theta)
    return np.array([pinocchio.rnea(pin_model, data, q[k], velocities[k], accelerations[k])
                     for k in range(q.shape[0])]).reshape(q.shape[0], model.nj)


def planned_knot_torques(model: 'MechanismModel', torques: ArrayLike) -> np.ndarray:
    """
    Planned joint torques at the interior knots, ``(u_{k-1} + u_k) / 2``; (N-2, nj).

    Parameters
    ----------
    model : MechanismModel
        The robot (``actuated``).
    torques : array_like, shape (N-1, nu)
        Torques held on each interval.

    """
    torques = np.asarray(torques, dtype=float)
    out = np.zeros((torques.shape[0] - 1, model.nj))
    out[:, model.actuated] = 0.5 * (torques[:-1] + torques[1:])
    return out


def plan_fidelity(model: 'MechanismModel', theta: ArrayLike, h: float, torques: ArrayLike,
                  start_velocity: ArrayLike, terminal: str) -> 'Fidelity':
    """
    Compute the fidelity figure of a plan.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    theta : array_like, shape (N, nj)
        Joint angles at the knots, tracked through their winding.
    h : float
        Time step, s.
    torques : array_like, shape (N-1, nu)
        Planned torques.
    start_velocity : array_like, shape (nj,)
        Start rates (the motion before the first knot).
    terminal : str
        ``'rest'`` or ``'free'`` (how the knot derivatives end).

    Returns
    -------
    Fidelity

    """
    theta = np.asarray(theta, dtype=float)
    velocities, accelerations = joint_limits.knot_derivatives(theta, h, start_velocity, terminal)
    inner = slice(1, theta.shape[0] - 1)
    tau_rnea = rnea_torques(model, theta[inner], velocities[inner], accelerations[inner])
    tau_plan = planned_knot_torques(model, torques)
    error = tau_rnea - tau_plan
    rms_error = float(np.sqrt(np.mean(error ** 2))) if error.size else float('nan')
    actuated = tau_plan[:, model.actuated]
    rms_torque = float(np.sqrt(np.mean(actuated ** 2))) if actuated.size else 0.0
    figure = rms_error / rms_torque if rms_torque > 0.0 else float('nan')
    max_error = np.max(np.abs(error), axis=0) if error.size else np.zeros(model.nj)
    return Fidelity(figure=figure, rms_error=rms_error, rms_torque=rms_torque,
                    max_error=max_error, tau_rnea=tau_rnea, tau_plan=tau_plan)
