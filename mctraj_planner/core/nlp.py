# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The maximal-coordinate trajectory optimisation problem (28) for cyipopt.

Decision variables (docs/method.md §14: nothing inert is kept):

- link poses ``x_k`` for knots k = 2..N-1 (0-based); knots 0 and 1 are the
  start state (pose and velocity) and enter as parameters;
- torques ``u_k`` of the actuated joints for k = 0..N-2, held on [t_k, t_{k+1}];
- joint forces ``lambda_k`` for the interior knots k = 1..N-2, each used by
  the DEL residual of its own knot;
- joint angles ``theta_k`` of every joint for k = 2..N-1 (the start angles of
  knots 0 and 1 are parameters), tracked through their winding
  (:mod:`.joint_limits`).

Constraints, in this order: the DEL residual at k = 1..N-2 (eq. 25/41, 6 per
body), the joint constraints at k = 2..N-1 (eq. 22, 5 per joint), unit norms
at k = 2..N-1, attitude steps ``tan^2(max_step/2) s^2 - |v|^2 >= 0`` with
``[s; v] = q_k* (x) q_{k+1}`` for the intervals k = 1..N-2, and the
end-effector goal at the last knot as a box (eq. 29, docs/method.md §15), optionally
with an attitude goal ``vec(q_goal* (x) q_ee)``; then the joint-angle rows
of :mod:`.joint_limits`: the angle rows tying ``theta_k`` to the attitudes at
k = 2..N-1 and the step rows ``theta_{k+1} - theta_k`` for k = 1..N-2, bounded
by the velocity limits (and zero on the last interval for a goal reached at
rest). The URDF position limits bound ``theta``.

The step rows are ours, not the paper's: the midpoint angular velocity
``(2/h) vec(q_k* (x) q_{k+1})`` saturates for large steps, so the discrete
dynamics admit a link "flipping" in one time step (the paper's failure); a
bounded step rules it out, like a velocity limit. The form is homogeneous in
each quaternion, so on its boundary its gradient is tangent to the unit
sphere and independent of the unit-norm rows (``q . q' >= cos`` is not, and
made the Jacobian nearly singular).

Objective (docs/method.md §16-§17): ``sum_k 1/2 w_ee |r_ee,k - r_goal|^2`` over the free
knots, ``sum 1/2 w_vl |(r_{k+1} - r_k)/h|^2 + 1/2 w_va |w_k|^2`` over every
interval and body, ``sum 1/2 w_u |u_k|^2``, and ``w_att (1 - q . q_ref)`` per
free knot and body with ``q_ref`` sign-aligned to the initial guess (so the
term is smooth, and linear in q).

The problem is put together from named pieces, as crocoddyl builds its
problems from cost and residual models: every constraint block is a
:class:`~.constraints.Constraint` and every objective term a
:class:`~.costs.Cost`, each holding
its value, its Jacobian (or gradient) and its Hessian side by side, with the
sparsity of each derivative declared next to the code that fills it.
:data:`.constraints.CONSTRAINTS` and :data:`.costs.COSTS` register them; a
new block is a new class and one line there. The structure is built once per problem: every
piece is registered with its row and column indices and its structural
pattern, and at evaluation the piece values are gathered in registration
order and summed into the unique nonzeros with one ``bincount``. The
callbacks loop over the pieces (a dozen), never over knots or bodies.

One concern, read top to bottom (about 500 lines): the problem class, from
its structure through the callbacks Ipopt calls.
"""

import dataclasses
from typing import Optional, Tuple, TYPE_CHECKING

from mctraj_planner.core import dynamics
from mctraj_planner.core import joint_limits
from mctraj_planner.core import joints
from mctraj_planner.core import kinematics
from mctraj_planner.core import quaternion as quat
from mctraj_planner.core.constraints import CONSTRAINTS
from mctraj_planner.core.constraints import LAST_STAGE
from mctraj_planner.core.costs import PoseObjective
from mctraj_planner.core.deadline import check as deadline_check
from mctraj_planner.core.deadline import Deadline
import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel

# Entries of a sparsity pattern merged between two deadline checks (some 10 ms of work).
FINISH_CHUNK = 2**17


@dataclasses.dataclass(frozen=True)
class CostWeights:
    """Objective weights (robot settings ``cost``)."""

    ee: float = 1.0
    velocity_linear: float = 0.0
    velocity_angular: float = 0.0
    control: float = 0.1
    attitude: float = 0.0


class _Assembler:
    """Sparse triplet assembly: pieces registered once, their values summed by bincount."""

    def __init__(self, n_cols, lower=False):
        self.n_cols = n_cols
        self.lower = lower
        self.shapes = []
        self._sel = []
        self._rows = []
        self._cols = []

    def add(self, rows, cols, pattern=None, symmetric=False):
        """
        Register a piece: a dense block repeated K times.

        Parameters
        ----------
        rows : ndarray of int, shape (K, a)
            Row index of each block row (-1: not a row/variable; dropped).
        cols : ndarray of int, shape (K, b)
            Column (variable) index of each block column (-1: fixed; dropped).
        pattern : ndarray of bool, broadcastable to (K, a, b), optional
            Structural nonzeros of the block.
        symmetric : bool
            Hessian only: rows and cols index the same variables, so only the
            entries on or below the diagonal are kept.

        """
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        k, a = rows.shape
        b = cols.shape[1]
        r = np.broadcast_to(rows[:, :, None], (k, a, b))
        c = np.broadcast_to(cols[:, None, :], (k, a, b))
        keep = (r >= 0) & (c >= 0)
        if pattern is not None:
            keep &= np.broadcast_to(np.asarray(pattern, dtype=bool), (k, a, b))
        if symmetric:
            keep &= r >= c
        sel = np.flatnonzero(keep.ravel())
        r = r.ravel()[sel]
        c = c.ravel()[sel]
        if self.lower:
            r, c = np.maximum(r, c), np.minimum(r, c)
        self.shapes.append((k, a, b))
        self._sel.append(sel)
        self._rows.append(r)
        self._cols.append(c)

    def finish(self, deadline=None, phase='merging the sparsity'):
        """
        Merge the registered entries into the unique nonzeros (``rows``, ``cols``, ``nnz``).

        The entries are merged in buckets of consecutive rows of at most about
        :data:`FINISH_CHUNK` entries each, so the ``deadline``
        (:class:`~.deadline.Deadline`) is checked between steps of bounded
        size whatever the problem's size; the result is that of one
        ``np.unique`` over every key ``row * n_cols + col`` (a bucket's keys
        all precede the next bucket's).
        """
        rows = np.concatenate(self._rows)
        cols = np.concatenate(self._cols)
        del self._rows, self._cols
        per_row = np.bincount(rows)
        row_bucket = (np.cumsum(per_row) - per_row) // FINISH_CHUNK
        n_buckets = int(row_bucket[-1]) + 1 if row_bucket.size else 0
        bucket = row_bucket[rows].astype(np.uint16 if n_buckets <= 2**16 else np.int64)
        # A stable sort of 16-bit keys is a radix sort: linear in the entries.
        order = np.argsort(bucket, kind='stable')
        bounds = np.concatenate([[0], np.cumsum(np.bincount(bucket, minlength=n_buckets))])
        self.inverse = np.empty(rows.size, dtype=np.intp)
        uniq, offset = [], 0
        for b in range(n_buckets):
            deadline_check(deadline, phase)
            entries = order[bounds[b]:bounds[b + 1]]
            keys, inverse = np.unique(rows[entries] * self.n_cols + cols[entries],
                                      return_inverse=True)
            self.inverse[entries] = inverse + offset
            offset += keys.size
            uniq.append(keys)
        uniq = np.concatenate(uniq) if uniq else np.zeros(0, dtype=np.int64)
        self.rows = (uniq // self.n_cols).astype(np.int32)
        self.cols = (uniq % self.n_cols).astype(np.int32)
        self.nnz = uniq.size
        self._bounds = np.concatenate([[0], np.cumsum([sel.size for sel in self._sel])])
        self._entries = np.empty(rows.size)
        self._sources = {}

    def assemble(self, values):
        """
        Sum the piece values (a list in registration order, each broadcastable to (K, a, b)).

        Each piece's selected entries are gathered straight into their slice of
        one preallocated entry vector (a scalar fills it, a smaller array is
        read through a cached index instead of being broadcast first), and
        ``bincount`` sums the entries into the nonzeros in registration
        order: the sums, bit for bit, of gathering every piece and
        concatenating.
        """
        if len(values) != len(self.shapes):
            raise ValueError(f'{len(values)} block values for {len(self.shapes)} pieces')
        entries = self._entries
        bounds = self._bounds
        for i, value in enumerate(values):
            out = entries[bounds[i]:bounds[i + 1]]
            value = np.asarray(value, dtype=float)
            if value.ndim == 0:
                out[...] = value
            elif value.shape == self.shapes[i]:
                np.take(value.reshape(-1), self._sel[i], out=out)
            else:
                np.take(value.reshape(-1), self._source(i, value.shape), out=out)
        return np.bincount(self.inverse, weights=entries, minlength=self.nnz)

    def _source(self, i, shape):
        """Flat indices into a value of ``shape`` that piece ``i`` broadcasts (cached)."""
        key = (i, shape)
        if key not in self._sources:
            flat = np.arange(int(np.prod(shape))).reshape(shape)
            self._sources[key] = np.broadcast_to(flat, self.shapes[i]).reshape(-1)[self._sel[i]]
        return self._sources[key]


class TrajectoryProblem(PoseObjective):
    """
    Problem (28) for one robot and shape; its structure is built once.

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
    deadline : Deadline, optional
        Checked between the steps of building the structure
        (:mod:`.deadline`): a request out of time stops here with ``TIMEOUT``.

    Per-solve data (start state, goal, reference attitudes, tolerance) are
    set with :meth:`set_parameters` without touching the structure. The
    constraint blocks (:data:`.constraints.CONSTRAINTS`) are in :attr:`blocks`,
    the cost terms (:data:`.costs.COSTS`) in :attr:`terms`.

    """

    def __init__(self, model: 'MechanismModel', knots: int, h: float, weights: CostWeights,
                 orientation_goal: bool = False, deadline: Optional[Deadline] = None) -> None:
        super().__init__(model, knots, h, weights, orientation_goal)
        n = self.knots
        self._deadline = deadline
        nb, nj, nu = model.nb, model.nj, model.nu
        self.nb, self.nj, self.nu = nb, nj, nu
        # Variable index maps; -1 marks the fixed start knots 0 and 1.
        nx = (n - 2) * nb * 7
        self.idx_x = np.full((n, nb, 7), -1, dtype=np.int64)
        self.idx_x[2:] = np.arange(nx).reshape(n - 2, nb, 7)
        self.idx_u = nx + np.arange((n - 1) * nu).reshape(n - 1, nu)
        self.idx_lam = nx + (n - 1) * nu + np.arange((n - 2) * nj * 5).reshape(n - 2, nj, 5)
        self.n = nx + (n - 1) * nu + (n - 2) * nj * 5
        # Joint angles; -1 marks the start angles (parameters) of knots 0 and 1.
        self.idx_theta = np.full((n, nj), -1, dtype=np.int64)
        self.idx_theta[2:] = self.n + np.arange((n - 2) * nj).reshape(n - 2, nj)
        self.n += (n - 2) * nj
        self.act = dynamics.actuation_matrix(model)
        # Constraint rows, numbered block after block.
        self.blocks = [block() for block in CONSTRAINTS if block.enabled(self)]
        offset = 0
        for block in self.blocks:
            size = int(np.prod(block.shape(self)))
            block.rows = offset + np.arange(size).reshape(block.shape(self))
            offset += size
        self.m = offset
        rows = {block.name: block.rows for block in self.blocks}
        self.row_del, self.row_joint = rows['del'], rows['joint']
        self.row_norm, self.row_step = rows['norm'], rows['step']
        self.row_goal = np.concatenate([rows['goal']] + (
            [rows['goal_rot']] if self.orientation_goal else []))
        self.row_angle, self.row_joint_step = rows['angle'], rows['joint_step']
        self._build_structure()
        self._deadline = None
        self._cache_key = None
        self.x_start = None

    # ------------------------------------------------------------------ structure

    def parent_idx(self, knots: np.ndarray) -> np.ndarray:
        """Pose columns of each joint's parent (-1 for the world); (len, nj, 7)."""
        pad = np.concatenate([self.idx_x[knots], np.full((len(knots), 1, 7), -1)], axis=1)
        return pad[:, self.model.joint_parent]

    def parent_rows(self, rows: np.ndarray) -> np.ndarray:
        """Rows (K, nb, c) of each joint's parent body (-1 for the world); (K, nj, c)."""
        pad = np.concatenate([rows, np.full(rows.shape[:1] + (1,) + rows.shape[2:], -1)],
                             axis=1)
        return pad[:, self.model.joint_parent]

    def _build_structure(self):
        """
        Register every block's Jacobian and Hessian pieces, in block order.

        Hessian pieces are summed stage by stage (``Constraint.hessian_stage``;
        cost terms are in the last stage), in block order within a stage.
        Floating-point sums depend on their order, and Ipopt's iterates on
        the last bits: the stages keep the order with which the benchmark
        figures were measured (the discrete Lagrangian and joint rows first).
        """
        phase = f'building the problem structure ({self.knots} knots)'
        self.jac = _Assembler(self.n)
        self.hess = _Assembler(self.n, lower=True)
        for block in self.blocks:
            for rows, cols, pattern in block.jacobian_structure(self):
                deadline_check(self._deadline, phase)
                self.jac.add(rows, cols, pattern)
        pieces = []  # (stage, registration index, piece)
        for block in self.blocks:
            structure = block.hessian_structure(self)
            stages = np.broadcast_to(block.hessian_stage, (len(structure),))
            pieces += [(int(stage), len(pieces) + i, piece)
                       for i, (stage, piece) in enumerate(zip(stages, structure))]
        for term in self.terms:
            structure = term.hessian_structure(self)
            term.n_hessian = len(structure)
            pieces += [(LAST_STAGE, len(pieces) + i, piece) for i, piece in enumerate(structure)]
        pieces.sort(key=lambda item: item[:2])
        for *_, piece in pieces:
            deadline_check(self._deadline, phase)
            self.hess.add(*piece)
        # hessian() lists the values in registration order; this is their summation order.
        self._hess_order = [index for _, index, _ in pieces]
        self.jac.finish(self._deadline, phase)
        self.hess.finish(self._deadline, phase)

    # ------------------------------------------------------------------ parameters

    def set_parameters(self, x_start: ArrayLike, goal_position: ArrayLike,
                       goal_tolerance: float, goal_orientation: Optional[ArrayLike] = None,
                       q_ref: Optional[ArrayLike] = None, max_step: float = np.pi / 2,
                       constr_viol_tol: float = 1e-6, theta_start: Optional[ArrayLike] = None,
                       terminal: str = joint_limits.DEFAULT_TERMINAL,
                       velocity_scaling: float = 1.0) -> None:
        """
        Set the per-solve data.

        Parameters
        ----------
        x_start : array_like, shape (2, nb, 7)
            The fixed knots 0 and 1.
        goal_position : array_like, shape (3,)
            End-effector target.
        goal_tolerance : float
            Euclidean end-effector tolerance; each component gets a box of
            ``goal_tolerance / sqrt(3)`` so the distance is within it.
        goal_orientation : array_like, shape (4,), optional
            Required iff the problem was built with ``orientation_goal``.
        q_ref : array_like, shape (N, nb, 4), optional
            Reference attitudes of the attitude cost.
        max_step : float
            Largest attitude change of any body between two knots, rad.
        constr_viol_tol : float
            Ipopt's constraint tolerance, kept out of the goal box.
        theta_start : array_like, shape (2, nj), optional
            Joint angles of the fixed knots 0 and 1, as given (never wrapped);
            default: read from ``x_start`` in [-pi, pi).
        terminal : str
            ``'rest'`` (the last step rows are 0) or ``'free'``.
        velocity_scaling : float
            ``max_velocity_scaling`` in (0, 1] applied to the URDF velocity limits.

        """
        self.x_start = np.array(x_start, dtype=float)
        self.theta_start = (kinematics.joint_angles(self.model, self.x_start)
                            if theta_start is None else np.array(theta_start, dtype=float))
        self.terminal = joint_limits.check_terminal(terminal)
        self.velocity_scaling = joint_limits.check_velocity_scaling(velocity_scaling)
        self.goal_position = np.array(goal_position, dtype=float)
        self.goal_tolerance = float(goal_tolerance)
        self.max_step = float(max_step)
        self.step_t2 = np.tan(0.5 * self.max_step) ** 2
        self.constr_viol_tol = float(constr_viol_tol)
        self.goal_box = max(self.goal_tolerance / np.sqrt(3.0) - self.constr_viol_tol,
                            0.5 * self.goal_tolerance / np.sqrt(3.0))
        self.goal_orientation = (None if goal_orientation is None
                                 else np.array(goal_orientation, dtype=float))
        if self.orientation_goal and self.goal_orientation is None:
            raise ValueError('this problem needs a goal orientation')
        n = self.knots
        self.q_ref = (np.tile(quat.IDENTITY, (n, self.nb, 1)) if q_ref is None
                      else np.array(q_ref, dtype=float))
        self._cache_key = None

    def bounds(self, effort_limit: np.ndarray
               ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """
        Variable and constraint bounds ``(lb, ub, cl, cu)``.

        Torques are bounded by the URDF effort limits; each constraint block
        gives its own bounds (``Constraint.bounds``). The goal rows are a
        box of half-width ``tol / sqrt(3) - constr_viol_tol`` per component,
        so that the Euclidean error stays within ``tol`` even at Ipopt's
        allowed violation. The step rows keep every body's turn between two
        knots within ``max_step``. The joint angles stay within the URDF
        position limits (continuous joints: unbounded).
        """
        lb, ub = joint_limits.variable_bounds(self.model, self.n, self.idx_u,
                                              self.idx_theta[2:], effort_limit)
        cl = np.zeros(self.m)
        cu = np.zeros(self.m)
        for block in self.blocks:
            cl[block.rows], cu[block.rows] = block.bounds(self)
        return lb, ub, cl, cu

    def variable_scaling(self) -> np.ndarray:
        """
        Ipopt's variable scaling, shape (n,): torques and forces as impulses.

        Torques and joint forces enter the DEL residual multiplied by h, the
        poses with ``m / h``; scaling both by h lets the solver work with the
        impulses ``h u`` and ``h lambda``, of the size of the pose changes they
        cause. Measured here: the arm reach took 17-26 instead of 44-167
        iterations, the acrobot 83 instead of 179.
        """
        scale = np.ones(self.n)
        scale[self.idx_u] = self.h
        scale[self.idx_lam] = self.h
        return scale

    # ------------------------------------------------------------------ packing

    def pack(self, x: np.ndarray, u: np.ndarray, lam: np.ndarray,
             theta: Optional[np.ndarray] = None) -> np.ndarray:
        """
        Decision vector from poses (N, nb, 7), torques (N-1, nu), forces (N-2, nj, 5).

        ``theta`` (N, nj): joint angles; default: read from the poses and
        unwrapped from the start angles (:func:`kinematics.joint_angles`).
        """
        if theta is None:
            theta = kinematics.joint_angles(self.model, x, reference=self.theta_start[0])
        z = np.empty(self.n)
        z[self.idx_x[2:].ravel()] = np.asarray(x)[2:].ravel()
        z[self.idx_u.ravel()] = np.asarray(u).ravel()
        z[self.idx_lam.ravel()] = np.asarray(lam).ravel()
        z[self.idx_theta[2:].ravel()] = np.asarray(theta)[2:].ravel()
        return z

    def angles(self, z: np.ndarray) -> np.ndarray:
        """Joint-angle variables with the start angles; (N, nj)."""
        theta = np.empty((self.knots, self.nj))
        theta[:2] = self.theta_start
        theta[2:] = z[self.idx_theta[2:]]
        return theta

    def unpack(self, z: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Inverse of :meth:`pack`; the poses include the fixed start knots."""
        x = np.empty((self.knots, self.nb, 7))
        x[:2] = self.x_start
        x[2:] = z[self.idx_x[2:]]
        return x, z[self.idx_u], z[self.idx_lam]

    def _state(self, z):
        """Quantities shared by the callbacks at one point, computed once."""
        key = z.tobytes()
        if key != self._cache_key:
            x, u, lam = self.unpack(z)
            xp, xc = joints.parent_child_poses(self.model, x)
            self._st = {'x': x, 'u': u, 'lam': lam, 'xp': xp, 'xc': xc,
                        'theta': self.angles(z)}
            self._cache_key = key
        return self._st

    # ------------------------------------------------------------------ functions

    def gradient(self, z: np.ndarray) -> np.ndarray:
        """Objective gradient, shape (n,): :meth:`pose_gradient` at the pose variables."""
        gx, gu = self.pose_gradient(self._state(z))
        g = np.zeros(self.n)
        g[self.idx_x[2:].ravel()] = gx[2:].ravel()
        g[self.idx_u.ravel()] = gu.ravel()
        return g

    def constraints(self, z: np.ndarray) -> np.ndarray:
        """Constraint values, shape (m,), in row order."""
        st = self._state(z)
        c = np.empty(self.m)
        for block in self.blocks:
            c[block.rows.ravel()] = np.ravel(block.value(self, st))
        return c

    def jacobianstructure(self) -> Tuple[np.ndarray, np.ndarray]:
        """``(rows, cols)`` of the constraint Jacobian, computed once."""
        return self.jac.rows, self.jac.cols

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        """Constraint Jacobian values in :meth:`jacobianstructure` order."""
        st = self._state(z)
        return self.jac.assemble([value for block in self.blocks
                                  for value in block.jacobian(self, st)])

    def hessianstructure(self) -> Tuple[np.ndarray, np.ndarray]:
        """``(rows, cols)`` of the lower triangle of the Lagrangian Hessian."""
        return self.hess.rows, self.hess.cols

    def hessian(self, z: np.ndarray, lagrange: np.ndarray, obj_factor: float) -> np.ndarray:
        """Lower-triangle values of ``obj_factor * d2f + sum lagrange_i d2c_i``."""
        st = self._state(z)
        values = []
        for block in self.blocks:
            values += block.hessian(self, st, lagrange[block.rows])
        for term in self.terms:
            w = float(getattr(self.weights, term.weight))
            values += term.hessian(self, st, w, obj_factor) if w else [0.0] * term.n_hessian
        return self.hess.assemble([values[index] for index in self._hess_order])
