# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The metadata records of a solve log: the file's and each robot's.

Each file starts with a ``mctraj_planner`` record (:func:`file_metadata`:
``version``, ``format``, ``namespace``, ``created``, ``pid``, ``host``,
``file_index``) and one ``mctraj_planner.robot.<name>`` record per robot
(:func:`robot_record`: ``robot``, ``urdf``, ``settings`` as YAML
(:func:`settings_yaml`), ``version``); the reader finds them by these names.
"""

import datetime
import os
import pathlib
import socket
import types

import mctraj_planner
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
import numpy as np
import yaml

FORMAT = 'mctraj_planner solve log 1'
METADATA_FILE = 'mctraj_planner'
METADATA_ROBOT_PREFIX = 'mctraj_planner.robot.'


def _plain(value):
    """Plain YAML-safe copy of settings (mappings, sequences, numpy values)."""
    if isinstance(value, (dict, types.MappingProxyType)):
        return {str(key): _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item) for item in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, pathlib.PurePath):
        return str(value)
    return value


def settings_yaml(settings):
    """
    Return planning settings as YAML text (a str is taken as YAML already).

    Parameters
    ----------
    settings : mapping or str or None
        E.g. ``model.settings``.

    Returns
    -------
    str

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` if the settings hold a value YAML cannot represent.

    """
    if settings is None:
        return ''
    if isinstance(settings, str):
        return settings
    try:
        return yaml.safe_dump(_plain(settings), sort_keys=False, default_flow_style=None)
    except yaml.YAMLError as exc:
        raise MctrajError(ErrorCode.INVALID_REQUEST,
                          f'robot settings cannot be written as YAML: {exc}') from exc


def robot_record(name, urdf_text, settings):
    """
    Return the ``mctraj_planner.robot.<name>`` metadata record of a robot.

    Parameters
    ----------
    name : str
        Robot name, as in requests.
    urdf_text : str
        The URDF XML.
    settings : mapping or str
        Planning settings, or their YAML text (:func:`settings_yaml`).

    Returns
    -------
    dict
        ``robot``, ``urdf``, ``settings`` (YAML) and ``version``.

    """
    return {'robot': str(name), 'urdf': str(urdf_text or ''),
            'settings': settings_yaml(settings),
            'version': mctraj_planner.__version__}


def file_metadata(namespace, file_index):
    """
    Return the ``mctraj_planner`` metadata record at the start of each file.

    Parameters
    ----------
    namespace : str
        The topics' prefix (the node's fully qualified name).
    file_index : int
        The file's number within its log, from 0.

    Returns
    -------
    dict
        ``version``, ``format``, ``namespace``, ``created``, ``pid``,
        ``host``, ``file_index``, each a str.

    """
    return {
        'version': mctraj_planner.__version__,
        'format': FORMAT,
        'namespace': str(namespace),
        'created': datetime.datetime.now(datetime.timezone.utc).isoformat(),
        'pid': str(os.getpid()),
        'host': socket.gethostname(),
        'file_index': str(file_index),
    }
