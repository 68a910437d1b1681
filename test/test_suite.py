# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The robot suite of issue 9 (``mctraj bench --suite robots``), its goals and defaults.

The defaults that make any URDF plannable without settings (the end effector,
the joints locked automatically off its chain, a start inside the limits) are
checked on real URDFs of ``example-robot-data`` and on a small tree written
here. The CI subset of the suite plans three goals on each of two robots
through the CLI and checks the table against the plans; the full suite is a
benchmark (``mctraj bench --suite robots``, figures in the README).
"""

import json

from mctraj_planner import cli
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import suite
from mctraj_planner.core.validation import LIMIT_TOL
from mctraj_planner.errors import MctrajError
import numpy as np
import pytest

# A tree: hinge -> a -> wrist -> c, and a gripper finger (revolute) and a prismatic slide
# hanging off a; the default end effector is c, so finger and slide are off its chain.
TREE_URDF = """<robot name="tree">
  <link name="world"/>
  <link name="a"><inertial><mass value="1.0"/><origin xyz="0 0 0.2"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="c"><inertial><mass value="0.5"/><origin xyz="0 0 0.1"/>
    <inertia ixx="0.004" iyy="0.004" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="finger_link"><inertial><mass value="0.1"/><origin xyz="0 0 0.02"/>
    <inertia ixx="1e-4" iyy="1e-4" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="s"><inertial><mass value="0.2"/><origin xyz="0 0 0.02"/>
    <inertia ixx="1e-4" iyy="1e-4" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="hinge" type="revolute"><parent link="world"/><child link="a"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="3"/></joint>
  <joint name="wrist" type="revolute"><parent link="a"/><child link="c"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="0.5" upper="2.5" effort="20" velocity="3"/></joint>
  <joint name="finger_joint" type="revolute"><parent link="a"/><child link="finger_link"/>
    <origin xyz="0.05 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="0.1" upper="0.8" effort="5" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="a"/><child link="s"/>
    <origin xyz="-0.05 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.04" effort="5" velocity="1"/></joint>
</robot>"""

CI_ROBOTS = ('so101', 'twodof')
CI_GOALS = 3


def test_off_chain_joints_are_locked_at_their_start_value():
    model = mechanism.MechanismModel.from_urdf(TREE_URDF)
    assert model.settings['ee_link'] == 'c', model.settings['ee_link']
    assert model.joint_names == ('hinge', 'wrist'), model.joint_names
    assert model.auto_locked == ('finger_joint', 'slide'), model.auto_locked
    # 0 clipped into the limits; the mass of the locked links is merged into a.
    assert model.settings['locked_joints'] == {'finger_joint': 0.1, 'slide': 0.0}
    assert abs(model.mass[0] - 1.3) < 1e-12, model.mass
    assert model.actuated_names == ('hinge', 'wrist')
    # wrist's range excludes 0: the default start is the middle of the range.
    assert model.start_positions.tolist() == [0.0, 1.5], model.start_positions
    given = mechanism.MechanismModel.from_urdf(TREE_URDF, {'start': {'finger_joint': 0.6}})
    assert given.settings['locked_joints']['finger_joint'] == 0.6, 'the start value is the lock'


def test_a_non_revolute_joint_on_the_chain_still_gets_the_clear_error():
    with pytest.raises(MctrajError) as info:
        mechanism.MechanismModel.from_urdf(TREE_URDF, {'ee_link': 's'})
    assert "'slide'" in info.value.message and 'prismatic' in info.value.message, \
        info.value.message


@pytest.mark.parametrize('name, ee_link, locked', [
    ('panda', 'panda_link7', ('panda_finger_joint1', 'panda_finger_joint2')),
    ('so101', 'gripper_link', ('gripper',)),
    ('z1', 'link06', ('jointGripper',)),
    ('talos_left_arm', 'arm_left_7_link', ('gripper_left_joint',)),
    ('ur5', 'wrist_3_link', ()),
])
def test_suite_arms_load_with_default_settings_only(name, ee_link, locked):
    model = suite.load_arm(name)
    assert model.settings['ee_link'] == ee_link, model.settings['ee_link']
    assert model.auto_locked == locked, model.auto_locked
    assert np.all(model.start_positions >= model.lower)
    assert np.all(model.start_positions <= model.upper)


def test_every_suite_robot_loads():
    for name in suite.ARMS:
        model = suite.load_arm(name)
        assert model.nu == model.nj >= 2, f'{name}: {model}'


def test_goals_are_seeded_reachable_and_of_every_kind():
    model = suite.load_arm('ur5')
    goals = suite.suite_goals(model, suite.DEFAULT_GOALS)
    again = suite.suite_goals(model, suite.DEFAULT_GOALS)
    assert [g.position.tolist() for g in goals] == [g.position.tolist() for g in again]
    kinds = [g.kind for g in goals]
    assert {k: kinds.count(k) for k in set(kinds)} == {
        'random': 12, 'orientation': 4, 'boundary': 2, 'singular': 2}, kinds
    for goal in goals:
        assert np.all(goal.theta >= model.lower) and np.all(goal.theta <= model.upper)
        poses = kinematics.forward_kinematics(model, goal.theta)
        assert np.allclose(kinematics.end_effector_position(model, poses), goal.position)
        if goal.kind == 'orientation':
            assert np.allclose(goal.orientation, poses[model.ee_body, 3:])
            assert abs(np.linalg.norm(goal.orientation) - 1.0) < 1e-12
        else:
            assert goal.orientation is None
    # Boundary goals are the farthest of the pool from the first joint; singular ones have the
    # smallest singular value of the position Jacobian.
    pool = suite.random_configurations(
        model, suite.POOL, np.random.default_rng([suite.SUITE_SEED, 0]))
    reach = np.linalg.norm(kinematics.end_effector_position(
        model, kinematics.forward_kinematics(model, pool)) - model.joint_p1[0], axis=-1)
    for goal in goals:
        if goal.kind == 'boundary':
            assert np.linalg.norm(goal.position - model.joint_p1[0]) > np.percentile(reach, 95)
    sigma = suite._position_jacobian_sigma(model, np.array([g.theta for g in goals]))
    singular = [s for s, g in zip(sigma, goals) if g.kind == 'singular']
    assert max(singular) < np.percentile(suite._position_jacobian_sigma(model, pool), 5)


@pytest.mark.slow
def test_the_ci_subset_prints_the_table_and_json(capsys):
    argv = ['bench', '--suite', 'robots', '--goals', str(CI_GOALS), '--timeout', '3600',
            '--json']
    for name in CI_ROBOTS:
        argv += ['--arm', name]
    code = cli.main(argv)
    captured = capsys.readouterr()
    assert code == 0, captured.err
    report = json.loads(captured.out)
    err = captured.err
    assert '| robot | DOF | variables | success |' in err, err
    assert set(report['robots']) == set(CI_ROBOTS)
    plans = report['plans']
    assert len(plans) == CI_GOALS * len(CI_ROBOTS)
    assert [p['kind'] for p in plans[:CI_GOALS]] == list(suite.GOAL_PATTERN[:CI_GOALS])
    for name, row in report['robots'].items():
        mine = [p for p in plans if p['robot'] == name]
        iters = sorted(p['iterations'] for p in mine)
        assert row['goals'] == CI_GOALS and row['iterations']['max'] == iters[-1]
        assert row['iterations']['median'] == iters[len(iters) // 2]
        assert row['success_rate'] == sum(p['status'] == 'OK' for p in mine) / CI_GOALS
        assert row['factorizations_per_iteration'] == pytest.approx(
            sum(p['factorizations'] for p in mine) / sum(p['iterations'] for p in mine))
        assert row['factorizations_per_iteration'] >= 1.0
        assert len(row['failures']) == sum(p['status'] != 'OK' for p in mine)
        assert f'| {name} | {row["dof"]} | {row["variables"]} |' in err
    # Each solve is limited by CPU time (--timeout), and the table gives its CPU time
    # (SolveStats.time_solve_cpu).
    assert report['cpu_limit_s'] == 3600 and report['cpu_total_s'] > 0
    for name, row in report['robots'].items():
        cpu = sorted(p['cpu_time_s'] for p in plans if p['robot'] == name)
        assert row['cpu_time_s']['max'] == pytest.approx(cpu[-1], abs=1e-3)
        assert 0 < cpu[0] and row['cpu_time_s']['median'] == pytest.approx(
            cpu[len(cpu) // 2], abs=1e-3)
    assert report['robots']['so101']['auto_locked'] == ['gripper']
    assert report['robots']['so101']['dof'] == 5
    for plan in plans:
        if plan['status'] == 'OK':
            assert plan['position_excess'] <= LIMIT_TOL and plan['velocity_excess'] <= LIMIT_TOL
        else:
            # A failure says why: Ipopt's status and the limits active at its end.
            assert 'Ipopt ended with' in plan['message'] or 'failed validation' in plan['message']
            assert 'active limits: ' in plan['message'] or plan['failures'], plan['message']
    # The SO-101 reaches all three goals (two of them near the workspace boundary or with
    # orientation); the 2-DOF arm's orientation goal needs J1 faster than its 1 rad/s in the
    # default 2 s, so it fails naming that limit.
    assert report['robots']['so101']['success_rate'] == 1.0, report['robots']['so101']
