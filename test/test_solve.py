# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
``Planner.plan`` (issue 4 items 2-5, 7-8): solves, guesses, stream, cancel, errors, validation.

The ``slow`` tests solve the paper's three problems once each (module-scoped
fixtures) from their default guesses with the default options. The fast tests
use a short acrobot problem: 21 knots over 1 s, the goal being the end-effector
position after a small joint motion from the hanging start.
"""

import math
import threading
import time

from mctraj_planner.core import ipopt_run
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import nlp
from mctraj_planner.core import quaternion
from mctraj_planner.core import urdf
from mctraj_planner.core import validation
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import IterationInfo, JointStart, PlanRequest, PlanResult
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np
from planner_doubles import SOLVE_TIMEOUT
import pytest

# Issue 4 item 8: the accuracy targets, never loosened.
TOL = 1e-6
CONSTR_VIOL_TOL = 1e-6
GOAL_TOL = 1e-4
COST_RTOL = 1e-6

SHORT_KNOTS = 21
SHORT_DURATION = 1.0
# Joint motion from the hanging start whose end-effector position is the short goal
# (measured: 22 iterations exact, 51 limited-memory).
SHORT_MOTION = (0.6, -0.4)
CANCEL_AFTER = 3
# Solves that must succeed get the longest time limit: a slow machine must not fail them.
# The timeout test holds its solve at this iteration until the time limit has passed.
HOLD_AT = 2
# Tampering that validation must catch.
TORQUE_OFFSET = 1.0  # N m on every planned torque
FLIP_ANGLE = 2.0  # rad added to joint 2 at one knot

PAPER_PROBLEMS = {'acrobot_swing_up': ('acrobot', None), 'arm_reach_no_gravity': ('arm', 0.0),
                  'arm_reach_gravity': ('arm', None)}


@pytest.fixture(scope='module')
def planner():
    """Return the one planner of this module (its problem cache persists across tests)."""
    return Planner()


def paper_request(planner, name, **fields):
    fields.setdefault('timeout', SOLVE_TIMEOUT)
    robot, gravity = PAPER_PROBLEMS[name]
    fields.setdefault('terminal', 'free')    # the paper's problems end free
    if robot == 'acrobot':
        fields.setdefault('initial_guess', 'paper')   # and problem A starts from its guess
    return PlanRequest(robot=robot, goal_position=mechanism.default_goal(planner.robot(robot)),
                       gravity=gravity, solve_id=name, **fields)


def solve_paper(planner, name):
    result = planner.plan(paper_request(planner, name))
    s = result.stats
    print(f'{name}: {result.code.name}, {s.iterations} iterations, wall {s.wall_time:.3f} s '
          f'(build {s.time_build:.3f}, guess {s.time_guess:.3f}, '
          f'callbacks {s.time_callbacks:.3f}, Ipopt {s.time_ipopt:.3f}), cost {s.cost:.6g}, '
          f'ee error {s.ee_error:.2e} m, max violation {s.max_violation:.1e}; '
          f'n={s.n_variables}, m={s.n_constraints}, nnz(jac)={s.nnz_jac}, nnz(hess)={s.nnz_hess}')
    return result


@pytest.fixture(scope='module')
def acrobot_swing_up(planner):
    return solve_paper(planner, 'acrobot_swing_up')


@pytest.fixture(scope='module')
def arm_reach_no_gravity(planner):
    return solve_paper(planner, 'arm_reach_no_gravity')


@pytest.fixture(scope='module')
def arm_reach_gravity(planner):
    return solve_paper(planner, 'arm_reach_gravity')


@pytest.fixture(scope='module')
def short_goal(acrobot):
    """End-effector position of a small joint motion of the acrobot from its start."""
    theta = acrobot.start_positions + np.array(SHORT_MOTION)
    return kinematics.end_effector_position(acrobot, kinematics.forward_kinematics(acrobot, theta))


def short_request(goal, **fields):
    fields.setdefault('timeout', SOLVE_TIMEOUT)
    # The goal is no equilibrium of the passive first joint: the short problem ends free.
    fields.setdefault('terminal', 'free')
    return PlanRequest(robot='acrobot', goal_position=goal, knots=SHORT_KNOTS,
                       duration=SHORT_DURATION, **fields)


@pytest.fixture(scope='module')
def short_result(planner, short_goal):
    return planner.plan(short_request(short_goal, solve_id='short'))


def describe(result):
    s = result.stats
    return (f'{result.code.name} ({s.solver_status_text}) "{result.message}", '
            f'{s.iterations} iterations, failures {result.validation.failures}')


# --------------------------------------------------------------------------- the paper's problems


@pytest.mark.slow
@pytest.mark.parametrize('name', list(PAPER_PROBLEMS))
def test_paper_problem_solves_and_validates(name, request):
    result = request.getfixturevalue(name)
    s = result.stats
    assert float(s.options['tol']) == TOL and float(s.options['constr_viol_tol']) == (
        CONSTR_VIOL_TOL), f'{name}: options {s.options}'
    assert s.options['hessian_approximation'] == 'exact'
    assert result.success and result.code == ErrorCode.OK and s.solver_status == 0, (
        f'{name}: {describe(result)}')
    assert result.validation.ok, f'{name}: validation failed: {result.validation.failures}'
    assert s.ee_error <= GOAL_TOL, f'{name}: end-effector error {s.ee_error:.3e} m'
    assert s.max_violation <= CONSTR_VIOL_TOL, f'{name}: max violation {s.max_violation:.3e}'
    assert math.isfinite(s.cost), f'{name}: cost {s.cost}'


@pytest.mark.slow
def test_warm_start_converges_faster_to_the_same_cost(planner, arm_reach_gravity):
    cold = arm_reach_gravity
    assert cold.success, describe(cold)
    warm = planner.plan(paper_request(planner, 'arm_reach_gravity', warm_start=cold))
    rel = abs(warm.stats.cost - cold.stats.cost) / abs(cold.stats.cost)
    print(f'arm warm start: {warm.stats.iterations} iterations (cold {cold.stats.iterations}), '
          f'cost {warm.stats.cost:.10g} (cold {cold.stats.cost:.10g}, rel diff {rel:.1e}), '
          f'wall {warm.stats.wall_time:.3f} s (cold {cold.stats.wall_time:.3f} s)')
    assert warm.success, f'warm: {describe(warm)}'
    assert warm.stats.iterations < cold.stats.iterations, (
        f'warm start took {warm.stats.iterations} iterations, cold {cold.stats.iterations}')
    assert rel <= COST_RTOL, (
        f'warm cost {warm.stats.cost:.10g} vs cold {cold.stats.cost:.10g}: rel diff {rel:.2e}')


# --------------------------------------------------------------------------- a short problem


def test_short_problem_result_shapes(short_result, short_goal, acrobot):
    r = short_result
    assert isinstance(r, PlanResult) and r.success, describe(r)
    n, nb, nj, nu = SHORT_KNOTS, acrobot.nb, acrobot.nj, acrobot.nu
    assert r.times.shape == (n,) and r.link_poses.shape == (n, nb, 7)
    assert r.joint_positions.shape == r.joint_velocities.shape == (n, nj)
    assert r.torques.shape == (n - 1, nu) and r.joint_forces.shape == (n - 2, nj, 5)
    assert r.ee_positions.shape == (n, 3)
    np.testing.assert_allclose(r.times[-1], SHORT_DURATION, rtol=1e-12)
    np.testing.assert_allclose(r.joint_positions[0], acrobot.start_positions, atol=1e-12,
                               err_msg='the plan starts at the start')
    err = float(np.linalg.norm(r.ee_positions[-1] - short_goal))
    assert err <= GOAL_TOL and abs(err - r.stats.ee_error) <= 1e-12, (
        f'terminal error {err:.3e} m, reported {r.stats.ee_error:.3e} m')
    assert np.all(np.abs(r.torques) <= acrobot.effort_limit + 1e-6), (
        f'max |torque| {np.max(np.abs(r.torques)):.4g}, limit {acrobot.effort_limit}')
    s = r.stats
    print(f'short acrobot: {s.iterations} iterations, wall {s.wall_time:.3f} s, cost {s.cost:.6g}')


def test_reported_times_cover_the_measured_phases(planner, short_goal):
    """The phases (each measured by its own clock) fit in the wall time, which fits in ours."""
    started = time.perf_counter()
    result = planner.plan(short_request(short_goal))
    elapsed = time.perf_counter() - started
    s = result.stats
    assert result.success, describe(result)
    assert min(s.time_build, s.time_guess, s.time_callbacks, s.time_ipopt) >= 0.0, s
    assert s.time_callbacks > 0.0 and s.time_ipopt > 0.0, s
    assert s.time_build + s.time_guess + s.time_callbacks <= s.wall_time <= elapsed, (
        f'build {s.time_build}, guess {s.time_guess}, callbacks {s.time_callbacks}, wall '
        f'{s.wall_time}, measured around plan() {elapsed}')


def test_lbfgs_solves_the_short_problem(planner, short_goal, monkeypatch):
    calls = []
    exact_hessian = nlp.TrajectoryProblem.hessian

    def counting_hessian(self, *args):
        calls.append(1)
        return exact_hessian(self, *args)

    monkeypatch.setattr(nlp.TrajectoryProblem, 'hessian', counting_hessian)
    result = planner.plan(short_request(short_goal, hessian='lbfgs'))
    s = result.stats
    print(f'lbfgs short acrobot: {describe(result)}, wall {s.wall_time:.3f} s, '
          f'cost {s.cost:.6g}, success {result.success}')
    assert isinstance(result, PlanResult) and result.success, describe(result)
    assert s.ee_error <= GOAL_TOL and s.max_violation <= CONSTR_VIOL_TOL, describe(result)
    assert s.options['hessian_approximation'] == 'limited-memory', s.options
    assert not calls, f'the exact Hessian was evaluated {len(calls)} times under lbfgs'
    assert s.nnz_hess == 0, f'lbfgs reports nnz_hess = {s.nnz_hess}'
    assert s.iterations > 0 and s.wall_time > 0.0 and s.solver_status_text, s
    assert s.n_variables > 0 and s.n_constraints > 0 and s.nnz_jac > 0, s
    assert math.isfinite(s.cost) and math.isfinite(s.max_violation), s


def test_iteration_stream(planner, short_goal):
    stream = []
    result = planner.plan(short_request(short_goal), on_iteration=stream.append)
    assert result.success, describe(result)
    assert stream and all(isinstance(info, IterationInfo) for info in stream)
    numbers = [info.iteration for info in stream]
    # Ipopt reports the iteration that leaves its restoration phase twice
    # (once in restoration, once back in the regular algorithm).
    steps = np.diff(numbers)
    assert numbers[0] == 0 and np.all((steps == 0) | (steps == 1)), (
        f'iteration numbers {numbers}')
    assert numbers[-1] == result.stats.iterations, (
        f'last streamed iteration {numbers[-1]}, result {result.stats.iterations}')
    for info in stream:
        values = [getattr(info, f) for f in ('objective', 'inf_pr', 'inf_du', 'mu', 'd_norm',
                                             'regularization_size', 'alpha_du', 'alpha_pr',
                                             'elapsed')]
        assert all(math.isfinite(v) for v in values), f'non-finite figures in {info}'
        assert info.mu > 0.0 and info.ls_trials >= 0, info
    elapsed = [info.elapsed for info in stream]
    assert elapsed == sorted(elapsed), f'elapsed times not increasing: {elapsed}'
    print(f'stream: {len(stream)} reports for {numbers[-1]} iterations '
          f'({int(np.sum(steps == 0))} repeated), final inf_pr {stream[-1].inf_pr:.1e}, '
          f'inf_du {stream[-1].inf_du:.1e}, mu {stream[-1].mu:.1e}')


def test_cancel_from_the_iteration_callback(planner, acrobot):
    cancel = threading.Event()
    stream = []

    def on_iteration(info):
        stream.append(info.iteration)
        if info.iteration >= CANCEL_AFTER:
            cancel.set()

    result = planner.plan(paper_request(planner, 'acrobot_swing_up'), on_iteration=on_iteration,
                          cancel=cancel)
    print(f'cancel: {describe(result)}, streamed {stream}')
    assert result.code == ErrorCode.CANCELLED and not result.success, describe(result)
    assert result.stats.iterations <= CANCEL_AFTER + 1, (
        f'cancel set at iteration {CANCEL_AFTER}, solve ended at {result.stats.iterations}')
    assert max(stream) <= CANCEL_AFTER + 1, f'streamed {stream}'


def test_cancel_from_another_thread(planner, short_goal):
    """The callback parks at iteration 3 until the main thread has set the event."""
    cancel = threading.Event()
    reached = threading.Event()
    resume = threading.Event()
    outcome = {}

    def on_iteration(info):
        if info.iteration == CANCEL_AFTER:
            reached.set()
            resume.wait(120.0)

    def worker():
        outcome['result'] = planner.plan(short_request(short_goal), on_iteration=on_iteration,
                                         cancel=cancel)

    thread = threading.Thread(target=worker)
    thread.start()
    try:
        assert reached.wait(30.0), 'the solve never reached iteration 3'
        cancel.set()
    finally:
        resume.set()
        thread.join(30.0)
    assert not thread.is_alive(), 'the solve did not stop'
    result = outcome['result']
    assert result.code == ErrorCode.CANCELLED, describe(result)
    assert result.stats.iterations <= CANCEL_AFTER + 1, describe(result)


def test_timeout_ends_the_solve(planner, short_goal):
    """The solve is held at iteration 2 until its time limit has passed, then must stop there."""
    # The time limit: far more than this machine, now, takes to reach iteration 2 of the
    # same request (its structure and guess are cached by then, as they are below), so
    # that the solve reaches the hold however loaded the machine is.
    reached = []

    def time_to_hold(info):
        if info.iteration == HOLD_AT and not reached:
            reached.append(info.elapsed)

    assert planner.plan(short_request(short_goal), on_iteration=time_to_hold).success
    timeout = round(max(1.0, 20.0 * reached[0]), 1)
    held = []

    def on_iteration(info):
        if info.iteration == HOLD_AT and not held:
            held.append(info.elapsed)
            # info.elapsed counts from after the plan call began: past the timeout by this
            # clock, the solve's own deadline has passed too.
            until = time.perf_counter() + timeout - info.elapsed
            while time.perf_counter() <= until:
                threading.Event().wait(until - time.perf_counter())

    result = planner.plan(short_request(short_goal, timeout=timeout), on_iteration=on_iteration)
    print(f'timeout {timeout} s: {describe(result)}, wall {result.stats.wall_time:.3f} s '
          f'(held at iteration {HOLD_AT} from {held} s)')
    assert held, f'the solve never reached iteration {HOLD_AT}: {describe(result)}'
    assert result.code == ErrorCode.TIMEOUT and not result.success, describe(result)
    assert result.stats.iterations == HOLD_AT, describe(result)
    assert f'time limit of {timeout:g} s' in result.message, result.message


def test_repeat_solve_reuses_the_structure(short_goal, acrobot, monkeypatch):
    built = []

    class CountingProblem(nlp.TrajectoryProblem):
        """Count the problems built (their knots and time step)."""

        def __init__(self, *args, **kwargs):
            built.append(args[1:3])
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(nlp, 'TrajectoryProblem', CountingProblem)
    planner = Planner()
    first = planner.plan(short_request(short_goal))
    h = SHORT_DURATION / (SHORT_KNOTS - 1)
    problem, key = planner.problem(planner.robot('acrobot'), SHORT_KNOTS, h, False)
    second = planner.plan(short_request(short_goal))
    again, _ = planner.problem(planner.robot('acrobot'), SHORT_KNOTS, h, False)
    print(f'time_build: first {first.stats.time_build * 1e3:.1f} ms, repeat '
          f'{second.stats.time_build * 1e3:.1f} ms; time_guess: first '
          f'{first.stats.time_guess * 1e3:.1f} ms, repeat {second.stats.time_guess * 1e3:.1f} ms')
    assert first.success and second.success, f'{describe(first)}; {describe(second)}'
    assert len(built) == 1, f'problems built: {built}'
    assert isinstance(problem, CountingProblem) and again is problem
    assert first.solution['shape'] == second.solution['shape'] == key
    np.testing.assert_allclose(second.stats.cost, first.stats.cost, rtol=1e-9)


# --------------------------------------------------------------------------- bad requests


def bad_request(robot='acrobot', goal_position=(0.0, 0.0, 1.0), **fields):
    """Return a request that only differs from a good one in the fields given."""
    return PlanRequest(robot=robot, goal_position=np.array(goal_position, dtype=float),
                       **fields)


def _start(names, positions, velocities=None):
    return JointStart(tuple(names), np.array(positions, dtype=float),
                      None if velocities is None else np.array(velocities, dtype=float))


ARM_GOAL = (0.3, 0.1, 0.6)
BAD_REQUESTS = {
    'nan_goal': (bad_request(goal_position=[np.nan, 0.0, 1.0]),
                 ErrorCode.INVALID_REQUEST, 'goal position'),
    'inf_goal': (bad_request(goal_position=[0.0, np.inf, 1.0]),
                 ErrorCode.INVALID_REQUEST, 'goal position'),
    'two_component_goal': (bad_request(goal_position=[0.0, 1.0]),
                           ErrorCode.INVALID_REQUEST, 'goal position'),
    'zero_quaternion': (bad_request('arm', ARM_GOAL, goal_orientation=np.zeros(4)),
                        ErrorCode.INVALID_REQUEST, 'orientation'),
    'nan_quaternion': (bad_request('arm', ARM_GOAL,
                                   goal_orientation=np.array([1.0, np.nan, 0.0, 0.0])),
                       ErrorCode.INVALID_REQUEST, 'orientation'),
    'unknown_robot': (bad_request('r2d2'), ErrorCode.UNKNOWN_ROBOT, 'r2d2'),
    'two_knots': (bad_request(knots=2), ErrorCode.INVALID_REQUEST, 'knots'),
    'negative_knots': (bad_request(knots=-5), ErrorCode.INVALID_REQUEST, 'knots'),
    'negative_duration': (bad_request(duration=-1.0), ErrorCode.INVALID_REQUEST, 'duration'),
    'nan_duration': (bad_request(duration=np.nan), ErrorCode.INVALID_REQUEST, 'duration'),
    'beyond_reach': (bad_request('arm', (5.0, 0.0, 0.0)), ErrorCode.UNREACHABLE, 'reach'),
    'out_of_plane': (bad_request('acrobot', (0.0, 0.3, 0.5)), ErrorCode.UNREACHABLE,
                     'workspace'),
    'unknown_start_joint': (bad_request(start=_start(['elbow'], [0.0])),
                            ErrorCode.INVALID_REQUEST, 'elbow'),
    'repeated_start_joint': (bad_request(start=_start(['joint1', 'joint1'], [0.0, 0.1])),
                             ErrorCode.INVALID_REQUEST, 'repeated'),
    'start_positions_size': (bad_request(start=_start(['joint1', 'joint2'], [0.0])),
                             ErrorCode.INVALID_REQUEST, 'positions'),
    'start_velocities_size': (bad_request(start=_start(['joint1', 'joint2'], [0.0, 0.0],
                                                       [1.0])),
                              ErrorCode.INVALID_REQUEST, 'velocities'),
    'nan_start': (bad_request(start=_start(['joint1'], [np.nan])),
                  ErrorCode.INVALID_REQUEST, 'finite'),
    'bad_hessian': (bad_request(hessian='bfgs'), ErrorCode.INVALID_REQUEST, 'hessian'),
    'warm_without_result': (bad_request(initial_guess='warm'), ErrorCode.INVALID_REQUEST,
                            'warm'),
}


@pytest.mark.parametrize('name', list(BAD_REQUESTS))
def test_bad_request_raises_before_any_solve(name, planner, monkeypatch):
    request, code, phrase = BAD_REQUESTS[name]

    def no_solve(*args, **kwargs):
        raise AssertionError(f'{name}: an Ipopt problem was created for a bad request')

    monkeypatch.setattr(ipopt_run.ipopt_c, 'IpoptProblem', no_solve)
    calls = []
    for check in (planner.validate,
                  lambda req: planner.plan(req, on_iteration=calls.append)):
        with pytest.raises(MctrajError) as info:
            check(request)
        error = info.value
        assert error.code == code, f'{name}: {error.code.name} ({error.message}), want {code.name}'
        assert phrase in error.message, f'{name}: message {error.message!r} lacks {phrase!r}'
        assert not calls, f'{name}: on_iteration called {len(calls)} times'


# --------------------------------------------------------------------------- plan validation


def test_validate_plan_flags_tampered_plans(planner, short_result, short_goal, acrobot):
    r = short_result
    assert r.success, describe(r)
    # validate_plan takes the planner's resolved request (goal, tolerance, knots, h).
    prep = planner._prepare(short_request(short_goal))
    x, u, angles = r.link_poses, r.torques, r.joint_positions
    violation = r.stats.max_violation
    clean = validation.validate_plan(acrobot, prep, x, u, angles, violation)
    assert clean.ok, f'the planned trajectory fails validation: {clean.failures}'
    assert clean.sim_error <= validation.SIM_CHECK_TOL, clean

    tampered = validation.validate_plan(acrobot, prep, x, u + TORQUE_OFFSET, angles, violation)
    print(f'torques + {TORQUE_OFFSET} N m: sim error {tampered.sim_error:.3e} rad '
          f'(clean {clean.sim_error:.1e}); {tampered.failures}')
    assert not tampered.ok and tampered.sim_error > validation.SIM_CHECK_TOL, tampered
    assert any('forward simulation' in f for f in tampered.failures), tampered.failures

    knot = SHORT_KNOTS - 3
    theta = np.array(angles)
    theta[knot, 1] += FLIP_ANGLE
    flipped_x = np.array(x)
    flipped_x[knot] = kinematics.forward_kinematics(acrobot, theta[knot])
    flipped_angles = kinematics.joint_angles(acrobot, flipped_x)
    flipped = validation.validate_plan(acrobot, prep, flipped_x, u, flipped_angles, violation)
    print(f'joint 2 flipped by {FLIP_ANGLE} rad at knot {knot}: max step '
          f'{flipped.max_joint_step:.3f} rad (clean {clean.max_joint_step:.3f}); '
          f'{flipped.failures}')
    assert not flipped.ok and flipped.max_joint_step > float(acrobot.settings['max_joint_step'])
    assert any('moves' in f for f in flipped.failures), flipped.failures

    violated = validation.validate_plan(acrobot, prep, x, u, angles, 10 * CONSTR_VIOL_TOL)
    assert not violated.ok and any('violation' in f for f in violated.failures), violated


def test_the_simulation_check_restarts_from_the_plan_and_still_flags_tampered_torques(
        planner, short_result, short_goal, acrobot, monkeypatch):
    # Segments of two intervals: the rollout restarts from the plan's poses at knots 0, 2, ...
    r = short_result
    prep = planner._prepare(short_request(short_goal))
    monkeypatch.setattr(validation, 'SIM_SEGMENT_TIME', 2.0 * prep.h)
    calls = []
    simulate_once = validation.simulate.simulate

    def simulator(model, x0, x1, u, h):
        calls.append((x0, len(u)))
        return simulate_once(model, x0, x1, u, h)

    monkeypatch.setattr(validation.simulate, 'simulate', simulator)
    x, u, angles = r.link_poses, r.torques, r.joint_positions
    clean = validation.validate_plan(acrobot, prep, x, u, angles, r.stats.max_violation,
                                     simulator)
    assert clean.ok and clean.sim_error <= validation.SIM_CHECK_TOL, clean
    starts = [int(np.flatnonzero([np.array_equal(xk, x0) for xk in x])[0]) for x0, _ in calls]
    assert len(calls) >= 2 and starts == [2 * i for i in range(len(calls))], starts
    assert all(n == 2 for _, n in calls), calls
    tampered = validation.validate_plan(acrobot, prep, x, u + TORQUE_OFFSET, angles,
                                        r.stats.max_violation, simulator)
    assert not tampered.ok and tampered.sim_error > validation.SIM_CHECK_TOL, tampered


# --------------------------------------------------------------------------- README promises

# The request limits as the README states them ("Answers"): knots 0 or in [3, 2001],
# duration in [0, 60] s, timeout in [0, 3600] s (0: the default).
LIMIT_CASES = [('knots', 3, True), ('knots', 2001, True), ('knots', 2002, False),
               ('duration', 60.0, True), ('duration', 60.000001, False),
               ('timeout', 3600.0, True), ('timeout', 3600.000001, False),
               ('timeout', 1e-3, True), ('timeout', -1e-3, False)]


@pytest.mark.parametrize('field, value, accepted', LIMIT_CASES,
                         ids=[f'{f}={v}' for f, v, _ in LIMIT_CASES])
def test_request_limits_are_the_documented_ones(planner, field, value, accepted):
    request = PlanRequest(robot='acrobot',
                          goal_position=mechanism.default_goal(planner.robot('acrobot')),
                          **{field: value})
    if accepted:
        planner.validate(request)
        return
    with pytest.raises(MctrajError) as info:
        planner.validate(request)
    assert info.value.code == ErrorCode.INVALID_REQUEST and field in info.value.message, (
        info.value)


def test_orientation_goal_from_a_partial_start(planner, arm):
    """
    The README's service example, solved: arm, imposed attitude, a start naming two joints.

    Checked outside the solver: pinocchio's forward kinematics of the planned
    final joint angles gives the end-effector link's rotation, compared with the
    goal's; the named start joints start where asked, the others at the
    configured start, all at rest.
    """
    import pinocchio

    angles = np.deg2rad(arm.settings['goal_angles_deg'])
    poses = kinematics.forward_kinematics(arm, angles)
    goal = kinematics.end_effector_position(arm, poses)
    attitude = poses[arm.ee_body, 3:]
    start = _start(['joint1', 'joint5'], [0.2, 0.5])
    result = planner.plan(PlanRequest(robot='arm', goal_position=goal, goal_orientation=attitude,
                                      start=start, duration=1.5, knots=31, solve_id='readme',
                                      timeout=SOLVE_TIMEOUT))
    assert result.success, describe(result)
    first = dict(zip(result.joint_names, result.joint_positions[0]))
    expected = dict(zip(arm.joint_names, arm.start_positions))
    expected.update(joint1=0.2, joint5=0.5)
    assert first == pytest.approx(expected, abs=1e-9), first
    np.testing.assert_allclose(result.joint_velocities[0], 0.0, atol=1e-9)
    data = arm.pin_model.createData()
    pinocchio.forwardKinematics(arm.pin_model, data,
                                urdf.to_pinocchio_q(arm, result.joint_positions[-1]))
    rotation = data.oMi[arm.ee_body + 1].rotation
    gap = float(np.linalg.norm(pinocchio.log3(quaternion.rotmat(attitude).T @ rotation)))
    # The goal rows box each component of vec(q_goal* q) in +-tol/sqrt(3): |vec| <= tol,
    # so the rotation angle is at most 2 asin(tol).
    attitude_tol = 2.0 * math.asin(float(arm.settings['goal_tolerance']))
    end = kinematics.end_effector_position(
        arm, kinematics.forward_kinematics(arm, result.joint_positions[-1]))
    print(f'orientation goal: {describe(result)}, attitude gap {gap:.2e} rad, position gap '
          f'{np.linalg.norm(end - goal):.2e} m')
    assert np.linalg.norm(end - goal) <= GOAL_TOL
    assert gap <= attitude_tol, f'final attitude {gap:.2e} rad away from the goal'


def test_problem_structures_are_kept_least_recently_used_first(arm):
    """A worker's Planner keeps at most max_problems structures (issue 10: bounded memory)."""
    planner = Planner(max_problems=2)
    first, _ = planner.problem(arm, 5, 0.1, False)
    second, _ = planner.problem(arm, 6, 0.1, False)
    assert planner.problem(arm, 5, 0.1, False)[0] is first  # a hit, now the most recent
    planner.problem(arm, 7, 0.1, False)
    assert planner.problem(arm, 5, 0.1, False)[0] is first
    assert planner.problem(arm, 6, 0.1, False)[0] is not second  # dropped, rebuilt
    assert len(planner._problems) == 2
