# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
What every ``mctraj`` verb prints and returns: exit codes, JSON, the summary dict.

``--json`` prints exactly one JSON object on stdout (non-finite numbers become
``null``); text for humans goes to stderr. Exit codes: 0 ok; 1 the solve ran
but failed (or a ``replay --resolve`` difference); 2 usage or input error
(argparse's own code); 3 environment (no graph, no service, no answer, I/O).
The codes are defined in :mod:`mctraj_planner.errors` (the node's process
exits with them too); :data:`EXIT_CODES` maps error codes onto them.
"""

import json
import math
import sys
from typing import Any, Optional, TYPE_CHECKING, Union

from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import EXIT_ENVIRONMENT
from mctraj_planner.errors import EXIT_FAILED
from mctraj_planner.errors import EXIT_OK
from mctraj_planner.errors import EXIT_USAGE
from mctraj_planner.errors import MctrajError

if TYPE_CHECKING:  # for the annotations only (neither loads unless a verb needs it)
    from mctraj_msgs.msg import SolveSummary
    from mctraj_planner.core.types import PlanResult
    from trajectory_msgs.msg import JointTrajectory

# Error code of an outcome -> exit code.
EXIT_CODES = {
    ErrorCode.OK: EXIT_OK,
    ErrorCode.INVALID_REQUEST: EXIT_USAGE,
    ErrorCode.UNKNOWN_ROBOT: EXIT_USAGE,
    ErrorCode.UNREACHABLE: EXIT_USAGE,
    ErrorCode.SOLVER_FAILED: EXIT_FAILED,
    ErrorCode.TIMEOUT: EXIT_FAILED,
    ErrorCode.BUSY: EXIT_ENVIRONMENT,
    ErrorCode.CANCELLED: EXIT_FAILED,
    ErrorCode.INTERNAL: EXIT_FAILED,
}

# The keys of a solve summary, in print order (README "Command line" lists them).
SUMMARY_KEYS = (
    'robot', 'solve_id', 'status', 'success', 'error_code', 'message', 'iterations',
    'wall_time_s', 'cost', 'ee_error', 'max_violation', 'n_variables', 'n_constraints',
    'nnz_jac', 'nnz_hess', 'solver_status', 'solver_status_text', 'time_build_s',
    'time_guess_s', 'time_callbacks_s', 'time_ipopt_s', 'regularised_iterations', 'terminal',
    'fidelity', 'knots', 'duration_s', 'final_positions', 'validation',
)


def exit_code(code: int) -> int:
    """
    Return the exit code of an outcome's error code.

    Parameters
    ----------
    code : int or ErrorCode
        ``ErrorCode`` value (a message's ``error_code`` is accepted too).

    Returns
    -------
    int
        0, 1, 2 or 3; 1 for a code this version does not know.

    """
    try:
        return EXIT_CODES[ErrorCode(code)]
    except ValueError:
        return EXIT_FAILED


def say(text: str = '') -> None:
    """Print one line for humans on stderr."""
    print(text, file=sys.stderr)


def json_safe(value: Any) -> Any:
    """Return ``value`` with every non-finite float (recursively) replaced by None."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    return value


def print_json(obj: dict) -> None:
    """Print ``obj`` as the one JSON object of stdout (one line, keys in order)."""
    print(json.dumps(json_safe(obj), allow_nan=False))


def status_name(code: int) -> str:
    """Return the ``status`` word of an error code: ``ok``, ``solver_failed``, ..."""
    try:
        return ErrorCode(code).name.lower()
    except ValueError:
        return f'error_{int(code)}'


def _float(value) -> Optional[float]:
    value = float(value)
    return value if math.isfinite(value) else None


def _text(value) -> str:
    return value.decode(errors='replace') if isinstance(value, bytes) else str(value)


# The figures of a summary: key, ``SolveStats`` field of a core result, ``SolveSummary``
# field of a message (None: the message has none), conversion.
_FIGURES = (
    ('iterations', 'iterations', 'iterations', int),
    ('wall_time_s', 'wall_time', 'wall_time', _float),
    ('cost', 'cost', 'cost', _float),
    ('ee_error', 'ee_error', 'ee_error', _float),
    ('max_violation', 'max_violation', 'max_violation', _float),
    ('n_variables', 'n_variables', 'n_variables', int),
    ('n_constraints', 'n_constraints', 'n_constraints', int),
    ('nnz_jac', 'nnz_jac', 'nnz_jacobian', int),
    ('nnz_hess', 'nnz_hess', 'nnz_hessian', int),
    ('solver_status', 'solver_status', 'solver_status', int),
    ('solver_status_text', 'solver_status_text', 'solver_status_text', _text),
    ('time_build_s', 'time_build', None, _float),
    ('time_guess_s', 'time_guess', None, _float),
    ('time_callbacks_s', 'time_callbacks', 'time_callbacks', _float),
    ('time_ipopt_s', 'time_ipopt', 'time_ipopt', _float),
    ('regularised_iterations', 'regularised_iterations', None, int),
    ('fidelity', 'fidelity', 'fidelity', _float),
)


def _from_result(result) -> dict:
    s, v = result.stats, result.validation
    final = {}
    if result.joint_positions.size:
        final = dict(zip(result.joint_names, (float(a) for a in result.joint_positions[-1])))
    out = {key: convert(getattr(s, field)) for key, field, _, convert in _FIGURES}
    out.update({
        'robot': result.robot, 'solve_id': result.solve_id, 'error_code': int(result.code),
        'success': bool(result.success), 'message': result.message,
        'terminal': result.terminal, 'knots': int(result.times.size),
        'duration_s': _float(result.times[-1]) if result.times.size else None,
        'final_positions': final or None,
        'validation': {'ok': bool(v.ok), 'max_joint_step': _float(v.max_joint_step),
                       'sim_error': _float(v.sim_error),
                       'position_excess': _float(v.position_excess),
                       'velocity_excess': _float(v.velocity_excess),
                       'effort_excess': _float(v.effort_excess),
                       'final_speed': _float(v.final_speed), 'failures': list(v.failures)},
    })
    return out


def _from_message(msg) -> dict:
    out = {key: convert(getattr(msg, field))
           for key, _, field, convert in _FIGURES if field is not None}
    out.update({
        'robot': msg.robot, 'solve_id': msg.solve_id, 'error_code': int(msg.error_code),
        'success': bool(msg.success), 'message': msg.message, 'terminal': msg.terminal or None,
    })
    return out


def _from_trajectory(trajectory) -> dict:
    last = trajectory.points[-1]
    return {'knots': len(trajectory.points),
            'duration_s': last.time_from_start.sec + last.time_from_start.nanosec * 1e-9,
            'final_positions': dict(zip(trajectory.joint_names,
                                        (float(a) for a in last.positions)))}


def summary_dict(outcome: Union['PlanResult', MctrajError, 'SolveSummary', None] = None,
                 trajectory: Optional['JointTrajectory'] = None, *, robot: str = '',
                 solve_id: str = '') -> dict:
    """
    Return the JSON form of a solve's outcome, the one key set of every verb.

    The keys are :data:`SUMMARY_KEYS`, always all of them, in that order; a
    figure the source does not carry is None (``null``): a summary message has
    no build/guess times or validation, an error has no figures at all.

    Parameters
    ----------
    outcome : PlanResult, MctrajError, mctraj_msgs.msg.SolveSummary or None
        A core result (``mctraj plan``), the error that stopped a request, a
        summary message (``call``, ``goal``, a logged solve), or None for a
        solve whose summary was never logged (status ``incomplete``).
    trajectory : trajectory_msgs.msg.JointTrajectory, optional
        The plan of a summary message; gives ``knots``, ``duration_s`` and
        ``final_positions`` (joint name -> final angle, rad).
    robot, solve_id : str
        Used when the outcome does not carry them (an error, None).

    Returns
    -------
    dict
        ``status`` is the lower-case error code name (``ok``,
        ``solver_failed``, ...) or ``incomplete``; ``error_code`` its number.

    """
    out = dict.fromkeys(SUMMARY_KEYS)
    out.update(robot=robot, solve_id=solve_id, message='')
    if outcome is None:
        out.update(status='incomplete')
        return out
    if isinstance(outcome, MctrajError):
        out.update(error_code=int(outcome.code), success=False, message=outcome.message)
    elif hasattr(outcome, 'stats'):
        out.update(_from_result(outcome))
    else:
        out.update(_from_message(outcome))
    if trajectory is not None and trajectory.points:
        out.update(_from_trajectory(trajectory))
    out['robot'] = out['robot'] or robot
    out['solve_id'] = out['solve_id'] or solve_id
    out['status'] = status_name(out['error_code'])
    return out
