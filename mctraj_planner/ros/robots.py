# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The node's robots from its parameters: a shipped robot, a URDF file, URDF XML, or a topic.

Per robot R (the ``robots`` parameter) exactly one source of its URDF:
nothing (a shipped robot), ``robots.R.urdf`` (a file), ``robots.R.robot_description``
(the XML) or ``robots.R.robot_description_topic`` (a ``std_msgs/String``
topic, as robot_state_publisher offers ``/robot_description``; the node builds
the model when the message arrives). ``robots.R.settings`` names its planning
settings, else the shipped ones or the defaults of the URDF.
"""

from mctraj_planner.core import mechanism
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError
from mctraj_planner.ros.parameters import ParameterError


def model_overrides(config):
    """
    Return the settings every robot takes from the node's parameters.

    Parameters
    ----------
    config : dict
        The node's parameter values by name.

    Returns
    -------
    dict
        ``duration`` and ``knots`` where ``default_duration``/``default_knots`` set them.

    """
    overrides = {}
    if config['default_duration'] > 0.0:
        overrides['duration'] = float(config['default_duration'])
    if config['default_knots'] > 0:
        overrides['knots'] = int(config['default_knots'])
    return overrides


def load_robot(name, urdf, settings_path, overrides):
    """
    Return the model of one robot.

    Parameters
    ----------
    name : str
        The robot's name (its topics' and messages' name).
    urdf : str
        A URDF path or XML; empty: the shipped robot ``name`` (or the robot of
        ``settings_path``).
    settings_path : str
        A planning-settings YAML; empty: the shipped settings or the defaults.
    overrides : dict
        Settings that win over the file's (:func:`model_overrides`).

    Returns
    -------
    MechanismModel

    Raises
    ------
    MctrajError
        For an unreadable or invalid URDF or settings file (``UNKNOWN_ROBOT``
        for a name that is not shipped).

    """
    overrides = dict(overrides, name=name)
    if not urdf:
        return mechanism.load_robot(settings_path or name, overrides)
    settings = robot_settings.read_settings_file(settings_path) if settings_path else {}
    settings.pop('urdf', None)
    settings.update(overrides)
    return mechanism.MechanismModel.from_urdf(urdf, settings)


def load_models(config):
    """
    Build every robot's model from the node's parameters.

    Parameters
    ----------
    config : dict
        The node's parameter values by name (robot parameters included).

    Returns
    -------
    models : dict
        Robot -> MechanismModel, for the robots whose URDF is at hand.
    topics : dict
        Robot -> its ``robot_description_topic``, for the robots that wait for one.

    Raises
    ------
    ParameterError
        Naming the parameter: two sources for one robot, a robot that is not
        shipped, an unreadable or invalid URDF or settings file.

    """
    overrides = model_overrides(config)
    models, topics = {}, {}
    for name in config['robots']:
        prefix = f'robots.{name}'
        urdf = config[f'{prefix}.urdf']
        description = config[f'{prefix}.robot_description']
        topic = config[f'{prefix}.robot_description_topic']
        settings_path = config[f'{prefix}.settings']
        given = [key for key, value in (('urdf', urdf), ('robot_description', description),
                                        ('robot_description_topic', topic)) if value]
        if len(given) > 1:
            raise ParameterError(f'{prefix}.{given[1]}', config[f'{prefix}.{given[1]}'],
                                 f'set only one of {", ".join(f"{prefix}.{g}" for g in given)}')
        if topic:
            topics[name] = topic
            continue
        try:
            models[name] = load_robot(name, urdf or description, settings_path, overrides)
        except MctrajError as exc:
            raise _blame(name, urdf, description, settings_path, exc)
    return models, topics


def _blame(name, urdf, description, settings_path, exc):
    """Return the ParameterError that names the parameter behind a robot's load error."""
    prefix = f'robots.{name}'
    blamed = (f'{prefix}.settings' if settings_path else
              f'{prefix}.urdf' if urdf else f'{prefix}.robot_description')
    value = urdf or settings_path or ('<URDF XML>' if description else '')
    if exc.code == ErrorCode.UNKNOWN_ROBOT and settings_path:
        return ParameterError(blamed, value, f'no settings file {settings_path!r}')
    if exc.code == ErrorCode.UNKNOWN_ROBOT and not (urdf or description):
        return ParameterError(
            f'{prefix}.urdf', '', f'robot {name!r} is not shipped (shipped: '
            f'{", ".join(mechanism.available_robots())}); set {prefix}.urdf, '
            f'{prefix}.robot_description or {prefix}.robot_description_topic')
    return ParameterError(blamed, value, exc.message)
