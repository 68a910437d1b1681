# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
What a solve log's channels are: topics, types, rosbag2 definitions, type hashes, QoS.

Every record kind is a ROS 2 message of its real type on its own topic
(``<ns>`` is the node's fully qualified name, :data:`DEFAULT_NAMESPACE` =
``/mctraj_planner``, so ``mctraj replay --publish`` republishes onto the names
the node itself uses):

=======================================  ====================================  ==================
topic                                    type                                  per solve
=======================================  ====================================  ==================
``<ns>/request``                         ``mctraj_msgs/msg/PlanRequest``       1, when received
``<ns>/iterations``                      ``mctraj_msgs/msg/SolverIteration``   1 per Ipopt iter.
``<ns>/<robot>/joint_trajectory``        ``trajectory_msgs/msg/JointTrajectory``  0 or 1
``<ns>/<robot>/link_poses``              ``mctraj_msgs/msg/LinkTrajectory``    0 or 1
``<ns>/<robot>/markers``                 ``visualization_msgs/msg/MarkerArray``   0 or 1
``<ns>/summary``                         ``mctraj_msgs/msg/SolveSummary``      1, at its end
``<ns>/<robot>/robot_description``       ``std_msgs/msg/String``               once per file
=======================================  ====================================  ==================

The schema of each type is built as rosbag2's ``LocalMessageDefinitionSource``
does: the type's installed ``.msg`` text verbatim, then each dependency
(sorted, depth first, each once) after a line of 80 ``=`` and ``MSG: pkg/Type``
(:func:`message_definition`; the files are found with ament_index_python,
i.e. through ``AMENT_PREFIX_PATH``). :func:`type_hash` reads the ``RIHS01_``
hash from the installed ``.json`` type description. :data:`TOPIC_QOS` is the
QoS the node offers (the one table, :mod:`mctraj_planner.ros.qos`), written
with :func:`qos_profile_yaml` as rosbag2's ``offered_qos_profiles``.
"""

import functools
import json
import os
import pathlib
import re
from typing import Tuple

from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.ros import qos
import yaml

DEFAULT_NAMESPACE = '/mctraj_planner'

# Record kind -> ROS type; the kinds in ROBOT_KINDS get a per-robot topic.
KIND_TYPES = {
    'request': 'mctraj_msgs/msg/PlanRequest',
    'iterations': 'mctraj_msgs/msg/SolverIteration',
    'joint_trajectory': 'trajectory_msgs/msg/JointTrajectory',
    'link_poses': 'mctraj_msgs/msg/LinkTrajectory',
    'markers': 'visualization_msgs/msg/MarkerArray',
    'summary': 'mctraj_msgs/msg/SolveSummary',
    'robot_description': 'std_msgs/msg/String',
}
RESULT_KINDS = ('joint_trajectory', 'link_poses', 'markers')
# The kinds that belong to a solve (the robot description belongs to the file).
SOLVE_KINDS = ('request', 'iterations', *RESULT_KINDS, 'summary')
ROBOT_KINDS = (*RESULT_KINDS, 'robot_description')

# The QoS the node offers per kind (the one table, ros/qos.py). Recorded as the
# channels' offered_qos_profiles and used by ``mctraj replay --publish``.
TOPIC_QOS = {kind: qos.policies(kind) for kind in KIND_TYPES}

_DELIMITER = '=' * 80 + '\n'
# Field types of a .msg text, as rosbag2 matches them ("pkg/Type" in "pkg/Type[] name").
_MSG_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_PRIMITIVE_TYPES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string'))
_ROS_NAME = r'[a-zA-Z][a-zA-Z0-9_]*'
_TYPE_NAME = re.compile(rf'({_ROS_NAME})/(?:({_ROS_NAME})/)?({_ROS_NAME})\Z')
_MAX_DEPTH = 50


def _internal(message, **fields):
    return MctrajError(ErrorCode.INTERNAL, message, **fields)


# --------------------------------------------------------------------------- names


def topic_name(kind, robot='', namespace=DEFAULT_NAMESPACE):
    """
    Return the topic a record kind is logged on.

    Parameters
    ----------
    kind : str
        A key of :data:`KIND_TYPES`.
    robot : str
        The robot, for the per-robot kinds (:data:`ROBOT_KINDS`).
    namespace : str
        The node's fully qualified name.

    Returns
    -------
    str
        E.g. ``/mctraj_planner/arm/joint_trajectory`` or ``/mctraj_planner/summary``.

    """
    if kind not in KIND_TYPES:
        raise ValueError(f'unknown record kind {kind!r} (one of {", ".join(KIND_TYPES)})')
    base = namespace.rstrip('/')
    if kind in ROBOT_KINDS:
        return f'{base}/{robot}/{kind}'
    return f'{base}/{kind}'


def split_type_name(type_name: str) -> Tuple[str, str, str]:
    """Return (package, namespace, name) of ``pkg/Type`` or ``pkg/msg/Type``, else raise."""
    match = _TYPE_NAME.match(type_name)
    if match is None:
        raise _internal(f'{type_name!r} is not a ROS type name (pkg/msg/Type)', type=type_name)
    package, namespace, name = match.groups()
    return package, namespace or 'msg', name


@functools.lru_cache(maxsize=None)
def _share_directory(package):
    from ament_index_python.packages import get_package_share_directory
    from ament_index_python.packages import PackageNotFoundError

    try:
        return pathlib.Path(get_package_share_directory(package))
    except (PackageNotFoundError, ValueError) as exc:
        raise _internal(f'package {package!r} is not installed (searched AMENT_PREFIX_PATH '
                        f'{os.environ.get("AMENT_PREFIX_PATH", "")!r}): {exc}',
                        package=package) from exc


def _interface_file(type_name, suffix):
    package, namespace, name = split_type_name(type_name)
    return _share_directory(package) / namespace / f'{name}{suffix}'


@functools.lru_cache(maxsize=None)
def _msg_text(type_name):
    path = _interface_file(type_name, '.msg')
    try:
        return path.read_text(encoding='utf-8')
    except OSError as exc:
        raise _internal(f'no message definition for {type_name} at {path}: {exc}',
                        type=type_name, path=str(path)) from exc


def _dependencies(text, package):
    """Sorted field types of a .msg text that are not primitive, as ``pkg/Type``."""
    found = set()
    for match in _MSG_FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in _PRIMITIVE_TYPES:
            continue
        found.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(found)


@functools.lru_cache(maxsize=None)
def message_definition(type_name):
    """
    Return the complete ``ros2msg`` definition of a type, as rosbag2 stores it.

    The type's ``.msg`` text, then every type it depends on (directly or not,
    each once, sorted per level, depth first), each preceded by a line of 80
    ``=`` and a line ``MSG: pkg/Type``.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type``.

    Returns
    -------
    str

    Raises
    ------
    MctrajError
        ``INTERNAL`` if a package or ``.msg`` file is not installed.

    """
    seen = set()

    def expand(name, depth):
        if depth <= 0:
            raise _internal(f'message definition of {type_name} nests too deep',
                            type=type_name)
        text = _msg_text(name)
        package = split_type_name(name)[0]
        for dependency in _dependencies(text, package):
            if dependency not in seen:
                seen.add(dependency)
                text += f'\n{_DELIMITER}MSG: {dependency}\n' + expand(dependency, depth - 1)
        return text

    return expand(type_name, _MAX_DEPTH)


@functools.lru_cache(maxsize=None)
def type_hash(type_name):
    """
    Return the ``RIHS01_...`` hash of a type from its installed type description.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type``.

    Returns
    -------
    str
        Empty if the type has no ``.json`` description.

    """
    try:
        path = _interface_file(type_name, '.json')
        description = json.loads(path.read_text(encoding='utf-8'))
    except (MctrajError, OSError, ValueError):
        return ''
    for entry in description.get('type_hashes', ()):
        if entry.get('type_name') == type_name:
            return str(entry.get('hash_string', ''))
    return ''


def qos_profile_entry(profile):
    """
    Return one offered profile as rosbag2 (Jazzy, metadata version 9) writes it.

    Parameters
    ----------
    profile : dict
        ``history``, ``depth``, ``reliability``, ``durability`` as in
        :data:`TOPIC_QOS`; deadline, lifespan and lease are left unspecified.

    Returns
    -------
    dict

    """
    unspecified = {'sec': 0, 'nsec': 0}
    return {
        'history': profile['history'], 'depth': int(profile['depth']),
        'reliability': profile['reliability'], 'durability': profile['durability'],
        'deadline': dict(unspecified), 'lifespan': dict(unspecified),
        'liveliness': 'automatic', 'liveliness_lease_duration': dict(unspecified),
        'avoid_ros_namespace_conventions': False,
    }


def qos_profile_yaml(profile):
    """
    Return rosbag2's ``offered_qos_profiles`` channel metadata for one offered profile.

    Parameters
    ----------
    profile : dict
        As for :func:`qos_profile_entry`.

    Returns
    -------
    str
        A YAML list of one :func:`qos_profile_entry`.

    """
    return yaml.safe_dump([qos_profile_entry(profile)], sort_keys=False,
                          default_flow_style=False)
