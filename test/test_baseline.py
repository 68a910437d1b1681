# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""Minimal-coordinate reference (pinocchio ABA + RK4), energy, static torques and IK."""

from mctraj_planner.core import baseline
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import quaternion
from mctraj_planner.errors import MctrajError
import numpy as np
import pytest

ENERGY_REL_TOL = 1e-6
IK_TOL = 1e-8
REST_TOL = 1e-9
ARM_GOAL_DEG = [0, 45, 90, -70, 90, 45]


def test_rk4_conserves_energy_of_unactuated_acrobot(acrobot):
    times, theta, dtheta = baseline.simulate_minimal(
        acrobot, [-np.pi / 2, np.pi / 4], [0.0, 0.0], [0.0], duration=2.0, h=1e-3)
    assert theta.shape == (2001, 2) and times.shape == (2001,), f'shapes {theta.shape}'
    assert abs(times[-1] - 2.0) < 1e-12, f'last time {times[-1]}'
    energy = baseline.energy_minimal(acrobot, theta, dtheta)
    drift = abs(energy - energy[0]).max() / abs(energy[0])
    assert drift < ENERGY_REL_TOL, f'relative energy drift {drift:.2e} > {ENERGY_REL_TOL:.0e}'
    swing = np.ptp(theta[:, 0])
    assert swing > 1.0, f'the released acrobot must swing, range {swing}'


KINETIC_FD_STEP = 1e-6
KINETIC_RTOL = 1e-7


def kinetic_from_link_velocities(model, theta, dtheta):
    """
    Kinetic energy from the links' own motion, without pinocchio's energy.

    Each body's centre-of-mass velocity and body-frame angular velocity
    (``omega = 2 vec(q* (x) qdot)``) come from central differences of the
    forward kinematics along ``dtheta``; the energy is
    ``sum_b m_b |c_b'|^2 / 2 + omega_b^T J_b omega_b / 2``.
    """
    eps = KINETIC_FD_STEP
    plus = kinematics.forward_kinematics(model, theta + eps * dtheta)
    minus = kinematics.forward_kinematics(model, theta - eps * dtheta)
    here = kinematics.forward_kinematics(model, theta)
    velocity = (plus[:, :3] - minus[:, :3]) / (2 * eps)
    qdot = (plus[:, 3:] - minus[:, 3:]) / (2 * eps)
    omega = 2.0 * quaternion.mul(quaternion.conj(here[:, 3:]), qdot)[:, 1:]
    return 0.5 * (np.sum(model.mass * np.sum(velocity ** 2, axis=1))
                  + np.einsum('bi,bij,bj->', omega, model.inertia, omega))


@pytest.mark.parametrize('name', ['acrobot', 'arm'])
def test_energy_matches_hand_formula(name, acrobot, arm, rng):
    model = {'acrobot': acrobot, 'arm': arm}[name]
    for _ in range(3):
        theta, dtheta = rng.normal(size=model.nj), rng.normal(size=model.nj)
        poses = kinematics.forward_kinematics(model, theta)
        potential = -np.sum(model.mass * (poses[:, :3] @ model.gravity))
        rest = baseline.energy_minimal(model, theta, np.zeros(model.nj))
        assert abs(rest - potential) < 1e-12, f'potential {rest} != sum m g z {potential}'
        moving = baseline.energy_minimal(model, theta[None], dtheta[None])
        kinetic = kinetic_from_link_velocities(model, theta, dtheta)
        assert moving.shape == (1,) and kinetic > 0.0
        assert abs((moving[0] - rest) - kinetic) <= KINETIC_RTOL * kinetic, (
            f'{name}: kinetic energy {moving[0] - rest:.12g} (pinocchio) != {kinetic:.12g} '
            '(link velocities)')


def test_static_torques_hold_the_arm(arm):
    theta = np.deg2rad([10, 30, -20, 40, 15, -25])
    tau = baseline.static_torques(arm, theta)
    _, traj, rates = baseline.simulate_minimal(arm, theta, np.zeros(6), tau, 0.1, 0.01)
    drift = abs(traj - theta).max() + abs(rates).max()
    assert drift < REST_TOL, f'gravity-compensated arm moved by {drift}'
    assert abs(tau).max() > 1.0, f'gravity torques suspiciously small: {tau}'


def test_callable_torques_and_passive_joints(acrobot):
    def ramp(t):
        return np.array([5.0 * t])

    _, theta_c, _ = baseline.simulate_minimal(acrobot, [-np.pi, 0], [0, 0], ramp, 0.2, 0.01)
    _, theta_0, _ = baseline.simulate_minimal(acrobot, [-np.pi, 0], [0, 0], [0.0], 0.2, 0.01)
    assert abs(theta_0 - theta_0[0]).max() < 1e-12, 'hanging acrobot without torque must rest'
    assert abs(theta_c[-1, 1]) > 1e-3, 'the elbow must move under the ramp torque'
    with pytest.raises(MctrajError):
        baseline.simulate_minimal(acrobot, [0, 0], [0, 0], [0.0, 0.0], 0.2, 0.01)
    with pytest.raises(MctrajError):
        baseline.simulate_minimal(acrobot, [0, 0], [0, 0], [0.0], 0.205, 0.01)


def test_ik_reaches_the_arm_goal(arm):
    goal = mechanism.default_goal(arm)
    theta, residual = baseline.inverse_kinematics(arm, goal, arm.start_positions)
    assert residual < IK_TOL, f'IK residual {residual:.2e}'
    reached = kinematics.end_effector_position(arm, kinematics.forward_kinematics(arm, theta))
    err = abs(reached - goal).max()
    assert err < IK_TOL, f'FK of the IK solution misses the goal by {err}'
    assert np.all((arm.lower <= theta) & (theta <= arm.upper)), f'IK left the limits: {theta}'


def test_ik_with_orientation_recovers_the_paper_angles(arm):
    angles = np.deg2rad(ARM_GOAL_DEG)
    poses = kinematics.forward_kinematics(arm, angles)
    goal = kinematics.end_effector_position(arm, poses)
    start = angles + np.deg2rad([5, -5, 5, -5, 5, -5])
    theta, residual = baseline.inverse_kinematics(arm, goal, start,
                                                  orientation=poses[arm.ee_body, 3:])
    assert residual < IK_TOL, f'IK residual with orientation {residual:.2e}'
    assert abs(theta - angles).max() < 1e-6, f'IK angles {np.rad2deg(theta)}'


def test_ik_reports_unreachable_targets(arm):
    _, residual = baseline.inverse_kinematics(arm, [5.0, 0.0, 0.0], arm.start_positions,
                                              max_iter=50)
    assert residual > 1.0, f'a target 5 m away cannot be reached, residual {residual}'
