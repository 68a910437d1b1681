# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""The test environment: each pytest-xdist worker of ``make test`` on its own ROS domain."""

import os

from conftest import _worker_domain_id, BASE_DOMAIN_ID
import pytest


def test_workers_get_consecutive_domains():
    assert _worker_domain_id(73, '') == 73          # no xdist: the domain as given
    assert _worker_domain_id(73, 'gw0') == 73
    assert _worker_domain_id(73, 'gw1') == 74
    assert _worker_domain_id(0, 'gw5') == 5


def test_a_domain_past_the_linux_range_is_refused():
    # 101 is the largest domain whose DDS ports stay below Linux's ephemeral range.
    assert _worker_domain_id(100, 'gw1') == 101
    with pytest.raises(pytest.UsageError, match='at most 100'):
        _worker_domain_id(101, 'gw1')


def test_this_process_is_on_its_workers_domain():
    # Under make test, worker gw1 must not have stayed on the domain pytest was started with.
    worker = os.environ.get('PYTEST_XDIST_WORKER', '')
    assert os.environ['ROS_DOMAIN_ID'] == str(_worker_domain_id(BASE_DOMAIN_ID, worker))
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
