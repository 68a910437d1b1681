# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Malformed URDFs and settings files (issue 10 item 4): clear errors naming the problem.

Each case breaks the shipped acrobot one way (its URDF or its settings YAML) and
loads it as the node does at start-up: the core raises ``INVALID_REQUEST`` with
a one-line message naming what is wrong; the node process started with such a
robot exits 2 after one ``cannot start`` line, without a traceback.
"""

import os
import pathlib
import re
import subprocess
import sys

from mctraj_planner.core import mechanism
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
import pytest
import yaml

ROBOTS = mechanism.config_dir() / 'robots'
LINK1_INERTIAL = re.compile(r'(<link name="link1">\s*)<inertial>.*?</inertial>', re.S)


def _urdf(change):
    return change((ROBOTS / 'acrobot.urdf').read_text())


def _mass(value):
    def change(text):
        return re.sub(r'<mass value="[^"]*"/>', f'<mass value="{value}"/>', text, count=1)
    return change


def _cycle(text):
    # link1 becomes the child of link2 as well: the kinematic graph has a loop.
    return text.replace('</robot>', '<joint name="loop" type="fixed"><parent link="link2"/>'
                        '<child link="link1"/></joint></robot>')


def _prismatic(text):
    return text.replace('<joint name="joint2" type="continuous">',
                        '<joint name="joint2" type="prismatic">').replace(
        '<joint name="joint2" type="revolute">', '<joint name="joint2" type="prismatic">')


URDF_CASES = [
    ('missing-inertia', lambda text: LINK1_INERTIAL.sub(r'\1', text), "link 'link1'"),
    ('zero-mass', _mass(0), 'has mass 0'),
    ('negative-mass', _mass(-2.5), 'has mass -2.5'),
    ('cycle', _cycle, 'link1'),
    ('prismatic', _prismatic, 'joint2'),
    ('not-xml', lambda text: text[:len(text) // 2], 'not valid XML'),
]

SETTINGS_CASES = [
    ('unknown-key', {'knotz': 5}, "unknown key 'knotz'"),
    ('knots-type', {'knots': 'many'}, 'knots'),
    ('duration-type', {'duration': [1.0]}, 'duration'),
    ('gravity-size', {'gravity': [0.0, -9.81]}, 'gravity'),
    ('cost-type', {'cost': 5}, 'cost'),
    ('cost-key', {'cost': {'speed': 1.0}}, "unknown key 'speed'"),
    ('start-type', {'start': [0.0, 0.0]}, 'settings start must map joint names'),
    ('start-joint', {'start': {'elbow': 0.0}}, "'elbow'"),
    ('start-value', {'start': {'joint1': 'down'}}, "joint 'joint1' must be a number"),
    ('ee-link', {'ee_link': 'hand'}, "'hand'"),
    ('actuated-type', {'actuated_joints': 'joint2'}, 'actuated_joints must be a list'),
    ('terminal', {'terminal': 'stop'}, 'terminal'),
]


def write_robot(folder, urdf_change=None, settings_change=None):
    """Write the acrobot, broken as asked, into ``folder``; return its settings path."""
    folder = pathlib.Path(folder)
    settings = yaml.safe_load((ROBOTS / 'acrobot.yaml').read_text())
    settings.update(settings_change or {})
    urdf = _urdf(urdf_change) if urdf_change else (ROBOTS / 'acrobot.urdf').read_text()
    (folder / 'bad.urdf').write_text(urdf)
    settings['urdf'] = 'bad.urdf'
    path = folder / 'bad.yaml'
    path.write_text(yaml.safe_dump(settings))
    return path


def _refused(path):
    with pytest.raises(MctrajError) as info:
        mechanism.load_robot(path)
    return info.value


@pytest.mark.parametrize('case, change, needle', URDF_CASES, ids=[c[0] for c in URDF_CASES])
def test_malformed_urdf_is_refused_naming_the_problem(tmp_path, case, change, needle):
    error = _refused(write_robot(tmp_path, urdf_change=change))
    assert error.code == ErrorCode.INVALID_REQUEST
    assert needle in error.message, error.message
    assert '\n' not in error.message


@pytest.mark.parametrize('case, change, needle', SETTINGS_CASES,
                         ids=[c[0] for c in SETTINGS_CASES])
def test_malformed_settings_are_refused_naming_the_problem(tmp_path, case, change, needle):
    error = _refused(write_robot(tmp_path, settings_change=change))
    assert error.code == ErrorCode.INVALID_REQUEST
    assert needle in error.message, error.message
    assert '\n' not in error.message


def test_a_settings_file_that_is_not_a_mapping_is_refused(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('- just\n- a list\n')
    assert 'mapping' in _refused(path).message
    path.write_text('urdf: [unclosed\n')
    assert 'cannot read settings' in _refused(path).message


def _planner_node():
    script = pathlib.Path(sys.executable).with_name('planner_node')
    return [str(script)] if script.exists() else [sys.executable, '-m',
                                                  'mctraj_planner.ros.node']


@pytest.mark.ros
@pytest.mark.parametrize('case, urdf_change, settings_change, needle', [
    ('zero-mass', _mass(0), None, 'has mass 0'),
    ('prismatic', _prismatic, None, 'joint2'),
    ('unknown-key', None, {'knotz': 5}, "unknown key 'knotz'"),
    ('knots-type', None, {'knots': 'many'}, 'knots'),
])
def test_node_refuses_to_start_with_a_malformed_robot(tmp_path, case, urdf_change,
                                                      settings_change, needle):
    path = write_robot(tmp_path, urdf_change, settings_change)
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    run = subprocess.run(_planner_node() + [
        '--ros-args', '-p', 'robots:=[bad]', '-p', f'robots.bad.settings:={path}',
        '-p', f'log_directory:={tmp_path / "logs"}',
        '-r', f'__ns:=/malformed_{os.getpid()}'],
        capture_output=True, text=True, timeout=120, env=env)
    assert run.returncode == 2, run.stderr
    assert 'Traceback' not in run.stderr, run.stderr
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and 'cannot start' in lines[0], run.stderr
    assert needle in lines[0], run.stderr
