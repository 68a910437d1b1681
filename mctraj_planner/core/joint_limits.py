# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Joint angles, joint position and velocity limits and the terminal rest as NLP rows.

A joint's angle is a function of its neighbouring links' attitudes. With the
joint-frame relative attitude ``psi_j = q0* (x) q_p* (x) q_c = [s; v]`` (the
quaternion whose normal components the rotation rows of eq. (22) set to zero,
docs/method.md on joints), on the joint manifold
``psi_j = +-[cos(phi/2); a sin(phi/2)]``: the angle phi is only known modulo
2 pi from the attitudes. So the problem carries one angle variable ``theta``
per joint and knot, tied to the attitudes by the *angle rows*

    ``c_theta = cos(theta/2) a . v - sin(theta/2) s  (= +-sin((phi - theta)/2))``

which vanish iff ``theta = phi`` modulo 2 pi, and to its neighbours by the
*step rows* ``theta_{k+1} - theta_k`` in ``[-b, b]`` with ``b < pi``. From the
start angle (a parameter, never wrapped) the step rows carry the winding: each
``theta_k`` is the joint angle itself, whatever the joint's range (UR joints
+-2 pi, ranges crossing +-pi). Then

- position limits are bounds on ``theta`` (none for continuous joints);
- velocity limits are the step rows with ``b = scaling * v_max * h`` (the
  angle change per knot interval against ``velocity * h``), capped at
  :data:`WINDING_STEP` so that they always pin the winding;
- terminal rest is the last step row with ``b = 0``: with the joint rows at
  both knots, every link's pose at the last two knots is then the same (zero
  final velocity in the discrete sense).

The angle rows are smooth, their first and second derivatives are exact and
tested on the manifold (``test/test_joint_limits.py``); the step rows are
linear. Everything is batched over knots, shapes ``(..., nj)``.
"""

from typing import Any, Optional, Tuple, TYPE_CHECKING

from mctraj_planner.core import dynamics
from mctraj_planner.core import quaternion as quat
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.core.quaternion import T
from mctraj_planner.errors import clip_text, invalid
import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel

# Ipopt's infinity (cyipopt.INF): an unbounded side.
INF = 1e19
WINDING_STEP = 0.5 * np.pi
TERMINAL_MODES = robot_settings.TERMINAL_MODES
DEFAULT_TERMINAL = robot_settings.DEFAULT_TERMINAL


def joint_frame_attitude(model: 'MechanismModel', qp: ArrayLike, qc: ArrayLike) -> np.ndarray:
    """
    Return ``psi_j = q0* (x) q_p* (x) q_c`` of every joint; (..., nj, 4).

    Parameters
    ----------
    model : MechanismModel
        The robot (``joint_q0``).
    qp, qc : array_like, shape (..., nj, 4)
        Parent and child attitude of every joint (the world is the identity).

    """
    return quat.mul(quat.conj(model.joint_q0), dynamics.relative_attitude(qp, qc))


def angle_residual(model: 'MechanismModel', qp: ArrayLike, qc: ArrayLike,
                   theta: ArrayLike, psi_j: Optional[np.ndarray] = None) -> np.ndarray:
    """
    Return the angle rows ``cos(theta/2) a . vec(psi_j) - sin(theta/2) s(psi_j)``; (..., nj).

    Parameters
    ----------
    model : MechanismModel
        The robot (``joint_q0``, ``joint_axis``).
    qp, qc : array_like, shape (..., nj, 4)
        Parent and child attitudes.
    theta : array_like, shape (..., nj)
        Joint-angle variables.
    psi_j : ndarray, shape (..., nj, 4), optional
        :func:`joint_frame_attitude` of ``qp, qc``, if already computed.

    """
    psi = joint_frame_attitude(model, qp, qc) if psi_j is None else psi_j
    half = 0.5 * np.asarray(theta, dtype=float)
    axial = np.sum(model.joint_axis * psi[..., 1:], axis=-1)
    return np.cos(half) * axial - np.sin(half) * psi[..., 0]


def _dres_dpsi(model, theta):
    """``d c_theta / d psi`` with ``psi = q_p* (x) q_c``: ``L(q0) [-sin; cos a]``; (..., nj, 4)."""
    half = 0.5 * np.asarray(theta, dtype=float)
    g = np.concatenate([-np.sin(half)[..., None],
                        np.cos(half)[..., None] * model.joint_axis], axis=-1)
    return np.einsum('...ij,...j->...i', quat.lmat(model.joint_q0), g)


def _dres_dpsi_dtheta(model, theta):
    """``d2 c_theta / d psi d theta``: ``L(q0) [-cos/2; -sin/2 a]``; (..., nj, 4)."""
    half = 0.5 * np.asarray(theta, dtype=float)
    g = -0.5 * np.concatenate([np.cos(half)[..., None],
                               np.sin(half)[..., None] * model.joint_axis], axis=-1)
    return np.einsum('...ij,...j->...i', quat.lmat(model.joint_q0), g)


def _chain(w, qp, qc, chain=None):
    """
    Row vectors ``w^T d psi/d q_p = w^T R(q_c) T`` and ``w^T d psi/d q_c = w^T L(q_p)^T``.

    ``chain``: :func:`dynamics.psi_chain` of ``qp, qc``, if already computed.
    """
    if chain is None:
        dpsi_dqp, lmat_qp = quat.rmat(qc) @ T, quat.lmat(qp)
    else:
        dpsi_dqp, lmat_qp = chain[1], np.swapaxes(chain[2], -1, -2)
    dqp = np.einsum('...i,...ij->...j', w, dpsi_dqp)
    dqc = np.einsum('...i,...ji->...j', w, lmat_qp)
    return dqp, dqc


def angle_residual_jacobians(model: 'MechanismModel', qp: ArrayLike, qc: ArrayLike,
                             theta: ArrayLike, psi_j: Optional[np.ndarray] = None,
                             chain: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None
                             ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Jacobians of :func:`angle_residual`.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    qp, qc : array_like, shape (..., nj, 4)
        Parent and child attitudes.
    theta : array_like, shape (..., nj)
        Joint-angle variables.
    psi_j : ndarray, shape (..., nj, 4), optional
        :func:`joint_frame_attitude` of ``qp, qc``, if already computed.
    chain : tuple, optional
        :func:`dynamics.psi_chain` of ``qp, qc``, if already computed.

    Returns
    -------
    dres_dqp, dres_dqc : ndarray, shape (..., nj, 4)
        With respect to the parent and child quaternion (free 4-vectors, docs/method.md §4).
    dres_dtheta : ndarray, shape (..., nj)
        ``-1/2 (sin(theta/2) a . v + cos(theta/2) s)``.

    """
    psi = joint_frame_attitude(model, qp, qc) if psi_j is None else psi_j
    half = 0.5 * np.asarray(theta, dtype=float)
    axial = np.sum(model.joint_axis * psi[..., 1:], axis=-1)
    dres_dqp, dres_dqc = _chain(_dres_dpsi(model, theta), qp, qc, chain)
    dres_dtheta = -0.5 * (np.sin(half) * axial + np.cos(half) * psi[..., 0])
    return dres_dqp, dres_dqc, dres_dtheta


def angle_residual_hessian(model: 'MechanismModel', qp: ArrayLike, qc: ArrayLike,
                           theta: ArrayLike, mu: ArrayLike,
                           residual: Optional[np.ndarray] = None,
                           chain: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None
                           ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """
    Hessian of ``mu . angle_residual`` (the row is linear in ``psi``, psi bilinear).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    qp, qc : array_like, shape (..., nj, 4)
        Parent and child attitudes.
    theta : array_like, shape (..., nj)
        Joint-angle variables.
    mu : array_like, shape (..., nj)
        Multipliers of the angle rows.
    residual : ndarray, shape (..., nj), optional
        :func:`angle_residual` at the same point, if already computed.
    chain : tuple, optional
        :func:`dynamics.psi_chain` of ``qp, qc``, if already computed.

    Returns
    -------
    hpc : ndarray, shape (..., nj, 4, 4)
        ``d2 / dq_p dq_c^T`` (``T L(w) T``, as in :func:`dynamics.psi_chain_hessian`);
        the (q_p, q_p) and (q_c, q_c) blocks are zero.
    htp, htc : ndarray, shape (..., nj, 4)
        ``d2 / d theta dq_p`` and ``d2 / d theta dq_c``.
    htt : ndarray, shape (..., nj)
        ``d2 / d theta^2 = -mu c_theta / 4``.

    """
    mu = np.asarray(mu, dtype=float)
    w = mu[..., None] * _dres_dpsi(model, theta)
    hpc = T @ quat.lmat(w) @ T
    htp, htc = _chain(mu[..., None] * _dres_dpsi_dtheta(model, theta), qp, qc, chain)
    if residual is None:
        residual = angle_residual(model, qp, qc, theta)
    htt = -0.25 * mu * residual
    return hpc, htp, htc, htt


# --------------------------------------------------------------------------- bounds


def velocity_limit(model: 'MechanismModel', scaling: float = 1.0) -> np.ndarray:
    """
    Joint speed limits after scaling, rad/s; (nj,) (inf where the URDF has none).

    Parameters
    ----------
    model : MechanismModel
        The robot (``velocity_limit``).
    scaling : float
        ``max_velocity_scaling`` in (0, 1].

    """
    return float(scaling) * np.asarray(model.velocity_limit, dtype=float)


def step_bounds(model: 'MechanismModel', knots: int, h: float, scaling: float = 1.0,
                terminal: str = DEFAULT_TERMINAL) -> Tuple[np.ndarray, np.ndarray]:
    """
    Bounds of the step rows ``theta_{k+1} - theta_k``, k = 1..N-2; each (N-2, nj).

    ``+-min(scaling v_max h, WINDING_STEP)``; with ``terminal='rest'`` the last
    interval's bounds are 0 (every link's pose equal at the last two knots).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    knots : int
        N.
    h : float
        Time step, s.
    scaling : float
        ``max_velocity_scaling`` in (0, 1].
    terminal : str
        ``'rest'`` or ``'free'``.

    Returns
    -------
    lower, upper : ndarray, shape (N-2, nj)

    """
    bound = np.minimum(velocity_limit(model, scaling) * h, WINDING_STEP)
    upper = np.broadcast_to(bound, (knots - 2, model.nj)).copy()
    if terminal == 'rest':
        upper[-1] = 0.0
    return -upper, upper


def position_bounds(model: 'MechanismModel') -> Tuple[np.ndarray, np.ndarray]:
    """Return the URDF position limits ``(lower, upper)`` as finite-or-inf arrays; (nj,) each."""
    return np.asarray(model.lower, dtype=float), np.asarray(model.upper, dtype=float)


def variable_bounds(model: 'MechanismModel', n: int, idx_u: np.ndarray, idx_theta: np.ndarray,
                    effort_limit: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return the variable bounds ``(lb, ub)`` of a transcription (maximal or minimal).

    Torques within the effort limits, joint angles within the URDF position
    limits (an infinite limit, e.g. a continuous joint's: unbounded), every
    other variable unbounded (:data:`INF`).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    n : int
        Number of variables.
    idx_u : ndarray of int, shape (..., nu)
        Indices of the torque variables.
    idx_theta : ndarray of int, shape (..., nj)
        Indices of the bounded joint-angle variables.
    effort_limit : ndarray, shape (nu,)
        Effort limit of each actuated joint (inf: none).

    Returns
    -------
    lb, ub : ndarray, shape (n,)

    """
    lb = np.full(n, -INF)
    ub = np.full(n, INF)
    lim = np.where(np.isfinite(effort_limit), effort_limit, INF)
    lb[idx_u] = -lim
    ub[idx_u] = lim
    lower, upper = position_bounds(model)
    lb[idx_theta] = np.where(np.isfinite(lower), lower, -INF)
    ub[idx_theta] = np.where(np.isfinite(upper), upper, INF)
    return lb, ub


# --------------------------------------------------------------------------- requests


def check_terminal(terminal: Any) -> str:
    """Return a valid terminal mode or raise ``MctrajError(INVALID_REQUEST)`` naming it."""
    if terminal not in TERMINAL_MODES:
        raise invalid(f'terminal must be one of {", ".join(TERMINAL_MODES)}, got '
                      f'{clip_text(repr(terminal))}',
                      field='terminal', value=terminal)
    return terminal


def check_velocity_scaling(scaling: Any) -> float:
    """Return ``max_velocity_scaling`` as a float in (0, 1], or raise naming the field."""
    try:
        value = float(scaling)
    except (TypeError, ValueError):
        value = float('nan')
    if isinstance(scaling, bool) or not 0.0 < value <= 1.0:
        raise invalid(f'max_velocity_scaling must be in (0, 1], got {scaling!r}',
                      field='max_velocity_scaling', value=scaling)
    return value


def check_start(model: 'MechanismModel', theta0: np.ndarray, dtheta0: np.ndarray) -> None:
    """
    Refuse a start state outside the URDF position or velocity limits.

    The start angle is taken as given (never wrapped): 4.0 rad on a +-pi joint
    is outside its limits, not -2.28 rad.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    theta0, dtheta0 : ndarray, shape (nj,)
        Start angles (rad) and rates (rad/s).

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` naming the joint, its value and its limits.

    """
    lower, upper = position_bounds(model)
    for j, name in enumerate(model.joint_names):
        if not lower[j] <= theta0[j] <= upper[j]:
            raise invalid(f'start position {theta0[j]:.6g} rad of joint {name!r} is outside its '
                          f'limits [{lower[j]:.6g}, {upper[j]:.6g}]', field='start.position',
                          joint=name, value=float(theta0[j]),
                          limits=[float(lower[j]), float(upper[j])])
        vmax = float(model.velocity_limit[j])
        if not abs(dtheta0[j]) <= vmax:
            raise invalid(f'start velocity {dtheta0[j]:.6g} rad/s of joint {name!r} is outside '
                          f'its limits [{-vmax:.6g}, {vmax:.6g}]', field='start.velocity',
                          joint=name, value=float(dtheta0[j]), limits=[-vmax, vmax])


# --------------------------------------------------------------------------- trajectories


def interval_rates(theta: ArrayLike, h: float) -> np.ndarray:
    """Return the midpoint joint rates ``(theta_{k+1} - theta_k) / h``; (N-1, nj)."""
    return np.diff(np.asarray(theta, dtype=float), axis=0) / h


def knot_derivatives(theta: ArrayLike, h: float, start_velocity: ArrayLike,
                     terminal: str) -> Tuple[np.ndarray, np.ndarray]:
    """
    Joint velocities and accelerations at the knots, consistent with the discrete path.

    The discrete trajectory is the knot angles with the midpoint rates
    ``w_{k+1/2} = (theta_{k+1} - theta_k) / h`` of the variational integrator
    (eq. 37). They are extended past the horizon by the motion it joins:
    ``w_{-1/2} = start_velocity`` (which the fixed start knots move at), and
    ``w_{N-1/2} = 0`` at rest or ``w_{N-3/2}`` when free. With ``terminal='rest'``
    the last interval is a row fixed to zero (and checked by plan validation),
    so its rate is that row's value, 0. Then at every knot

    ``v_k = (w_{k-1/2} + w_{k+1/2}) / 2`` and ``a_k = (w_{k+1/2} - w_{k-1/2}) / h``,

    i.e. central differences inside, the start velocity and zero acceleration at
    the start, and exactly zero velocity and acceleration at a rest end.

    Parameters
    ----------
    theta : array_like, shape (N, nj)
        Joint angles tracked through their winding.
    h : float
        Time step, s.
    start_velocity : array_like, shape (nj,)
        The start rates.
    terminal : str
        ``'rest'`` or ``'free'``.

    Returns
    -------
    velocities, accelerations : ndarray, shape (N, nj)

    """
    w = interval_rates(theta, h)
    if terminal == 'rest':
        w[-1] = 0.0
        after = np.zeros_like(w[-1:])
    else:
        after = w[-1:]
    ext = np.concatenate([np.asarray(start_velocity, dtype=float)[None], w, after], axis=0)
    return 0.5 * (ext[:-1] + ext[1:]), (ext[1:] - ext[:-1]) / h
