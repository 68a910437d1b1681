# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The minimal-coordinate transcription: the paper's baseline (issue 11 item 1).

The same trajectory optimisation problem as :mod:`.nlp`, written in joint
coordinates (the paper's "Min coords" column, Tables I and II). Decision
variables, 0-based knots:

- joint angles ``theta_k`` and rates ``omega_k`` for k = 1..N-1; knot 0 is the
  start state and enters as a parameter (nothing inert, as docs/method.md
  docs/method.md §14 asks of the maximal problem);
- torques ``u_k`` of the actuated joints for k = 0..N-2, held on
  [t_k, t_{k+1}] (the maximal problem's convention, docs/method.md §13).

Constraints, in this order:

- implicit-midpoint dynamics on every interval k = 0..N-2, ``2 nj`` rows:
  ``theta_{k+1} - theta_k - h omega_mid = 0`` and
  ``omega_{k+1} - omega_k - h ABA(theta_mid, omega_mid, B u_k) = 0`` with
  ``theta_mid = (theta_k + theta_{k+1}) / 2``, likewise ``omega_mid``; ABA is
  pinocchio's articulated-body algorithm and its Jacobian comes from
  pinocchio's analytical ``computeABADerivatives`` (ddq/dq, ddq/dv and
  ddq/dtau = M^-1);
- joint steps ``theta_{k+1} - theta_k`` within ``2 max_step`` (less Ipopt's
  constraint tolerance)
  (``max_step`` is the maximal problem's per-body turn limit, half of
  ``max_joint_step``: this bounds each joint by ``max_joint_step``, the limit
  plan validation checks; the maximal problem bounds every body's turn by
  half of it instead);
- the end-effector goal at the last knot as the same box as the maximal
  problem's (eq. 29, docs/method.md §15), optionally with the attitude rows
  ``vec(q_goal* (x) q_ee)``.

Bounds: URDF effort limits on the torques, URDF position limits on the angles.

The objective is the maximal problem's (docs/method.md §16-§17), evaluated on the link
poses of the forward kinematics ``x(theta)`` (:func:`kinematics.forward_kinematics`):
``sum_k 1/2 w_ee |r_ee,k - r_goal|^2`` and ``w_att (1 - q . q_ref)`` over the
knots k = 2..N-1, the link midpoint velocity terms over every interval, and
``1/2 w_u |u_k|^2``. It is the one implementation of the cost terms
(:class:`.costs.PoseObjective`, :data:`.costs.COSTS`); the gradient in the
poses is chained through ``d x / d theta`` (:func:`.kinematics.pose_jacobians`). On the
same trajectory both formulations give the same value (``test_minimal``
checks it).

Hessian: none. pinocchio 4.1's Python API binds no second-order derivatives of
ABA or RNEA, so this formulation runs Ipopt's limited-memory quasi-Newton
approximation (``hessian_approximation limited-memory``), the paper's setting
for both of its formulations.

Vectorisation: the forward kinematics, the objective, its gradient and the
assembly are numpy over knots. pinocchio computes one configuration per call,
so the dynamics rows and their Jacobian call pinocchio's C++ once per interval
in a loop (the one loop over knots in a callback of this formulation).

One concern, read top to bottom (about 500 lines): the problem class, from
its structure through the callbacks Ipopt calls.
"""

from typing import Optional, Tuple, TYPE_CHECKING

from mctraj_planner.core import joint_limits
from mctraj_planner.core import kinematics
from mctraj_planner.core import quaternion as quat
from mctraj_planner.core import urdf
from mctraj_planner.core.costs import PoseObjective
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np
from numpy.typing import ArrayLike
import pinocchio

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.mechanism import MechanismModel
    from mctraj_planner.core.nlp import CostWeights

COORDINATES = ('maximal', 'minimal')
NEWTON_TOL = 1e-12
NEWTON_MAX_ITER = 30


class MinimalProblem(PoseObjective):
    """
    The minimal-coordinate NLP for one robot and shape; structure built once.

    Offers the interface of :class:`nlp.TrajectoryProblem` that
    :class:`mctraj_planner.core.solve.Planner` uses (sizes, parameters, bounds,
    scaling, pack/unpack to link poses, the cyipopt callbacks), so both
    formulations run through the same solve path.

    Parameters
    ----------
    model : MechanismModel
    knots : int
        N >= 3.
    h : float
        Time step, s.
    weights : nlp.CostWeights
    orientation_goal : bool
        Whether the goal constrains the end-effector body attitude.

    """

    coordinates = 'minimal'

    def __init__(self, model: 'MechanismModel', knots: int, h: float, weights: 'CostWeights',
                 orientation_goal: bool = False) -> None:
        super().__init__(model, knots, h, weights, orientation_goal)
        n = self.knots
        nj, nu = model.nj, model.nu
        self.nb, self.nj, self.nu = model.nb, nj, nu
        self.anc = kinematics.ancestors(model)
        self.act = np.asarray(model.actuated, dtype=np.int64)
        # Variable index maps; -1 marks the fixed start knot.
        ns = (n - 1) * 2 * nj
        state = np.full((n, 2, nj), -1, dtype=np.int64)
        state[1:] = np.arange(ns).reshape(n - 1, 2, nj)
        self.idx_theta = state[:, 0]
        self.idx_omega = state[:, 1]
        self.idx_u = ns + np.arange((n - 1) * nu).reshape(n - 1, nu)
        self.n = ns + (n - 1) * nu
        # Constraint index maps.
        self.row_dyn = np.arange((n - 1) * 2 * nj).reshape(n - 1, 2, nj)
        off = self.row_dyn.size
        self.row_joint_step = off + np.arange((n - 1) * nj).reshape(n - 1, nj)
        off += self.row_joint_step.size
        n_goal = 6 if self.orientation_goal else 3
        self.row_goal = off + np.arange(n_goal)
        self.m = off + n_goal
        # The maximal problem's attitude-step rows have no counterpart here.
        self.row_step = np.zeros(0, dtype=np.int64)
        self._build_jacobian()
        self._data = model.pin_model.createData()
        self._cache_key = None
        self._jac_key = None
        self.x_start = None

    # ------------------------------------------------------------------ structure

    def _build_jacobian(self):
        """Row and column indices of every structural nonzero, in value order."""
        n, nj, nu = self.knots, self.nj, self.nu
        # Dynamics: one (2 nj, 4 nj + nu) block per interval, columns
        # [theta_k, omega_k, theta_k+1, omega_k+1, u_k].
        cols = np.concatenate([self.idx_theta[:-1], self.idx_omega[:-1], self.idx_theta[1:],
                               self.idx_omega[1:], self.idx_u], axis=1)
        rows = self.row_dyn.reshape(n - 1, 2 * nj)
        eye = np.eye(nj, dtype=bool)
        pattern = np.zeros((2 * nj, 4 * nj + nu), dtype=bool)
        pattern[:nj, :4 * nj] = np.tile(eye, (1, 4))
        pattern[nj:, :4 * nj] = True
        pattern[nj:, 4 * nj:] = True
        r = np.broadcast_to(rows[:, :, None], (n - 1,) + pattern.shape)
        c = np.broadcast_to(cols[:, None, :], (n - 1,) + pattern.shape)
        keep = pattern[None] & (c >= 0)
        self._dyn_sel = np.flatnonzero(keep.ravel())
        parts_r = [r.ravel()[self._dyn_sel]]
        parts_c = [c.ravel()[self._dyn_sel]]
        # Joint steps theta_k+1 - theta_k.
        step_c = np.stack([self.idx_theta[:-1], self.idx_theta[1:]], axis=-1)
        step_r = np.broadcast_to(self.row_joint_step[..., None], step_c.shape)
        self._step_keep = step_c.ravel() >= 0
        parts_r.append(step_r.ravel()[self._step_keep])
        parts_c.append(step_c.ravel()[self._step_keep])
        self._step_vals = np.broadcast_to([-1.0, 1.0], step_c.shape).ravel()[self._step_keep]
        # Goal rows on the last knot's angles.
        goal_r, goal_c = np.meshgrid(self.row_goal, self.idx_theta[-1], indexing='ij')
        parts_r.append(goal_r.ravel())
        parts_c.append(goal_c.ravel())
        self.jac_rows = np.concatenate(parts_r).astype(np.int32)
        self.jac_cols = np.concatenate(parts_c).astype(np.int32)
        self.jac = _Structure(self.jac_rows.size)
        self.hess = _Structure(0)

    # ------------------------------------------------------------------ parameters

    def set_parameters(self, x_start: ArrayLike, goal_position: ArrayLike,
                       goal_tolerance: float, goal_orientation: Optional[ArrayLike] = None,
                       q_ref: Optional[ArrayLike] = None, max_step: float = np.pi / 2,
                       constr_viol_tol: float = 1e-6, theta_start: Optional[ArrayLike] = None,
                       terminal: str = 'free', velocity_scaling: float = 1.0) -> None:
        """
        Set the per-solve data (the arguments of the maximal problem's).

        Parameters
        ----------
        x_start : array_like, shape (2, nb, 7)
            Link poses at knots 0 and 1 of the start state at rest or moving:
            ``theta_0`` and ``omega_0 = (theta(x_1) - theta_0) / h`` are read
            back from them.
        goal_position : array_like, shape (3,)
            End-effector target.
        goal_tolerance : float
            Euclidean end-effector tolerance (box ``tol / sqrt(3)`` per component).
        goal_orientation : array_like, shape (4,), optional
            Required iff the problem was built with ``orientation_goal``.
        q_ref : array_like, shape (N, nb, 4), optional
            Reference attitudes of the attitude cost.
        max_step : float
            The maximal problem's per-body turn limit; joints get twice it.
        constr_viol_tol : float
            Ipopt's constraint tolerance, kept out of the goal box.
        theta_start : array_like, shape (2, nj), optional
            Start angles of knots 0 and 1 as given (never wrapped); default:
            read from ``x_start``.
        terminal : str
            ``'rest'``: the last joint step is 0 (every link's pose equal at the
            last two knots), or ``'free'``.
        velocity_scaling : float
            Factor in (0, 1] on the URDF velocity limits, which bound the steps.

        """
        self.x_start = np.array(x_start, dtype=float)
        angles = (kinematics.joint_angles(self.model, self.x_start) if theta_start is None
                  else np.array(theta_start, dtype=float))
        self.terminal = terminal
        self.velocity_scaling = float(velocity_scaling)
        self.theta0 = angles[0]
        self.omega0 = (angles[1] - angles[0]) / self.h
        self.goal_position = np.array(goal_position, dtype=float)
        self.goal_tolerance = float(goal_tolerance)
        self.max_step = float(max_step)
        self.constr_viol_tol = float(constr_viol_tol)
        self.goal_orientation = (None if goal_orientation is None
                                 else np.array(goal_orientation, dtype=float))
        if self.orientation_goal and self.goal_orientation is None:
            raise ValueError('this problem needs a goal orientation')
        self.q_ref = (np.tile(quat.IDENTITY, (self.knots, self.nb, 1)) if q_ref is None
                      else np.array(q_ref, dtype=float))
        self._cache_key = None
        self._jac_key = None

    def bounds(self, effort_limit: np.ndarray
               ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """
        Variable and constraint bounds ``(lb, ub, cl, cu)``.

        Torques within the URDF effort limits, angles within the URDF position
        limits, joint steps within ``2 max_step - constr_viol_tol`` (so that
        validation's ``max_joint_step`` holds at Ipopt's allowed violation);
        the goal box is the maximal
        problem's (``tol / sqrt(3) - constr_viol_tol`` per component).
        """
        lb, ub = joint_limits.variable_bounds(self.model, self.n, self.idx_u,
                                              self.idx_theta[1:], effort_limit)
        cl = np.zeros(self.m)
        cu = np.zeros(self.m)
        step = np.minimum(2.0 * self.max_step - self.constr_viol_tol,
                          self.velocity_scaling * np.asarray(self.model.velocity_limit) * self.h)
        steps = np.broadcast_to(step, self.row_joint_step.shape).copy()
        if self.terminal == 'rest':
            steps[-1] = 0.0
        cl[self.row_joint_step] = -steps
        cu[self.row_joint_step] = steps
        box = max(self.goal_tolerance / np.sqrt(3.0) - self.constr_viol_tol,
                  0.5 * self.goal_tolerance / np.sqrt(3.0))
        cl[self.row_goal] = -box
        cu[self.row_goal] = box
        return lb, ub, cl, cu

    def variable_scaling(self) -> np.ndarray:
        """
        Ipopt's variable scaling, shape (n,): none (all ones).

        The maximal problem scales torques and forces by h (impulses). Here the
        same idea (rates and torques by h, or torques alone) made Ipopt slower,
        measured with the limited-memory Hessian: acrobot 208 instead of 87
        iterations, arm 167 instead of 42 (no gravity 187 instead of 77), and a
        2-link chain reported infeasible instead of solving in 55.
        """
        return np.ones(self.n)

    # ------------------------------------------------------------------ packing

    def pack(self, x: ArrayLike, u: ArrayLike, lam: Optional[np.ndarray] = None,
             theta: Optional[ArrayLike] = None) -> np.ndarray:
        """
        Decision vector from the maximal problem's guess (the guess translated).

        Parameters
        ----------
        x : array_like, shape (N, nb, 7)
            Link poses; the joint angles are read from them, the rates are
            their differences (``kinematics.joint_velocities``).
        u : array_like, shape (N-1, nu)
            Torques.
        lam : ndarray, optional
            Joint forces of the maximal guess; they have no counterpart here.
        theta : array_like, shape (N, nj), optional
            Joint angles of the guess; default: read from x.

        Returns
        -------
        ndarray, shape (n,)

        """
        if theta is None:
            theta = kinematics.joint_angles(self.model, x, reference=self.theta0)
        omega = kinematics.joint_velocities(self.model, theta, self.h)
        return self.pack_states(theta, omega, u)

    def pack_states(self, theta: ArrayLike, omega: ArrayLike, u: ArrayLike) -> np.ndarray:
        """Decision vector from angles and rates (N, nj) and torques (N-1, nu)."""
        z = np.empty(self.n)
        z[self.idx_theta[1:].ravel()] = np.asarray(theta)[1:].ravel()
        z[self.idx_omega[1:].ravel()] = np.asarray(omega)[1:].ravel()
        z[self.idx_u.ravel()] = np.asarray(u).ravel()
        return z

    def unpack_states(self, z: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Angles and rates (N, nj), start included, and torques (N-1, nu)."""
        theta = np.empty((self.knots, self.nj))
        omega = np.empty((self.knots, self.nj))
        theta[0] = self.theta0
        omega[0] = self.omega0
        theta[1:] = z[self.idx_theta[1:]]
        omega[1:] = z[self.idx_omega[1:]]
        return theta, omega, z[self.idx_u]

    def unpack(self, z: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Link poses (N, nb, 7), torques (N-1, nu) and joint forces, like the maximal problem.

        Knot 0 is the start pose. Joint forces are no variable here: the
        third value is an all-NaN array of the maximal shape (N-2, nj, 5).
        """
        theta, _, u = self.unpack_states(z)
        x = kinematics.forward_kinematics(self.model, theta)
        return x, u, np.full((self.knots - 2, self.nj, 5), np.nan)

    def _state(self, z):
        """Kinematics shared by the callbacks at one point, computed once."""
        key = z.tobytes()
        if key != self._cache_key:
            theta, omega, u = self.unpack_states(z)
            x, dr, dq, axis_w, point_w = kinematics.pose_jacobians(self.model, theta, self.anc)
            self._st = {'theta': theta, 'omega': omega, 'u': u, 'x': x, 'dr': dr, 'dq': dq,
                        'axis_w': axis_w, 'point_w': point_w}
            self._cache_key = key
        return self._st

    def _midpoints(self, st):
        theta, omega = st['theta'], st['omega']
        tau = np.zeros((self.knots - 1, self.model.pin_model.nv))
        tau[:, self.act] = st['u']
        q_mid = urdf.to_pinocchio_q(self.model, 0.5 * (theta[:-1] + theta[1:]))
        return q_mid, 0.5 * (omega[:-1] + omega[1:]), tau

    # ------------------------------------------------------------------ functions

    def _ee(self, st):
        """End-effector points at every knot; (N, 3)."""
        return kinematics.end_effector_position(self.model, st['x'])

    def gradient(self, z: np.ndarray) -> np.ndarray:
        """Objective gradient, shape (n,): :meth:`pose_gradient` times ``d x / d theta``."""
        st = self._state(z)
        gx, gu = self.pose_gradient(st)
        gtheta = (np.einsum('kbi,kbij->kj', gx[..., :3], st['dr'])
                  + np.einsum('kbi,kbij->kj', gx[..., 3:], st['dq']))
        g = np.zeros(self.n)
        g[self.idx_theta[1:].ravel()] = gtheta[1:].ravel()
        g[self.idx_u.ravel()] = gu.ravel()
        return g

    def constraints(self, z: np.ndarray) -> np.ndarray:
        """Constraint values, shape (m,), in row order."""
        st = self._state(z)
        theta, omega = st['theta'], st['omega']
        pin_model, data = self.model.pin_model, self._data
        q_mid, v_mid, tau = self._midpoints(st)
        acc = np.array([pinocchio.aba(pin_model, data, q_mid[k], v_mid[k], tau[k])
                        for k in range(self.knots - 1)])
        c = np.empty(self.m)
        c[self.row_dyn[:, 0].ravel()] = (theta[1:] - theta[:-1] - self.h * v_mid).ravel()
        c[self.row_dyn[:, 1].ravel()] = (omega[1:] - omega[:-1] - self.h * acc).ravel()
        c[self.row_joint_step.ravel()] = (theta[1:] - theta[:-1]).ravel()
        c[self.row_goal[:3]] = self._ee(st)[-1] - self.goal_position
        if self.orientation_goal:
            c[self.row_goal[3:]] = quat.mul(quat.conj(self.goal_orientation),
                                            st['x'][-1, self.model.ee_body, 3:])[1:]
        return c

    def jacobianstructure(self) -> Tuple[np.ndarray, np.ndarray]:
        """``(rows, cols)`` of the constraint Jacobian, computed once."""
        return self.jac_rows, self.jac_cols

    def dynamics_jacobian(self, z: np.ndarray) -> np.ndarray:
        """
        Dense Jacobian blocks of the dynamics rows of every interval.

        Returns
        -------
        ndarray, shape (N-1, 2 nj, 4 nj + nu)
            Columns ``[theta_k, omega_k, theta_k+1, omega_k+1, u_k]``.

        """
        st = self._state(z)
        nj, h = self.nj, self.h
        pin_model, data = self.model.pin_model, self._data
        q_mid, v_mid, tau = self._midpoints(st)
        blocks = np.zeros((self.knots - 1, 2 * nj, 4 * nj + self.nu))
        eye = np.eye(nj)
        blocks[:, :nj, :nj] = -eye
        blocks[:, :nj, nj:2 * nj] = -0.5 * h * eye
        blocks[:, :nj, 2 * nj:3 * nj] = eye
        blocks[:, :nj, 3 * nj:4 * nj] = -0.5 * h * eye
        for k in range(self.knots - 1):
            da_dq, da_dv, minv = pinocchio.computeABADerivatives(
                pin_model, data, q_mid[k], v_mid[k], tau[k])
            # pinocchio fills the upper triangle of M^-1 only.
            minv = np.triu(minv) + np.triu(minv, 1).T
            blocks[k, nj:, :nj] = -0.5 * h * da_dq
            blocks[k, nj:, nj:2 * nj] = -eye - 0.5 * h * da_dv
            blocks[k, nj:, 2 * nj:3 * nj] = -0.5 * h * da_dq
            blocks[k, nj:, 3 * nj:4 * nj] = eye - 0.5 * h * da_dv
            blocks[k, nj:, 4 * nj:] = -h * minv[:, self.act]
        return blocks

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        """Constraint Jacobian values in :meth:`jacobianstructure` order."""
        st = self._state(z)
        mdl = self.model
        blocks = self.dynamics_jacobian(z)
        ee = self._ee(st)[-1:]
        goal = kinematics.point_jacobian(mdl, ee, mdl.ee_body, st['axis_w'][-1:],
                                         st['point_w'][-1:], self.anc)[0]
        if self.orientation_goal:
            rot = quat.lmat(quat.conj(self.goal_orientation))[1:] @ st['dq'][-1, mdl.ee_body]
            goal = np.vstack([goal, rot])
        return np.concatenate([blocks.ravel()[self._dyn_sel], self._step_vals, goal.ravel()])

    def simulate(self, model: 'MechanismModel', x0: np.ndarray, x1: np.ndarray, u: ArrayLike,
                 h: float) -> Tuple[np.ndarray, None]:
        """
        Forward-simulate torques with this formulation's integrator (plan validation).

        Solves the implicit-midpoint step for ``(theta_k+1, omega_k+1)`` by
        Newton's method on the ABA derivatives, from the start state of
        :meth:`set_parameters`: the counterpart of :func:`simulate.simulate`
        (same signature) for the maximal problem's validation.

        Parameters
        ----------
        model : MechanismModel
            Must be this problem's.
        x0, x1 : ndarray, shape (nb, 7)
            Start poses at knots 0 and 1 (ignored beyond the signature: the
            start state is the problem's).
        u : array_like, shape (K, nu)
            Torques of the first K intervals.
        h : float
            Time step.

        Returns
        -------
        x : ndarray, shape (K + 1, nb, 7)
            Link poses at the simulated knots.
        None
            (The maximal simulator's joint forces have no counterpart.)

        """
        del x0, x1
        if model is not self.model:
            raise ValueError('simulate() needs this problem model')
        nj = self.nj
        pin_model, data = self.model.pin_model, self._data
        theta = [self.theta0]
        omega = [self.omega0]
        eye = np.eye(nj)
        for uk in np.asarray(u, dtype=float):
            tau = np.zeros(pin_model.nv)
            tau[self.act] = uk
            th, om = theta[-1], omega[-1]
            th1, om1 = th + h * om, om.copy()
            for _ in range(NEWTON_MAX_ITER):
                q_mid = urdf.to_pinocchio_q(self.model, 0.5 * (th + th1))
                v_mid = 0.5 * (om + om1)
                da_dq, da_dv, _ = pinocchio.computeABADerivatives(
                    pin_model, data, q_mid, v_mid, tau)
                acc = np.array(data.ddq)
                res = np.concatenate([th1 - th - h * v_mid, om1 - om - h * acc])
                if np.max(np.abs(res)) < NEWTON_TOL:
                    break
                jac = np.block([[eye, -0.5 * h * eye],
                                [-0.5 * h * da_dq, eye - 0.5 * h * da_dv]])
                step = np.linalg.solve(jac, -res)
                th1, om1 = th1 + step[:nj], om1 + step[nj:]
            else:
                raise MctrajError(ErrorCode.SOLVER_FAILED,
                                  f'implicit-midpoint step did not converge in '
                                  f'{NEWTON_MAX_ITER} Newton iterations '
                                  f'(residual {np.max(np.abs(res)):.2e})')
            theta.append(th1)
            omega.append(om1)
        return kinematics.forward_kinematics(self.model, np.array(theta)), None

    def hessianstructure(self) -> Tuple[np.ndarray, np.ndarray]:
        """Empty: this formulation has no exact Hessian (module docstring)."""
        return np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.int32)

    def hessian(self, z: np.ndarray, lagrange: np.ndarray, obj_factor: float) -> np.ndarray:
        """Never called under the limited-memory approximation; raises if it is."""
        raise MctrajError(ErrorCode.INVALID_REQUEST,
                          'the minimal-coordinate formulation has no exact Hessian',
                          field='hessian')


class _Structure:
    """Sizes of a sparse structure, as :class:`nlp.TrajectoryProblem` reports them."""

    def __init__(self, nnz):
        self.nnz = int(nnz)
