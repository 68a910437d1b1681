# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
One Ipopt run on a problem: the callback adapter, the iteration stream and the stop.

:class:`IpoptAdapter` is the problem object Ipopt calls (through
:class:`~.ipopt_c.IpoptProblem`, cyipopt's protocol): it times the problem's
callbacks, turns a non-finite value into an evaluation error (Ipopt then
shortens the step), streams an :class:`IterationInfo` after every iteration
and stops the solve within one iteration on cancel or at its deadline (or before
an iteration as long as the last that would end past it).
:func:`run_ipopt` sets a problem up for Ipopt (bounds, options, scaling,
warm-start duals) and solves it once. :data:`IPOPT_STATUS` names Ipopt's
return codes, :data:`IPOPT_FAILURE_CAUSES` says what the failures mean.
"""

import time
from typing import Callable, Mapping, Optional, Tuple, TYPE_CHECKING, Union

import cyipopt
from mctraj_planner.core import ipopt_c
from mctraj_planner.core import ipopt_options
from mctraj_planner.core.deadline import CancelEvent
from mctraj_planner.core.types import IterationInfo
from mctraj_planner.errors import ErrorCode
import numpy as np

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.minimal import MinimalProblem
    from mctraj_planner.core.nlp import TrajectoryProblem

#: A transcription of the planning problem: maximal or minimal coordinates.
Problem = Union['TrajectoryProblem', 'MinimalProblem']

IPOPT_STATUS = {
    0: 'Solve_Succeeded', 1: 'Solved_To_Acceptable_Level', 2: 'Infeasible_Problem_Detected',
    3: 'Search_Direction_Becomes_Too_Small', 4: 'Diverging_Iterates', 5: 'User_Requested_Stop',
    6: 'Feasible_Point_Found', -1: 'Maximum_Iterations_Exceeded', -2: 'Restoration_Failed',
    -3: 'Error_In_Step_Computation', -4: 'Maximum_CpuTime_Exceeded',
    -5: 'Maximum_WallTime_Exceeded', -10: 'Not_Enough_Degrees_Of_Freedom',
    -11: 'Invalid_Problem_Definition', -12: 'Invalid_Option', -13: 'Invalid_Number_Detected',
    -100: 'Unrecoverable_Exception', -101: 'NonIpopt_Exception_Thrown',
    -102: 'Insufficient_Memory', -199: 'Internal_Error'}
# What an Ipopt failure means for a plan, said in the answer after the status.
IPOPT_FAILURE_CAUSES = {
    2: 'the constraints cannot all hold together (Ipopt converged to a point of least '
       'infeasibility): the goal may not be reachable in this duration within the effort, '
       'velocity and step limits',
    -1: 'no convergence within the max_iter iterations allowed',
    -4: 'no convergence within the CPU time allowed (max_cpu_time)',
    -2: 'the restoration phase found no feasible step (a constraint or its derivative may be '
        'non-finite or degenerate near this point)',
    3: 'the steps became too small to make progress',
    4: 'the iterates diverged',
    -3: 'the step computation failed (a singular KKT system)',
    -12: 'Ipopt refused an option (its name or value; see the options asked for)',
    -13: 'a callback returned a non-finite value at the start or in a derivative',
}


class IpoptAdapter:
    """The problem object Ipopt calls: times our callbacks, streams iterations, stops."""

    def __init__(self, problem: Problem,
                 on_iteration: Optional[Callable[[IterationInfo], None]],
                 cancel: Optional[CancelEvent],
                 deadline: float, exact_hessian: bool) -> None:
        self.problem = problem
        self.on_iteration = on_iteration
        self.cancel = cancel
        self.deadline = deadline
        self.time_callbacks = 0.0
        self.cpu_callbacks = 0.0
        # Process CPU seconds of the Ipopt solves (callbacks included), set by run_ipopt.
        self.cpu_solve = 0.0
        self.iterations = 0
        self.regularised = 0
        # Iterations in Ipopt's feasibility restoration phase, and whether the last one was.
        self.restoration = 0
        self.in_restoration = False
        self.stop_reason = None
        self.start = self._resumed = time.perf_counter()
        # Ipopt's time to its first iteration, then of its latest iteration (ours excluded).
        self.first_iteration = None
        self.iteration_time = 0.0
        # With hessian_approximation limited-memory Ipopt never calls hessian().
        self.exact_hessian = bool(exact_hessian)

    def _timed(self, fun, *args):
        t, cpu = time.perf_counter(), time.process_time()
        try:
            return fun(*args)
        finally:
            self.time_callbacks += time.perf_counter() - t
            self.cpu_callbacks += time.process_time() - cpu

    def objective(self, z: np.ndarray) -> float:
        f = self._timed(self.problem.objective, z)
        if not np.isfinite(f):
            raise cyipopt.CyIpoptEvaluationError()
        return f

    def gradient(self, z: np.ndarray) -> np.ndarray:
        return self._timed(self.problem.gradient, z)

    def constraints(self, z: np.ndarray) -> np.ndarray:
        c = self._timed(self.problem.constraints, z)
        if not np.all(np.isfinite(c)):
            raise cyipopt.CyIpoptEvaluationError()
        return c

    def jacobianstructure(self) -> Tuple[np.ndarray, np.ndarray]:
        return self.problem.jacobianstructure()

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        return self._timed(self.problem.jacobian, z)

    def hessianstructure(self) -> Tuple[np.ndarray, np.ndarray]:
        return self.problem.hessianstructure()

    def hessian(self, z: np.ndarray, lagrange: np.ndarray, obj_factor: float) -> np.ndarray:
        return self._timed(self.problem.hessian, z, lagrange, obj_factor)

    def intermediate(self, alg_mod: int, iter_count: int, obj_value: float, inf_pr: float,
                     inf_du: float, mu: float, d_norm: float, regularization_size: float,
                     alpha_du: float, alpha_pr: float, ls_trials: int) -> bool:
        self.iterations = int(iter_count)
        if regularization_size > 0:
            self.regularised += 1
        self.in_restoration = alg_mod == 1
        self.restoration += self.in_restoration
        now = time.perf_counter()
        if self.first_iteration is None:
            self.first_iteration = now - self.start
        else:
            self.iteration_time = now - self._resumed
        elapsed = now - self.start
        if self.on_iteration is not None:
            self.on_iteration(IterationInfo(
                iteration=int(iter_count), objective=float(obj_value), inf_pr=float(inf_pr),
                inf_du=float(inf_du), mu=float(mu), d_norm=float(d_norm),
                regularization_size=float(regularization_size), alpha_du=float(alpha_du),
                alpha_pr=float(alpha_pr), ls_trials=int(ls_trials), elapsed=elapsed,
                restoration=alg_mod == 1))
        if self.cancel is not None and self.cancel.is_set():
            self.stop_reason = ErrorCode.CANCELLED
            return False
        # Past the deadline, or the next iteration (as long as this one) would end past it.
        if time.perf_counter() + self.iteration_time > self.deadline:
            self.stop_reason = ErrorCode.TIMEOUT
            return False
        self._resumed = time.perf_counter()
        return True


def run_ipopt(problem: Problem, adapter: IpoptAdapter,
              options: Mapping[str, ipopt_options.OptionValue], z0: np.ndarray,
              warm: Optional[dict],
              effort_limit: np.ndarray) -> Tuple[np.ndarray, dict, float, float]:
    """
    Run Ipopt on ``problem`` through ``adapter``; return ``(z, info, t_setup, t_solve)``.

    ``options`` are checked (:func:`ipopt_options.check`; a warm start's
    include :data:`ipopt_options.WARM_START`); ``warm`` holds the duals of a
    warm start (or None). Times are wall seconds of setting the
    problem up and of the solve itself.
    """
    t_setup = time.perf_counter()
    lb, ub, cl, cu = problem.bounds(effort_limit)
    ipopt = ipopt_c.IpoptProblem(n=problem.n, m=problem.m, problem_obj=adapter,
                                 lb=lb, ub=ub, cl=cl, cu=cu)
    ipopt_options.apply(ipopt, options)
    # Ipopt applies these only with nlp_scaling_method user-scaling (our default).
    ipopt.set_problem_scaling(1.0, problem.variable_scaling(), None)
    solve_kwargs = {}
    if warm is not None:
        solve_kwargs = {'lagrange': warm['mult_g'], 'zl': warm['mult_x_l'],
                        'zu': warm['mult_x_u']}
    t_setup = time.perf_counter() - t_setup
    t_solve, cpu = time.perf_counter(), time.process_time()
    try:
        z, info = ipopt.solve(z0, **solve_kwargs)
    finally:
        t_solve = time.perf_counter() - t_solve
        adapter.cpu_solve += time.process_time() - cpu
        ipopt.close()
    return z, info, t_setup, t_solve
