# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The cost terms of problem (28) (docs/method.md §16-§17), each with value, gradient and Hessian.

A term is a :class:`Cost` subclass; :data:`COSTS` lists them in the order
their values are summed, and
:class:`~mctraj_planner.core.nlp.TrajectoryProblem` builds their Hessian
sparsity once, whatever the weights (a zero weight gives zero values).
:class:`PoseObjective` sums them on link poses for both transcriptions: the
maximal one, whose variables are the poses, and the minimal one
(:class:`~mctraj_planner.core.minimal.MinimalProblem`), which computes the
poses from joint angles and chains the pose gradient through them.
Adding a term: one class here, its weight in
:class:`~mctraj_planner.core.nlp.CostWeights` and one line in :data:`COSTS`.
"""

from typing import List, Tuple, TYPE_CHECKING

from mctraj_planner.core import dynamics
from mctraj_planner.core import kinematics
from mctraj_planner.core import quaternion as quat
from mctraj_planner.core.constraints import HessianPiece, State
from mctraj_planner.core.quaternion import T
import numpy as np

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel
    from mctraj_planner.core.nlp import CostWeights, TrajectoryProblem

_EYE3 = np.eye(3, dtype=bool)


class Cost:
    """
    A term of the objective of problem (28): value, gradient and Hessian side by side.

    A subclass sets :attr:`name` and :attr:`weight` (the field of
    :class:`CostWeights` that scales it) and writes :meth:`value`,
    :meth:`gradient` (added into the pose and torque gradients) and
    :meth:`hessian_structure`/:meth:`hessian` like a :class:`Constraint`,
    the Hessian scaled by Ipopt's objective factor ``sigma``. The structure
    does not depend on the weight (a zero weight gives zero values).
    """

    name = ''
    weight = ''

    def value(self, p: 'PoseObjective', st: State, w: float) -> float:
        """Return the term's value at weight ``w``."""
        raise NotImplementedError

    def gradient(self, p: 'PoseObjective', st: State, w: float, gx: np.ndarray,
                 gu: np.ndarray) -> None:
        """Add the gradient into ``gx`` (N, nb, 7) and ``gu`` (N-1, nu)."""
        raise NotImplementedError

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        """Return the Hessian pieces ``(rows, cols, pattern, symmetric)``; none if linear."""
        return []

    def hessian(self, p: 'TrajectoryProblem', st: State, w: float,
                sigma: float) -> List[np.ndarray]:
        """Return the values of the Hessian pieces of ``sigma`` times the term."""
        return []


class EndEffectorCost(Cost):
    """``1/2 w_ee |r_ee,k - r_goal|^2`` over the free knots 2..N-1 (docs/method.md §16-§17)."""

    name = 'ee'
    weight = 'ee'

    @staticmethod
    def _error(p, st):
        """Return the end-effector error of the free knots, once per point."""
        if 'ee_error' not in st:
            st['ee_error'] = p.ee_error(st['x'])
        return st['ee_error']

    @staticmethod
    def _drotate(p, st):
        """Return ``d A(q) p_ee / dq`` of the end-effector body at the free knots, once."""
        if 'ee_drotate' not in st:
            st['ee_drotate'] = quat.drotate_dq(st['x'][2:, p.model.ee_body, 3:],
                                               p.model.ee_offset)
        return st['ee_drotate']

    def value(self, p: 'PoseObjective', st: State, w: float) -> float:
        e = self._error(p, st)
        return 0.5 * w * np.sum(e * e)

    def gradient(self, p: 'PoseObjective', st: State, w: float, gx: np.ndarray,
                 gu: np.ndarray) -> None:
        ee = p.model.ee_body
        e = self._error(p, st)
        gx[2:, ee, :3] += w * e
        gx[2:, ee, 3:] += w * np.einsum('kij,ki->kj', self._drotate(p, st), e)

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        ee = p.idx_x[2:, p.model.ee_body]
        return [(ee, ee, None, True)]

    def hessian(self, p: 'TrajectoryProblem', st: State, w: float,
                sigma: float) -> List[np.ndarray]:
        mdl = p.model
        d = self._drotate(p, st)
        blk = np.zeros((p.knots - 2, 7, 7))
        blk[:, :3, :3] = np.eye(3)
        blk[:, :3, 3:] = d
        blk[:, 3:, :3] = np.swapaxes(d, -1, -2)
        e = self._error(p, st)
        blk[:, 3:, 3:] = np.swapaxes(d, -1, -2) @ d + quat.rotate_hess(mdl.ee_offset, e)
        return [sigma * w * blk]


class ControlCost(Cost):
    """``1/2 w_u |u_k|^2`` over every interval (docs/method.md §16-§17)."""

    name = 'control'
    weight = 'control'

    def value(self, p: 'PoseObjective', st: State, w: float) -> float:
        return 0.5 * w * np.sum(st['u'] * st['u'])

    def gradient(self, p: 'PoseObjective', st: State, w: float, gx: np.ndarray,
                 gu: np.ndarray) -> None:
        gu += w * st['u']

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        u = p.idx_u.reshape(-1, p.nu)
        return [(u, u, np.eye(p.nu, dtype=bool), True)]

    def hessian(self, p: 'TrajectoryProblem', st: State, w: float,
                sigma: float) -> List[np.ndarray]:
        return [sigma * w * np.eye(p.nu)]


class LinearVelocityCost(Cost):
    """``1/2 w_vl |(r_{k+1} - r_k)/h|^2`` of every body and interval (docs/method.md §17)."""

    name = 'velocity_linear'
    weight = 'velocity_linear'

    def value(self, p: 'PoseObjective', st: State, w: float) -> float:
        x = st['x']
        dr = (x[1:, :, :3] - x[:-1, :, :3]) / p.h
        return 0.5 * w * np.sum(dr * dr)

    def gradient(self, p: 'PoseObjective', st: State, w: float, gx: np.ndarray,
                 gu: np.ndarray) -> None:
        x = st['x']
        dr = w * (x[1:, :, :3] - x[:-1, :, :3]) / p.h ** 2
        gx[1:, :, :3] += dr
        gx[:-1, :, :3] -= dr

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        r0 = p.idx_x[:-1, :, :3].reshape(-1, 3)  # first knot of every interval
        r1 = p.idx_x[1:, :, :3].reshape(-1, 3)  # second knot of every interval
        return [(r0, r0, _EYE3, True), (r0, r1, _EYE3, False), (r1, r1, _EYE3, True)]

    def hessian(self, p: 'TrajectoryProblem', st: State, w: float,
                sigma: float) -> List[np.ndarray]:
        vl = sigma * w / p.h ** 2 * np.eye(3)
        return [vl, -vl, vl]


class AngularVelocityCost(Cost):
    """``1/2 w_va |w_k|^2``, ``w_k = (2/h) vec(q_k* (x) q_{k+1})``, every body and interval."""

    name = 'velocity_angular'
    weight = 'velocity_angular'

    def value(self, p: 'PoseObjective', st: State, w: float) -> float:
        x = st['x']
        v = dynamics.relative_attitude(x[:-1, :, 3:], x[1:, :, 3:])[..., 1:]
        return 0.5 * w * (4.0 / p.h ** 2) * np.sum(v * v)

    def _grad_psi(self, p, w, q0, q1):
        psi = dynamics.relative_attitude(q0, q1)
        psi[..., 0] = 0.0
        return w * (4.0 / p.h ** 2) * psi

    def gradient(self, p: 'PoseObjective', st: State, w: float, gx: np.ndarray,
                 gu: np.ndarray) -> None:
        q0, q1 = st['x'][:-1, :, 3:], st['x'][1:, :, 3:]
        gpsi = self._grad_psi(p, w, q0, q1)
        gx[:-1, :, 3:] += np.einsum('...ij,...i->...j', quat.rmat(q1) @ T, gpsi)
        gx[1:, :, 3:] += np.einsum('...ij,...j->...i', quat.lmat(q0), gpsi)

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        q0 = p.idx_x[:-1, :, 3:].reshape(-1, 4)  # first knot of every interval
        q1 = p.idx_x[1:, :, 3:].reshape(-1, 4)  # second knot of every interval
        return [(q0, q0, None, True), (q0, q1, None, False), (q1, q1, None, True)]

    def hessian(self, p: 'TrajectoryProblem', st: State, w: float,
                sigma: float) -> List[np.ndarray]:
        q0, q1 = st['x'][:-1, :, 3:], st['x'][1:, :, 3:]
        scale = sigma * w * 4.0 / p.h ** 2
        blocks = dynamics.psi_chain_hessian(q0, q1, sigma * self._grad_psi(p, w, q0, q1),
                                            np.diag([0.0, scale, scale, scale]))
        return [block.reshape(-1, 4, 4) for block in blocks]


class AttitudeCost(Cost):
    """``w_att (1 - q . q_ref)`` per body at the free knots 2..N-1 (docs/method.md §17)."""

    name = 'attitude'
    weight = 'attitude'

    def value(self, p: 'PoseObjective', st: State, w: float) -> float:
        return w * np.sum(1.0 - np.sum(st['x'][2:, :, 3:] * p.q_ref[2:], axis=-1))

    def gradient(self, p: 'PoseObjective', st: State, w: float, gx: np.ndarray,
                 gu: np.ndarray) -> None:
        gx[2:, :, 3:] -= w * p.q_ref[2:]


#: The cost terms, in the order their values are summed. A new term: a class and a line here.
COSTS = (EndEffectorCost, ControlCost, LinearVelocityCost, AngularVelocityCost, AttitudeCost)


class PoseObjective:
    """
    The objective of problem (28) on link poses, shared by both transcriptions.

    A subclass keeps ``goal_position`` (3,) and ``q_ref`` (N, nb, 4) (its
    ``set_parameters``) and its ``_state(z)`` returns a dict holding at least
    the link poses ``x`` (N, nb, 7) and the torques ``u`` (N-1, nu) at ``z``.

    Parameters
    ----------
    model : MechanismModel
    knots : int
        N >= 3.
    h : float
        Time step, s.
    weights : CostWeights
    orientation_goal : bool
        Whether the goal constrains the end-effector body attitude.

    """

    def __init__(self, model: 'MechanismModel', knots: int, h: float, weights: 'CostWeights',
                 orientation_goal: bool = False) -> None:
        if knots < 3:
            raise ValueError('knots must be >= 3')
        self.model = model
        self.knots = int(knots)
        self.h = float(h)
        self.weights = weights
        self.orientation_goal = bool(orientation_goal)
        self.terms = [term() for term in COSTS]

    def ee_error(self, x: np.ndarray) -> np.ndarray:
        """End-effector error of the free knots 2..N-1; (N-2, 3)."""
        return kinematics.end_effector_position(self.model, x[2:]) - self.goal_position

    def _active_costs(self):
        """Return the cost terms with a non-zero weight, with their weights."""
        return [(term, float(getattr(self.weights, term.weight))) for term in self.terms
                if getattr(self.weights, term.weight)]

    def objective(self, z: np.ndarray) -> float:
        """Objective value (a float): the sum of the weighted terms at ``z``."""
        st = self._state(z)
        f = 0.0
        for term, w in self._active_costs():
            f += term.value(self, st, w)
        return float(f)

    def pose_gradient(self, st: State) -> Tuple[np.ndarray, np.ndarray]:
        """Return the objective's gradient in the poses, (N, nb, 7), and torques, (N-1, nu)."""
        gx = np.zeros_like(st['x'])
        gu = np.zeros_like(st['u'])
        for term, w in self._active_costs():
            term.gradient(self, st, w, gx, gu)
        return gx, gu
