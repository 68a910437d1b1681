# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
One whole solve of the core, logged: ``mctraj plan --mcap FILE``.

:func:`record_plan` turns a core request and its outcome (with the
iterations it streamed) into the messages the node would have logged, and
writes them into a :class:`~mctraj_planner.log.writer.SolveLog` at the times
they happened.
"""

from builtin_interfaces.msg import Time
from mctraj_planner.errors import MctrajError
from mctraj_planner.ros import convert
from mctraj_planner.ros import markers as ros_markers
from mctraj_planner.ros import result_msgs


def record_plan(log, request, outcome, model=None, iterations=(), source='cli', stamp=None,
                received=None, iteration_times=None, ended=None):
    """
    Log one whole solve from core types (for ``mctraj plan --mcap``).

    Builds the messages with :mod:`mctraj_planner.ros.convert` exactly as
    the node does, then writes them with :meth:`SolveLog.begin_solve`,
    :meth:`SolveLog.iteration` and :meth:`SolveLog.end_solve`, each at the
    time it happened.

    Parameters
    ----------
    log : SolveLog
        Where to write.
    request : mctraj_planner.core.types.PlanRequest
        What was planned.
    outcome : PlanResult or MctrajError
        The result, or the error the request raised (then only the
        request and the summary are logged).
    model : MechanismModel, optional
        The robot; needed for the markers and for URDF link-frame poses
        (without it no markers are logged and the poses are body frames).
    iterations : iterable of IterationInfo
        The iterations streamed by ``Planner.plan(on_iteration=...)``.
    source : str
        ``'cli'``, ``'service'`` or ``'topic'``.
    stamp : builtin_interfaces.msg.Time, optional
        Stamp of the result messages; ``ended`` (or now) if None.
    received : int, optional
        When the solve started, ns (the request's log time); if None,
        ``ended`` less the solve's wall time (or its last iteration's
        ``elapsed``), so a solve logged after it ran keeps its timeline.
    iteration_times : sequence of int, optional
        When each iteration was reported, ns; ``received`` plus the
        iteration's ``elapsed`` if None.
    ended : int, optional
        When the solve ended, ns; the clock now if None.

    Returns
    -------
    bool

    """
    iterations = list(iterations)
    ended = int(log.clock()) if ended is None else int(ended)
    if received is None:
        span = max([float(info.elapsed) for info in iterations], default=0.0)
        if not isinstance(outcome, MctrajError):
            span = max(span, float(outcome.stats.wall_time))
        received = ended - int(span * 1e9)
    received = int(received)
    if iteration_times is None:
        iteration_times = [received + int(info.elapsed * 1e9) for info in iterations]
    frame = model.root_frame if model is not None else ''
    ok = log.begin_solve(convert.request_to_msg(
        request, source, stamp=_stamp(received), frame_id=frame), log_time=received)
    for info, when in zip(iterations, iteration_times):
        ok = log.iteration(result_msgs.iteration_msg(info, request.solve_id, request.robot,
                                                     stamp=_stamp(when)),
                           log_time=when) and ok
    stamp = _stamp(ended) if stamp is None else stamp
    if isinstance(outcome, MctrajError):
        summary = result_msgs.summary_msg(outcome, solve_id=request.solve_id,
                                          robot=request.robot, stamp=stamp)
        return log.end_solve(summary=summary, log_time=ended) and ok
    markers = None
    if model is not None:
        markers = ros_markers.result_to_markers(outcome, model, frame, stamp=stamp)
    return log.end_solve(
        result_msgs.result_to_joint_trajectory(outcome, stamp=stamp, effort=True),
        result_msgs.result_to_link_trajectory(outcome, frame, stamp=stamp, model=model),
        markers, result_msgs.summary_msg(outcome, stamp=stamp), log_time=ended) and ok


def _stamp(ns):
    """Return a ``builtin_interfaces/Time`` of integer nanoseconds."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))
