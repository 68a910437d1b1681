# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The one exception type of the package and its stable error codes.

Solver outcomes are results (:class:`mctraj_planner.core.types.PlanResult`);
misuse and bad input raise :class:`MctrajError`. The numeric values equal the
``ERROR_*`` constants of ``mctraj_msgs/srv/PlanTrajectory`` so that the node
copies them without a table.

:func:`invalid` is the one factory of ``INVALID_REQUEST`` errors, and
:func:`clip_text` shortens user text echoed in a message. The process exit
codes (``EXIT_*``) of every command and of the node are here too, so that the
CLI (``cli/output.EXIT_CODES`` maps error codes onto them) and the node's
``main`` share one definition.
"""

import enum

# Exit codes of the mctraj commands and of the node process.
EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2  # bad arguments, request or parameters
EXIT_ENVIRONMENT = 3  # no node, no file, busy


class ErrorCode(enum.IntEnum):
    """Stable error codes shared by core, node, logs and CLI."""

    OK = 0
    INVALID_REQUEST = 1
    UNKNOWN_ROBOT = 2
    UNREACHABLE = 3
    SOLVER_FAILED = 4
    TIMEOUT = 5
    BUSY = 6
    CANCELLED = 7
    INTERNAL = 8


class MctrajError(Exception):
    """
    An error with a stable code and a message built from structured fields.

    Parameters
    ----------
    code : ErrorCode
        What went wrong, for callers that branch.
    message : str
        Human-readable reason; names the offending field and value.
    **fields
        Structured context (e.g. ``field='goal.position', value=nan``), kept in
        :attr:`fields` for logs and JSON output.

    """

    def __init__(self, code, message, **fields):
        self.code = ErrorCode(code)
        self.message = str(message)
        self.fields = dict(fields)
        super().__init__(f'{self.code.name.lower()}: {self.message}')


def clip_text(text, limit=200):
    """
    Return ``str(text)``, cut to at most ``limit`` characters for echoing in a message.

    Parameters
    ----------
    text : object
        User input to quote (a value, a NAME=VALUE item, a file name, ...).
    limit : int
        Longest result, >= 4; a longer text keeps its first ``limit - 3``
        characters followed by ``...``.

    Returns
    -------
    str

    """
    text = str(text)
    if len(text) <= limit:
        return text
    return text[:max(limit - 3, 1)] + '...'


def invalid(message, **fields):
    """
    Return (not raise) the ``INVALID_REQUEST`` error of bad input.

    Parameters
    ----------
    message : str
        Names the offending field and value, e.g. ``'knots 2 is out of range: ...'``.
    **fields
        Structured context, e.g. ``field='knots', value=2``.

    Returns
    -------
    MctrajError

    """
    return MctrajError(ErrorCode.INVALID_REQUEST, message, **fields)
