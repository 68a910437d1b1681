# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The core's request checks and Ipopt option handling (core.request_limits, ipopt_options, errors).

Every front end (CLI, node, message conversion) calls these, so the texts
asserted here are what a user sees from all of them.
"""

import math

from mctraj_planner.core import ipopt_options
from mctraj_planner.core import request_limits
from mctraj_planner.core.types import JointStart
from mctraj_planner.errors import clip_text
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import invalid
from mctraj_planner.errors import MctrajError
import numpy as np
import pytest


def test_invalid_and_clip_text():
    error = invalid('knots 2 is out of range', field='knots', value=2)
    assert error.code == ErrorCode.INVALID_REQUEST and error.fields == {'field': 'knots',
                                                                        'value': 2}
    assert clip_text('abc') == 'abc'
    clipped = clip_text('x' * 500, limit=20)
    assert len(clipped) == 20 and clipped.endswith('...'), clipped


@pytest.mark.parametrize('duration, knots, timeout, field', [
    (-1.0, 0, 0.0, 'duration'), (math.nan, 0, 0.0, 'duration'), (100.0, 0, 0.0, 'duration'),
    (0.0, 2, 0.0, 'knots'), (0.0, 5000, 0.0, 'knots'), (0.0, 0, math.inf, 'timeout'),
    (0.0, 0, -1.0, 'timeout'), (0.0, 21.5, 0.0, 'knots'), (0.0, True, 0.0, 'knots'),
])
def test_check_horizon(duration, knots, timeout, field):
    assert request_limits.check_horizon(1.0, 21, 5.0) == (1.0, 21, 5.0)
    assert request_limits.check_horizon(0, 0, 0) == (0.0, 0, 0.0)
    with pytest.raises(MctrajError) as info:
        request_limits.check_horizon(duration, knots, timeout)
    assert info.value.code == ErrorCode.INVALID_REQUEST
    assert info.value.fields['field'] == field
    assert info.value.message.startswith(f'{field} '), info.value.message


def test_range_texts_name_both_limits():
    # Issue 10 defect 6: too few knots names the upper limit too, and a negative and a huge
    # duration get the same range text.
    messages = {}
    for key, call in {'knots 1': lambda: request_limits.check_knots(1),
                      'duration -1': lambda: request_limits.check_duration(-1.0),
                      'duration 1e9': lambda: request_limits.check_duration(1e9),
                      'timeout 1e300': lambda: request_limits.check_timeout(1e300)}.items():
        with pytest.raises(MctrajError) as info:
            call()
        messages[key] = info.value.message
    assert str(request_limits.MAX_KNOTS) in messages['knots 1'], messages
    assert messages['knots 1'].endswith(request_limits.KNOTS_RANGE), messages
    assert messages['duration -1'].endswith(request_limits.DURATION_RANGE), messages
    assert messages['duration 1e9'].endswith(request_limits.DURATION_RANGE), messages
    assert '<= 3600' in messages['timeout 1e300'], messages


@pytest.mark.parametrize('start, needle', [
    (JointStart(('a', 'b'), [1.0]), 'names 2 joints but has 1 positions'),
    (JointStart(('a',), [1.0], [1.0, 2.0]), 'has 2 velocities'),
    (JointStart(('a', 'a'), [1.0, 2.0]), 'repeats a joint name: a'),
    (JointStart(('a', 'zz'), [1.0, 2.0]), 'unknown joint(s) zz'),
    (JointStart(('a',), [math.nan]), "start.position of joint 'a' is not finite"),
    (JointStart(('a',), [1.0], [math.inf]), "start.velocity of joint 'a' is not finite"),
    (JointStart((), [], [1.0]), '0 positions and 1 velocities but no joint names'),
])
def test_check_start_rejects(start, needle):
    with pytest.raises(MctrajError) as info:
        request_limits.check_start(start, ['a', 'b'])
    assert info.value.code == ErrorCode.INVALID_REQUEST
    assert needle in info.value.message, info.value.message
    assert info.value.fields['field'].startswith('start.'), info.value.fields


def test_check_start_accepts():
    assert request_limits.check_start(None) is None
    assert request_limits.check_start(JointStart((), np.zeros(0))) is None
    start = request_limits.check_start(JointStart(('b',), [2.0], []), ['a', 'b'])
    assert start.names == ('b',) and start.velocities is None
    np.testing.assert_array_equal(start.positions, [2.0])


@pytest.mark.parametrize('position, orientation, needle', [
    ([math.nan, 0.0, 1.0], None, 'goal.position.x is nan; the goal position'),
    ([0.0, 1.0], None, 'the goal position must be 3 finite numbers'),
    ([0.0, 0.0, 1.0], [1.0, 0.0, math.inf, 0.0], 'goal.orientation.y is inf'),
    ([0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0], 'zero quaternion'),
    ([0.0, 0.0, 1.0], [1.0, 0.0], 'must be 4 (w, x, y, z) finite numbers'),
])
def test_check_goal_rejects(position, orientation, needle):
    with pytest.raises(MctrajError) as info:
        request_limits.check_goal(position, orientation)
    assert needle in info.value.message, info.value.message


def test_check_goal_normalises():
    position, orientation = request_limits.check_goal([0, 0, 1], [0.0, 0.0, 0.0, 2.0])
    np.testing.assert_array_equal(position, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(orientation, [0.0, 0.0, 0.0, 1.0])
    assert request_limits.check_goal([0, 0, 1])[1] is None


def test_parse_options():
    options = ipopt_options.parse(['max_iter=200', 'tol = 1e-8', 'mu_strategy=adaptive'])
    assert options == {'max_iter': 200, 'tol': 1e-8, 'mu_strategy': 'adaptive'}
    assert isinstance(options['max_iter'], int) and isinstance(options['tol'], float)
    with pytest.raises(MctrajError, match='NAME=VALUE'):
        ipopt_options.parse(['tol'])


def test_option_types_follow_ipopt():
    # An integer (or its text) is fine for a real option, and an integral real for an integer
    # one; YAML's yes/no booleans become Ipopt's text.
    options = ipopt_options.parse(['tol=1', 'acceptable_tol=2', 'max_iter=30.0'])
    assert options == {'tol': 1.0, 'acceptable_tol': 2.0, 'max_iter': 30}
    assert isinstance(options['tol'], float) and isinstance(options['max_iter'], int)
    assert ipopt_options.check({'tol': 1, 'sb': True, 'mu_strategy': 'ADAPTIVE'}) == {
        'tol': 1.0, 'sb': 'yes', 'mu_strategy': 'ADAPTIVE'}
    specs = ipopt_options.ipopt_option_specs()
    assert specs['tol'].kind == 'real' and specs['tol'].range_text() == '0 < tol'
    assert specs['max_iter'].kind == 'integer'
    assert specs['mu_strategy'].choices == ('monotone', 'adaptive')
    assert specs['output_file'].choices == (), 'any file name'
    assert ipopt_options.check({'warm_start_target_mu': 0}) == {'warm_start_target_mu': 0.0}
    assert len(specs) > 200, f'only {len(specs)} options read from Ipopt'


@pytest.mark.parametrize('item, needle', [
    ('x=', "'x=' is not NAME=VALUE (no value)"),
    ('=3', "'=3' is not NAME=VALUE (no name)"),
    ('tol', "'tol' is not NAME=VALUE (no =)"),
    ('no_such_option=3', 'Ipopt rejects no_such_option=3 (--option): no such option'),
    ('mu_strategi=adaptive', 'did you mean mu_strategy'),
    ('tol=fast', 'tol takes a real number'),
    ('tol=nan', 'tol takes a real number, not nan'),
    ('tol=-1', 'out of range (valid: 0 < tol)'),
    ('max_iter=2.5', 'max_iter takes an integer'),
    ('mumps_pivot_order=9', 'valid: 0 <= mumps_pivot_order <= 7'),
    ('mu_strategy=fastest', 'mu_strategy is one of: monotone, adaptive'),
    ('warm_start_target_mu=1e-4', 'any value but 0 crashes its warm start'),
])
def test_bad_options_are_refused_before_ipopt(item, needle, capfd):
    with pytest.raises(MctrajError) as info:
        ipopt_options.parse([item], field='--option')
    assert info.value.code == ErrorCode.INVALID_REQUEST
    assert needle in info.value.message, info.value.message
    assert info.value.fields['field'] == '--option'
    # Ipopt prints its own complaints on stdout; a refused option never reaches it.
    assert capfd.readouterr().out == ''


def test_apply_sets_checked_options():
    from mctraj_planner.core import ipopt_c

    problem = ipopt_c.IpoptProblem(n=1, m=0, problem_obj=ipopt_options._Probe(), lb=[-1.0],
                                   ub=[1.0])
    try:
        ipopt_options.apply(problem, ipopt_options.parse(['tol=1', 'print_level=0',
                                                          'sb=yes', 'max_iter=20']))
        z, info = problem.solve([0.5])
    finally:
        problem.close()
    assert info['status'] == 0, info['status']
    np.testing.assert_allclose(z, [0.0], atol=1e-6)
