# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""MechanismModel from URDF (issue 3 items 2 and 6): geometry, joints, kinematics, errors."""

import dataclasses
import math
import pathlib
import pickle

from mctraj_planner.core import fidelity
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import quaternion as quat
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.core import urdf
from mctraj_planner.errors import ErrorCode, MctrajError
import numpy as np
import pinocchio
import pytest

TIGHT = 1e-12
PIN_TOL = 1e-9
RHO = 2700.0
DATA = pathlib.Path(__file__).parent / 'data'
CHAIN5_SETTINGS = {'ee_link': 'tool', 'ee_offset': [0.0, 0.02, 0.05]}

ACROBOT_LINKS = [(0.03, 0.5), (0.03, 0.5)]
ARM_LINKS = [(0.15, 0.50), (0.10, 0.25), (0.10, 0.25), (0.10, 0.25), (0.10, 0.25), (0.10, 0.10)]
# The paper's problem B: (point in parent COM frame, point in child COM frame, axis).
ARM_JOINTS = [
    ((0, 0, 0), (0, 0, -0.25), (0, 0, 1)),
    ((0, 0.15, 0.25), (0, -0.10, -0.125), (0, 1, 0)),
    ((0, 0, 0.125), (0, 0, -0.125), (0, 0, 1)),
    ((0, -0.10, 0.125), (0, 0.10, -0.125), (0, 1, 0)),
    ((0, 0, 0.125), (0, 0, -0.125), (0, 0, 1)),
    ((0, 0, 0.125), (0, 0, -0.05), (0, 1, 0)),
]

SLIDER_URDF = """<robot name="slider">
  <link name="world"/>
  <joint name="hinge" type="revolute">
    <parent link="world"/><child link="a"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <link name="a"><inertial><origin xyz="0 0 0.2"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="slide" type="prismatic">
    <parent link="a"/><child link="b"/><origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.1" effort="10" velocity="1"/>
  </joint>
  <link name="b"><inertial><origin xyz="0 0 0.1"/><mass value="0.5"/>
    <inertia ixx="0.004" iyy="0.004" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="wrist" type="continuous">
    <parent link="b"/><child link="c"/><origin xyz="0 0 0.2"/><axis xyz="1 0 0"/>
  </joint>
  <link name="c"><inertial><origin xyz="0 0 0.1"/><mass value="0.3"/>
    <inertia ixx="0.002" iyy="0.002" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
</robot>
"""


@pytest.fixture(scope='module')
def chain5():
    """Build the 5-joint test chain with rotated origins and merged fixed links."""
    return mechanism.MechanismModel.from_urdf(DATA / 'chain5.urdf', CHAIN5_SETTINGS)


@pytest.fixture(scope='module', params=['acrobot', 'arm', 'chain5'])
def model(request):
    """Each of the three robots in turn."""
    return request.getfixturevalue(request.param)


def random_angles(model, rng, n):
    """Joint angles within the limits (continuous joints in [-2 pi, 2 pi]); (n, nj)."""
    lower = np.where(np.isfinite(model.lower), model.lower, -2 * np.pi)
    upper = np.where(np.isfinite(model.upper), model.upper, 2 * np.pi)
    return rng.uniform(lower, upper, size=(n, model.nj))


def cylinder(r, length):
    """Mass and inertia about the COM of a solid aluminium cylinder along z."""
    m = math.pi * r ** 2 * length * RHO
    ixx = m * (3 * r ** 2 + length ** 2) / 12
    return m, np.diag([ixx, ixx, m * r ** 2 / 2])


def quat_distance(a, b):
    """Elementwise max distance between quaternions up to sign."""
    return np.minimum(abs(a - b).max(-1), abs(a + b).max(-1))


@pytest.mark.parametrize('name, links', [('acrobot', ACROBOT_LINKS), ('arm', ARM_LINKS)])
def test_masses_and_inertias_match_reference(name, links, request):
    model = request.getfixturevalue(name)
    for b, (r, length) in enumerate(links):
        m, inertia = cylinder(r, length)
        assert abs(model.mass[b] - m) < 1e-12 * m, f'{name} link {b + 1} mass {model.mass[b]}'
        err = abs(model.inertia[b] - inertia).max()
        assert err < 1e-12, f'{name} link {b + 1} inertia off by {err}'


def test_acrobot_geometry(acrobot):
    sizes = (acrobot.nb, acrobot.nj, acrobot.nu)
    assert sizes == (2, 2, 1), f'acrobot nb, nj, nu = {sizes}'
    assert acrobot.root_frame == 'world', f'root frame {acrobot.root_frame!r}'
    assert acrobot.actuated_names == ('joint2',), f'actuated {acrobot.actuated_names}'
    assert acrobot.effort_limit.tolist() == [50.0], f'effort {acrobot.effort_limit}'
    assert np.all(np.isinf(acrobot.lower)) and np.all(np.isinf(acrobot.upper)), \
        'continuous joints must have infinite limits'
    want_p1 = [[0, 0, 0], [0, 0, 0.25]]
    want_p2 = [[0, 0, -0.25], [0, 0, -0.25]]
    assert np.allclose(acrobot.joint_p1, want_p1, atol=TIGHT), f'p1 {acrobot.joint_p1}'
    assert np.allclose(acrobot.joint_p2, want_p2, atol=TIGHT), f'p2 {acrobot.joint_p2}'
    assert np.allclose(acrobot.joint_axis, [[0, 1, 0]] * 2, atol=TIGHT), 'axes must be y'
    assert np.allclose(acrobot.joint_q0, [quat.IDENTITY] * 2, atol=TIGHT), 'q0 must be 1'
    assert np.allclose(acrobot.ee_offset, [0, 0, 0.25], atol=TIGHT), f'{acrobot.ee_offset}'
    assert np.allclose(acrobot.gravity, [0, 0, -9.81], atol=TIGHT), f'{acrobot.gravity}'
    assert np.allclose(acrobot.start_positions, [-np.pi, 0], atol=TIGHT), 'start [-pi, 0]'
    top = kinematics.end_effector_position(acrobot, kinematics.forward_kinematics(acrobot, [0, 0]))
    assert np.allclose(top, [0, 0, 1.0], atol=TIGHT), f'upright end effector at {top}'
    assert np.allclose(mechanism.default_goal(acrobot), [0, 0, 1.0], atol=TIGHT), 'goal'


def test_arm_geometry(arm):
    sizes = (arm.nb, arm.nj, arm.nu)
    assert sizes == (6, 6, 6), f'arm nb, nj, nu = {sizes}'
    assert arm.joint_parent.tolist() == [-1, 0, 1, 2, 3, 4], f'parents {arm.joint_parent}'
    for j, (p1, p2, axis) in enumerate(ARM_JOINTS):
        assert np.allclose(arm.joint_p1[j], p1, atol=TIGHT), f'joint{j + 1} p1 {arm.joint_p1[j]}'
        assert np.allclose(arm.joint_p2[j], p2, atol=TIGHT), f'joint{j + 1} p2 {arm.joint_p2[j]}'
        assert np.allclose(arm.joint_axis[j], axis, atol=TIGHT), f'joint{j + 1} axis'
    assert np.allclose(arm.ee_offset, [0, 0, 0.05], atol=TIGHT), f'ee offset {arm.ee_offset}'
    assert arm.ee_body == 5, f'ee body {arm.ee_body}'
    goal_angles = np.deg2rad([0, 45, 90, -70, 90, 45])
    assert np.all((arm.lower < goal_angles) & (goal_angles < arm.upper)), 'goal outside limits'
    goal = kinematics.end_effector_position(arm, kinematics.forward_kinematics(arm, goal_angles))
    err = abs(mechanism.default_goal(arm) - goal).max()
    assert err < TIGHT, f'default goal is not the ee at goal_angles_deg: {err}'


def test_perpendiculars_are_orthonormal_and_right_handed(model):
    frame = np.concatenate([model.joint_perp, model.joint_axis[:, None]], axis=1)
    gram = frame @ np.swapaxes(frame, -1, -2)
    assert np.allclose(gram, np.eye(3), atol=TIGHT), f'{model.name}: (perp, axis) not orthonormal'
    assert np.allclose(np.linalg.det(frame), 1.0, atol=TIGHT), f'{model.name}: not right-handed'


def test_joint_constraints_hold_at_forward_kinematics(model, rng):
    theta = random_angles(model, rng, 16)
    poses = kinematics.forward_kinematics(model, theta)
    assert poses.shape == (16, model.nb, 7), f'FK shape {poses.shape}'
    root = np.broadcast_to(np.concatenate([np.zeros(3), quat.IDENTITY]), (16, 1, 7))
    everything = np.concatenate([root, poses], axis=1)
    parent = everything[:, model.joint_parent + 1]
    child = everything[:, model.joint_child + 1]
    q_rel = quat.mul(quat.conj(model.joint_q0),
                     quat.mul(quat.conj(parent[..., 3:]), child[..., 3:]))
    rot_rows = np.einsum('jkc,njc->njk', model.joint_perp, q_rel[..., 1:])
    assert abs(rot_rows).max() < TIGHT, f'{model.name}: rotation rows {abs(rot_rows).max()}'
    point_parent = parent[..., :3] + quat.rotate(parent[..., 3:], model.joint_p1)
    point_child = child[..., :3] + quat.rotate(child[..., 3:], model.joint_p2)
    err = abs(point_parent - point_child).max()
    assert err < TIGHT, f'{model.name}: joint points differ by {err}'
    expected = quat.mul(parent[..., 3:], quat.mul(model.joint_q0, quat.axis_angle(
        model.joint_axis, theta)))
    err = quat_distance(child[..., 3:], expected).max()
    assert err < TIGHT, f'{model.name}: q_child != q_parent q0 axis_angle: {err}'


def test_forward_kinematics_agrees_with_pinocchio(model, rng):
    theta = random_angles(model, rng, 10)
    ours = kinematics.forward_kinematics(model, theta)
    data = model.pin_model.createData()
    for k in range(theta.shape[0]):
        ref = kinematics.pinocchio_link_poses(model, theta[k], data)
        err_r = abs(ours[k, :, :3] - ref[:, :3]).max()
        err_q = quat_distance(ours[k, :, 3:], ref[:, 3:]).max()
        assert err_r < PIN_TOL, f'{model.name}: positions differ from pinocchio by {err_r}'
        assert err_q < PIN_TOL, f'{model.name}: attitudes differ from pinocchio by {err_q}'


def test_end_effector_through_merged_fixed_link(chain5, rng):
    assert chain5.link_names == ('link1', 'link2', 'link3', 'link4', 'link5'), \
        f'chain5 bodies {chain5.link_names}'
    assert chain5.joint_parent.tolist() == [-1, 0, 1, 2, 3], f'parents {chain5.joint_parent}'
    assert chain5.ee_body == 4, f'ee body {chain5.ee_body}'
    assert abs(chain5.mass[2] - 1.5) < TIGHT, 'link3b (fixed) must merge into link3'
    assert abs(chain5.mass[4] - 0.5) < TIGHT, 'tool (fixed) must merge into link5'
    assert not np.allclose(chain5.joint_q0[1], quat.IDENTITY), 'joint2 origin rpy lost'
    pin_model = chain5.pin_model
    data = pin_model.createData()
    frame = pin_model.getFrameId('tool', pinocchio.FrameType.BODY)
    for theta in random_angles(chain5, rng, 5):
        pinocchio.framesForwardKinematics(pin_model, data, urdf.to_pinocchio_q(chain5, theta))
        want = data.oMf[frame].act(np.array(CHAIN5_SETTINGS['ee_offset']))
        poses = kinematics.forward_kinematics(chain5, theta)
        got = kinematics.end_effector_position(chain5, poses)
        err = abs(got - want).max()
        assert err < PIN_TOL, f'ee through the merged tool link off by {err}'


def test_joint_angles_invert_forward_kinematics(model, rng):
    theta = np.clip(random_angles(model, rng, 12), -np.pi + 1e-6, np.pi - 1e-6)
    poses = kinematics.forward_kinematics(model, theta)
    single = np.stack([kinematics.joint_angles(model, p) for p in poses])
    err = abs(single - theta).max()
    assert err < 1e-12, f'{model.name}: joint_angles(FK(theta)) != theta: {err}'


def test_joint_angles_unwrap_across_pi(acrobot):
    t = np.linspace(0.0, 2.0, 201)
    theta = np.stack([-np.pi + 4.0 * t ** 2, 3.0 * np.sin(3.0 * t)], axis=-1)
    poses = kinematics.forward_kinematics(acrobot, theta)
    got = kinematics.joint_angles(acrobot, poses, reference=theta[0])
    err = abs(got - theta).max()
    assert err < 1e-10, f'unwrapped joint angles off by {err}'
    free = kinematics.joint_angles(acrobot, poses)
    turns = (free - theta) / (2 * np.pi)
    assert np.allclose(turns, np.round(turns[0]), atol=1e-10), \
        'without a reference the angles must be continuous and off by whole turns'
    rates = kinematics.joint_velocities(acrobot, got, t[1] - t[0])
    want = np.stack([8.0 * t, 9.0 * np.cos(3.0 * t)], axis=-1)
    h = t[1] - t[0]
    err_inner = abs(rates[1:-1] - want[1:-1]).max()
    err_ends = abs(rates[[0, -1]] - want[[0, -1]]).max()
    assert err_inner < 30 * h ** 2, f'central-difference rates off by {err_inner}'
    assert err_ends < 30 * h, f'one-sided end rates off by {err_ends}'


def test_pinocchio_q_round_trip(acrobot, chain5):
    theta = np.array([0.3, -2.5])
    q = urdf.to_pinocchio_q(acrobot, theta)
    want = [math.cos(0.3), math.sin(0.3), math.cos(-2.5), math.sin(-2.5)]
    assert np.allclose(q, want, atol=TIGHT), f'continuous joints as (cos, sin): {q}'
    back = urdf.from_pinocchio_q(acrobot, q)
    assert np.allclose(back, theta, atol=TIGHT), f'from_pinocchio_q: {back}'
    theta5 = np.array([[0.1, 0.2, 0.3, 0.4, 0.5]] * 2)
    q5 = urdf.to_pinocchio_q(chain5, theta5)
    assert q5.shape == (2, chain5.pin_model.nq), f'batched pinocchio q shape {q5.shape}'


def test_model_is_frozen_and_read_only(arm):
    with pytest.raises(dataclasses.FrozenInstanceError):
        arm.nb = 3
    with pytest.raises(ValueError):
        arm.mass[0] = 1.0
    with pytest.raises(TypeError):
        arm.settings['knots'] = 3
    with pytest.raises(TypeError):
        arm.settings['cost']['ee'] = 0.0
    assert 'pin_model' not in repr(arm), 'pin_model must stay out of repr'


def test_model_equality_pickle_and_xml_source(acrobot):
    again = mechanism.load_robot('acrobot')
    assert again == acrobot and hash(again) == hash(acrobot), 'same robot must compare equal'
    clone = pickle.loads(pickle.dumps(acrobot))
    assert clone == acrobot, 'pickle round trip must give an equal model'
    assert np.array_equal(clone.inertia, acrobot.inertia), 'pickled inertia differs'
    from_xml = mechanism.MechanismModel.from_urdf(acrobot.urdf,
                                                  robot_settings.thaw(acrobot.settings))
    assert from_xml == acrobot, 'model from the XML string must equal the model from the file'
    other = mechanism.load_robot('acrobot', {'gravity': [0.0, 0.0, 0.0]})
    assert other != acrobot, 'different settings must compare unequal'
    assert np.allclose(other.gravity, 0.0), f'override of gravity ignored: {other.gravity}'
    assert other.settings['cost']['control'] == 0.1, 'overrides must keep the other keys'


def test_default_settings_for_an_arbitrary_urdf():
    path = DATA / 'chain5.urdf'
    settings = robot_settings.default_settings(path)
    assert settings['ee_link'] == 'link5', f'default ee link {settings["ee_link"]!r}'
    assert settings['knots'] == 0 and settings['duration'] == 0.0, 'horizon from the motion'
    assert settings['gravity'] == [0.0, 0.0, -9.81], 'default gravity'
    model = mechanism.MechanismModel.from_urdf(path)
    assert model.nu == 5 and model.name == 'chain5', f'default model {model}'
    assert np.allclose(model.start_positions, 0.0), 'default start is zero'
    acro = robot_settings.default_settings(mechanism.config_dir() / 'robots' / 'acrobot.urdf')
    assert acro['actuated_joints'] == ['joint2'], \
        f'an explicit effort 0 means passive: {acro["actuated_joints"]}'


def test_gravity_torque_bound_holds_everywhere(model, rng):
    """The gravity torque bound lies above every static gravity torque (pinocchio's RNEA)."""
    bound = kinematics.gravity_torque_bound(model)
    theta = random_angles(model, rng, 500)
    static = np.abs(fidelity.rnea_torques(model, theta, np.zeros_like(theta),
                                          np.zeros_like(theta)))
    excess = static - bound * (1.0 + 1e-12)
    assert np.all(excess <= 0.0), f'static torque above the bound by {excess.max():.3g} N m'


def test_gravity_torque_bound_is_reached_stretched_out(acrobot):
    """The acrobot stretched out horizontally takes each joint's bound (COMs on the links)."""
    bound = kinematics.gravity_torque_bound(acrobot)
    sweep = np.linspace(-np.pi, np.pi, 20001)
    theta = np.stack([sweep, np.zeros_like(sweep)], axis=-1)
    static = np.abs(fidelity.rnea_torques(acrobot, theta, np.zeros_like(theta),
                                          np.zeros_like(theta))).max(axis=0)
    assert np.all(static >= (1.0 - 1e-6) * bound), f'max static {static} below bound {bound}'


def test_default_control_weight_comes_from_the_robot():
    """A URDF's default control weight is capped at its own scales; a given weight stays."""
    default = robot_settings.DEFAULT_COST['control']
    light = mechanism.MechanismModel.from_urdf(DATA / 'chain5.urdf')
    assert light.settings['cost']['control'] == default, 'a light arm keeps the default'
    urdf_path = mechanism.config_dir() / 'robots' / 'arm.urdf'
    heavy = mechanism.MechanismModel.from_urdf(urdf_path)
    control = heavy.settings['cost']['control']
    torque = kinematics.gravity_torque_bound(heavy).max()
    reach = kinematics.reach_bound(heavy)[0]
    assert control < 0.01 * default, f'the heavy arm kept control weight {control}'
    assert math.isclose(control * torque ** 2, robot_settings.CONTROL_TERM_RATIO * reach ** 2,
                        rel_tol=1e-12), 'the control term must be the cap times the ee term'
    heavier_ee = mechanism.MechanismModel.from_urdf(urdf_path, {'cost': {'ee': 4.0}})
    assert math.isclose(heavier_ee.settings['cost']['control'], 4.0 * control, rel_tol=1e-12)
    given = mechanism.MechanismModel.from_urdf(urdf_path, {'cost': {'control': 0.2}})
    assert given.settings['cost']['control'] == 0.2, 'a given control weight must stay'
    weightless = mechanism.MechanismModel.from_urdf(urdf_path, {'gravity': [0.0, 0.0, 0.0]})
    assert weightless.settings['cost']['control'] == default, 'no gravity, no cap'
    assert mechanism.load_robot('arm').settings['cost']['control'] == default, \
        "the shipped arm's settings file gives its weights"
    assert pickle.loads(pickle.dumps(heavy)) == heavy, 'the worker must rebuild the same model'


def expect_invalid(fragment, urdf, settings=None):
    """Build and expect an INVALID_REQUEST whose message contains fragment."""
    with pytest.raises(MctrajError) as info:
        mechanism.MechanismModel.from_urdf(urdf, settings)
    assert info.value.code == ErrorCode.INVALID_REQUEST, f'code {info.value.code}'
    assert fragment in info.value.message, f'{fragment!r} not in {info.value.message!r}'
    return info.value


def test_prismatic_joint_is_rejected_by_name():
    error = expect_invalid("'slide'", SLIDER_URDF)
    assert 'prismatic' in error.message, f'message should name the type: {error.message}'
    assert error.fields.get('joint') == 'slide', f'fields {error.fields}'
    floating = SLIDER_URDF.replace('type="prismatic"', 'type="floating"')
    expect_invalid("'slide'", floating)


def test_locked_prismatic_joint_is_merged(rng):
    model = mechanism.MechanismModel.from_urdf(
        SLIDER_URDF, {'locked_joints': {'slide': 0.05}, 'ee_link': 'c'})
    assert model.joint_names == ('hinge', 'wrist'), f'joints {model.joint_names}'
    assert model.link_names == ('a', 'c'), f'bodies {model.link_names}'
    assert abs(model.mass[0] - 1.5) < TIGHT, f'locked child must merge: mass {model.mass}'
    lever_a = (1.0 * 0.2 + 0.5 * (0.4 + 0.05 + 0.1)) / 1.5
    want_p1 = [0.0, 0.0, 0.4 + 0.05 + 0.2 - lever_a]
    assert np.allclose(model.joint_p1[1], want_p1, atol=TIGHT), f'p1 {model.joint_p1[1]}'
    for theta in random_angles(model, rng, 4):
        ours = kinematics.forward_kinematics(model, theta)
        ref = kinematics.pinocchio_link_poses(model, theta)
        assert abs(ours[:, :3] - ref[:, :3]).max() < PIN_TOL, 'locked model FK vs pinocchio'


@pytest.mark.parametrize('settings, fragment', [
    ({'knotz': 51}, "'knotz'"),
    ({'cost': {'ee': 1.0, 'contrl': 0.1}}, "'contrl'"),
    ({'initial_guess': {'methd': 'paper'}}, "'methd'"),
    ({'ee_link': 'no_such_link'}, "'no_such_link'"),
    ({'actuated_joints': ['joint2', 'joint9']}, "'joint9'"),
    ({'start': {'joint7': 0.0}}, "'joint7'"),
    ({'locked_joints': {'joint9': 0.0}}, "'joint9'"),
    ({'gravity': [0.0, -9.81]}, 'gravity'),
    ({'knots': 2}, 'knots'),
    ({'cost': {'ee': -1.0}}, "'ee'"),
    ({'ee_link': 'world'}, "'world'"),
])
def test_bad_settings_are_rejected(settings, fragment):
    expect_invalid(fragment, mechanism.config_dir() / 'robots' / 'acrobot.urdf', settings)


def test_bad_urdfs_are_rejected():
    expect_invalid('root link', '<robot name="x"><link name="a"/><link name="b"/></robot>')
    expect_invalid('not valid XML', '<robot name="x"><link name="a"></robot>')
    expect_invalid('cannot read', '/no/such/file.urdf')
    two_parents = """<robot name="x"><link name="w"/><link name="a"/><link name="b"/>
      <joint name="j1" type="fixed"><parent link="w"/><child link="a"/></joint>
      <joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"""
    expect_invalid('not a tree', two_parents)
    massless = SLIDER_URDF.replace('<mass value="0.3"/>', '<mass value="0"/>').replace(
        'ixx="0.002" iyy="0.002" izz="0.001"', 'ixx="0" iyy="0" izz="0"')
    expect_invalid("'c'", massless, {'locked_joints': {'slide': 0.0}})


def test_unknown_robot():
    with pytest.raises(MctrajError) as info:
        mechanism.load_robot('no_such_robot')
    assert info.value.code == ErrorCode.UNKNOWN_ROBOT, f'code {info.value.code}'
    assert {'acrobot', 'arm'} <= set(mechanism.available_robots()), 'shipped robots missing'


def test_planning_settings_reuse_the_physical_model(acrobot):
    """A cost weight or the horizon changes the settings only: same pinocchio model and arrays."""
    # Built here: the session's acrobot may have left the bounded cache since.
    base = mechanism.MechanismModel.from_urdf(acrobot.urdf, acrobot.settings)
    settings = robot_settings.thaw(acrobot.settings)
    settings['cost']['control'] = 0.5
    settings['knots'] = 31
    planning = mechanism.MechanismModel.from_urdf(acrobot.urdf, settings)
    assert planning.settings['cost']['control'] == 0.5 and planning.settings['knots'] == 31
    assert planning != base, 'other settings, other model'
    assert planning.pin_model is base.pin_model, 'a cost weight rebuilt the pinocchio model'
    assert planning.inertia is base.inertia and planning.joint_axis is base.joint_axis
    settings['gravity'] = [0.0, 0.0, -1.0]
    lighter = mechanism.MechanismModel.from_urdf(acrobot.urdf, settings)
    assert lighter.pin_model is not base.pin_model, 'gravity is physics: a new model'
    np.testing.assert_array_equal(lighter.pin_model.gravity.linear, [0.0, 0.0, -1.0])
    np.testing.assert_array_equal(acrobot.pin_model.gravity.linear, acrobot.gravity)
    np.testing.assert_array_equal(lighter.inertia, acrobot.inertia)


def test_settings_file_is_read_in_one_place(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('[1, 2]\n')
    with pytest.raises(MctrajError, match='must hold a mapping'):
        robot_settings.read_settings_file(path)
    with pytest.raises(MctrajError, match='cannot read settings'):
        robot_settings.read_settings_file(tmp_path / 'missing.yaml')
    path.write_text('knots: 21\ncost: {control: 0.2}\n')
    assert robot_settings.read_settings_file(path, {'cost': {'ee': 2.0}}) == {
        'knots': 21, 'cost': {'control': 0.2, 'ee': 2.0}}
