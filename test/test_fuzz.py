# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Hostile input (issue 10 item 4): property-based fuzzing of the request path.

Thousands of generated service requests, topic goals, start states,
parameter values and Ipopt option texts go through the path the node takes before any solve (the
message conversion of :mod:`mctraj_planner.ros.convert` and the core's checks,
:meth:`Planner.validate`), so no solve runs. The property: every input is
either accepted or refused with a :class:`MctrajError` of a defined refusal
code whose message is short (user text is clipped); nothing else escapes.
``test_fuzz_node.py`` sends a few hundred of them through a running node.
"""

import math

from hypothesis import given
from hypothesis import HealthCheck
from hypothesis import settings
from hypothesis import strategies as st
from mctraj_planner.core import mechanism
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.ros import parameters
import pytest

pytestmark = pytest.mark.ros  # the strategies build ROS 2 messages (no node, no DDS)

# The codes a request may be refused with before a solve.
REFUSALS = {ErrorCode.INVALID_REQUEST, ErrorCode.UNKNOWN_ROBOT, ErrorCode.UNREACHABLE}
# The longest message a refusal may have: user text is clipped to 200 characters, a message
# echoes a few such fields at most.
MAX_MESSAGE = 1500
ROBOTS = ('acrobot', 'arm')
FUZZ = settings(max_examples=500, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@pytest.fixture(scope='module')
def planner():
    """Return the core planner with the shipped robots."""
    return Planner([mechanism.load_robot(name) for name in ROBOTS])


# --------------------------------------------------------------------------- strategies

def any_float():
    """Floats of every kind: NaN, infinities, huge, tiny, negative zero and plain ones."""
    return st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                     st.floats(-2.0, 2.0), st.sampled_from([0.0, -0.0, 1e-300, 1e300]))


def hostile_text(known=()):
    """Names users might send: known ones, unicode, empty, very long."""
    return st.one_of(st.sampled_from(list(known) or ['']), st.text(max_size=30),
                     st.sampled_from(['', ' ', 'arm ', 'ARM', '\x00', 'é' * 3]),
                     st.integers(1000, 200_000).map(lambda n: 'r' * n))


def joint_names(robot):
    return [f'joint{i}' for i in range(1, 7 if robot == 'arm' else 3)]


@st.composite
def joint_states(draw, robot):
    from sensor_msgs.msg import JointState
    names = draw(st.lists(hostile_text(joint_names(robot) + ['jointX']), max_size=8))
    size = st.one_of(st.just(len(names)), st.integers(0, 8))
    positions = draw(st.lists(any_float(), min_size=draw(size), max_size=8))
    velocities = draw(st.lists(any_float(), min_size=draw(st.integers(0, 8)), max_size=8)
                      if draw(st.booleans()) else st.just([]))
    return JointState(name=names, position=positions, velocity=velocities)


@st.composite
def pose_stampeds(draw):
    from geometry_msgs.msg import PoseStamped
    msg = PoseStamped()
    msg.header.frame_id = draw(hostile_text(['', 'world', 'world', 'base_link']))
    p = msg.pose.position
    p.x, p.y, p.z = (draw(any_float()) for _ in range(3))
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = draw(st.one_of(
        st.tuples(*(any_float() for _ in range(4))),
        st.sampled_from([(0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 0.0), (1e-200, 0.0, 0.0, 0.0)])))
    return msg


@st.composite
def service_requests(draw):
    from mctraj_msgs.srv import PlanTrajectory
    robot = draw(hostile_text(ROBOTS + ROBOTS))
    return PlanTrajectory.Request(
        robot=robot, goal=draw(pose_stampeds()),
        constrain_orientation=draw(st.booleans()),
        start=draw(joint_states(robot if robot in ROBOTS else 'arm')),
        duration=draw(st.one_of(any_float(), st.floats(0.0, 70.0))),
        knots=draw(st.one_of(st.integers(0, 2 ** 32 - 1), st.integers(0, 60))),
        timeout=draw(st.one_of(any_float(), st.floats(0.0, 4000.0))),
        terminal=draw(hostile_text(['', 'rest', 'free'])),
        max_velocity_scaling=draw(st.one_of(any_float(), st.floats(0.0, 1.5))))


# --------------------------------------------------------------------------- the path

def assert_refusal(exc):
    """Check a refusal: a defined code and a short message."""
    assert exc.code in REFUSALS, f'{exc.code.name}: {exc.message}'
    assert exc.message and len(exc.message) <= MAX_MESSAGE, len(exc.message)


def check_service_request(planner, msg):
    """
    Run a ``PlanTrajectory`` request through the node's path up to the solve.

    Returns
    -------
    ErrorCode
        OK if the request would be solved, else the refusal's code.

    """
    from mctraj_planner.ros import convert
    try:
        model = planner.robot(msg.robot) if msg.robot in ROBOTS else None
        if model is None:
            planner.robot(msg.robot)  # raises UNKNOWN_ROBOT, as the node does
            raise AssertionError(f'robot {msg.robot!r} accepted')
        request = convert.plan_request_from_service(msg, model.root_frame, 'fuzz',
                                                    joint_names=model.joint_names)
        planner.validate(request)
    except MctrajError as exc:
        assert_refusal(exc)
        return exc.code
    return ErrorCode.OK


@FUZZ
@given(msg=service_requests())
def test_service_requests_are_answered_or_refused_clearly(planner, msg):
    code = check_service_request(planner, msg)
    if code == ErrorCode.OK:
        # Accepted: then every value was in range.
        assert msg.robot in ROBOTS and msg.goal.header.frame_id in ('', 'world')
        assert msg.knots == 0 or 3 <= msg.knots
        assert math.isfinite(msg.duration) and math.isfinite(msg.timeout)


@FUZZ
@given(robot=st.sampled_from(ROBOTS), msg=pose_stampeds(), constrain=st.booleans())
def test_topic_goals_are_accepted_or_refused_clearly(planner, robot, msg, constrain):
    from mctraj_planner.ros import convert
    model = planner.robot(robot)
    try:
        position, orientation = convert.goal_from_pose_stamped(msg, model.root_frame, constrain)
        planner.validate(PlanRequest(robot=robot, goal_position=position,
                                     goal_orientation=orientation))
    except MctrajError as exc:
        assert_refusal(exc)
        return
    assert all(math.isfinite(v) for v in position)


@FUZZ
@given(data=st.data(), robot=st.sampled_from(ROBOTS), select=st.booleans())
def test_start_states_are_taken_or_refused_clearly(planner, data, robot, select):
    from mctraj_planner.ros import convert
    model = planner.robot(robot)
    msg = data.draw(joint_states(robot))
    try:
        start = convert.start_from_joint_state(msg, model.joint_names, select=select)
        planner.validate(PlanRequest(robot=robot, goal_position=mechanism.default_goal(model),
                                     start=start))
    except MctrajError as exc:
        assert_refusal(exc)
        return
    if start is not None:
        # Taken: finite, inside the joint limits (never wrapped).
        assert all(name in model.joint_names for name in start.names)
        index = [model.joint_names.index(name) for name in start.names]
        lower, upper = model.lower[index], model.upper[index]
        assert ((start.positions >= lower) & (start.positions <= upper)).all()


def parameter_values():
    """Values of every type a parameter set may carry."""
    return st.one_of(any_float(), st.integers(-2 ** 63, 2 ** 63 - 1), st.booleans(),
                     hostile_text(['exact', 'zero', 'plan_time', 'joint_states']),
                     st.lists(hostile_text(['arm', 'acrobot', 'max_iter=5', 'tol=1e-6']),
                              max_size=4),
                     st.lists(st.integers(), max_size=3), st.lists(any_float(), max_size=3),
                     st.none())


@FUZZ
@given(name=st.one_of(st.sampled_from([spec.name for spec in parameters.SPECS]),
                      st.text(max_size=20)),
       value=parameter_values())
def test_parameter_values_are_checked_without_raising(name, value):
    reason = parameters.check(name, value)
    assert isinstance(reason, str) and len(reason) <= MAX_MESSAGE
    spec = parameters.spec_for(name)
    if spec is not None and not reason:
        # Accepted: then it has the parameter's type.
        kind = spec.type_kind
        if kind == 'double':
            assert isinstance(value, (int, float)) and not isinstance(value, bool)
        elif kind == 'integer':
            assert isinstance(value, int) and not isinstance(value, bool)


def option_items():
    """NAME=VALUE texts: real Ipopt options with hostile values, and hostile names."""
    names = st.one_of(st.sampled_from(['max_iter', 'tol', 'print_level', 'mu_strategy',
                                       'linear_solver', 'hessian_approximation', 'max_cpu_time']),
                      hostile_text(['', '=', 'max iter']))
    values = st.one_of(st.text(max_size=12), st.integers().map(str), any_float().map(repr),
                       st.sampled_from(['', 'nan', 'inf', '-1', '1e999', 'adaptive', 'yes']))
    return st.one_of(st.tuples(names, values).map('='.join), st.text(max_size=30))


@FUZZ
@given(items=st.lists(option_items(), max_size=4))
def test_ipopt_option_texts_are_taken_or_refused_clearly(items):
    from mctraj_planner.core import ipopt_options
    try:
        options = ipopt_options.check(ipopt_options.parse(items))
    except MctrajError as exc:
        assert_refusal(exc)
        return
    # Taken: every name is one of Ipopt's options, every value of its type.
    specs = ipopt_options.ipopt_option_specs()
    for name, value in options.items():
        assert name in specs, name
        assert ipopt_options.coerce(name, value) == value
