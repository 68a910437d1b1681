# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Forward simulation by the variational integrator (issue 3 item 5).

Knot times: a run starts from two equal knots ``x0 = x1 = FK(theta0)``, so the
mechanism is at rest at the midpoint ``t = h/2`` of the first interval. Taking
that instant as the reference's t = 0 (at rest at theta0), knot k sits at
``t = k h - h/2``. Released from rest under constant torques, the motion is
even in t (the dynamics are time-reversible), so knot 0, at ``t = -h/2``, is
compared with the reference at ``+h/2``.
"""

from mctraj_planner.core import baseline
from mctraj_planner.core import dynamics
from mctraj_planner.core import joints
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import simulate
from mctraj_planner.core import urdf
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np
import pinocchio
import pytest
from scipy.interpolate import CubicHermiteSpline

ACROBOT_START = (-np.pi / 2, np.pi / 4)
# Second order: the error shrinks by 4 when h halves.
ORDER_RATIO_RANGE = (3.5, 4.6)
REFERENCE_H = 1e-4
CONVERGENCE_DURATION = 1.0
ACROBOT_STEPS = (0.02, 0.01, 0.005)
ACROBOT_ANGLE_TOL = 2e-2  # at h = 0.01
ARM_STEPS = (0.01, 0.005, 0.0025)
ARM_ANGLE_TOL = 3e-2  # at h = 0.0025
# The arm starts bent and holds 80 % of its gravity torques: it sags and swings
# under the remaining fifth of its weight (the torques stay constant).
ARM_START = (0.0, 0.5, 0.5, 0.0, 0.0, 0.0)
ARM_TORQUE_FRACTION = 0.8

ENERGY_DURATION = 10.0
ENERGY_H = 0.01
CONSTRAINT_TOL = 1e-9
UNIT_NORM_TOL = 1e-12
# The energy error oscillates O(h^2); it peaks (about 1.8 J of 6.6 J at h = 0.01)
# when link 2 whips round at about 35 rad/s, a third of a radian per step.
ENERGY_ERROR_BOUND = 2.5
# Drift: the mean error of the last second against that of the first.
ENERGY_DRIFT_TOL = 0.2

HOLD_H = 0.02
HOLD_STEPS = 50
HOLD_TOL = 1e-8
STATIC_TORQUE_TOL = 1e-8
NEWTON_RESIDUAL_TOL = 1e-12
SMALL_STEP_ACCEL_RTOL = 1e-4


@pytest.fixture(scope='module')
def robots():
    """Load the shipped acrobot (joint 2 actuated) and arm (gravity on), by name."""
    return {name: mechanism.load_robot(name) for name in ('acrobot', 'arm')}


def _run(model, theta0, torques, h, duration):
    """Simulate from rest at theta0 with constant torques; (angles (N, nj), x, lam)."""
    n = int(round(duration / h)) + 1
    x_start = kinematics.forward_kinematics(model, np.asarray(theta0, dtype=float))
    x, lam = simulate.simulate(model, x_start, x_start, np.tile(torques, (n - 1, 1)), h)
    assert x.shape == (n, model.nb, 7) and lam.shape == (n - 2, model.nj, 5), \
        f'simulate returned shapes {x.shape}, {lam.shape} for {n} knots'
    return kinematics.joint_angles(model, x, reference=theta0), x, lam


def _angle_errors(model, theta0, torques, steps):
    """Max joint-angle error over 1 s against pinocchio ABA + RK4, per step size."""
    times, theta, dtheta = baseline.simulate_minimal(
        model, theta0, np.zeros(model.nj), torques, CONVERGENCE_DURATION, REFERENCE_H)
    reference = CubicHermiteSpline(times, theta, dtheta)
    errors = []
    for h in steps:
        angles, _, _ = _run(model, theta0, torques, h, CONVERGENCE_DURATION)
        knot_times = np.abs(np.arange(len(angles)) * h - h / 2)
        errors.append(np.abs(angles - reference(knot_times)).max())
    return np.array(errors)


def _assert_second_order(what, steps, errors, h_tol, tol):
    ratios = errors[:-1] / errors[1:]
    figures = f'{what}: errors {errors} rad at h = {steps}, ratios {ratios}'
    assert errors[steps.index(h_tol)] <= tol, f'{figures}; must be <= {tol} at h = {h_tol}'
    assert np.all((ratios >= ORDER_RATIO_RANGE[0]) & (ratios <= ORDER_RATIO_RANGE[1])), \
        f'{figures}; ratios must lie in {ORDER_RATIO_RANGE} (second order)'


def test_acrobot_converges_at_second_order(robots):
    acrobot = robots['acrobot']
    errors = _angle_errors(acrobot, ACROBOT_START, np.zeros(acrobot.nu), ACROBOT_STEPS)
    _assert_second_order('acrobot', ACROBOT_STEPS, errors, 0.01, ACROBOT_ANGLE_TOL)


def test_arm_under_gravity_converges_at_second_order(robots):
    arm = robots['arm']
    torques = ARM_TORQUE_FRACTION * baseline.static_torques(arm, ARM_START)[arm.actuated]
    assert np.abs(torques).max() > 10.0, f'gravity torques {torques} should be large'
    errors = _angle_errors(arm, ARM_START, torques, ARM_STEPS)
    _assert_second_order('arm', ARM_STEPS, errors, 0.0025, ARM_ANGLE_TOL)


def _energy_error(model, angles, h):
    """``E - E0`` per interval, from midpoint angles and midpoint joint rates."""
    energy = baseline.energy_minimal(model, 0.5 * (angles[1:] + angles[:-1]),
                                     np.diff(angles, axis=0) / h)
    return energy - energy[0], energy[0]


@pytest.mark.slow
def test_unactuated_acrobot_keeps_constraints_and_energy(robots):
    acrobot = robots['acrobot']
    torques = np.zeros(acrobot.nu)
    angles, x, _ = _run(acrobot, ACROBOT_START, torques, ENERGY_H, ENERGY_DURATION)
    xp, xc = joints.parent_child_poses(acrobot, x)
    violation = np.abs(joints.joint_constraint(acrobot, xp, xc)).max()
    assert violation <= CONSTRAINT_TOL, \
        f'joint-constraint violation {violation:.2e} over {ENERGY_DURATION} s > {CONSTRAINT_TOL}'
    unit = np.abs(np.linalg.norm(x[..., 3:], axis=-1) - 1.0).max()
    assert unit <= UNIT_NORM_TOL, f'quaternion norms drift by {unit:.2e} > {UNIT_NORM_TOL}'

    error, e0 = _energy_error(acrobot, angles, ENERGY_H)
    per_second = int(round(1.0 / ENERGY_H))
    worst = np.abs(error).max()
    first, last = error[:per_second].mean(), error[-per_second:].mean()
    figures = (f'E0 = {e0:.3f} J, max |E - E0| = {worst:.3f} J, mean error first second '
               f'{first:.4f} J, last second {last:.4f} J')
    assert worst <= ENERGY_ERROR_BOUND, f'{figures}; bound {ENERGY_ERROR_BOUND} J'
    assert abs(last - first) <= ENERGY_DRIFT_TOL, \
        f'{figures}; drift tolerance {ENERGY_DRIFT_TOL} J'

    # The oscillation is the integrator's O(h^2): a quarter at h / 2.
    half_angles, _, _ = _run(acrobot, ACROBOT_START, torques, ENERGY_H / 2, 1.0)
    worst_first = np.abs(error[:per_second]).max()
    ratio = worst_first / np.abs(_energy_error(acrobot, half_angles, ENERGY_H / 2)[0]).max()
    assert ORDER_RATIO_RANGE[0] <= ratio <= ORDER_RATIO_RANGE[1], \
        f'first-second energy error {worst_first:.4f} J at h = {ENERGY_H} is {ratio:.2f} ' \
        f'times that at h / 2, expected {ORDER_RATIO_RANGE}'


@pytest.mark.parametrize('pose', ['zero', 'random'])
def test_gravity_compensation_holds_the_arm_at_rest(robots, rng, pose):
    arm = robots['arm']
    theta = np.zeros(arm.nj) if pose == 'zero' else rng.uniform(arm.lower, arm.upper)
    x = kinematics.forward_kinematics(arm, theta)
    torques, lam = simulate.gravity_compensation(arm, x)
    static = baseline.static_torques(arm, theta)
    gap = np.abs(torques - static[arm.actuated]).max()
    assert gap <= STATIC_TORQUE_TOL, \
        f'{pose} pose: compensation {torques} differs from pinocchio gravity {static} by {gap:.2e}'
    angles, _, lam_sim = _run(arm, theta, torques, HOLD_H, HOLD_STEPS * HOLD_H)
    drift = np.abs(angles - theta).max()
    assert drift <= HOLD_TOL, \
        f'{pose} pose: joint angles drift {drift:.2e} rad in {HOLD_STEPS} steps'
    lam_gap = np.abs(lam_sim - lam).max() / max(1.0, np.abs(lam).max())
    assert lam_gap <= HOLD_TOL, \
        f'{pose} pose: simulated joint forces differ by {lam_gap:.2e} (relative)'


def test_newton_step_solves_del_and_constraints(robots):
    acrobot = robots['acrobot']
    h = 0.01
    _, x, _ = _run(acrobot, ACROBOT_START, np.zeros(acrobot.nu), h, 0.5)
    torques = np.array([[0.7], [-0.4]])
    x2, lam = simulate.step(acrobot, x[-2], x[-1], torques[0], torques[1], h)
    knots = np.stack([x[-2], x[-1], x2])
    del_res = np.abs(dynamics.del_residual(acrobot, knots, torques, lam[None], h)).max()
    xp, xc = joints.parent_child_poses(acrobot, x2)
    joint_res = np.abs(joints.joint_constraint(acrobot, xp, xc)).max()
    assert max(del_res, joint_res) < NEWTON_RESIDUAL_TOL, \
        f'Newton step residuals: DEL {del_res:.2e}, joints {joint_res:.2e}'


@pytest.mark.filterwarnings('ignore::RuntimeWarning')
@pytest.mark.parametrize('h, torque', [(10.0, 0.0), (1e3, 0.0), (0.01, np.nan), (0.01, np.inf)],
                         ids=['h=10', 'h=1000', 'nan-torque', 'inf-torque'])
def test_failed_step_raises_a_clear_error(robots, h, torque):
    acrobot = robots['acrobot']
    x = kinematics.forward_kinematics(acrobot, ACROBOT_START)
    u = np.full(acrobot.nu, torque)
    with pytest.raises(MctrajError) as info:
        simulate.step(acrobot, x, x, u, u, h)
    assert info.value.code in (ErrorCode.SOLVER_FAILED, ErrorCode.INVALID_REQUEST), \
        f'h = {h}, torque = {torque}: code {info.value.code!r}, message {info.value.message!r}'


def test_zero_step_size_is_rejected(robots):
    acrobot = robots['acrobot']
    x = kinematics.forward_kinematics(acrobot, ACROBOT_START)
    u = np.zeros(acrobot.nu)
    with pytest.raises(MctrajError) as info:
        simulate.step(acrobot, x, x, u, u, 0.0)
    assert info.value.code == ErrorCode.INVALID_REQUEST, f'code {info.value.code!r}'


def test_newton_tolerance_scales_with_the_residual(robots, rng):
    """
    At a small step (momentum rows scaled by m |r| / h) Newton converges, to the true motion.

    The oracle is pinocchio's ABA at the middle knot: the joint angles' second
    difference over the step is the acceleration of the continuous dynamics
    to O(h^2) (measured: 2e-6 of the largest acceleration at h = 5e-4).
    """
    arm = robots['arm']
    arm.pin_model.gravity = pinocchio.Motion(np.asarray(arm.gravity), np.zeros(3))
    data = arm.pin_model.createData()
    h = 5e-4
    for _ in range(3):
        theta = rng.uniform(-1.0, 1.0, arm.nj)
        rates = rng.normal(size=arm.nj)
        x0 = kinematics.forward_kinematics(arm, theta)
        x1 = kinematics.forward_kinematics(arm, theta + h * rates)
        x2, lam = simulate.step(arm, x0, x1, np.zeros(arm.nu), np.zeros(arm.nu), h)
        assert np.abs(np.linalg.norm(x2[:, 3:], axis=1) - 1.0).max() < UNIT_NORM_TOL
        theta1 = theta + h * rates
        theta2 = kinematics.joint_angles(arm, x2, reference=theta1)
        acceleration = (theta2 - 2.0 * theta1 + theta) / h ** 2
        expected = pinocchio.aba(arm.pin_model, data, urdf.to_pinocchio_q(arm, theta1),
                                 (theta2 - theta) / (2.0 * h), np.zeros(arm.nj))
        gap = np.abs(acceleration - expected).max()
        assert gap <= SMALL_STEP_ACCEL_RTOL * np.abs(expected).max(), (
            f'step acceleration {acceleration} != ABA {expected} (gap {gap:.2e})')
