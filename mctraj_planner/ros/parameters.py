# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The node's parameters as one declarative table: declarations, reads and checks.

Each :class:`Spec` holds a parameter's name, default, description, range or
choices, read-only flag and an extra validator; from it come the
``ParameterDescriptor`` (``ros2 param describe`` prints it), the check of a
start-up override and of a run-time set (one text for both, also in the
descriptor's ``additional_constraints``) and the value the node reads.
:data:`SPECS` are the node's global parameters, :func:`robot_specs` those of
one robot (``robots.<R>.*``). ``config/planner.yaml`` holds the same defaults
(a test checks it).

An integer is accepted for a real parameter (``-p timeout:=5`` is 5.0), at
start-up and at run time (:func:`coerce_parameters`, the node's pre-set
callback). A value the node cannot start with raises :class:`ParameterError`.

One concern, read top to bottom (about 500 lines): the spec type, the table,
and what the node does with it.
"""

import dataclasses
import math
from typing import Any, Callable, Dict, List, Optional, Tuple

from mctraj_planner.core import ipopt_options
from mctraj_planner.core.request_limits import DEFAULT_TIMEOUT
from mctraj_planner.core.request_limits import MAX_DURATION
from mctraj_planner.core.request_limits import MAX_KNOTS
from mctraj_planner.core.request_limits import MAX_TIMEOUT
from mctraj_planner.core.request_limits import MIN_KNOTS
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError

DEFAULT_ROBOTS = ('acrobot', 'arm')
HESSIANS = ('exact', 'lbfgs')
# Kind of a parameter -> the Python types a value of it may have.
_KINDS = {
    'bool': (bool,),
    'integer': (int,),
    'double': (float, int),
    'string': (str,),
    'string_array': (list, tuple),
}
_INT64_MAX = 2 ** 63 - 1
# Longest text of a value echoed in a message.
_SHOWN_CHARS = 200


def _shown(value):
    text = repr(value)
    return text if len(text) <= _SHOWN_CHARS else f'{text[:_SHOWN_CHARS]}... ({len(text)} chars)'


class ParameterError(MctrajError):
    """
    A parameter value the node cannot start with (``INVALID_REQUEST``).

    Parameters
    ----------
    name : str
        The parameter.
    value : object
        Its value.
    reason : str
        What is wrong with it.

    """

    def __init__(self, name, value, reason):
        self.name = name
        self.value = value
        self.reason = reason
        super().__init__(ErrorCode.INVALID_REQUEST,
                         f'parameter {name!r} = {_shown(value)} is invalid: '
                         f'{reason}', field=name)

    def __str__(self):
        """Return the message alone: it names the parameter already."""
        return self.message


@dataclasses.dataclass(frozen=True)
class Spec:
    """
    One parameter: what is declared, read and checked.

    Attributes
    ----------
    name : str
        Parameter name (dotted).
    default : object
        Default value; its type is the parameter's type (``kind`` overrides).
    description : str
        What it does (``ros2 param describe``).
    low, high : float, optional
        Accepted interval; None: unbounded on that side.
    open_low : bool
        ``low`` itself is refused (``(low, high]``).
    or_zero : bool
        0 is accepted besides the interval (the robot's own setting).
    choices : tuple of str
        The accepted values of a text parameter.
    note : str
        Said after the rule in the constraints (e.g. ``0: no limit``).
    read_only : bool
        Fixed at start-up (the robots, the NLP size).
    check : callable, optional
        ``check(value) -> str``: why a value is refused ('' if it is fine),
        for what a range cannot say.
    kind : str
        ``bool``, ``integer``, ``double``, ``string`` or ``string_array``;
        from ``default`` if empty.
    empty_ok : bool
        An empty list (no type in a params file) means the default.

    """

    name: str
    default: Any
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    open_low: bool = False
    or_zero: bool = False
    choices: Tuple[str, ...] = ()
    note: str = ''
    read_only: bool = False
    check: Optional[Callable[[Any], str]] = None
    kind: str = ''
    empty_ok: bool = False

    @property
    def type_kind(self) -> str:
        """Return the parameter's kind (see :attr:`kind`)."""
        if self.kind:
            return self.kind
        for kind, types in _KINDS.items():
            if isinstance(self.default, types[0]):
                return kind
        raise TypeError(f'no parameter kind for {self.default!r}')

    @property
    def rule(self) -> str:
        """Return the accepted values as text, e.g. ``in (0, 3600]``; '' if any."""
        if self.choices:
            return f'one of: {", ".join(self.choices)}'
        if self.low is None and self.high is None:
            return ''
        if self.high is None:
            rule = f'> {self.low:g}' if self.open_low else f'>= {self.low:g}'
        else:
            opening = '(' if self.open_low else '['
            rule = f'in {opening}{self.low:g}, {self.high:g}]'
        return f'0 or {rule}' if self.or_zero else rule

    @property
    def constraints(self) -> str:
        """Return the descriptor's ``additional_constraints`` text."""
        parts = [f'Must be {self.rule}.'] if self.rule else []
        if self.note:
            parts.append(self.note)
        return ' '.join(parts)

    def coerce(self, value: Any) -> Any:
        """
        Return ``value`` as this parameter's type (an integer for a real is a real).

        Raises
        ------
        ParameterError
            For a value of another type.

        """
        kind = self.type_kind
        number = kind in ('integer', 'double')
        if isinstance(value, _KINDS[kind]) and not (number and isinstance(value, bool)):
            if kind == 'double':
                return float(value)
            if kind == 'string_array':
                return list(value)
            return value
        article = 'an' if kind == 'integer' else 'a'
        raise ParameterError(self.name, value, f'must be {article} {kind.replace("_", " ")}, '
                             f'not {type(value).__name__}')

    def validate(self, value: Any) -> str:
        """Return why ``value`` (already coerced) is refused, or ''."""
        if self.choices and value not in self.choices:
            return f'must be {self.rule}'
        if self.low is not None or self.high is not None:
            if not (self.or_zero and value == 0) and not self._within(value):
                return f'must be {self.rule}'
        return self.check(value) if self.check is not None else ''

    def _within(self, value):
        if not math.isfinite(value):
            return False
        if self.low is not None and (value < self.low or (self.open_low and value == self.low)):
            return False
        return self.high is None or value <= self.high

    def descriptor(self):
        """Return the ``rcl_interfaces/ParameterDescriptor`` to declare with."""
        from rcl_interfaces.msg import FloatingPointRange
        from rcl_interfaces.msg import IntegerRange
        from rcl_interfaces.msg import ParameterDescriptor
        from rcl_interfaces.msg import ParameterType

        kind = self.type_kind
        descriptor = ParameterDescriptor(
            description=self.description, additional_constraints=self.constraints,
            read_only=self.read_only, dynamic_typing=self.empty_ok)
        if kind == 'string_array' and not self.empty_ok:
            descriptor.type = ParameterType.PARAMETER_STRING_ARRAY
        if self.low is not None or self.high is not None:
            low = 0.0 if self.or_zero else self.low
            if kind == 'double':
                descriptor.floating_point_range = [FloatingPointRange(
                    from_value=float(low if low is not None else -math.inf),
                    to_value=float(self.high if self.high is not None else math.inf),
                    step=0.0)]
            elif kind == 'integer':
                descriptor.integer_range = [IntegerRange(
                    from_value=int(low if low is not None else -_INT64_MAX),
                    to_value=int(self.high if self.high is not None else _INT64_MAX),
                    step=1)]
        return descriptor


# --------------------------------------------------------------------------- checks


def _check_robots(names):
    if not names or any(not isinstance(n, str) or not n.isidentifier() for n in names):
        return 'must list one or more robot names (letters, digits, underscores)'
    if len(set(names)) != len(names):
        return 'names a robot twice'
    return ''


def _check_options(items):
    if any(not isinstance(item, str) for item in items):
        return 'must be a list of NAME=VALUE strings'
    try:
        ipopt_options.parse(option_items(items), field='solver.options')
    except MctrajError as exc:
        return exc.message
    return ''


def _check_topic(name):
    return '' if name else 'must name a topic'


def option_items(items):
    """Return the non-empty ``NAME=VALUE`` items of ``solver.options`` (list of str)."""
    return [item for item in items or () if item.strip()]


# --------------------------------------------------------------------------- the table

SPECS = (
    Spec('robots', list(DEFAULT_ROBOTS),
         'Robots to plan for; each gets ~/<robot>/goal and the outputs.',
         note='One or more names. Shipped: acrobot, arm; any other needs robots.<name>.urdf '
         'or robots.<name>.robot_description.', read_only=True, check=_check_robots,
         kind='string_array'),
    Spec('default_duration', 0.0,
         "Horizon (s) of requests that give none; 0: each robot's setting.",
         low=0.0, high=MAX_DURATION, open_low=True, or_zero=True, read_only=True),
    Spec('default_knots', 0,
         "Knots of requests that give none (sets the NLP size); 0: each robot's setting.",
         low=MIN_KNOTS, high=MAX_KNOTS, or_zero=True, read_only=True),
    Spec('solver.hessian', 'exact',
         'Hessian of the Lagrangian: exact (analytic) or lbfgs (Ipopt limited-memory).',
         choices=HESSIANS, read_only=True),
    # An empty list has no type: dynamic typing lets a string list replace it, _check_options
    # insists on strings.
    Spec('solver.options', [],
         "Ipopt option overrides as NAME=VALUE, over the robot's option set.",
         note="A list of NAME=VALUE strings, checked against Ipopt's option list and typed by "
         'it (an integer is fine for a real option); empty items are ignored.', read_only=True,
         check=_check_options, kind='string_array', empty_ok=True),
    Spec('timeout', DEFAULT_TIMEOUT, 'Wall-time limit (s) of a solve whose request gives none.',
         low=0.0, high=MAX_TIMEOUT, open_low=True),
    Spec('watchdog_margin', 5.0,
         'Seconds past its timeout before a stuck solver process is killed and restarted.',
         low=0.0, high=600.0, open_low=True),
    Spec('queue_depth', 2,
         'Service requests per robot that may wait behind the running solve; more are '
         'answered ERROR_BUSY.', low=0, high=100),
    Spec('max_goal_rate', 5.0,
         'Most topic goals per second and robot that start a solve; goals in between are '
         'coalesced (the latest wins).', low=0.0, high=1000.0, note='0: no limit.'),
    Spec('constrain_goal_orientation', False,
         'Impose the orientation of topic goals too (service requests say per call).'),
    Spec('joint_states_topic', 'joint_states',
         'sensor_msgs/JointState topic whose latest message is the start state of requests '
         'that give none (used only if it names every joint of the robot).',
         note='A topic name.', read_only=True, check=_check_topic),
    Spec('status_rate', 2.0, 'Rate (Hz) of ~/status besides every change.',
         low=0.0, high=100.0, open_low=True, read_only=True),
    Spec('markers.max_knots', 11, 'Knots drawn as link skeletons in ~/<robot>/markers.',
         low=2, high=1000),
    Spec('joint_trajectory.effort', False,
         'Put the planned torques in the effort field of ~/<robot>/joint_trajectory (for '
         'controllers that command effort: a joint_trajectory_controller with a position or '
         'velocity interface rejects a trajectory with efforts).',
         note='The ~/plan answer and the log always carry them.'),
    Spec('joint_trajectory.stamp', 'zero',
         'header.stamp of ~/<robot>/joint_trajectory: zero ("start now", the '
         "controller's convention) or plan_time (the node clock when the plan was made).",
         choices=('zero', 'plan_time')),
    Spec('diagnostics.restart_warn_period', 60.0,
         'Seconds a solver-process restart keeps a robot at WARN on /diagnostics.',
         low=0.0, high=3600.0),
    Spec('log.enabled', True, 'Write every solve to MCAP files in log_directory.',
         read_only=True),
    Spec('log_directory', '',
         'Folder of the MCAP solve logs; empty: $ROS_HOME/mctraj_logs (~/.ros/mctraj_logs).',
         note='A writable folder (created if missing).', read_only=True),
    Spec('log.max_bytes', 64 * 2 ** 20,
         'Size (bytes) at which the log writer starts a new MCAP file; 0: no limit.',
         low=0, read_only=True),
    Spec('log.max_solves', 500, 'Solves per MCAP file before a new one starts; 0: no limit.',
         low=0, high=2 ** 31, read_only=True),
)


def robot_specs(robot: str) -> Tuple[Spec, ...]:
    """
    Return the parameters of one robot (``robots.<robot>.*``).

    Parameters
    ----------
    robot : str
        A name of the ``robots`` parameter.

    Returns
    -------
    tuple of Spec

    """
    prefix = f'robots.{robot}'
    return (
        Spec(f'{prefix}.urdf', '', f'URDF file of robot {robot}; empty: the shipped one.',
             note='A readable URDF path; not together with robot_description.',
             read_only=True),
        Spec(f'{prefix}.robot_description', '',
             f'URDF XML of robot {robot}, an alternative to {prefix}.urdf.',
             note='URDF XML text, or empty.', read_only=True),
        Spec(f'{prefix}.robot_description_topic', '',
             f'std_msgs/String topic (transient local, as robot_state_publisher offers '
             f'/robot_description) whose message is the URDF XML of robot {robot}; the robot '
             'is built when it arrives and rebuilt, between solves, when it changes.',
             note='A topic name, or empty (no topic).', read_only=True),
        Spec(f'{prefix}.settings', '',
             f'Planning-settings YAML of robot {robot} (schema: config/robots/*.yaml); '
             'empty: the shipped settings (with the shipped URDF) or the defaults.',
             note='A readable YAML path, or empty.', read_only=True),
    )


_BY_NAME = {spec.name: spec for spec in SPECS}


def spec_for(name: str) -> Optional[Spec]:
    """Return the Spec of a parameter name (robot parameters too), or None."""
    if name in _BY_NAME:
        return _BY_NAME[name]
    parts = name.split('.')
    if len(parts) == 3 and parts[0] == 'robots':
        return next((s for s in robot_specs(parts[1]) if s.name == name), None)
    return None


# --------------------------------------------------------------------------- node side


def declare(node, specs) -> Dict[str, Any]:
    """
    Declare ``specs`` on ``node`` and return their checked values by name.

    A start-up override (``-p``, ``--params-file``, ``parameter_overrides``) is
    coerced and checked before it is declared, so a bad one stops the node
    with the table's text rather than rclpy's.

    Parameters
    ----------
    node : rclpy.node.Node
        The node.
    specs : iterable of Spec
        What to declare.

    Returns
    -------
    dict
        Name -> value (real parameters as float, lists as list).

    Raises
    ------
    ParameterError
        For an override of the wrong type or outside its range.

    """
    from rclpy.parameter import Parameter

    values = {}
    for spec in specs:
        value = spec.default
        override = node._parameter_overrides.get(spec.name)  # rclpy keeps them only here
        if override is not None:
            if override.type_ == Parameter.Type.NOT_SET:
                if not spec.empty_ok:
                    reason = spec.validate([]) if spec.check else ''
                    raise ParameterError(spec.name, [], reason or (
                        'has no value (an empty YAML list has no type in a params file; '
                        'leave the parameter out instead)'))
            else:
                value = spec.coerce(override.value)
        reason = spec.validate(value)
        if reason:
            raise ParameterError(spec.name, value, reason)
        node.declare_parameter(spec.name, value, spec.descriptor(), ignore_override=True)
        values[spec.name] = value
    return values


def declare_node(node) -> Dict[str, Any]:
    """
    Declare the whole table on the planner node; return the checked values by name.

    The global parameters, then those of each robot named; ``options`` is the
    parsed ``solver.options`` (:func:`~mctraj_planner.core.ipopt_options.parse`).
    Raises :class:`ParameterError` for an override the node cannot start with.
    """
    config = declare(node, SPECS)
    for name in config['robots']:
        config.update(declare(node, robot_specs(name)))
    config['solver.options'] = option_items(config['solver.options'])
    config['options'] = ipopt_options.parse(config['solver.options'], field='solver.options')
    return config


def check_changes(changes: List[Any]) -> Any:
    """Return the on-set answer: refused (``'<name>: <reason>'``) if :func:`check` refuses."""
    from rcl_interfaces.msg import SetParametersResult

    for parameter in changes:
        reason = check(parameter.name, parameter.value)
        if reason:
            return SetParametersResult(successful=False, reason=f'{parameter.name}: {reason}')
    return SetParametersResult(successful=True)


def check(name: str, value: Any) -> str:
    """
    Return why ``value`` is refused for parameter ``name`` at run time, or ''.

    Parameters
    ----------
    name : str
        A parameter name; names outside the table pass.
    value : object
        The proposed value.

    Returns
    -------
    str

    """
    spec = spec_for(name)
    if spec is None:
        return ''
    try:
        value = spec.coerce(value)
    except ParameterError as exc:
        return exc.reason
    return spec.validate(value)


def coerce_parameters(parameters: List[Any]) -> List[Any]:
    """
    Return ``parameters`` with each integer for a real parameter made a real.

    The node's pre-set callback, so that ``ros2 param set <node> timeout 5``
    works as ``5.0`` does.

    Parameters
    ----------
    parameters : list of rclpy.parameter.Parameter
        The parameters being set.

    Returns
    -------
    list of rclpy.parameter.Parameter

    """
    from rclpy.parameter import Parameter

    out = []
    for parameter in parameters:
        spec = spec_for(parameter.name)
        if (spec is not None and spec.type_kind == 'double'
                and parameter.type_ == Parameter.Type.INTEGER):
            parameter = Parameter(parameter.name, Parameter.Type.DOUBLE, float(parameter.value))
        out.append(parameter)
    return out
