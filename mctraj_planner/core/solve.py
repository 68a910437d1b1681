# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The solver driver: ``Planner.plan(request) -> PlanResult`` on cyipopt.

A :class:`Planner` holds robot models and the NLP structures built for them
(cached per robot and shape, so a repeat solve builds nothing). ``plan``
validates the request (raising :class:`MctrajError` before any solve), builds
the initial guess, runs Ipopt with an exact Hessian (or its limited-memory
quasi-Newton, the paper's setting), streams iterations to a callback, stops on
cancel or timeout within one iteration, and validates the plan before calling
it a success.

Initial guesses (:data:`mctraj_planner.core.guess.INITIAL_GUESSES`, built in that
module; ``auto`` takes the robot setting):

``paper``
    The paper's: the start pose at every knot, ``u(t) = torque_slope * t`` and
    lambda from a forward simulation with those torques (docs/method.md §20).
    Default for the acrobot, whose start is an equilibrium, so that the
    static multipliers carry no information about the swing.
``gravity_compensation``
    The start pose at every knot with the torques and multipliers that hold it
    at rest (docs/method.md §19: from zero multipliers the arm under gravity fails).
``interpolation``
    Joint angles on a straight line from the start to an inverse-kinematics
    goal configuration, with the static torques and multipliers of each knot.
    Default for the arm: measured here 17-26 iterations against 44-167 from
    gravity compensation (with and without gravity).
``rest_to_rest``
    Default for any URDF without settings of its own (issue 9): the joint
    angles go from the start to the inverse-kinematics goal configuration
    (within the limits, closest to the start) along a rest-to-rest quintic,
    so the guess meets the terminal rest rows; the link poses by forward
    kinematics; the torques and joint forces under which those poses satisfy
    the DEL (:func:`~mctraj_planner.core.simulate.inverse_dynamics`, close to
    RNEA on the same motion). Measured on the robot suite against
    ``gravity_compensation`` in the README ("Initial guess and horizon").
``warm``
    The primal and dual solution of ``request.warm_start`` (same robot and
    shape; otherwise its joint trajectory resampled to the new knots).
"""

import logging
import threading
import time
from typing import Callable, Iterable, Optional, Tuple

from mctraj_planner.core import fidelity
from mctraj_planner.core import guess as guesses
from mctraj_planner.core import ipopt_options
from mctraj_planner.core import ipopt_run
from mctraj_planner.core import joint_limits
from mctraj_planner.core import kinematics
from mctraj_planner.core import linsolve
from mctraj_planner.core import mechanism
from mctraj_planner.core import minimal
from mctraj_planner.core import nlp
from mctraj_planner.core import request as requests
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.core import simulate
from mctraj_planner.core import validation as checks
from mctraj_planner.core.deadline import CancelEvent, Deadline
from mctraj_planner.core.lru import LRU
from mctraj_planner.core.types import IterationInfo, PlanRequest, PlanResult, SolveStats
from mctraj_planner.errors import clip_text, ErrorCode, invalid, MctrajError
import numpy as np

# Problem structures a Planner keeps (least recently used dropped first).
MAX_CACHED_PROBLEMS = 4
# Forward simulations of the paper guess a Planner keeps (one per robot, shape, start, slope;
# an arm at 2001 knots: 0.5 MB each).
MAX_CACHED_GUESSES = 16
LOG = logging.getLogger(__name__)
# A step row at most this far from its bound counts as active (in a failure message).
STEP_ACTIVE_TOL = 1e-6


class Planner:
    """
    Robots, their cached NLP structures, and :meth:`plan`.

    One planner serves one solve at a time (the NLP objects keep per-solve
    state); the node runs it in a worker process.

    Parameters
    ----------
    robots : iterable of MechanismModel, optional
        Robots besides the shipped ones (``acrobot``, ``arm``), which load
        lazily by name.
    max_problems : int
        Most problem structures (and gravity variants) kept, least recently
        used dropped first, so that a long-running worker serving varied knot
        counts has bounded memory.
    max_guesses : int
        Most forward simulations of the paper guess kept (the same way).

    """

    def __init__(self, robots: Iterable[mechanism.MechanismModel] = (),
                 max_problems: int = MAX_CACHED_PROBLEMS,
                 max_guesses: int = MAX_CACHED_GUESSES) -> None:
        self._robots = {}
        self.max_problems = int(max_problems)
        self._problems = LRU(self.max_problems)
        self._guesses = LRU(int(max_guesses))
        # Seconds of Ipopt's first iteration per structural nonzero, on the latest solve.
        self._first_iteration_rate = None
        self._lock = threading.Lock()
        for model in robots:
            self.add_robot(model)

    def add_robot(self, model: mechanism.MechanismModel) -> None:
        """Make ``model`` plannable under ``model.name`` (replacing any robot of that name)."""
        self._robots[model.name] = model
        self._problems.drop(lambda key: key[0] == model.name)
        self._guesses.drop(lambda key: key[0][0] == model.name)

    @property
    def robot_names(self) -> Tuple[str, ...]:
        """Names of the robots added so far (shipped ones load on first use)."""
        return tuple(self._robots)

    def robot(self, name: str) -> mechanism.MechanismModel:
        """Return the model of robot ``name``; raises ``MctrajError(UNKNOWN_ROBOT)``."""
        if name not in self._robots:
            if not isinstance(name, str) or name not in mechanism.available_robots():
                known = sorted(set(self._robots) | set(mechanism.available_robots()))
                raise MctrajError(ErrorCode.UNKNOWN_ROBOT,
                                  f'unknown robot {clip_text(repr(name))} '
                                  f'(known: {", ".join(known)})', robot=name)
            self._robots[name] = mechanism.load_robot(name)
        return self._robots[name]

    # ------------------------------------------------------------------ validation

    def validate(self, request: PlanRequest) -> None:
        """Check a request without solving; raises :class:`MctrajError`."""
        self._prepare(request)

    def _prepare(self, request):
        """Check ``request`` and resolve it (:func:`request.prepare`) on its robot."""
        model = self.robot(request.robot)
        if request.gravity is not None:
            g = float(request.gravity)
            if not np.isfinite(g):
                raise invalid('gravity must be finite', field='gravity', value=g)
            model = self._with_gravity(model, g)
        return requests.prepare(model, request)

    def _with_gravity(self, model, g):
        key = (model.name, 'gravity', g)
        if key not in self._problems:
            settings = robot_settings.thaw(model.settings)
            settings['gravity'] = [0.0, 0.0, -g]
            self._problems[key] = mechanism.MechanismModel.from_urdf(model.urdf, settings)
        return self._problems[key]

    # ------------------------------------------------------------------ solving

    def problem(self, model: mechanism.MechanismModel, knots: int, h: float,
                orientation_goal: bool, coordinates: str = 'maximal',
                deadline: Optional[Deadline] = None) -> Tuple[ipopt_run.Problem, tuple]:
        """
        Return the cached problem of a robot, shape and formulation, and its cache key.

        :class:`nlp.TrajectoryProblem` for maximal coordinates,
        :class:`minimal.MinimalProblem` for minimal ones; both offer the same
        interface to the rest of the solve. A new structure is built under
        ``deadline`` (:mod:`.deadline`): out of time it raises ``TIMEOUT`` and
        nothing is cached.
        """
        key = (model.name, tuple(model.gravity), knots, round(h, 12), orientation_goal,
               coordinates)
        with self._lock:
            if key not in self._problems:
                weights = nlp.CostWeights(**dict(model.settings['cost']))
                if coordinates == 'minimal':
                    built = minimal.MinimalProblem(model, knots, h, weights, orientation_goal)
                else:
                    built = nlp.TrajectoryProblem(model, knots, h, weights, orientation_goal,
                                                  deadline=deadline)
                self._problems[key] = built
            return self._problems[key], key

    def plan(self, request: PlanRequest,
             on_iteration: Optional[Callable[[IterationInfo], None]] = None,
             cancel: Optional[CancelEvent] = None) -> PlanResult:
        """
        Plan a trajectory.

        Long because it is one linear sequence of steps, each a call, joined by
        their timings: check the request, build (or reuse) the problem, the
        initial guess, its parameters, the Ipopt options, Ipopt (again on
        MUMPS if the run-time linear solver failed), the result and its times.

        Parameters
        ----------
        request : PlanRequest
            What to plan.
        on_iteration : callable, optional
            Called with an :class:`IterationInfo` after every Ipopt iteration.
        cancel : CancelEvent, optional
            ``cancel.is_set()`` (a ``threading.Event``, a ``multiprocessing.Event``)
            stops the solve within one iteration.

        Returns
        -------
        PlanResult
            Also for failed solves (``success`` False, ``code`` says why).

        Raises
        ------
        MctrajError
            For bad requests, before any solve; ``TIMEOUT`` (or
            ``CANCELLED``) when the request's time runs out (or it is
            cancelled) before Ipopt starts, naming the phase
            (:mod:`.deadline`: checking the request, building the problem
            structure, the initial guess, setting up Ipopt).

        """
        t_start = time.perf_counter()
        prep = self._prepare(request)
        # The timeout bounds the whole request, from its start (the checks above count).
        deadline = Deadline(prep.timeout, cancel, start=t_start)
        deadline.check('checking the request')
        model = prep.model
        t_build = time.perf_counter()
        problem, key = self.problem(model, prep.knots, prep.h, prep.orientation is not None,
                                    request.coordinates, deadline=deadline)
        t_build = time.perf_counter() - t_build
        t_guess = time.perf_counter()
        x0, u0, lam0, q_ref, warm = guesses.initial_guess(prep, problem, request, self._guesses,
                                                          deadline)
        t_guess = time.perf_counter() - t_guess
        problem.set_parameters(prep.x_start, prep.goal, prep.tolerance, prep.orientation, q_ref,
                               # A joint turns by at most its parent's plus its child's turn.
                               max_step=0.5 * float(model.settings['max_joint_step']),
                               constr_viol_tol=float(prep.options['constr_viol_tol']),
                               theta_start=np.stack([prep.theta0, prep.theta0 + prep.h
                                                     * prep.dtheta0]),
                               terminal=prep.terminal, velocity_scaling=prep.velocity_scaling)
        z0 = problem.pack(x0, u0, lam0, _guess_angles(problem, x0, prep))
        options = dict(prep.options)
        if warm is not None:
            # From a previous optimum and its multipliers (docs/method.md §22).
            goal_change = np.inf if prep.orientation is not None else float(
                np.linalg.norm(prep.goal - request.warm_start.ee_positions[-1]))
            options.update({name: value for name, value in
                            ipopt_options.warm_start_options(goal_change).items()
                            if name not in request.options})
        options['hessian_approximation'] = ('exact' if request.hessian == 'exact'
                                            else 'limited-memory')
        nonzeros = problem.jac.nnz + (problem.hess.nnz if request.hessian == 'exact' else 0)
        deadline.check('setting up Ipopt', needed=nonzeros * (self._first_iteration_rate or 0.0))
        options.setdefault('max_wall_time', max(deadline.remaining(), 1e-3))
        options = linsolve.kkt_solver_options(options)
        adapter = ipopt_run.IpoptAdapter(problem, on_iteration, cancel, deadline.at,
                                         request.hessian == 'exact')
        z, info, t_setup, t_solve = ipopt_run.run_ipopt(problem, adapter, options, z0, warm,
                                                        model.effort_limit)
        fallback = linsolve.fallback_options(options, info['status'])
        if fallback is not None and adapter.stop_reason is None:
            # The run-time linear solver failed: the same solve on MUMPS (logged once).
            options = fallback
            adapter.regularised = 0
            z, info, t_setup_again, t_solve_again = ipopt_run.run_ipopt(
                problem, adapter, options, z0, warm, model.effort_limit)
            t_setup += t_setup_again
            t_solve += t_solve_again
        if adapter.first_iteration is not None:
            self._first_iteration_rate = adapter.first_iteration / max(nonzeros, 1)
        result = self._result(request, prep, problem, key, z, info, adapter, options)
        stats = result.stats
        stats.time_build = t_build + t_setup
        stats.time_guess = t_guess
        stats.time_callbacks = adapter.time_callbacks
        stats.time_callbacks_cpu = adapter.cpu_callbacks
        stats.time_solve_cpu = adapter.cpu_solve
        stats.time_ipopt = t_solve - adapter.time_callbacks
        stats.wall_time = time.perf_counter() - t_start
        LOG.debug('solve %s: %s in %d iterations, %.3f s', request.solve_id, result.code.name,
                  stats.iterations, stats.wall_time)
        return result

    def _result(self, request, prep, problem, key, z, info, adapter, options):
        model = prep.model
        x, u, lam = problem.unpack(z)
        status = int(info['status'])
        status_text = ipopt_run.IPOPT_STATUS.get(status, str(status))
        c = problem.constraints(z)
        lb, ub, cl, cu = problem.bounds(model.effort_limit)
        violation = float(max(np.max(np.maximum(cl - c, 0.0)), np.max(np.maximum(c - cu, 0.0)),
                              np.max(np.maximum(lb - z, 0.0)), np.max(np.maximum(z - ub, 0.0))))
        angles = kinematics.joint_angles(model, x, reference=prep.theta0)
        ee = kinematics.end_effector_position(model, x)
        validation = checks.validate_plan(model, prep, x, u, angles, violation,
                                          getattr(problem, 'simulate', simulate.simulate))
        velocities, accelerations = joint_limits.knot_derivatives(angles, prep.h, prep.dtheta0,
                                                                  prep.terminal)
        stats = SolveStats(
            iterations=adapter.iterations, n_variables=problem.n, n_constraints=problem.m,
            nnz_jac=problem.jac.nnz, nnz_hess=problem.hess.nnz if adapter.exact_hessian else 0,
            cost=float(info['obj_val']), max_violation=violation,
            ee_error=validation.ee_error, solver_status=status,
            solver_status_text=status_text, options={k: str(v) for k, v in options.items()})
        stats.regularised_iterations = adapter.regularised
        stats.fidelity = fidelity.plan_fidelity(model, angles, prep.h, u, prep.dtheta0,
                                                prep.terminal).figure
        code, message = _outcome(prep, problem, stats, validation, adapter, status_text, z, c,
                                 (lb, ub, cl, cu))
        return PlanResult(
            solve_id=request.solve_id, robot=model.name, success=code == ErrorCode.OK,
            code=code, message=message, times=np.arange(prep.knots) * prep.h,
            link_names=model.link_names, link_poses=x, joint_names=model.joint_names,
            joint_positions=angles, joint_velocities=velocities,
            joint_accelerations=accelerations, terminal=prep.terminal,
            actuated_joint_names=model.actuated_names, torques=u, joint_forces=lam,
            ee_positions=ee, stats=stats, validation=validation,
            solution={'z': z, 'mult_g': info['mult_g'], 'mult_x_l': info['mult_x_L'],
                      'mult_x_u': info['mult_x_U'], 'shape': key})


def _outcome(prep, problem, stats, validation, adapter, status_text, z, c, bounds):
    """
    Return the ``(code, message)`` of a finished solve.

    ``adapter`` is the run's :class:`~.ipopt_run.IpoptAdapter` (its stop
    reason: cancel, timeout, or None; its restoration iterations); ``c`` the
    constraint values and ``bounds`` the ``(lb, ub, cl, cu)`` at the solution
    ``z``, for a failure message that names the most violated constraint, the
    restoration phase, and the step or URDF limits at their bound.
    """
    stop_reason = adapter.stop_reason
    converged = stats.solver_status == 0
    if stop_reason is not None:
        code = stop_reason
    elif stats.solver_status == -5:
        code = ErrorCode.TIMEOUT
    elif converged and validation.ok:
        code = ErrorCode.OK
    else:
        code = ErrorCode.SOLVER_FAILED
    if code == ErrorCode.OK:
        message = (f'planned in {stats.iterations} iterations: cost {stats.cost:.6g}, '
                   f'end-effector error {validation.ee_error:.2e} m')
    elif code == ErrorCode.SOLVER_FAILED and converged:
        message = 'plan failed validation: ' + '; '.join(validation.failures)
    elif code == ErrorCode.TIMEOUT:
        message = f'solve stopped at its time limit of {prep.timeout:g} s ({status_text})'
    elif code == ErrorCode.CANCELLED:
        message = 'solve cancelled'
    else:
        message = f'Ipopt ended with {status_text} after {stats.iterations} iterations'
        if stats.solver_status in ipopt_run.IPOPT_FAILURE_CAUSES:
            message += ': ' + ipopt_run.IPOPT_FAILURE_CAUSES[stats.solver_status]
        worst = (checks.worst_constraint(problem, c, bounds[2], bounds[3])
                 if isinstance(problem, nlp.TrajectoryProblem) else '')
        if worst:
            message += '; ' + worst
        if adapter.restoration:
            count = adapter.restoration
            message += (f'; {count} iteration{"s" if count > 1 else ""} in the restoration '
                        'phase' + (', the last one too' if adapter.in_restoration else ''))
    if code == ErrorCode.SOLVER_FAILED:
        steps = c[problem.row_step]
        if steps.size and np.min(steps) <= STEP_ACTIVE_TOL:
            message += (f'; the attitude-step limit of {problem.max_step:.3g} rad per knot '
                        f'(half of max_joint_step) is active: this motion may need more '
                        f'knots than {prep.knots}')
        active = (checks.active_limits(problem, z, c, *bounds)
                  if isinstance(problem, nlp.TrajectoryProblem) else [])
        if active:
            message += '; active limits: ' + ', '.join(active)
    return code, message


def _guess_angles(problem, x, prep):
    """Joint angles of an initial guess, unwrapped from the start angles; (N, nj)."""
    theta = kinematics.joint_angles(problem.model, x, reference=prep.theta0)
    theta[:2] = np.stack([prep.theta0, prep.theta0 + prep.h * prep.dtheta0])
    return theta


_DEFAULT = None


def plan(request: PlanRequest, on_iteration: Optional[Callable[[IterationInfo], None]] = None,
         cancel: Optional[CancelEvent] = None) -> PlanResult:
    """Plan with a process-wide default :class:`Planner` (shipped robots)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = Planner()
    return _DEFAULT.plan(request, on_iteration=on_iteration, cancel=cancel)
