# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The one exception type of the package and its stable error codes.

Solver outcomes are results (:class:`mctraj_planner.core.types.PlanResult`);
misuse and bad input raise :class:`MctrajError`. The numeric values equal the
``ERROR_*`` constants of ``mctraj_msgs/srv/PlanTrajectory`` so that the node
copies them without a table.
"""

import enum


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
