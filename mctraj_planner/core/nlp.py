# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The maximal-coordinate trajectory optimisation problem (28) for cyipopt.

Decision variables (docs/method.md §14: nothing inert is kept):

- link poses ``x_k`` for knots k = 2..N-1 (0-based); knots 0 and 1 are the
  start state (pose and velocity) and enter as parameters;
- torques ``u_k`` of the actuated joints for k = 0..N-2, held on [t_k, t_{k+1}];
- joint forces ``lambda_k`` for the interior knots k = 1..N-2, each used by
  the DEL residual of its own knot.

Constraints, in this order: the DEL residual at k = 1..N-2 (eq. 25/41, 6 per
body), the joint constraints at k = 2..N-1 (eq. 22, 5 per joint), unit norms
at k = 2..N-1, attitude steps ``tan^2(max_step/2) s^2 - |v|^2 >= 0`` with
``[s; v] = q_k* (x) q_{k+1}`` for the intervals k = 1..N-2, and the
end-effector goal at the last knot as a box (eq. 29, docs/method.md §15), optionally
with an attitude goal ``vec(q_goal* (x) q_ee)``.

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

The Jacobian and the lower triangle of the Hessian of the Lagrangian are
assembled from the dense blocks of :mod:`.dynamics`: every block type is
registered once with its row and column indices and its structural pattern;
at evaluation the block values are gathered in registration order and summed
into the unique nonzeros with one ``bincount``.
"""

import dataclasses

from mctraj_planner.core import dynamics
from mctraj_planner.core import mechanism
from mctraj_planner.core import quaternion as quat
from mctraj_planner.core.quaternion import T
import numpy as np

INF = 1e19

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
_EYE3 = np.eye(3, dtype=bool)


@dataclasses.dataclass(frozen=True)
class CostWeights:
    """Objective weights (robot settings ``cost``)."""

    ee: float = 1.0
    velocity_linear: float = 0.0
    velocity_angular: float = 0.0
    control: float = 0.1
    attitude: float = 0.0


class _Assembler:
    """Sparse triplet assembly: blocks registered once, values summed by bincount."""

    def __init__(self, n_cols, lower=False):
        self.n_cols = n_cols
        self.lower = lower
        self.terms = []
        self._rows = []
        self._cols = []

    def add(self, name, rows, cols, pattern=None, symmetric=False):
        """
        Register a block type.

        Parameters
        ----------
        name : str
            Key of the block values passed to :meth:`assemble`.
        rows : ndarray of int, shape (K, a)
            Row index of each block row (-1: not a row/variable; dropped).
        cols : ndarray of int, shape (K, b)
            Column (variable) index of each block column (-1: fixed; dropped).
        pattern : ndarray of bool, shape (a, b), optional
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
            keep &= np.asarray(pattern, dtype=bool)[None]
        if symmetric:
            keep &= r >= c
        sel = np.flatnonzero(keep.ravel())
        r = r.ravel()[sel]
        c = c.ravel()[sel]
        if self.lower:
            r, c = np.maximum(r, c), np.minimum(r, c)
        self.terms.append((name, (k, a, b), sel))
        self._rows.append(r)
        self._cols.append(c)

    def finish(self):
        rows = np.concatenate(self._rows)
        cols = np.concatenate(self._cols)
        key = rows * self.n_cols + cols
        uniq, self.inverse = np.unique(key, return_inverse=True)
        self.rows = (uniq // self.n_cols).astype(np.int32)
        self.cols = (uniq % self.n_cols).astype(np.int32)
        self.nnz = uniq.size
        del self._rows, self._cols

    def assemble(self, values):
        """Sum the block values (name -> array broadcastable to (K, a, b))."""
        parts = [np.broadcast_to(values[name], shape).reshape(-1)[sel]
                 for name, shape, sel in self.terms]
        return np.bincount(self.inverse, weights=np.concatenate(parts), minlength=self.nnz)


class TrajectoryProblem:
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

    Per-solve data (start state, goal, reference attitudes, tolerance) are
    set with :meth:`set_parameters` without touching the structure.

    """

    def __init__(self, model, knots, h, weights, orientation_goal=False):
        if knots < 3:
            raise ValueError('knots must be >= 3')
        self.model = model
        self.knots = n = int(knots)
        self.h = float(h)
        self.weights = weights
        self.orientation_goal = bool(orientation_goal)
        nb, nj, nu = model.nb, model.nj, model.nu
        self.nb, self.nj, self.nu = nb, nj, nu
        # Variable index maps; -1 marks the fixed start knots.
        nx = (n - 2) * nb * 7
        self.idx_x = np.full((n, nb, 7), -1, dtype=np.int64)
        self.idx_x[2:] = np.arange(nx).reshape(n - 2, nb, 7)
        self.idx_u = nx + np.arange((n - 1) * nu).reshape(n - 1, nu)
        self.idx_lam = nx + (n - 1) * nu + np.arange((n - 2) * nj * 5).reshape(n - 2, nj, 5)
        self.n = nx + (n - 1) * nu + (n - 2) * nj * 5
        # Constraint index maps.
        self.row_del = np.arange((n - 2) * nb * 6).reshape(n - 2, nb, 6)
        off = self.row_del.size
        self.row_joint = off + np.arange((n - 2) * nj * 5).reshape(n - 2, nj, 5)
        off += self.row_joint.size
        self.row_norm = off + np.arange((n - 2) * nb).reshape(n - 2, nb)
        off += self.row_norm.size
        self.row_step = off + np.arange((n - 2) * nb).reshape(n - 2, nb)
        off += self.row_step.size
        n_goal = 6 if self.orientation_goal else 3
        self.row_goal = off + np.arange(n_goal)
        self.m = off + n_goal
        self.act = dynamics.actuation_matrix(model)
        self._build_jacobian()
        self._build_hessian()
        self._cache_key = None
        self.x_start = None

    # ------------------------------------------------------------------ structure

    def _parent_idx(self, knots):
        """Pose columns of each joint's parent (-1 for the world); (len, nj, 7)."""
        pad = np.concatenate([self.idx_x[knots], np.full((len(knots), 1, 7), -1)], axis=1)
        return pad[:, self.model.joint_parent]

    def _parent_rows(self):
        pad = np.concatenate([self.row_del, np.full((self.knots - 2, 1, 6), -1)], axis=1)
        return pad[:, self.model.joint_parent]

    def _build_jacobian(self):
        n, nb = self.knots, self.nb
        mdl = self.model
        a = _Assembler(self.n)
        rows = self.row_del.reshape(-1, 6)
        interior = np.arange(1, n - 1)
        a.add('d2_dx1', rows, self.idx_x[interior - 1].reshape(-1, 7), _DLT_PATTERN)
        a.add('d2_dx2', rows, self.idx_x[interior].reshape(-1, 7), _DLT_PATTERN)
        a.add('d1_dx1', rows, self.idx_x[interior].reshape(-1, 7), _DLT_PATTERN)
        a.add('d1_dx2', rows, self.idx_x[interior + 1].reshape(-1, 7), _DLT_PATTERN)
        # Actuation: one block per (knot, body) with that body's pattern.
        act_pattern = np.abs(self.act) > 0
        for b in range(nb):
            a.add(f'act_prev_{b}', self.row_del[:, b], self.idx_u[interior - 1], act_pattern[b])
            a.add(f'act_next_{b}', self.row_del[:, b], self.idx_u[interior], act_pattern[b])
        prow = self._parent_rows().reshape(-1, 6)
        crow = self.row_del[:, mdl.joint_child].reshape(-1, 6)
        pcol = self._parent_idx(interior).reshape(-1, 7)
        ccol = self.idx_x[interior][:, mdl.joint_child].reshape(-1, 7)
        lcol = self.idx_lam.reshape(-1, 5)
        a.add('wp_dxp', prow, pcol, _ROT_PATTERN)
        a.add('wp_dxc', prow, ccol, _ROT_PATTERN)
        a.add('wc_dxp', crow, pcol, _ROT_PATTERN)
        a.add('wc_dxc', crow, ccol, _ROT_PATTERN)
        a.add('wp_dlam', prow, lcol, _WLAM_PATTERN)
        a.add('wc_dlam', crow, lcol, _WLAM_PATTERN)
        late = np.arange(2, n)
        jrow = self.row_joint.reshape(-1, 5)
        a.add('jc_dxp', jrow, self._parent_idx(late).reshape(-1, 7), _JOINT_PATTERN)
        a.add('jc_dxc', jrow, self.idx_x[late][:, mdl.joint_child].reshape(-1, 7),
              _JOINT_PATTERN)
        a.add('norm', self.row_norm.reshape(-1, 1), self.idx_x[late][:, :, 3:].reshape(-1, 4))
        srow = self.row_step.reshape(-1, 1)
        a.add('step_q0', srow, self.idx_x[1:-1, :, 3:].reshape(-1, 4))
        a.add('step_q1', srow, self.idx_x[2:, :, 3:].reshape(-1, 4))
        ee_cols = self.idx_x[n - 1, mdl.ee_body][None]
        a.add('goal', self.row_goal[None, :3], ee_cols, _GOAL_PATTERN)
        if self.orientation_goal:
            a.add('goal_rot', self.row_goal[None, 3:], ee_cols[:, 3:])
        a.finish()
        self.jac = a

    def _build_hessian(self):
        n = self.knots
        mdl = self.model
        a = _Assembler(self.n, lower=True)
        ix = self.idx_x
        q_all0 = ix[:-1, :, 3:].reshape(-1, 4)
        q_all1 = ix[1:, :, 3:].reshape(-1, 4)
        a.add('dlt_h11', q_all0, q_all0, symmetric=True)
        a.add('dlt_h12', q_all0, q_all1)
        a.add('dlt_h22', q_all1, q_all1, symmetric=True)
        late = np.arange(2, n)
        qp = self._parent_idx(late)[..., 3:].reshape(-1, 4)
        qc = ix[late][:, mdl.joint_child, 3:].reshape(-1, 4)
        a.add('jc_hpp', qp, qp, symmetric=True)
        a.add('jc_hpc', qp, qc)
        a.add('jc_hcc', qc, qc, symmetric=True)
        interior = np.arange(1, n - 1)
        qp = self._parent_idx(interior)[..., 3:].reshape(-1, 4)
        qc = ix[interior][:, mdl.joint_child, 3:].reshape(-1, 4)
        lam = self.idx_lam.reshape(-1, 5)
        a.add('w_hpp', qp, qp, symmetric=True)
        a.add('w_hpc', qp, qc)
        a.add('w_hcc', qc, qc, symmetric=True)
        a.add('w_hlp', lam, qp)
        a.add('w_hlc', lam, qc)
        qn = ix[late][:, :, 3:].reshape(-1, 4)
        a.add('norm', qn, qn, np.eye(4, dtype=bool), symmetric=True)
        q_prev = ix[1:-1, :, 3:].reshape(-1, 4)
        a.add('step_11', q_prev, q_prev, symmetric=True)
        a.add('step_12', q_prev, qn)
        a.add('step_22', qn, qn, symmetric=True)
        ee = ix[late, mdl.ee_body]
        a.add('goal', ee[-1:, 3:], ee[-1:, 3:], symmetric=True)
        a.add('cost_ee', ee, ee, symmetric=True)
        r0 = ix[:-1, :, :3].reshape(-1, 3)
        r1 = ix[1:, :, :3].reshape(-1, 3)
        a.add('cost_vl_00', r0, r0, _EYE3, symmetric=True)
        a.add('cost_vl_01', r0, r1, _EYE3)
        a.add('cost_vl_11', r1, r1, _EYE3, symmetric=True)
        a.add('cost_va_11', q_all0, q_all0, symmetric=True)
        a.add('cost_va_12', q_all0, q_all1)
        a.add('cost_va_22', q_all1, q_all1, symmetric=True)
        u = self.idx_u.reshape(-1, self.nu)
        a.add('cost_u', u, u, np.eye(self.nu, dtype=bool), symmetric=True)
        a.finish()
        self.hess = a

    # ------------------------------------------------------------------ parameters

    def set_parameters(self, x_start, goal_position, goal_tolerance, goal_orientation=None,
                       q_ref=None, max_step=np.pi / 2, constr_viol_tol=1e-6):
        """
        Set the per-solve data.

        Parameters
        ----------
        x_start : ndarray, shape (2, nb, 7)
            The fixed knots 0 and 1.
        goal_position : ndarray, shape (3,)
            End-effector target.
        goal_tolerance : float
            Euclidean end-effector tolerance; each component gets a box of
            ``goal_tolerance / sqrt(3)`` so the distance is within it.
        goal_orientation : ndarray, shape (4,), optional
            Required iff the problem was built with ``orientation_goal``.
        q_ref : ndarray, shape (N, nb, 4), optional
            Reference attitudes of the attitude cost.
        max_step : float
            Largest attitude change of any body between two knots, rad.
        constr_viol_tol : float
            Ipopt's constraint tolerance, kept out of the goal box.

        """
        self.x_start = np.array(x_start, dtype=float)
        self.goal_position = np.array(goal_position, dtype=float)
        self.goal_tolerance = float(goal_tolerance)
        self.max_step = float(max_step)
        self.constr_viol_tol = float(constr_viol_tol)
        self.goal_orientation = (None if goal_orientation is None
                                 else np.array(goal_orientation, dtype=float))
        if self.orientation_goal and self.goal_orientation is None:
            raise ValueError('this problem needs a goal orientation')
        n = self.knots
        self.q_ref = (np.tile(quat.IDENTITY, (n, self.nb, 1)) if q_ref is None
                      else np.array(q_ref, dtype=float))
        self._cache_key = None

    def bounds(self, effort_limit):
        """
        Variable and constraint bounds ``(lb, ub, cl, cu)``.

        Torques are bounded by the URDF effort limits. The goal rows are a box
        of half-width ``tol / sqrt(3) - constr_viol_tol`` per component, so
        that the Euclidean error stays within ``tol`` even at Ipopt's allowed
        violation. The step rows keep every body's turn between two knots
        within ``max_step`` (see :meth:`_step_value`).
        """
        lb = np.full(self.n, -INF)
        ub = np.full(self.n, INF)
        lim = np.where(np.isfinite(effort_limit), effort_limit, INF)
        lb[self.idx_u] = -lim
        ub[self.idx_u] = lim
        cl = np.zeros(self.m)
        cu = np.zeros(self.m)
        box = max(self.goal_tolerance / np.sqrt(3.0) - self.constr_viol_tol,
                  0.5 * self.goal_tolerance / np.sqrt(3.0))
        cl[self.row_goal] = -box
        cu[self.row_goal] = box
        cl[self.row_step] = 0.0
        cu[self.row_step] = INF
        return lb, ub, cl, cu

    def variable_scaling(self):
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

    def pack(self, x, u, lam):
        """Decision vector from poses (N, nb, 7), torques (N-1, nu), forces (N-2, nj, 5)."""
        z = np.empty(self.n)
        z[self.idx_x[2:].ravel()] = np.asarray(x)[2:].ravel()
        z[self.idx_u.ravel()] = np.asarray(u).ravel()
        z[self.idx_lam.ravel()] = np.asarray(lam).ravel()
        return z

    def unpack(self, z):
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
            xp, xc = dynamics.parent_child_poses(self.model, x)
            self._st = {'x': x, 'u': u, 'lam': lam, 'xp': xp, 'xc': xc}
            self._cache_key = key
        return self._st

    # ------------------------------------------------------------------ functions

    def _ee_error(self, x):
        """End-effector error of the free knots; (N-2, 3)."""
        return mechanism.end_effector_position(self.model, x[2:]) - self.goal_position

    def objective(self, z):
        """Objective value (a float)."""
        st = self._state(z)
        x, u = st['x'], st['u']
        w = self.weights
        e = self._ee_error(x)
        f = 0.5 * w.ee * np.sum(e * e) + 0.5 * w.control * np.sum(u * u)
        if w.velocity_linear:
            dr = (x[1:, :, :3] - x[:-1, :, :3]) / self.h
            f += 0.5 * w.velocity_linear * np.sum(dr * dr)
        if w.velocity_angular:
            v = dynamics.relative_attitude(x[:-1, :, 3:], x[1:, :, 3:])[..., 1:]
            f += 0.5 * w.velocity_angular * (4.0 / self.h ** 2) * np.sum(v * v)
        if w.attitude:
            f += w.attitude * np.sum(1.0 - np.sum(x[2:, :, 3:] * self.q_ref[2:], axis=-1))
        return float(f)

    def gradient(self, z):
        """Objective gradient, shape (n,)."""
        st = self._state(z)
        x, u = st['x'], st['u']
        w = self.weights
        mdl = self.model
        gx = np.zeros_like(x)
        e = self._ee_error(x)
        q_ee = x[2:, mdl.ee_body, 3:]
        gx[2:, mdl.ee_body, :3] += w.ee * e
        gx[2:, mdl.ee_body, 3:] += w.ee * np.einsum(
            'kij,ki->kj', quat.drotate_dq(q_ee, mdl.ee_offset), e)
        if w.velocity_linear:
            dr = w.velocity_linear * (x[1:, :, :3] - x[:-1, :, :3]) / self.h ** 2
            gx[1:, :, :3] += dr
            gx[:-1, :, :3] -= dr
        if w.velocity_angular:
            q0, q1 = x[:-1, :, 3:], x[1:, :, 3:]
            gpsi = self._va_grad_psi(q0, q1)
            gx[:-1, :, 3:] += np.einsum('...ij,...i->...j', quat.rmat(q1) @ T, gpsi)
            gx[1:, :, 3:] += np.einsum('...ij,...j->...i', quat.lmat(q0), gpsi)
        if w.attitude:
            gx[2:, :, 3:] -= w.attitude * self.q_ref[2:]
        g = np.zeros(self.n)
        g[self.idx_x[2:].ravel()] = gx[2:].ravel()
        g[self.idx_u.ravel()] = w.control * u.ravel()
        return g

    def _va_grad_psi(self, q0, q1):
        psi = dynamics.relative_attitude(q0, q1)
        psi[..., 0] = 0.0
        return self.weights.velocity_angular * (4.0 / self.h ** 2) * psi

    def _step_value(self, x):
        """``tan^2(max_step/2) s^2 - |v|^2`` of ``psi = q_k* (x) q_{k+1}``; (N-2, nb)."""
        psi = dynamics.relative_attitude(x[1:-1, :, 3:], x[2:, :, 3:])
        t2 = np.tan(0.5 * self.max_step) ** 2
        return t2 * psi[..., 0] ** 2 - np.sum(psi[..., 1:] ** 2, axis=-1)

    def _step_grad_psi(self, psi):
        t2 = np.tan(0.5 * self.max_step) ** 2
        grad = -2.0 * psi
        grad[..., 0] = 2.0 * t2 * psi[..., 0]
        return grad

    def constraints(self, z):
        """Constraint values, shape (m,), in row order."""
        st = self._state(z)
        x, u, lam = st['x'], st['u'], st['lam']
        mdl = self.model
        c = np.empty(self.m)
        c[self.row_del.ravel()] = dynamics.del_residual(mdl, x, u, lam, self.h).ravel()
        c[self.row_joint.ravel()] = dynamics.joint_constraint(
            mdl, st['xp'][2:], st['xc'][2:]).ravel()
        c[self.row_norm.ravel()] = dynamics.unit_norm(x[2:, :, 3:]).ravel()
        c[self.row_step.ravel()] = self._step_value(x).ravel()
        c[self.row_goal[:3]] = mechanism.end_effector_position(mdl, x[-1]) - self.goal_position
        if self.orientation_goal:
            c[self.row_goal[3:]] = quat.mul(quat.conj(self.goal_orientation),
                                            x[-1, mdl.ee_body, 3:])[1:]
        return c

    def jacobianstructure(self):
        """``(rows, cols)`` of the constraint Jacobian, computed once."""
        return self.jac.rows, self.jac.cols

    def jacobian(self, z):
        """Constraint Jacobian values in :meth:`jacobianstructure` order."""
        st = self._state(z)
        x, lam = st['x'], st['lam']
        mdl = self.model
        h = self.h
        d1_dx1, d1_dx2, d2_dx1, d2_dx2 = dynamics.dlt_jacobians(mdl, x[:-1], x[1:], h)
        vals = {'d2_dx1': d2_dx1[:-1].reshape(-1, 6, 7), 'd2_dx2': d2_dx2[:-1].reshape(-1, 6, 7),
                'd1_dx1': d1_dx1[1:].reshape(-1, 6, 7), 'd1_dx2': d1_dx2[1:].reshape(-1, 6, 7)}
        half = 0.5 * h * self.act
        for b in range(self.nb):
            vals[f'act_prev_{b}'] = half[b]
            vals[f'act_next_{b}'] = half[b]
        wj = dynamics.joint_wrench_jacobians(mdl, st['xp'][1:-1], st['xc'][1:-1], lam)
        for name, block in zip(('wp_dxp', 'wp_dxc', 'wc_dxp', 'wc_dxc', 'wp_dlam', 'wc_dlam'),
                               wj):
            vals[name] = h * block.reshape((-1,) + block.shape[-2:])
        dp, dc = dynamics.joint_constraint_jacobians(mdl, st['xp'][2:], st['xc'][2:])
        vals['jc_dxp'] = dp.reshape(-1, 5, 7)
        vals['jc_dxc'] = dc.reshape(-1, 5, 7)
        vals['norm'] = 2.0 * x[2:, :, 3:].reshape(-1, 1, 4)
        q0, q1 = x[1:-1, :, 3:], x[2:, :, 3:]
        grad = self._step_grad_psi(dynamics.relative_attitude(q0, q1))
        vals['step_q0'] = np.einsum('...i,...ij->...j', grad, quat.rmat(q1) @ T).reshape(-1, 1, 4)
        vals['step_q1'] = np.einsum('...i,...ji->...j', grad, quat.lmat(q0)).reshape(-1, 1, 4)
        q_ee = x[-1, mdl.ee_body, 3:]
        goal = np.zeros((1, 3, 7))
        goal[0, :, :3] = np.eye(3)
        goal[0, :, 3:] = quat.drotate_dq(q_ee, mdl.ee_offset)
        vals['goal'] = goal
        if self.orientation_goal:
            vals['goal_rot'] = quat.lmat(quat.conj(self.goal_orientation))[None, 1:, :]
        return self.jac.assemble(vals)

    def hessianstructure(self):
        """``(rows, cols)`` of the lower triangle of the Lagrangian Hessian."""
        return self.hess.rows, self.hess.cols

    def hessian(self, z, lagrange, obj_factor):
        """Lower-triangle values of ``obj_factor * d2f + sum lagrange_i d2c_i``."""
        st = self._state(z)
        x, lam = st['x'], st['lam']
        mdl = self.model
        h = self.h
        n, nb = self.knots, self.nb
        mu_del = np.zeros((n, nb, 6))
        mu_del[1:-1] = lagrange[self.row_del]
        h11, h12, h22 = dynamics.dlt_hessian(mdl, x[:-1], x[1:], h, mu_del[:-1], mu_del[1:])
        vals = {'dlt_h11': h11.reshape(-1, 4, 4), 'dlt_h12': h12.reshape(-1, 4, 4),
                'dlt_h22': h22.reshape(-1, 4, 4)}
        hpp, hpc, hcc = dynamics.joint_constraint_hessian(
            mdl, st['xp'][2:], st['xc'][2:], lagrange[self.row_joint])
        vals['jc_hpp'] = hpp.reshape(-1, 4, 4)
        vals['jc_hpc'] = hpc.reshape(-1, 4, 4)
        vals['jc_hcc'] = hcc.reshape(-1, 4, 4)
        mu_pad = np.concatenate([mu_del[1:-1], np.zeros((n - 2, 1, 6))], axis=1)
        mu_p = mu_pad[:, mdl.joint_parent]
        mu_c = mu_del[1:-1][:, mdl.joint_child]
        wh = dynamics.joint_wrench_hessian(mdl, st['xp'][1:-1], st['xc'][1:-1], lam, mu_p, mu_c)
        for name, block in zip(('w_hpp', 'w_hpc', 'w_hcc', 'w_hlp', 'w_hlc'), wh):
            vals[name] = h * block.reshape((-1,) + block.shape[-2:])
        vals['norm'] = 2.0 * lagrange[self.row_norm].reshape(-1, 1, 1) * np.eye(4)
        mu = lagrange[self.row_step][..., None]
        q0, q1 = x[1:-1, :, 3:], x[2:, :, 3:]
        t2 = np.tan(0.5 * self.max_step) ** 2
        h11, h12, h22 = dynamics.psi_chain_hessian(
            q0, q1, mu * self._step_grad_psi(dynamics.relative_attitude(q0, q1)),
            mu[..., None] * np.diag([2.0 * t2, -2.0, -2.0, -2.0]))
        vals['step_11'] = h11.reshape(-1, 4, 4)
        vals['step_12'] = h12.reshape(-1, 4, 4)
        vals['step_22'] = h22.reshape(-1, 4, 4)
        vals['goal'] = quat.rotate_hess(mdl.ee_offset, lagrange[self.row_goal[:3]])[None]
        vals.update(self._cost_hessian(x, obj_factor))
        return self.hess.assemble(vals)

    def _cost_hessian(self, x, sigma):
        mdl = self.model
        w = self.weights
        e = self._ee_error(x)
        q_ee = x[2:, mdl.ee_body, 3:]
        d = quat.drotate_dq(q_ee, mdl.ee_offset)
        blk = np.zeros((self.knots - 2, 7, 7))
        blk[:, :3, :3] = np.eye(3)
        blk[:, :3, 3:] = d
        blk[:, 3:, :3] = np.swapaxes(d, -1, -2)
        blk[:, 3:, 3:] = np.swapaxes(d, -1, -2) @ d + quat.rotate_hess(mdl.ee_offset, e)
        vals = {'cost_ee': sigma * w.ee * blk}
        vl = sigma * w.velocity_linear / self.h ** 2 * np.eye(3)
        vals.update({'cost_vl_00': vl, 'cost_vl_01': -vl, 'cost_vl_11': vl})
        if w.velocity_angular:
            q0, q1 = x[:-1, :, 3:], x[1:, :, 3:]
            scale = sigma * w.velocity_angular * 4.0 / self.h ** 2
            hpsi = np.diag([0.0, scale, scale, scale])
            gpsi = sigma * self._va_grad_psi(q0, q1)
            h11, h12, h22 = dynamics.psi_chain_hessian(q0, q1, gpsi, hpsi)
            vals.update({'cost_va_11': h11.reshape(-1, 4, 4), 'cost_va_12': h12.reshape(-1, 4, 4),
                         'cost_va_22': h22.reshape(-1, 4, 4)})
        else:
            vals.update({'cost_va_11': 0.0, 'cost_va_12': 0.0, 'cost_va_22': 0.0})
        vals['cost_u'] = sigma * w.control * np.eye(self.nu)
        return vals
