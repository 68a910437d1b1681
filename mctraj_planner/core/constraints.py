# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The constraint blocks of problem (28), each with its value, Jacobian and Hessian side by side.

A block is a :class:`Constraint` subclass; :data:`CONSTRAINTS` lists them in
row order, and :class:`~mctraj_planner.core.nlp.TrajectoryProblem` numbers
their rows and builds the sparsity from their declared structures once. The
blocks are written against the problem's index maps (``p.idx_x``, ``p.idx_u``,
``p.idx_lam``, with -1 for the fixed start knots 0 and 1) and its per-solve
parameters; every array is batched over knots (the leading axis) and bodies
or joints. Adding a block: one class here and one line in :data:`CONSTRAINTS`.
"""

from typing import Any, List, MutableMapping, Optional, Tuple, TYPE_CHECKING, Union

from mctraj_planner.core import dynamics
from mctraj_planner.core import joint_limits
from mctraj_planner.core import joints
from mctraj_planner.core import kinematics
from mctraj_planner.core import quaternion as quat
import numpy as np

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.nlp import TrajectoryProblem

#: The arrays of one point by name (``TrajectoryProblem._state``): ``x``, ``u``,
#: ``lam``, ``xp``, ``xc`` and ``theta``, plus what a block computes once per point for
#: its value, Jacobian and Hessian (``wrench_terms``: :func:`joints.wrench_terms`;
#: ``psi_chain``: :func:`dynamics.psi_chain` of every interval, and the like).
State = MutableMapping[str, Any]
#: A Jacobian piece: rows (K, a), cols (K, b) and its structural pattern,
#: broadcastable to (K, a, b) (None: dense).
JacobianPiece = Tuple[np.ndarray, np.ndarray, Optional[np.ndarray]]
#: A Hessian piece: rows, cols, pattern and whether rows and cols index the same
#: variables (only the lower triangle is kept).
HessianPiece = Tuple[np.ndarray, np.ndarray, Optional[np.ndarray], bool]
#: The values of a piece, broadcastable to (K, a, b); a float for a constant piece.
PieceValues = Union[np.ndarray, float]
#: One side of a block's bounds: a float for every row or an array shaped like the rows.
Bound = Union[float, np.ndarray]

# Hessian summation stages (see TrajectoryProblem._build_structure); cost terms use the last.
LAST_STAGE = 1

_DLT_PATTERN = np.zeros((6, 7), dtype=bool)
_DLT_PATTERN[:3, :3] = np.eye(3, dtype=bool)
_DLT_PATTERN[3:, 3:] = True
_ROT_PATTERN = np.zeros((6, 7), dtype=bool)
_ROT_PATTERN[3:, 3:] = True
_WLAM_PATTERN = np.zeros((6, 5), dtype=bool)
_WLAM_PATTERN[:3, :3] = np.eye(3, dtype=bool)
_WLAM_PATTERN[3:, :] = True
_JOINT_PATTERN = np.zeros((5, 7), dtype=bool)
_JOINT_PATTERN[:3, :3] = np.eye(3, dtype=bool)
_JOINT_PATTERN[:, 3:] = True
_GOAL_PATTERN = np.zeros((3, 7), dtype=bool)
_GOAL_PATTERN[:, :3] = np.eye(3, dtype=bool)
_GOAL_PATTERN[:, 3:] = True


def _late_joint_attitudes(p, st):
    """Return the joints' ``psi_j`` and :func:`dynamics.psi_chain` at knots 2..N-1, once."""
    if 'late_chain' not in st:
        qp, qc = st['xp'][2:, :, 3:], st['xc'][2:, :, 3:]
        st['late_psi_j'] = joint_limits.joint_frame_attitude(p.model, qp, qc)
        st['late_chain'] = dynamics.psi_chain(qp, qc)
    return st['late_psi_j'], st['late_chain']


class Constraint:
    """
    A block of rows of problem (28): its value, Jacobian and Hessian side by side.

    A subclass sets :attr:`name` and writes, for a :class:`TrajectoryProblem`
    ``p`` and its state ``st`` at one point (a :data:`State`: ``x``, ``u``,
    ``lam``, ``xp``, ``xc`` as :meth:`TrajectoryProblem.unpack` and
    :func:`joints.parent_child_poses` give them, and ``theta``):

    - :meth:`shape`: the shape of its rows (leading axis: knots);
    - :meth:`value`: the constraint values, shaped like :attr:`rows`;
    - :meth:`jacobian_structure` and :meth:`jacobian`: the pieces
      ``(rows (K, a), cols (K, b), pattern)`` and, in the same order, their
      values, each broadcastable to (K, a, b);
    - :meth:`hessian_structure` and :meth:`hessian`: the pieces
      ``(rows, cols, pattern, symmetric)`` of ``d2(mu . c)`` over the
      variables and their values for the multipliers ``mu`` of its rows
      (none for a linear constraint);
    - :meth:`bounds`: its ``(lower, upper)`` bounds (default: an equality).

    :class:`TrajectoryProblem` numbers the rows (:attr:`rows`) in the order of
    :data:`CONSTRAINTS` and builds the sparsity once from the structures.
    """

    name = ''
    #: Summation stage of each Hessian piece (an int for all of them); see
    #: ``TrajectoryProblem._build_structure``.
    hessian_stage = LAST_STAGE

    @staticmethod
    def enabled(p: 'TrajectoryProblem') -> bool:
        """Return whether the block belongs to problem ``p`` (default: always)."""
        return True

    def shape(self, p: 'TrajectoryProblem') -> Tuple[int, ...]:
        """Return the shape of the block's rows."""
        raise NotImplementedError

    def value(self, p: 'TrajectoryProblem', st: State) -> np.ndarray:
        """Return the constraint values, shaped like :attr:`rows`."""
        raise NotImplementedError

    def jacobian_structure(self, p: 'TrajectoryProblem') -> List[JacobianPiece]:
        """Return the Jacobian pieces ``(rows, cols, pattern)``."""
        raise NotImplementedError

    def jacobian(self, p: 'TrajectoryProblem', st: State) -> List[PieceValues]:
        """Return the values of the Jacobian pieces, in structure order."""
        raise NotImplementedError

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        """Return the Hessian pieces ``(rows, cols, pattern, symmetric)``; none if linear."""
        return []

    def hessian(self, p: 'TrajectoryProblem', st: State, mu: np.ndarray) -> List[np.ndarray]:
        """Return the values of the Hessian pieces of ``mu . c`` (``mu`` shaped like rows)."""
        return []

    def bounds(self, p: 'TrajectoryProblem') -> Tuple[Bound, Bound]:
        """Return ``(lower, upper)``, each a float or an array shaped like :attr:`rows`."""
        return 0.0, 0.0


class DelResidual(Constraint):
    """
    The DEL residual, eq. (25)/(41) with docs/method.md §12-§13; (N-2, nb, 6).

    ``DLT2(x_{k-1}, x_k) + DLT1(x_k, x_{k+1}) + h/2 B (u_{k-1} + u_k)
    + h G(x_k)^T Dc(x_k)^T lambda_k`` at every interior knot k = 1..N-2.
    """

    name = 'del'
    # The discrete Lagrangian's pieces are summed with the joint rows', before the wrenches'.
    hessian_stage = (0, 0, 0, 1, 1, 1, 1, 1)

    def shape(self, p: 'TrajectoryProblem') -> Tuple[int, ...]:
        return (p.knots - 2, p.nb, 6)

    @staticmethod
    def _wrench_terms(p, st):
        """Return the joint wrenches' shared terms at the interior knots, once per point."""
        if 'wrench_terms' not in st:
            st['wrench_terms'] = joints.wrench_terms(p.model, st['xp'][1:-1], st['xc'][1:-1],
                                                     st['lam'])
        return st['wrench_terms']

    @staticmethod
    def _psi_chain(st):
        """Return every interval's relative attitude and its Jacobians, once per point."""
        if 'psi_chain' not in st:
            x = st['x']
            st['psi_chain'] = dynamics.psi_chain(x[:-1][..., 3:], x[1:][..., 3:])
        return st['psi_chain']

    def value(self, p: 'TrajectoryProblem', st: State) -> np.ndarray:
        return dynamics.del_residual(p.model, st['x'], st['u'], st['lam'], p.h, act=p.act,
                                     terms=self._wrench_terms(p, st))

    def jacobian_structure(self, p: 'TrajectoryProblem') -> List[JacobianPiece]:
        mdl, n = p.model, p.knots
        rows = self.rows.reshape(-1, 6)
        interior = np.arange(1, n - 1)
        # Actuation: rows of every (interior knot, body), its body's pattern, that knot's torques.
        pattern = np.tile(np.abs(p.act) > 0, (n - 2, 1, 1))
        prow = p.parent_rows(self.rows).reshape(-1, 6)
        crow = self.rows[:, mdl.joint_child].reshape(-1, 6)
        pcol = p.parent_idx(interior).reshape(-1, 7)
        ccol = p.idx_x[interior][:, mdl.joint_child].reshape(-1, 7)
        lcol = p.idx_lam.reshape(-1, 5)
        return [(rows, p.idx_x[interior - 1].reshape(-1, 7), _DLT_PATTERN),
                (rows, p.idx_x[interior].reshape(-1, 7), _DLT_PATTERN),
                (rows, p.idx_x[interior].reshape(-1, 7), _DLT_PATTERN),
                (rows, p.idx_x[interior + 1].reshape(-1, 7), _DLT_PATTERN),
                (rows, np.repeat(p.idx_u[interior - 1], p.nb, axis=0), pattern),
                (rows, np.repeat(p.idx_u[interior], p.nb, axis=0), pattern),
                (prow, pcol, _ROT_PATTERN), (prow, ccol, _ROT_PATTERN),
                (crow, pcol, _ROT_PATTERN), (crow, ccol, _ROT_PATTERN),
                (prow, lcol, _WLAM_PATTERN), (crow, lcol, _WLAM_PATTERN)]

    def jacobian(self, p: 'TrajectoryProblem', st: State) -> List[PieceValues]:
        x, h = st['x'], p.h
        d1_dx1, d1_dx2, d2_dx1, d2_dx2 = dynamics.dlt_jacobians(p.model, x[:-1], x[1:], h,
                                                                self._psi_chain(st))
        half = np.broadcast_to(0.5 * h * p.act, (p.knots - 2,) + p.act.shape).reshape(
            (-1,) + p.act.shape[1:])
        # Intervals [k-1, k] for DLT2 (all but the last), [k, k+1] for DLT1 (all but the first).
        values = [d2_dx1[:-1], d2_dx2[:-1], d1_dx1[1:], d1_dx2[1:]]
        values = [v.reshape(-1, 6, 7) for v in values] + [half, half]
        # Joint wrenches at the interior knots 1..N-2.
        wrench = joints.joint_wrench_jacobians(p.model, st['xp'][1:-1], st['xc'][1:-1],
                                               st['lam'], self._wrench_terms(p, st))
        return values + [h * block.reshape((-1,) + block.shape[-2:]) for block in wrench]

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        mdl, ix = p.model, p.idx_x
        q0 = ix[:-1, :, 3:].reshape(-1, 4)  # first knot of every interval
        q1 = ix[1:, :, 3:].reshape(-1, 4)  # second knot of every interval
        interior = np.arange(1, p.knots - 1)
        qp = p.parent_idx(interior)[..., 3:].reshape(-1, 4)
        qc = ix[interior][:, mdl.joint_child, 3:].reshape(-1, 4)
        lam = p.idx_lam.reshape(-1, 5)
        return [(q0, q0, None, True), (q0, q1, None, False), (q1, q1, None, True),
                (qp, qp, None, True), (qp, qc, None, False), (qc, qc, None, True),
                (lam, qp, None, False), (lam, qc, None, False)]

    def hessian(self, p: 'TrajectoryProblem', st: State, mu: np.ndarray) -> List[np.ndarray]:
        mdl, x, h, n = p.model, st['x'], p.h, p.knots
        # Multipliers at every knot, zero at the first and the last (no DEL row there).
        mu_del = np.zeros((n, p.nb, 6))
        mu_del[1:-1] = mu
        h11, h12, h22 = dynamics.dlt_hessian(mdl, x[:-1], x[1:], h, mu_del[:-1], mu_del[1:],
                                             self._psi_chain(st))
        values = [block.reshape(-1, 4, 4) for block in (h11, h12, h22)]
        mu_pad = np.concatenate([mu, np.zeros((n - 2, 1, 6))], axis=1)  # the world: index -1
        wrench = joints.joint_wrench_hessian(mdl, st['xp'][1:-1], st['xc'][1:-1], st['lam'],
                                             mu_pad[:, mdl.joint_parent],
                                             mu[:, mdl.joint_child], self._wrench_terms(p, st))
        return values + [h * block.reshape((-1,) + block.shape[-2:]) for block in wrench]


class JointConstraint(Constraint):
    """Revolute joint constraints at knots 2..N-1, eq. (22), docs/method.md §5; (N-2, nj, 5)."""

    name = 'joint'
    hessian_stage = 0

    def shape(self, p: 'TrajectoryProblem') -> Tuple[int, ...]:
        return (p.knots - 2, p.nj, 5)

    def value(self, p: 'TrajectoryProblem', st: State) -> np.ndarray:
        return joints.joint_constraint(p.model, st['xp'][2:], st['xc'][2:],
                                       _late_joint_attitudes(p, st)[0])

    def _poses(self, p):
        late = np.arange(2, p.knots)
        return p.parent_idx(late), p.idx_x[late][:, p.model.joint_child]

    def jacobian_structure(self, p: 'TrajectoryProblem') -> List[JacobianPiece]:
        rows = self.rows.reshape(-1, 5)
        parent, child = self._poses(p)
        return [(rows, parent.reshape(-1, 7), _JOINT_PATTERN),
                (rows, child.reshape(-1, 7), _JOINT_PATTERN)]

    def jacobian(self, p: 'TrajectoryProblem', st: State) -> List[PieceValues]:
        dp, dc = joints.joint_constraint_jacobians(p.model, st['xp'][2:], st['xc'][2:])
        return [dp.reshape(-1, 5, 7), dc.reshape(-1, 5, 7)]

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        parent, child = self._poses(p)
        qp, qc = parent[..., 3:].reshape(-1, 4), child[..., 3:].reshape(-1, 4)
        return [(qp, qp, None, True), (qp, qc, None, False), (qc, qc, None, True)]

    def hessian(self, p: 'TrajectoryProblem', st: State, mu: np.ndarray) -> List[np.ndarray]:
        blocks = joints.joint_constraint_hessian(p.model, st['xp'][2:], st['xc'][2:], mu)
        return [block.reshape(-1, 4, 4) for block in blocks]


class UnitNorm(Constraint):
    """``|q|^2 - 1`` of every body at knots 2..N-1; (N-2, nb)."""

    name = 'norm'

    def shape(self, p: 'TrajectoryProblem') -> Tuple[int, ...]:
        return (p.knots - 2, p.nb)

    def value(self, p: 'TrajectoryProblem', st: State) -> np.ndarray:
        return dynamics.unit_norm(st['x'][2:, :, 3:])

    def jacobian_structure(self, p: 'TrajectoryProblem') -> List[JacobianPiece]:
        return [(self.rows.reshape(-1, 1), p.idx_x[2:, :, 3:].reshape(-1, 4), None)]

    def jacobian(self, p: 'TrajectoryProblem', st: State) -> List[PieceValues]:
        return [2.0 * st['x'][2:, :, 3:].reshape(-1, 1, 4)]

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        q = p.idx_x[2:, :, 3:].reshape(-1, 4)
        return [(q, q, np.eye(4, dtype=bool), True)]

    def hessian(self, p: 'TrajectoryProblem', st: State, mu: np.ndarray) -> List[np.ndarray]:
        return [2.0 * mu.reshape(-1, 1, 1) * np.eye(4)]


class AttitudeStep(Constraint):
    """
    Attitude steps ``tan^2(max_step/2) s^2 - |v|^2 >= 0``, intervals 1..N-2; (N-2, nb).

    ``[s; v] = q_k* (x) q_{k+1}``; ours, not the paper's (see
    :mod:`~mctraj_planner.core.nlp`). Bounded below by 0.
    """

    name = 'step'

    def shape(self, p: 'TrajectoryProblem') -> Tuple[int, ...]:
        return (p.knots - 2, p.nb)

    @staticmethod
    def _psi(st):
        x = st['x']
        # Intervals [k, k+1] for k = 1..N-2: the first one, from the fixed knot 0, is the start.
        return x[1:-1, :, 3:], x[2:, :, 3:]

    def _chain(self, st):
        """Return the steps' relative attitudes and their Jacobians, once per point."""
        if 'step_chain' not in st:
            st['step_chain'] = dynamics.psi_chain(*self._psi(st))
        return st['step_chain']

    def value(self, p: 'TrajectoryProblem', st: State) -> np.ndarray:
        psi = self._chain(st)[0]
        return p.step_t2 * psi[..., 0] ** 2 - np.sum(psi[..., 1:] ** 2, axis=-1)

    def _grad_psi(self, p, psi):
        grad = -2.0 * psi
        grad[..., 0] = 2.0 * p.step_t2 * psi[..., 0]
        return grad

    def jacobian_structure(self, p: 'TrajectoryProblem') -> List[JacobianPiece]:
        rows = self.rows.reshape(-1, 1)
        return [(rows, p.idx_x[1:-1, :, 3:].reshape(-1, 4), None),
                (rows, p.idx_x[2:, :, 3:].reshape(-1, 4), None)]

    def jacobian(self, p: 'TrajectoryProblem', st: State) -> List[PieceValues]:
        psi, dpsi_dq0, dpsi_dq1 = self._chain(st)
        grad = self._grad_psi(p, psi)
        # dpsi_dq1 is L(q0)^T: the sum over its rows is over L(q0)'s columns.
        return [np.einsum('...i,...ij->...j', grad, dpsi_dq0).reshape(-1, 1, 4),
                np.einsum('...i,...ji->...j', grad, np.swapaxes(dpsi_dq1, -1, -2)).reshape(
                    -1, 1, 4)]

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        q0 = p.idx_x[1:-1, :, 3:].reshape(-1, 4)
        q1 = p.idx_x[2:, :, 3:].reshape(-1, 4)
        return [(q0, q0, None, True), (q0, q1, None, False), (q1, q1, None, True)]

    def hessian(self, p: 'TrajectoryProblem', st: State, mu: np.ndarray) -> List[np.ndarray]:
        q0, q1 = self._psi(st)
        chain = self._chain(st)
        mu = mu[..., None]
        blocks = dynamics.psi_chain_hessian(
            q0, q1, mu * self._grad_psi(p, chain[0]),
            mu[..., None] * np.diag([2.0 * p.step_t2, -2.0, -2.0, -2.0]), chain)
        return [block.reshape(-1, 4, 4) for block in blocks]

    def bounds(self, p: 'TrajectoryProblem') -> Tuple[Bound, Bound]:
        return 0.0, joint_limits.INF


class GoalPosition(Constraint):
    """End-effector position at the last knot minus the goal, eq. (29) with docs/method.md §15."""

    name = 'goal'

    def shape(self, p: 'TrajectoryProblem') -> Tuple[int, ...]:
        return (3,)

    def value(self, p: 'TrajectoryProblem', st: State) -> np.ndarray:
        return kinematics.end_effector_position(p.model, st['x'][-1]) - p.goal_position

    def jacobian_structure(self, p: 'TrajectoryProblem') -> List[JacobianPiece]:
        return [(self.rows[None], p.idx_x[p.knots - 1, p.model.ee_body][None], _GOAL_PATTERN)]

    def jacobian(self, p: 'TrajectoryProblem', st: State) -> List[PieceValues]:
        goal = np.zeros((1, 3, 7))
        goal[0, :, :3] = np.eye(3)
        goal[0, :, 3:] = quat.drotate_dq(st['x'][-1, p.model.ee_body, 3:], p.model.ee_offset)
        return [goal]

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        q = p.idx_x[p.knots - 1, p.model.ee_body, 3:][None]
        return [(q, q, None, True)]

    def hessian(self, p: 'TrajectoryProblem', st: State, mu: np.ndarray) -> List[np.ndarray]:
        return [quat.rotate_hess(p.model.ee_offset, mu)[None]]

    def bounds(self, p: 'TrajectoryProblem') -> Tuple[Bound, Bound]:
        return -p.goal_box, p.goal_box


class GoalAttitude(Constraint):
    """End-effector attitude error ``vec(q_goal* (x) q_ee)`` at the last knot (linear in q)."""

    name = 'goal_rot'

    @staticmethod
    def enabled(p: 'TrajectoryProblem') -> bool:
        return p.orientation_goal

    def shape(self, p: 'TrajectoryProblem') -> Tuple[int, ...]:
        return (3,)

    def value(self, p: 'TrajectoryProblem', st: State) -> np.ndarray:
        return quat.mul(quat.conj(p.goal_orientation), st['x'][-1, p.model.ee_body, 3:])[1:]

    def jacobian_structure(self, p: 'TrajectoryProblem') -> List[JacobianPiece]:
        return [(self.rows[None], p.idx_x[p.knots - 1, p.model.ee_body, 3:][None], None)]

    def jacobian(self, p: 'TrajectoryProblem', st: State) -> List[PieceValues]:
        return [quat.lmat(quat.conj(p.goal_orientation))[None, 1:, :]]

    def bounds(self, p: 'TrajectoryProblem') -> Tuple[Bound, Bound]:
        return -p.goal_box, p.goal_box


class JointAngle(Constraint):
    """
    The angle rows of :mod:`.joint_limits` at k = 2..N-1; (N-2, nj).

    ``cos(theta/2) a . vec(psi_j) - sin(theta/2) s(psi_j)`` with
    ``psi_j = q0* (x) q_p* (x) q_c``: zero iff the angle variable ``theta`` is
    the joint angle modulo 2 pi (the step rows pin the winding).
    """

    name = 'angle'

    def shape(self, p: 'TrajectoryProblem') -> Tuple[int, ...]:
        return (p.knots - 2, p.nj)

    def _args(self, p, st):
        return p.model, st['xp'][2:, :, 3:], st['xc'][2:, :, 3:], st['theta'][2:]

    def _cols(self, p):
        late = np.arange(2, p.knots)
        return (p.parent_idx(late)[..., 3:].reshape(-1, 4),
                p.idx_x[late][:, p.model.joint_child, 3:].reshape(-1, 4),
                p.idx_theta[late].reshape(-1, 1))

    def value(self, p: 'TrajectoryProblem', st: State) -> np.ndarray:
        if 'angle_residual' not in st:
            st['angle_residual'] = joint_limits.angle_residual(
                *self._args(p, st), psi_j=_late_joint_attitudes(p, st)[0])
        return st['angle_residual']

    def jacobian_structure(self, p: 'TrajectoryProblem') -> List[JacobianPiece]:
        rows = self.rows.reshape(-1, 1)
        return [(rows, cols, None) for cols in self._cols(p)]

    def jacobian(self, p: 'TrajectoryProblem', st: State) -> List[PieceValues]:
        psi_j, chain = _late_joint_attitudes(p, st)
        dqp, dqc, dtheta = joint_limits.angle_residual_jacobians(*self._args(p, st), psi_j,
                                                                 chain)
        return [dqp.reshape(-1, 1, 4), dqc.reshape(-1, 1, 4), dtheta.reshape(-1, 1, 1)]

    def hessian_structure(self, p: 'TrajectoryProblem') -> List[HessianPiece]:
        qp, qc, theta = self._cols(p)
        return [(qp, qc, None, False), (theta, qp, None, False), (theta, qc, None, False),
                (theta, theta, None, True)]

    def hessian(self, p: 'TrajectoryProblem', st: State, mu: np.ndarray) -> List[np.ndarray]:
        hpc, htp, htc, htt = joint_limits.angle_residual_hessian(
            *self._args(p, st), mu, self.value(p, st), _late_joint_attitudes(p, st)[1])
        return [hpc.reshape(-1, 4, 4), htp.reshape(-1, 1, 4), htc.reshape(-1, 1, 4),
                htt.reshape(-1, 1, 1)]


class JointStep(Constraint):
    """
    Joint-angle steps ``theta_{k+1} - theta_k``, k = 1..N-2; (N-2, nj) (linear).

    Bounded by the (scaled) velocity limits times h, at most
    :data:`joint_limits.WINDING_STEP`, and 0 on the last interval for a goal
    reached at rest (:func:`joint_limits.step_bounds`).
    """

    name = 'joint_step'

    def shape(self, p: 'TrajectoryProblem') -> Tuple[int, ...]:
        return (p.knots - 2, p.nj)

    def value(self, p: 'TrajectoryProblem', st: State) -> np.ndarray:
        theta = st['theta']
        return theta[2:] - theta[1:-1]

    def jacobian_structure(self, p: 'TrajectoryProblem') -> List[JacobianPiece]:
        rows = self.rows.reshape(-1, 1)
        return [(rows, p.idx_theta[2:].reshape(-1, 1), None),
                (rows, p.idx_theta[1:-1].reshape(-1, 1), None)]

    def jacobian(self, p: 'TrajectoryProblem', st: State) -> List[PieceValues]:
        return [1.0, -1.0]

    def bounds(self, p: 'TrajectoryProblem') -> Tuple[Bound, Bound]:
        return joint_limits.step_bounds(p.model, p.knots, p.h, p.velocity_scaling, p.terminal)


#: The constraint blocks of problem (28), in row order. A new block: a class and a line here.
CONSTRAINTS = (DelResidual, JointConstraint, UnitNorm, AttitudeStep, GoalPosition,
               GoalAttitude, JointAngle, JointStep)
