# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The initial guess from the robot itself and the horizon from the motion (issue 9, issue 17 item 2).

Inverse kinematics at the goal within the joint limits (checked by forward
kinematics), the rest-to-rest joint-space interpolation, the torques and
joint forces of :func:`simulate.inverse_dynamics` against pinocchio's RNEA
and the DEL residual, the horizon rule of :mod:`mctraj_planner.core.horizon`,
and ``UNREACHABLE`` for a goal that only a configuration outside the limits
reaches. No solve runs here (the suite of ``mctraj bench --suite robots``
measures the solves).
"""

import pathlib
import types

from mctraj_planner.core import dynamics
from mctraj_planner.core import fidelity
from mctraj_planner.core import guess
from mctraj_planner.core import horizon
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import simulate
from mctraj_planner.core import suite
from mctraj_planner.core.request_limits import AUTO_EFFORT_ROOM, AUTO_LIMIT_FRACTION
from mctraj_planner.core.request_limits import AUTO_MIN_DURATION, AUTO_WARM_HORIZON_BAND
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np
import pytest

DATA = pathlib.Path(__file__).parent / 'data'
ARMS = ('ur5', 'panda', 'xarm7')

# A planar two-link arm whose joints only bend one way: [0, 1.2] rad each.
ONE_WAY_ARM = """<?xml version="1.0"?>
<robot name="one_way">
  <link name="base"/>
  <link name="link1">
    <inertial><origin xyz="0 0 0.25"/><mass value="1.0"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0 0 0.25"/><mass value="1.0"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="link1"/><axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.2" effort="50" velocity="2"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="0 0 0.5"/><axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.2" effort="50" velocity="2"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/><child link="tip"/><origin xyz="0 0 0.5"/>
  </joint>
</robot>
"""


@pytest.fixture(scope='module')
def arms():
    return {name: suite.load_arm(name) for name in ARMS}


@pytest.fixture(scope='module')
def chain5():
    return mechanism.MechanismModel.from_urdf(DATA / 'chain5.urdf')


def _prepared(planner, name, goal):
    """Return the resolved request: default guess and horizon (no solve)."""
    return planner._prepare(PlanRequest(robot=name, goal_position=goal))


@pytest.mark.parametrize('name', ARMS)
def test_goal_configuration_is_within_the_limits_and_reaches_the_goal(arms, name):
    model = arms[name]
    goals = suite.random_goals(model, 3)
    start = np.asarray(model.start_positions, dtype=float)
    for goal in goals:
        theta, residual = guess.goal_configuration(model, goal, None, start)
        assert np.all(theta >= model.lower) and np.all(theta <= model.upper), (
            f'{name}: IK angles {theta} outside [{model.lower}, {model.upper}]')
        reached = kinematics.end_effector_position(
            model, kinematics.forward_kinematics(model, theta[None]))[0]
        assert np.linalg.norm(reached - goal) <= guess.IK_REACH_TOL, (
            f'{name}: FK of the IK angles {reached} misses the goal {goal}')
        assert residual <= guess.IK_REACH_TOL
        # No whole turn of any joint, within its limits, brings it closer to the start.
        for j in range(model.nj):
            for turn in (-2.0 * np.pi, 2.0 * np.pi):
                other = theta[j] + turn
                if model.lower[j] <= other <= model.upper[j]:
                    assert abs(other - start[j]) >= abs(theta[j] - start[j]), (
                        f'{name} joint {j}: {theta[j]} is a turn further from the start '
                        f'{start[j]} than {other}')


def test_nearest_winding_moves_by_whole_turns_within_the_limits(arms):
    model = arms['ur5']   # +-2 pi joints
    theta = np.array([3.0, -3.0, 1.0, 6.0, -6.0, 0.5])
    start = np.zeros(6)
    shifted = guess.nearest_winding(model, theta, start)
    np.testing.assert_allclose(np.round((shifted - theta) / (2 * np.pi)) * 2 * np.pi,
                               shifted - theta, atol=1e-12)
    np.testing.assert_allclose(shifted, [3.0, -3.0, 1.0, 6.0 - 2 * np.pi, 2 * np.pi - 6.0, 0.5])


def test_rest_to_rest_profile_starts_and_ends_at_rest():
    for knots in (3, 4, 5, 21, 51):
        s = guess.rest_to_rest_profile(knots)
        assert s.shape == (knots,)
        assert s[0] == 0.0 and s[1] == 0.0, 'the start knots are fixed at rest'
        if knots >= 4:
            assert s[-1] == 1.0 and s[-2] == 1.0, 'equal last two knots: terminal rest'
        assert np.all(np.diff(s) >= 0.0), 'monotone'


def _interpolated(model, seed):
    """Return a seeded goal, its resolved request, the interpolated angles and their poses."""
    goal = suite.random_goals(model, 1, seed=seed)[0]
    prep = _prepared(Planner([model]), model.name, goal)
    theta = guess.interpolated_angles(prep)
    return goal, prep, theta, kinematics.forward_kinematics(model, theta)


@pytest.mark.parametrize('name', ARMS)
def test_interpolation_guess_reaches_the_goal_at_rest(arms, name):
    model = arms[name]
    goal, prep, theta, x = _interpolated(model, 11)
    np.testing.assert_allclose(theta[0], prep.theta0)
    np.testing.assert_allclose(theta[-1], prep.theta_goal)
    np.testing.assert_array_equal(x[-1], x[-2])
    assert np.linalg.norm(kinematics.end_effector_position(model, x[-1:])[0] - goal) <= 1e-4
    assert np.all(theta >= model.lower - 1e-12) and np.all(theta <= model.upper + 1e-12)


@pytest.mark.parametrize('name', ARMS)
def test_guess_torques_match_rnea_and_the_del_residual_is_small(arms, name):
    model = arms[name]
    _, prep, theta, x = _interpolated(model, 12)
    u, lam = simulate.inverse_dynamics(model, x, prep.h)
    assert u.shape == (prep.knots - 1, model.nu) and lam.shape == (prep.knots - 2, model.nj, 5)
    # Continuous-time RNEA on the same joint path (central-difference rates, as the
    # fidelity figure): the discrete inverse dynamics agree to the discretisation, O(h^2).
    fid = fidelity.plan_fidelity(model, theta, prep.h, u, prep.dtheta0, 'rest')
    assert fid.figure < 0.02, f'{name}: guess torques vs RNEA: {fid.figure:.4f} relative'
    # The DEL residual, relative to the weight forces m g h: small for these torques,
    # not for the static ones (gravity compensation knot by knot) on the same motion.
    scale = float(np.max(model.mass)) * 9.81 * prep.h
    moving = np.max(np.abs(dynamics.del_residual(model, x, u, lam, prep.h))) / scale
    static = [simulate.gravity_compensation(model, xk) for xk in x[1:-1]]
    u_s = np.array([s[0] for s in static])
    u_s = np.concatenate([u_s, u_s[-1:]])
    lam_s = np.array([s[1] for s in static])
    held = np.max(np.abs(dynamics.del_residual(model, x, u_s, lam_s, prep.h))) / scale
    assert moving < 1e-2 and moving < 0.1 * held, (
        f'{name}: DEL residual {moving:.2e} (static torques {held:.2e}) of m g h')


def test_inverse_dynamics_at_rest_is_gravity_compensation(chain5, rng):
    theta = rng.uniform(-1.0, 1.0, chain5.nj)
    x = kinematics.forward_kinematics(chain5, np.repeat(theta[None], 5, axis=0))
    u, lam = simulate.inverse_dynamics(chain5, x, 0.05)
    u_g, lam_g = simulate.gravity_compensation(chain5, x[0])
    np.testing.assert_allclose(u, np.broadcast_to(u_g, u.shape), atol=1e-8)
    np.testing.assert_allclose(lam, np.broadcast_to(lam_g, lam.shape), atol=1e-8)


@pytest.mark.parametrize('name', ARMS)
def test_chosen_horizon_keeps_the_guess_within_the_limits(arms, name):
    model = arms[name]
    planner = Planner([model])
    assert model.settings['duration'] == 0.0 and model.settings['knots'] == 0
    for i, goal in enumerate(suite.random_goals(model, 3, seed=13)):
        for scaling in (1.0, 0.3):
            prep = planner._prepare(PlanRequest(robot=name, goal_position=goal,
                                                max_velocity_scaling=scaling))
            duration = prep.h * (prep.knots - 1)
            assert duration == pytest.approx(horizon.choose_horizon(
                model, prep.theta0, prep.theta_goal, scaling)[0])
            theta = guess.interpolated_angles(prep)
            step = np.max(np.abs(np.diff(theta, axis=0)), axis=0) / prep.h
            assert np.all(step <= scaling * model.velocity_limit), (
                f'{name} goal {i}: guess rates {step} beyond {scaling} x the limits')
            x = kinematics.forward_kinematics(model, theta)
            u, _ = simulate.inverse_dynamics(model, x, prep.h)
            gravity = np.max([np.abs(simulate.gravity_compensation(model, xk)[0]) for xk in x],
                             axis=0)
            within = gravity < AUTO_LIMIT_FRACTION * model.effort_limit
            assert np.all(np.abs(u[:, within]) <= model.effort_limit[within]), (
                f'{name} goal {i}: guess torques beyond the effort limits')


def test_horizon_of_no_motion_and_given_values(arms):
    model = arms['ur5']
    start = np.zeros(model.nj)
    duration, knots = horizon.choose_horizon(model, start, start)
    assert duration == AUTO_MIN_DURATION and knots == 26
    assert horizon.choose_horizon(model, start, start + 1.0, duration=3.0) == (3.0, 76)
    assert horizon.choose_horizon(model, start, start, duration=3.0, knots=31) == (3.0, 31)
    far = horizon.choose_horizon(model, start, start + 3.0)
    near = horizon.choose_horizon(model, start, start + 1.0)
    slow = horizon.choose_horizon(model, start, start + 1.0, scaling=0.25)
    assert far[0] > near[0] and slow[0] > near[0], (far, near, slow)


def test_a_warm_start_keeps_its_plans_automatic_horizon_within_the_band(arms):
    model = arms['ur5']
    planner = Planner([model])
    goal = suite.random_goals(model, 1, seed=13)[0]
    own = planner._prepare(PlanRequest(robot='ur5', goal_position=goal))
    duration = own.h * (own.knots - 1)

    def warm(previous_duration, previous_knots, **fields):
        previous = types.SimpleNamespace(times=np.linspace(0.0, previous_duration,
                                                           previous_knots))
        return planner._prepare(PlanRequest(robot='ur5', goal_position=goal,
                                            warm_start=previous, **fields))

    # Within the band: the previous plan's shape, so Ipopt starts from its optimum.
    for factor in (1.0 + 0.9 * AUTO_WARM_HORIZON_BAND, 1.0 - 0.9 * AUTO_WARM_HORIZON_BAND):
        kept = warm(duration / factor, own.knots + 3)
        assert kept.knots == own.knots + 3
        assert kept.h == pytest.approx(duration / factor / (own.knots + 2), rel=1e-12)
    # Beyond it, a named guess, or a horizon the request or settings give: its own.
    for prep in (warm(duration * (1.0 + 1.5 * AUTO_WARM_HORIZON_BAND), own.knots + 3),
                 warm(duration * (1.0 - 1.5 * AUTO_WARM_HORIZON_BAND), own.knots + 3),
                 warm(duration, own.knots + 3, initial_guess='rest_to_rest')):
        assert (prep.knots, prep.h) == (own.knots, own.h)
    given = warm(duration, own.knots + 3, knots=own.knots)
    assert given.knots == own.knots
    duration_given = warm(duration * 1.02, own.knots + 3, duration=2.0)
    assert duration_given.knots != own.knots + 3
    assert duration_given.h * (duration_given.knots - 1) == pytest.approx(2.0)


def test_a_nudged_goal_of_an_automatic_horizon_starts_from_the_previous_multipliers():
    # Its own automatic horizon differs from the first goal's (48 and 47 knots here), so
    # without keeping the first plan's the warm start had the joint path but no multipliers.
    model = suite.load_arm('chain5')
    planner = Planner([model])
    goal = suite.random_goals(model, 1, seed=3)[0]
    first = planner.plan(PlanRequest(robot='chain5', goal_position=goal, timeout=600.0))
    assert first.success, first.message
    nudged = goal + np.array([0.012, 0.0, -0.016])
    request = PlanRequest(robot='chain5', goal_position=nudged, timeout=600.0,
                          warm_start=first)
    prep = planner._prepare(request)
    assert prep.knots == first.times.size
    problem, _ = planner.problem(model, prep.knots, prep.h, False, 'maximal')
    assert guess.problem_key(problem) == first.solution['shape']
    again = planner.plan(request)
    assert again.success, again.message
    assert again.stats.iterations < first.stats.iterations
    print(f'chain5, 2 cm nudge: {again.stats.iterations} iterations warm, '
          f'{first.stats.iterations} cold')


def test_the_effort_rule_leaves_room_where_gravity_takes_most_of_a_limit():
    # chain5's first suite goal: along the quintic, gravity alone takes 81 % of an effort limit,
    # so 0.8 x the limit left nothing for the motion and the rule asked for 24 s.
    model = suite.load_arm('chain5')
    goal = suite.suite_goals(model, 1)[0]
    start = model.start_positions
    travel = goal.theta - start
    s, ds, dds = horizon.quintic(np.linspace(0.0, 1.0, horizon.EFFORT_SAMPLES))
    theta = start + s[:, None] * travel
    zero = np.zeros_like(theta)
    gravity = fidelity.rnea_torques(model, theta, zero, zero)[:, model.actuated]
    limit = model.effort_limit
    assert np.max(np.abs(gravity) / limit) > AUTO_LIMIT_FRACTION - AUTO_EFFORT_ROOM
    moving = horizon.effort_time(model, start, travel)
    assert moving < 3.0, f'{moving:.3g} s'
    # At that moving time the quintic's torques stay within the full limits where gravity
    # alone is within 0.8 x them, and the rule is tight at one sample and joint.
    tau = fidelity.rnea_torques(model, theta, ds[:, None] * travel / moving,
                                dds[:, None] * travel / moving ** 2)[:, model.actuated]
    within = np.abs(gravity) < AUTO_LIMIT_FRACTION * limit
    assert np.all(np.abs(tau[within]) <= np.broadcast_to(limit, tau.shape)[within] * (1 + 1e-9))
    dynamic = np.abs(tau - gravity)
    room = np.maximum(AUTO_LIMIT_FRACTION * limit - np.sign(tau - gravity) * gravity,
                      AUTO_EFFORT_ROOM * limit)
    assert np.max(dynamic / room) == pytest.approx(1.0)


def test_a_goal_reached_only_outside_the_joint_limits_is_unreachable():
    model = mechanism.MechanismModel.from_urdf(ONE_WAY_ARM)
    planner = Planner([model])
    inside = kinematics.end_effector_position(
        model, kinematics.forward_kinematics(model, np.array([[0.6, 0.6]])))[0]
    assert _prepared(planner, 'one_way', inside).theta_goal is not None
    # The mirror image: within the reach, but the joints would have to bend the other way.
    outside = kinematics.end_effector_position(
        model, kinematics.forward_kinematics(model, np.array([[-0.6, -0.6]])))[0]
    with pytest.raises(MctrajError) as err:
        planner.plan(PlanRequest(robot='one_way', goal_position=outside))
    assert err.value.code == ErrorCode.UNREACHABLE
    assert 'joint position limits' in str(err.value) and 'misses it by' in str(err.value)
