# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""The test environment: each pytest-xdist worker of ``make test`` on its own ROS domain."""

import os
from pathlib import Path
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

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


def test_make_test_runs_one_worker_per_core_at_most_four():
    # README Quick start: `make test` takes nproc test processes, at most 4; TEST_JOBS overrides.
    root = Path(__file__).resolve().parents[1]
    env = {key: value for key, value in os.environ.items()
           if key not in ('MAKEFLAGS', 'MFLAGS', 'MAKELEVEL', 'MAKEOVERRIDES', 'OMP_NUM_THREADS')}
    cores = int(subprocess.run(['nproc'], env=env, capture_output=True, text=True,
                               check=True).stdout)

    def workers(*args, omp=None):
        run_env = env if omp is None else {**env, 'OMP_NUM_THREADS': omp}  # nproc reads it
        out = subprocess.run(['make', '-n', 'test', *args], cwd=root, env=run_env,
                             capture_output=True, text=True, timeout=120, check=True).stdout
        return re.search(r'-m pytest -n (\S+) --dist loadfile', out).group(1)

    assert workers() == str(min(cores, 4))
    assert workers(omp='8') == '4'     # a machine (or container) that shows 8 cores
    assert workers('TEST_JOBS=1') == '1'


PROFILE = Path(__file__).resolve().parent / 'data' / 'fastdds_test_profile.xml'


def _create_a_node(profile):
    """Create and destroy a node in a fresh interpreter with this Fast DDS profile file."""
    code = ('import rclpy\nrclpy.init()\nnode = rclpy.create_node("profile_check")\n'
            'node.destroy_node()\nrclpy.shutdown()\nprint("created")\n')
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, env={**os.environ,
                                            'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile)})
    return done.stdout + done.stderr


def test_the_suite_runs_with_discovery_over_the_transport(tmp_path):
    # README "Using the venv directly": conftest points Fast DDS at the test profile, whose
    # library setting keeps discovery off the intra-process path (the profile says why).
    assert Path(os.environ['FASTRTPS_DEFAULT_PROFILES_FILE']).resolve() == PROFILE
    root = ET.parse(PROFILE).getroot()
    ns = {'dds': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    assert root.findtext('dds:library_settings/dds:intraprocess_delivery',
                         namespaces=ns) == 'USER_DATA_ONLY'
    # Fast DDS reads the file and accepts it; a value it rejects is reported.
    output = _create_a_node(PROFILE)
    assert 'created' in output and 'XMLPARSER' not in output, output
    bad = tmp_path / 'bad.xml'
    bad.write_text(PROFILE.read_text().replace('USER_DATA_ONLY', 'SOMETIMES'))
    output = _create_a_node(bad)
    assert 'XMLPARSER' in output and 'intraprocess_delivery' in output, output
