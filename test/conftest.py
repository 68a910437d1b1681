# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Shared pytest fixtures and the test environment of mctraj_planner.

Tests that create ROS 2 nodes must keep DDS discovery on this machine and on
the project's test domain, whichever way pytest is started (``make test`` sets
the same values). They are set here, at import, before any test can call
``rclpy.init``. rclpy itself is imported lazily, inside the fixtures, so that
collecting the core tests never loads it.
"""

import os

import numpy as np
import pytest

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('ROS_DOMAIN_ID', '73')
# Discovery between the participants of one test process over the transport, not Fast DDS's
# intra-process delivery, which can deadlock when an endpoint is destroyed (the file says
# where and why). Subprocesses inherit it.
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE',
                      os.path.join(os.path.dirname(os.path.abspath(__file__)), 'data',
                                   'fastdds_test_profile.xml'))


def _worker_domain_id(base, worker):
    """
    Return the ROS domain of one pytest-xdist worker: ``base`` plus the worker's index.

    ``make test`` runs the suite in parallel processes (``gw0``, ``gw1``, ...); each
    must have its own domain, or one worker's nodes would answer another's clients
    (the tests reuse node and service names).
    """
    if not worker.startswith('gw'):
        return base
    domain = base + int(worker[2:])
    if domain > 101:
        raise pytest.UsageError(f'ROS_DOMAIN_ID {base} leaves no room for xdist worker '
                                f'{worker}: use a test domain of at most {101 - int(worker[2:])}')
    return domain


# The domain pytest was started with (make test: TEST_DOMAIN_ID), before the worker's offset.
BASE_DOMAIN_ID = int(os.environ['ROS_DOMAIN_ID'])
os.environ['ROS_DOMAIN_ID'] = str(_worker_domain_id(
    BASE_DOMAIN_ID, os.environ.get('PYTEST_XDIST_WORKER', '')))

RNG_SEED = 12345


def pytest_addoption(parser):
    """Add ``--reverse-order`` (run the tests last to first) and ``--all-arms``."""
    parser.addoption('--reverse-order', action='store_true', default=False,
                     help='run the tests in reverse order (shows order dependence)')
    parser.addoption('--all-arms', action='store_true', default=False,
                     help='test_controller_rules: every example-robot-data arm of the suite, '
                     'several seeded goals each (the full set; by default a subset)')


def pytest_collection_modifyitems(config, items):
    """Reverse the collected tests under ``--reverse-order``."""
    if config.getoption('--reverse-order'):
        items.reverse()


@pytest.fixture
def rng():
    """Return a seeded random generator, so that every run draws the same numbers."""
    return np.random.default_rng(RNG_SEED)


@pytest.fixture
def ros_context():
    """
    Yield a fresh, initialised rclpy Context and shut it down afterwards.

    Use it for every node a test creates (``rclpy.create_node(..., context=ctx)``,
    ``SingleThreadedExecutor(context=ctx)``), so tests never share the global
    context.
    """
    from node_harness import own_context

    with own_context() as context:
        yield context


@pytest.fixture
def spin_until():
    """
    Return a function that spins an executor until a condition holds.

    ``spin_until(executor, predicate, timeout=60.0) -> bool`` spins
    ``executor`` in short slices until ``predicate()`` is true or ``timeout``
    seconds of wall time have passed, and returns the last value of the
    predicate (:func:`node_harness.spin_until`). Use it instead of fixed sleeps.
    """
    from node_harness import spin_until as spin

    def spin_with_cap(executor, predicate, timeout=60.0):
        return spin(executor, predicate, timeout)

    return spin_with_cap


@pytest.fixture(scope='session')
def acrobot():
    """Return the shipped acrobot model (problem A)."""
    from mctraj_planner.core import mechanism
    return mechanism.load_robot('acrobot')


@pytest.fixture(scope='session')
def arm():
    """Return the shipped arm model (problem B), gravity on."""
    from mctraj_planner.core import mechanism
    return mechanism.load_robot('arm')


# No wall-clock bound on a full solve: the machine's speed must not decide a test.
DEFAULT_PLAN_TIMEOUT = 3600.0


@pytest.fixture(scope='session')
def default_plan():
    """
    Return ``plan(robot) -> (model, result)``: a shipped robot's default request, solved once.

    The request a user sends without options (the robot's default goal, knots,
    horizon and terminal rest) is the same full solve for several modules
    (test_fidelity, test_controller_rules); it is solved once per session and
    the result is shared (tests must not modify it).
    """
    from mctraj_planner.core import mechanism
    from mctraj_planner.core.solve import Planner
    from mctraj_planner.core.types import PlanRequest

    planner = Planner()
    plans = {}

    def plan(robot):
        if robot not in plans:
            model = planner.robot(robot)
            plans[robot] = model, planner.plan(PlanRequest(
                robot=robot, goal_position=mechanism.default_goal(model),
                timeout=DEFAULT_PLAN_TIMEOUT, solve_id=f'default-{robot}'))
        return plans[robot]

    return plan


_CHECKED = set()


def _check_logs(root):
    import strict_mcap

    for path in sorted(root.rglob('*.mcap')):
        if path not in _CHECKED:
            strict_mcap.check_log(path)
            _CHECKED.add(path)


@pytest.fixture(autouse=True)
def strict_logs(request):
    """
    After a test that used ``tmp_path``, check every MCAP file it left there strictly.

    Every message of every log a test writes (the node's, ``mctraj plan
    --mcap``'s, the writer's) must decode in rosbags and round-trip exactly
    (``strict_mcap.check_log``); damaged files are checked as far as they read.
    """
    root = request.getfixturevalue('tmp_path') if 'tmp_path' in request.fixturenames else None
    yield
    if root is not None:
        _check_logs(root)


@pytest.fixture(scope='session', autouse=True)
def strict_logs_of_the_session(tmp_path_factory):
    """At the end of the session, check the logs of module fixtures too (the same way)."""
    yield
    _check_logs(tmp_path_factory.getbasetemp())
