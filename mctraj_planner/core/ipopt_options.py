# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Ipopt options: the one parser and the one check, used by the CLI, the node and the core.

Options arrive as ``NAME=VALUE`` text (``mctraj plan --option``, the node's
``solver.options`` parameter, a logged request) or as a mapping
(``config/solver/*.yaml``, :attr:`PlanRequest.options`). :func:`parse` turns
text into a mapping; :func:`check` compares every name with the option list of
the Ipopt that cyipopt loaded and coerces every value to that option's type:

- a real option takes an integer (``tol=1`` is ``1.0``) or numeric text;
- an integer option takes an integer, or a real or text with an integral value;
- a string option takes one of its listed values (any case, as Ipopt) or any
  text where Ipopt lists ``*``; YAML's ``yes``/``no`` booleans become text.

Names, types, ranges and listed values are all checked here, so that Ipopt
never sees a bad option: it would print its complaint on stdout (where
``mctraj plan --json`` prints its one object) and cyipopt would only raise a
bare ``TypeError``. :func:`apply` sets checked options on an
:class:`~.ipopt_c.IpoptProblem`.

The option list is the documentation Ipopt prints itself
(``print_options_documentation``, doxygen mode), read once per process from a
one-variable probe solve of about 20 ms.
"""

import dataclasses
import difflib
import functools
import html
import math
import numbers
import os
import re
import tempfile
from typing import Iterable, Mapping, Optional, Tuple, TYPE_CHECKING, Union

from mctraj_planner.errors import clip_text, invalid

if TYPE_CHECKING:  # for the annotations only
    from mctraj_planner.core.ipopt_c import IpoptProblem

OptionValue = Union[int, float, str]

_INT_TEXT = re.compile(r'[+-]?\d+\Z')
_ENTRY = re.compile(r'<strong>(\w+)</strong>(.*?)</blockquote>', re.S)
_KIND = re.compile(r'this (real|integer|string) option')
_RANGE = re.compile(r'valid range for this (?:real|integer) option is (.*?) and its default',
                    re.S)
_BOUND = r'\s*([-+\w.]+)\s*(<=|<)\s*'


@dataclasses.dataclass(frozen=True)
class OptionSpec:
    """
    One Ipopt option as Ipopt documents it.

    Attributes
    ----------
    name : str
        Option name (case matters).
    kind : str
        ``'real'``, ``'integer'`` or ``'string'``.
    lower, upper : float
        Bounds of a numeric option (``-inf``/``inf`` when open).
    lower_strict, upper_strict : bool
        The bound itself is excluded.
    choices : tuple of str
        Listed values of a string option; empty means any text.

    """

    name: str
    kind: str
    lower: float = -math.inf
    upper: float = math.inf
    lower_strict: bool = False
    upper_strict: bool = False
    choices: Tuple[str, ...] = ()

    def range_text(self) -> str:
        """Return the valid range as Ipopt states it, e.g. ``0 < tol``, or ''."""
        left = '' if math.isinf(self.lower) else (
            f'{self.lower:g} {"<" if self.lower_strict else "<="} ')
        right = '' if math.isinf(self.upper) else (
            f' {"<" if self.upper_strict else "<="} {self.upper:g}')
        return f'{left}{self.name}{right}' if left or right else ''


# Options of a solve started from a previous solution and its multipliers (docs/method.md §22;
# a request's own options win). warm_start_mult_init_max: Ipopt clips every starting
# multiplier to it (default 1e6); the arm's optimum has constraint multipliers up to 1.3e6, so
# the clipped start had a scaled dual infeasibility of 2.7e5 instead of 0.5 (print_level 5,
# iteration 0). No clip: the previous optimum's multipliers arrive as they are.
# Ipopt's own barrier settings and pushes are kept (measured on the arm, rest at the goal,
# `mctraj bench --suite warm` and 5/10/20 cm jumps in three seeded directions), but for near
# goals (WARM_START_NEAR below); mu_init has no effect with the adaptive barrier; the
# probing and loqo oracles take 9-14 on the stream; a small monotone barrier (mu_init 1e-6,
# pushes 1e-6) 7-9 on 2 cm but 34 instead of 15 for 10 cm and 83 instead of 20 for 20 cm.
# Tried for goals within 5 cm of the previous plan's end only (measured 2026-12-16), that
# barrier took the arm's 2 cm stream to 7, 9, 6, 5 instead of 11, 10, 9, 9, but the suite's UR5 to
# 29, 36, 26, 40 instead of 14, 15, 14, 17 and Panda to 16, 16, 16, 18 instead of 12, 12, 13,
# 12 (2 cm streams from their suite goal 1, the same costs), so it is not used.
WARM_START = {'warm_start_init_point': 'yes', 'warm_start_mult_init_max': 1e20}
# Added to WARM_START for a position goal within WARM_START_NEAR_RADIUS (m) of where the
# previous plan's end effector ends: the primal point and the slacks are pushed 1e-5 into the
# interior instead of Ipopt's 1e-3 (the multipliers' push and the fractions stay). Measured on
# the arm (2026-12-16; from the default goal's cold solve, 8 seeded directions, two seeds):
# 2 cm changes 7-10 iterations against 8-10, 5 cm 8-10 against 9-12, the 2 cm stream of
# `mctraj bench --suite warm` 9, 10, 9, 8 against 11, 10, 9, 9 (the same costs); but 10 cm
# changes up to 114 against 21 and 20 cm changes fail more often, hence the radius. The suite
# arms' 2 cm streams (`--arm`): UR5 8, 6, 4, 25 against 8, 8, 8, 25, Kinova 11, 9, 9, 8
# against 9, 12, 8, 11, UR10 4, 7, 7, 10 against 6, 6, 10, 10, Panda 5, 19, 9, 9 against
# 8, 15, 8, 9, the same costs.
WARM_START_NEAR = {'warm_start_bound_push': 1e-5, 'warm_start_slack_bound_push': 1e-5}
WARM_START_NEAR_RADIUS = 0.05


def warm_start_options(goal_change: float) -> dict:
    """
    Return the Ipopt options of a warm start whose goal moved by ``goal_change``.

    :data:`WARM_START`, with :data:`WARM_START_NEAR` within
    :data:`WARM_START_NEAR_RADIUS`.

    Parameters
    ----------
    goal_change : float
        Distance (m) from the previous plan's end-effector end point to the
        new goal position; ``inf`` when it does not apply (an orientation goal).

    Returns
    -------
    dict

    """
    near = WARM_START_NEAR if goal_change <= WARM_START_NEAR_RADIUS else {}
    return {**WARM_START, **near}


# Registered by Ipopt but left out of the documentation it prints.
UNDOCUMENTED = {'sb': OptionSpec('sb', 'string', choices=('yes', 'no'))}

# Options whose only accepted value is their default, with the reason: Ipopt documents them as
# unsupported, and the wheel's Ipopt 3.14.11 ends the process with a segmentation fault in a
# warm start (warm_start_init_point yes, as every warm start here) with any other value.
UNSUPPORTED = {'warm_start_target_mu': (0.0, 'unsupported by Ipopt: any value but 0 crashes '
                                             'its warm start')}


class _Probe:
    """The smallest NLP Ipopt accepts: min z^2 on [-1, 1]."""

    def objective(self, z):
        return float(z @ z)

    def gradient(self, z):
        return 2.0 * z


def _number(text):
    text = re.sub(r'10<sup>([-+]?\d+)</sup>', r'1e\1', text).strip()
    return {'+inf': math.inf, 'inf': math.inf, '-inf': -math.inf}.get(text) or float(text)


def _spec(name, body):
    kind = _KIND.search(body)
    if kind is None:
        return None
    kind = kind.group(1)
    if kind == 'string':
        listed = body.partition('Possible values:')[2]
        choices = re.findall(r'^\s*-\s*([^:\s]+):', listed, re.M) or [
            value.strip() for value in listed.split(',') if value.strip()]
        return OptionSpec(name, kind, choices=() if '*' in choices else tuple(choices))
    bounds = {}
    stated = _RANGE.search(body)
    if stated is not None:
        left, found, right = html.unescape(stated.group(1)).replace('\u2264', '<=').partition(
            name)
        low = re.fullmatch(_BOUND, left) if found else None
        high = re.fullmatch(r'\s*(<=|<)\s*([-+\w.]+)\s*', right) if found else None
        if low is not None:
            bounds.update(lower=_number(low.group(1)), lower_strict=low.group(2) == '<')
        if high is not None:
            bounds.update(upper=_number(high.group(2)), upper_strict=high.group(1) == '<')
    return OptionSpec(name, kind, **bounds)


@functools.lru_cache(maxsize=1)
def ipopt_option_specs() -> Mapping[str, OptionSpec]:
    """
    Return every option of the loaded Ipopt, by name.

    Returns
    -------
    dict of str to OptionSpec
        About 270 documented options plus :data:`UNDOCUMENTED`.

    """
    from mctraj_planner.core import ipopt_c

    with tempfile.TemporaryDirectory(prefix='mctraj') as folder:
        # Ipopt writes the documentation into its output file, not on stdout (print_level 0).
        path = os.path.join(folder, 'options.txt')
        probe = ipopt_c.IpoptProblem(n=1, m=0, problem_obj=_Probe(), lb=[-1.0], ub=[1.0])
        try:
            for name, value in (('print_level', 0), ('sb', 'yes'), ('max_iter', 0),
                                ('print_options_documentation', 'yes'),
                                ('print_options_mode', 'doxygen'),
                                ('print_advanced_options', 'yes'), ('output_file', path),
                                ('file_print_level', 5)):
                probe.add_option(name, value)
            probe.solve([0.5])
        finally:
            probe.close()
        with open(path, encoding='utf-8', errors='replace') as stream:
            text = stream.read()
    specs = dict(UNDOCUMENTED)
    for name, body in _ENTRY.findall(text):
        spec = _spec(name, body)
        if spec is not None:
            specs[name] = spec
    return specs


def parse_value(text: str) -> OptionValue:
    """
    Return an option value from its text: int, float or (stripped) str.

    Parameters
    ----------
    text : str
        E.g. ``'200'`` (int), ``'1e-8'`` or ``'1.0'`` (float), ``'yes'`` (str).

    Returns
    -------
    int, float or str

    """
    text = str(text).strip()
    if _INT_TEXT.match(text):
        return int(text)
    try:
        return float(text)
    except ValueError:
        return text


def parse_items(items: Iterable[str], field: str = 'options') -> dict:
    """
    Return ``{name: value}`` from ``NAME=VALUE`` texts, values as :func:`parse_value` reads them.

    Names and values are not checked against Ipopt (see :func:`parse`).

    Parameters
    ----------
    items : iterable of str
        E.g. ``['max_iter=200', 'tol = 1e-8']``.
    field : str
        Where the items come from, for messages (``--option``, ``solver.options``).

    Returns
    -------
    dict

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` for an item without ``=``, a name or a value.

    """
    options = {}
    for item in items:
        name, sep, value = str(item).partition('=')
        if not sep or not name.strip() or not value.strip():
            missing = '=' if not sep else 'name' if not name.strip() else 'value'
            raise invalid(f'{field} item {clip_text(item)!r} is not NAME=VALUE (no {missing})',
                          field=field, value=clip_text(item))
        options[name.strip()] = parse_value(value)
    return options


def parse(items: Iterable[str], field: str = 'options') -> dict:
    """
    Return checked, typed options from ``NAME=VALUE`` texts (:func:`parse_items`, :func:`check`).

    Parameters
    ----------
    items : iterable of str
        ``NAME=VALUE`` texts.
    field : str
        Where they come from, for messages.

    Returns
    -------
    dict

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` naming the item or the option and why.

    """
    return check(parse_items(items, field), field)


def _rejected(name, value, reason, field):
    name = clip_text(name, 80)
    return invalid(f'Ipopt rejects {name}={clip_text(repr(value))} ({field}): {reason}',
                   field=field, option=name, value=clip_text(value))


def coerce(name: str, value: object, field: str = 'options') -> OptionValue:
    """
    Return ``value`` as the type Ipopt's option ``name`` takes; raise if it does not fit.

    Parameters
    ----------
    name : str
        Option name.
    value : int, float, str or bool
        The value as given (a bool, from YAML, only for yes/no string options).
    field : str
        Where the option comes from, for messages.

    Returns
    -------
    int, float or str

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` for an unknown name, a value of the wrong type, out
        of range, not among the listed values, or not the default of an
        :data:`UNSUPPORTED` option.

    """
    specs = ipopt_option_specs()
    spec = specs.get(str(name))
    if spec is None:
        near = difflib.get_close_matches(str(name), list(specs), n=3)
        hint = f'; did you mean {", ".join(near)}?' if near else ''
        raise _rejected(name, value, f'no such option{hint}', field)
    if spec.kind == 'string':
        return _coerce_text(spec, value, field)
    number = parse_value(value) if isinstance(value, str) else value
    if isinstance(number, bool) or not isinstance(number, numbers.Real):
        kind = 'a real number' if spec.kind == 'real' else 'an integer'
        raise _rejected(name, value, f'{name} takes {kind}', field)
    if spec.kind == 'integer':
        if not (math.isfinite(number) and float(number).is_integer()):
            raise _rejected(name, value, f'{name} takes an integer', field)
        number = int(number)
    else:
        number = float(number)
        if math.isnan(number):
            raise _rejected(name, value, f'{name} takes a real number, not nan', field)
    if (number < spec.lower or number > spec.upper
            or (spec.lower_strict and number == spec.lower)
            or (spec.upper_strict and number == spec.upper)):
        raise _rejected(name, value, f'out of range (valid: {spec.range_text()})', field)
    if spec.name in UNSUPPORTED and number != UNSUPPORTED[spec.name][0]:
        raise _rejected(name, value, UNSUPPORTED[spec.name][1], field)
    return number


def _coerce_text(spec, value, field):
    if isinstance(value, bool):
        text = 'yes' if value else 'no'
    elif isinstance(value, (str, numbers.Real)):
        text = str(value).strip()
    else:
        raise _rejected(spec.name, value, f'{spec.name} takes text', field)
    if spec.choices and text.lower() not in (choice.lower() for choice in spec.choices):
        raise _rejected(spec.name, value, f'{spec.name} is one of: {", ".join(spec.choices)}',
                        field)
    return text


def check(options: Optional[Mapping], field: str = 'options') -> dict:
    """
    Return a copy of ``options`` with every value coerced by :func:`coerce`.

    Parameters
    ----------
    options : mapping of str to value, or None
        Option name -> value.
    field : str
        Where they come from, for messages.

    Returns
    -------
    dict

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` for the first option that does not fit.

    """
    return {str(name): coerce(name, value, field) for name, value in (options or {}).items()}


def apply(problem: 'IpoptProblem', options: Mapping) -> None:
    """
    Set checked options (from :func:`check`) on an :class:`~.ipopt_c.IpoptProblem`.

    Parameters
    ----------
    problem : IpoptProblem
        The problem to configure.
    options : mapping of str to int, float or str
        Checked options.

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` if Ipopt still refuses one (an option that
        contradicts its own documentation).

    """
    for name, value in options.items():
        try:
            problem.add_option(name, value)
        except TypeError:
            raise _rejected(name, value, 'refused by Ipopt itself', 'options') from None
