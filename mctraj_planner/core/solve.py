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
    Default for any URDF without settings of its own.
``interpolation``
    Joint angles on a straight line from the start to an inverse-kinematics
    goal configuration, with the static torques and multipliers of each knot.
    Default for the arm: measured here 17-26 iterations against 44-167 from
    gravity compensation (with and without gravity).
``warm``
    The primal and dual solution of ``request.warm_start`` (same robot and
    shape; otherwise its joint trajectory resampled to the new knots).
"""

import collections
import dataclasses
import logging
import threading
import time
from typing import Any, Callable, Optional, Tuple

import cyipopt
from mctraj_planner.core import fidelity
from mctraj_planner.core import guess as guesses
from mctraj_planner.core import ipopt_options
from mctraj_planner.core import joint_limits
from mctraj_planner.core import kinematics
from mctraj_planner.core import linsolve
from mctraj_planner.core import mechanism
from mctraj_planner.core import minimal
from mctraj_planner.core import nlp
from mctraj_planner.core import quaternion as quat
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.core import simulate
from mctraj_planner.core import types
from mctraj_planner.core.types import IterationInfo, PlanRequest, PlanResult, SolveStats
from mctraj_planner.core.types import Validation
from mctraj_planner.errors import clip_text, ErrorCode, invalid, MctrajError
import numpy as np
import yaml

# Problem structures a Planner keeps (least recently used dropped first).
MAX_CACHED_PROBLEMS = 4
LOG = logging.getLogger(__name__)

MAX_VIOLATION = 1e-6
SIM_CHECK_TOL = 1e-2
SIM_CHECK_FRACTION = 0.25
STEP_ACTIVE_TOL = 1e-6
# Limits hold beyond the solver's tolerance: the angle rows meet constr_viol_tol (1e-6), i.e.
# the angle read from the attitudes is within 2e-6 rad of the bounded angle variable; ten times
# that is the slack of plan validation (rad, per interval for velocities, relative for efforts).
LIMIT_TOL = 2e-5

IPOPT_STATUS = {
    0: 'Solve_Succeeded', 1: 'Solved_To_Acceptable_Level', 2: 'Infeasible_Problem_Detected',
    3: 'Search_Direction_Becomes_Too_Small', 4: 'Diverging_Iterates', 5: 'User_Requested_Stop',
    6: 'Feasible_Point_Found', -1: 'Maximum_Iterations_Exceeded', -2: 'Restoration_Failed',
    -3: 'Error_In_Step_Computation', -4: 'Maximum_CpuTime_Exceeded',
    -5: 'Maximum_WallTime_Exceeded', -10: 'Not_Enough_Degrees_Of_Freedom',
    -11: 'Invalid_Problem_Definition', -12: 'Invalid_Option', -13: 'Invalid_Number_Detected',
    -100: 'Unrecoverable_Exception', -101: 'NonIpopt_Exception_Thrown',
    -102: 'Insufficient_Memory', -199: 'Internal_Error'}


def load_solver_options(name: str) -> dict:
    """
    Ipopt options of a named set: ``config/solver/default.yaml`` merged with ``<name>.yaml``.

    Each file is checked and typed by :func:`ipopt_options.check`.
    """
    folder = mechanism.config_dir() / 'solver'
    options = {}
    for stem in ('default', name):
        path = folder / f'{stem}.yaml'
        if stem != 'default' and not path.is_file():
            raise invalid(f'unknown solver option set {clip_text(name)!r} (no {path})',
                          solver=name)
        options.update(ipopt_options.check(yaml.safe_load(path.read_text()), field=str(path)))
    return options


@dataclasses.dataclass
class _Prepared:
    """A validated request, resolved against the robot's settings."""

    model: object
    knots: int
    h: float
    theta0: np.ndarray
    dtheta0: np.ndarray
    x_start: np.ndarray
    goal: np.ndarray
    orientation: object
    tolerance: float
    timeout: float
    options: dict
    guess: str
    terminal: str = joint_limits.DEFAULT_TERMINAL
    velocity_scaling: float = 1.0


class _IpoptAdapter:
    """cyipopt's problem object: times our callbacks, streams iterations, stops on request."""

    def __init__(self, problem, on_iteration, cancel, deadline, exact_hessian):
        self.problem = problem
        self.on_iteration = on_iteration
        self.cancel = cancel
        self.deadline = deadline
        self.time_callbacks = 0.0
        self.iterations = 0
        self.regularised = 0
        self.stop_reason = None
        self.start = time.perf_counter()
        # With hessian_approximation limited-memory Ipopt never calls hessian().
        self.exact_hessian = bool(exact_hessian)

    def _timed(self, fun, *args):
        t = time.perf_counter()
        try:
            return fun(*args)
        finally:
            self.time_callbacks += time.perf_counter() - t

    def objective(self, z):
        f = self._timed(self.problem.objective, z)
        if not np.isfinite(f):
            raise cyipopt.CyIpoptEvaluationError()
        return f

    def gradient(self, z):
        return self._timed(self.problem.gradient, z)

    def constraints(self, z):
        c = self._timed(self.problem.constraints, z)
        if not np.all(np.isfinite(c)):
            raise cyipopt.CyIpoptEvaluationError()
        return c

    def jacobianstructure(self):
        return self.problem.jacobianstructure()

    def jacobian(self, z):
        return self._timed(self.problem.jacobian, z)

    def hessianstructure(self):
        return self.problem.hessianstructure()

    def hessian(self, z, lagrange, obj_factor):
        return self._timed(self.problem.hessian, z, lagrange, obj_factor)

    def intermediate(self, alg_mod, iter_count, obj_value, inf_pr, inf_du, mu, d_norm,
                     regularization_size, alpha_du, alpha_pr, ls_trials):
        self.iterations = int(iter_count)
        if regularization_size > 0:
            self.regularised += 1
        elapsed = time.perf_counter() - self.start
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
        if time.perf_counter() > self.deadline:
            self.stop_reason = ErrorCode.TIMEOUT
            return False
        return True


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

    """

    def __init__(self, robots=(), max_problems=MAX_CACHED_PROBLEMS):
        self._robots = {}
        self.max_problems = int(max_problems)
        self._problems = collections.OrderedDict()
        self._guesses = {}
        self._lock = threading.Lock()
        for model in robots:
            self.add_robot(model)

    def add_robot(self, model: mechanism.MechanismModel) -> None:
        """Make ``model`` plannable under ``model.name`` (replacing any robot of that name)."""
        self._robots[model.name] = model
        self._problems = collections.OrderedDict(
            (k, v) for k, v in self._problems.items() if k[0] != model.name)
        self._guesses = {k: v for k, v in self._guesses.items() if k[0][0] != model.name}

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
        model = self.robot(request.robot)
        if request.gravity is not None:
            g = float(request.gravity)
            if not np.isfinite(g):
                raise invalid('gravity must be finite', field='gravity', value=g)
            model = self._with_gravity(model, g)
        settings = model.settings
        duration, knots, timeout = types.check_horizon(request.duration, request.knots,
                                                       request.timeout)
        knots = knots or int(settings['knots'])
        duration = duration or float(settings['duration'])
        timeout = timeout or types.DEFAULT_TIMEOUT
        goal, orientation = types.check_goal(request.goal_position, request.goal_orientation)
        theta0, dtheta0 = self._start(model, request.start)
        joint_limits.check_start(model, theta0, dtheta0)
        terminal = joint_limits.check_terminal(request.terminal or settings['terminal'])
        scaling = joint_limits.check_velocity_scaling(request.max_velocity_scaling or 1.0)
        guess = request.initial_guess
        if guess == 'auto':
            guess = 'warm' if request.warm_start is not None else (
                settings['initial_guess']['method'])
        if guess not in guesses.INITIAL_GUESSES:
            raise invalid(f'unknown initial guess {clip_text(guess)!r} (one of auto, '
                          f'{", ".join(guesses.INITIAL_GUESSES)})', field='initial_guess')
        if guess == 'warm' and request.warm_start is None:
            raise invalid('initial guess "warm" needs a previous result', field='warm_start')
        if request.hessian not in ('exact', 'lbfgs'):
            raise invalid(f'hessian must be exact or lbfgs, got {clip_text(request.hessian)!r}',
                          field='hessian')
        if request.coordinates not in minimal.COORDINATES:
            raise invalid(f'coordinates must be maximal or minimal, got '
                          f'{clip_text(request.coordinates)!r}', field='coordinates')
        if request.coordinates == 'minimal' and request.hessian != 'lbfgs':
            raise invalid('the minimal-coordinate formulation has no exact Hessian (pinocchio '
                          'binds no second-order dynamics derivatives): use hessian lbfgs',
                          field='hessian')
        guesses.check_reach(model, goal, orientation, theta0)
        h = duration / (knots - 1)
        x_start = kinematics.forward_kinematics(model, np.stack([theta0, theta0 + h * dtheta0]))
        options = load_solver_options(settings['solver'])
        options.update(ipopt_options.check(request.options))
        return _Prepared(model, knots, h, theta0, dtheta0, x_start, goal, orientation,
                         float(settings['goal_tolerance']), timeout, options, guess, terminal,
                         scaling)

    def _with_gravity(self, model, g):
        key = (model.name, 'gravity', g)
        if key not in self._problems:
            settings = robot_settings.thaw(model.settings)
            settings['gravity'] = [0.0, 0.0, -g]
            self._problems[key] = mechanism.MechanismModel.from_urdf(model.urdf, settings)
        return self._problems[key]

    @staticmethod
    def _start(model, start):
        theta0 = np.array(model.start_positions, dtype=float)
        dtheta0 = np.zeros(model.nj)
        start = types.check_start(start, model.joint_names)
        if start is None:
            return theta0, dtheta0
        index = [model.joint_names.index(name) for name in start.names]
        theta0[index] = start.positions
        if start.velocities is not None:
            dtheta0[index] = start.velocities
        return theta0, dtheta0

    # ------------------------------------------------------------------ solving

    def problem(self, model: mechanism.MechanismModel, knots: int, h: float,
                orientation_goal: bool, coordinates: str = 'maximal') -> tuple:
        """
        Return the cached problem of a robot, shape and formulation.

        :class:`nlp.TrajectoryProblem` for maximal coordinates,
        :class:`minimal.MinimalProblem` for minimal ones; both offer the same
        interface to the rest of the solve.
        """
        key = (model.name, tuple(model.gravity), knots, round(h, 12), orientation_goal,
               coordinates)
        with self._lock:
            if key in self._problems:
                self._problems.move_to_end(key)
            else:
                weights = nlp.CostWeights(**dict(model.settings['cost']))
                kind = minimal.MinimalProblem if coordinates == 'minimal' else (
                    nlp.TrajectoryProblem)
                self._problems[key] = kind(model, knots, h, weights, orientation_goal)
                while len(self._problems) > self.max_problems:
                    self._problems.popitem(last=False)
            return self._problems[key], key

    def plan(self, request: PlanRequest, on_iteration: Optional[Callable] = None,
             cancel: Any = None) -> PlanResult:
        """
        Plan a trajectory.

        Parameters
        ----------
        request : PlanRequest
            What to plan.
        on_iteration : callable, optional
            Called with an :class:`IterationInfo` after every Ipopt iteration.
        cancel : threading.Event-like, optional
            ``cancel.is_set()`` stops the solve within one iteration.

        Returns
        -------
        PlanResult
            Also for failed solves (``success`` False, ``code`` says why).

        Raises
        ------
        MctrajError
            For bad requests, before any solve.

        """
        t_start = time.perf_counter()
        prep = self._prepare(request)
        model = prep.model
        t_build = time.perf_counter()
        problem, key = self.problem(model, prep.knots, prep.h, prep.orientation is not None,
                                    request.coordinates)
        t_build = time.perf_counter() - t_build
        t_guess = time.perf_counter()
        x0, u0, lam0, q_ref, warm = guesses.initial_guess(prep, problem, request, self._guesses)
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
        options['hessian_approximation'] = ('exact' if request.hessian == 'exact'
                                            else 'limited-memory')
        options.setdefault('max_wall_time', float(prep.timeout))
        options = linsolve.kkt_solver_options(options, problem.n + problem.m)
        adapter = _IpoptAdapter(problem, on_iteration, cancel, t_start + prep.timeout,
                                request.hessian == 'exact')
        z, info, t_setup, t_solve = _run_ipopt(problem, adapter, options, z0, warm,
                                               model.effort_limit)
        fallback = linsolve.fallback_options(options, info['status'])
        if fallback is not None and adapter.stop_reason is None:
            # The run-time linear solver failed: the same solve on MUMPS (logged once).
            options = fallback
            adapter.regularised = 0
            z, info, t_setup_again, t_solve_again = _run_ipopt(problem, adapter, options, z0,
                                                               warm, model.effort_limit)
            t_setup += t_setup_again
            t_solve += t_solve_again
        result = self._result(request, prep, problem, key, z, info, adapter, options)
        stats = result.stats
        stats.time_build = t_build + t_setup
        stats.time_guess = t_guess
        stats.time_callbacks = adapter.time_callbacks
        stats.time_ipopt = t_solve - adapter.time_callbacks
        stats.wall_time = time.perf_counter() - t_start
        LOG.debug('solve %s: %s in %d iterations, %.3f s', request.solve_id, result.code.name,
                  stats.iterations, stats.wall_time)
        return result

    def _result(self, request, prep, problem, key, z, info, adapter, options):
        model = prep.model
        x, u, lam = problem.unpack(z)
        status = int(info['status'])
        status_text = IPOPT_STATUS.get(status, str(status))
        c = problem.constraints(z)
        lb, ub, cl, cu = problem.bounds(model.effort_limit)
        violation = float(max(np.max(np.maximum(cl - c, 0.0)), np.max(np.maximum(c - cu, 0.0)),
                              np.max(np.maximum(lb - z, 0.0)), np.max(np.maximum(z - ub, 0.0))))
        angles = kinematics.joint_angles(model, x, reference=prep.theta0)
        ee = kinematics.end_effector_position(model, x)
        validation = validate_plan(model, prep, x, u, angles, violation,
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
        converged = status == 0
        if adapter.stop_reason is not None:
            code = adapter.stop_reason
        elif status == -5:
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
        if code == ErrorCode.SOLVER_FAILED:
            steps = c[problem.row_step]
            if steps.size and np.min(steps) <= STEP_ACTIVE_TOL:
                message += (f'; the attitude-step limit of {problem.max_step:.3g} rad per knot '
                            f'(half of max_joint_step) is active: this motion may need more '
                            f'knots than {prep.knots}')
            active = (_active_limits(problem, z, c, lb, ub, cl, cu)
                      if isinstance(problem, nlp.TrajectoryProblem) else [])
            if active:
                message += '; active limits: ' + ', '.join(active)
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


def _run_ipopt(problem, adapter, options, z0, warm, effort_limit):
    """
    Run Ipopt on ``problem`` through ``adapter``; return ``(z, info, t_setup, t_solve)``.

    ``options`` are checked (:func:`ipopt_options.check`); ``warm`` holds the
    duals of a warm start (or None). Times are wall seconds of setting the
    problem up and of the solve itself.
    """
    t_setup = time.perf_counter()
    lb, ub, cl, cu = problem.bounds(effort_limit)
    ipopt = cyipopt.Problem(n=problem.n, m=problem.m, problem_obj=adapter,
                            lb=lb, ub=ub, cl=cl, cu=cu)
    ipopt_options.apply(ipopt, options)
    # Ipopt applies these only with nlp_scaling_method user-scaling (our default).
    ipopt.set_problem_scaling(1.0, problem.variable_scaling(), None)
    solve_kwargs = {}
    if warm is not None:
        ipopt.add_option('warm_start_init_point', 'yes')
        solve_kwargs = {'lagrange': warm['mult_g'], 'zl': warm['mult_x_l'],
                        'zu': warm['mult_x_u']}
    t_setup = time.perf_counter() - t_setup
    t_solve = time.perf_counter()
    try:
        z, info = ipopt.solve(z0, **solve_kwargs)
    finally:
        t_solve = time.perf_counter() - t_solve
        ipopt.close()
    return z, info, t_setup, t_solve


def validate_plan(model: mechanism.MechanismModel, prep: _Prepared, x: np.ndarray,
                  u: np.ndarray, angles: np.ndarray, violation: float,
                  simulator: Callable = simulate.simulate) -> Validation:
    """
    Run the checks of issue 4 item 7; returns a :class:`Validation`.

    ``simulator(model, x0, x1, u, h) -> (poses, ...)`` is the forward simulation
    of the formulation's own integrator: the variational integrator for maximal
    coordinates, ``MinimalProblem.simulate`` (implicit midpoint) for minimal ones.
    """
    failures = []
    ee_error = float(np.linalg.norm(kinematics.end_effector_position(model, x[-1]) - prep.goal))
    if not ee_error <= prep.tolerance:
        failures.append(f'end-effector error {ee_error:.3e} m exceeds the goal tolerance '
                        f'{prep.tolerance:.1e} m')
    if prep.orientation is not None:
        rot_err = float(np.linalg.norm(quat.mul(quat.conj(prep.orientation),
                                                x[-1, model.ee_body, 3:])[1:]))
        if not rot_err <= prep.tolerance:
            failures.append(f'end-effector attitude error {rot_err:.3e} exceeds the tolerance')
    if not violation <= MAX_VIOLATION:
        failures.append(f'max constraint violation {violation:.3e} exceeds {MAX_VIOLATION:.0e}')
    step = float(np.max(np.abs(np.diff(angles, axis=0)))) if len(angles) > 1 else 0.0
    max_step = float(model.settings['max_joint_step'])
    if not step <= max_step:
        failures.append(f'a joint moves {step:.3f} rad between two knots (limit {max_step} rad)')
    k = max(3, int(np.ceil(SIM_CHECK_FRACTION * (prep.knots - 1))) + 1)
    try:
        xs, _ = simulator(model, x[0], x[1], u[:k - 1], prep.h)
        sim_error = float(np.max(np.abs(kinematics.joint_angles(model, xs, reference=prep.theta0)
                                        - angles[:k])))
    except MctrajError as exc:
        sim_error = float('inf')
        failures.append(f'forward simulation of the plan failed: {exc.message}')
    if not sim_error <= SIM_CHECK_TOL:
        failures.append(f'forward simulation departs from the plan by {sim_error:.3e} rad '
                        f'(limit {SIM_CHECK_TOL:.0e}) over the first quarter')
    limits = check_limits(model, angles, u, prep.h, prep.velocity_scaling, prep.terminal)
    failures.extend(limits['failures'])
    return Validation(ok=not failures, ee_error=ee_error, max_violation=violation,
                      max_joint_step=step, sim_error=sim_error,
                      position_excess=limits['position'], velocity_excess=limits['velocity'],
                      effort_excess=limits['effort'], final_speed=limits['final_speed'],
                      failures=failures)


def _worst(excess, names, what, unit, tol):
    """Largest excess over a limit, and a failure line naming the joint if beyond tol."""
    flat = np.max(excess, axis=0) if excess.ndim > 1 else excess
    j = int(np.argmax(flat))
    worst = float(max(flat[j], 0.0))
    line = (f'joint {names[j]!r} leaves its {what} by {worst:.3g} {unit}'
            if worst > tol else None)
    return worst, line


def check_limits(model, angles, torques, h, scaling=1.0, terminal='free'):
    """
    Check a plan against the URDF limits and the terminal mode (issue 17 item 3).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    angles : ndarray, shape (N, nj)
        Joint angles tracked through their winding.
    torques : ndarray, shape (N-1, nu)
        Planned torques.
    h : float
        Time step, s.
    scaling : float
        ``max_velocity_scaling`` the plan was made with; the planned intervals
        (all but the start's, which the request gives) are held to it.
    terminal : str
        ``'rest'`` also requires the last interval to stand still.

    Returns
    -------
    dict
        ``position`` (rad), ``velocity`` (rad/s), ``effort`` (N m): the largest
        excess over a limit (0 inside); ``final_speed`` (rad/s); ``failures``:
        one line per limit left by more than :data:`LIMIT_TOL` (relative for
        efforts), naming the joint and the amount.

    """
    failures = []
    lower, upper = joint_limits.position_bounds(model)
    excess = np.maximum(angles - upper, lower - angles)
    position, line = _worst(excess, model.joint_names, 'position limits', 'rad', LIMIT_TOL)
    failures += [line] if line else []
    rates = joint_limits.interval_rates(angles, h)
    vmax = joint_limits.velocity_limit(model, scaling)
    excess = np.abs(rates[1:]) - vmax if len(rates) > 1 else np.zeros((1, model.nj))
    velocity, line = _worst(excess, model.joint_names, 'velocity limit', 'rad/s', LIMIT_TOL / h)
    failures += [line] if line else []
    limit = np.where(np.isfinite(model.effort_limit), model.effort_limit, np.inf)
    excess = np.abs(np.asarray(torques)) - limit
    effort, line = _worst(excess if excess.size else np.zeros(1), model.actuated_names or ('',),
                          'effort limit', 'N m', LIMIT_TOL * max(1.0, float(np.min(limit))))
    failures += [line] if line else []
    final = np.abs(rates[-1])
    final_speed = float(np.max(final))
    if terminal == 'rest' and final_speed * h > LIMIT_TOL:
        j = int(np.argmax(final))
        failures.append(f'the plan ends moving (rest was asked): joint '
                        f'{model.joint_names[j]!r} at {final_speed:.3g} rad/s over the last '
                        'interval')
    return {'position': position, 'velocity': velocity, 'effort': effort,
            'final_speed': final_speed, 'failures': failures}


def _guess_angles(problem, x, prep):
    """Joint angles of an initial guess, unwrapped from the start angles; (N, nj)."""
    theta = kinematics.joint_angles(problem.model, x, reference=prep.theta0)
    theta[:2] = np.stack([prep.theta0, prep.theta0 + prep.h * prep.dtheta0])
    return theta


def _active_limits(problem, z, c, lb, ub, cl, cu, tol=1e-6):
    """Names of the joint position and velocity limits at or beyond their bound at z."""
    names = problem.model.joint_names
    out = []
    theta = z[problem.idx_theta[2:]]
    lo, hi = lb[problem.idx_theta[2:]], ub[problem.idx_theta[2:]]
    at = (theta <= lo + tol) | (theta >= hi - tol)
    out += [f'{names[j]} position' for j in np.flatnonzero(np.any(at, axis=0))]
    rows = problem.row_joint_step[:-1] if problem.terminal == 'rest' else problem.row_joint_step
    at = (c[rows] <= cl[rows] + tol) | (c[rows] >= cu[rows] - tol)
    at &= cu[rows] < joint_limits.WINDING_STEP
    out += [f'{names[j]} velocity' for j in np.flatnonzero(np.any(at, axis=0))]
    return out


_DEFAULT = None


def plan(request: PlanRequest, on_iteration: Optional[Callable] = None,
         cancel: Any = None) -> PlanResult:
    """Plan with a process-wide default :class:`Planner` (shipped robots)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = Planner()
    return _DEFAULT.plan(request, on_iteration=on_iteration, cancel=cancel)
