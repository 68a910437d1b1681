# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Faults (issue 10 item 3): each answered clearly, the node goes on, completed solves stay readable.

Ipopt's failures are real solves: an infeasible goal (the acrobot swung up in
0.1 s), the iteration limit (``max_iter``), and a restoration failure (the
constraints turn non-finite from iteration 2 on, a stand-in for a numerical
blow-up). The log faults run against one in-process node (acrobot only, a new
log file per solve): the log directory replaced by a regular file mid-run (the
tests run as root, for whom ``chmod`` stops no write) and the disk full
mid-solve, simulated in-process by a log stream whose writes raise ENOSPC once
"full" (no tmpfs without root privileges in CI; ``test_log`` tests the writer
alone the same way). The solver timeout, the worker killed (SIGKILL, SIGSEGV)
and SIGTERM/SIGINT mid-solve are in test_node, test_action and test_log.
"""

import errno
import functools
import os
import pathlib
import threading
import time

from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import nlp
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.errors import ErrorCode
from mctraj_planner.log import files as log_files
from mctraj_planner.log.reader import read_log
from node_harness import NodeHarness
from node_harness import own_context
from node_harness import Recorder
from node_harness import start_planner_node
import numpy as np
from planner_doubles import HeldPlanner
from planner_doubles import hold
from planner_doubles import HOLD_AT
from planner_doubles import release
import pytest
import strict_mcap

NAMESPACE = f'/faults_test_{os.getpid()}'
NODE = f'{NAMESPACE}/mctraj_planner'
# A short acrobot problem (a small motion from the start, free at the end): a few iterations.
SHORT = {'knots': 21, 'duration': 1.0, 'terminal': 'free'}
# The acrobot swung up in 0.1 s: the effort limit makes it infeasible.
INFEASIBLE = {'knots': 11, 'duration': 0.1}


def short_goal(acrobot):
    theta = acrobot.start_positions + np.array([0.6, -0.4])
    return kinematics.end_effector_position(acrobot, kinematics.forward_kinematics(acrobot,
                                                                                   theta))


# --------------------------------------------------------------------------- Ipopt


def test_an_infeasible_goal_is_answered_naming_the_cause(acrobot):
    result = Planner().plan(PlanRequest(robot='acrobot', goal_position=mechanism.default_goal(
        acrobot), timeout=3600.0, **INFEASIBLE))
    assert result.code == ErrorCode.SOLVER_FAILED and not result.success
    assert result.stats.solver_status_text == 'Infeasible_Problem_Detected'
    assert 'Infeasible_Problem_Detected' in result.message
    assert 'cannot all hold together' in result.message
    # The answer names the most violated constraint and the restoration phase it ended in.
    assert 'largest constraint violation' in result.message, result.message
    assert 'in the restoration phase, the last one too' in result.message, result.message


def test_the_iteration_limit_is_answered_naming_the_cause(acrobot):
    result = Planner().plan(PlanRequest(robot='acrobot', goal_position=short_goal(acrobot),
                                        timeout=3600.0, options={'max_iter': 2}, **SHORT))
    assert result.code == ErrorCode.SOLVER_FAILED and result.stats.iterations == 2
    assert 'Maximum_Iterations_Exceeded after 2 iterations' in result.message
    assert 'max_iter' in result.message
    assert 'largest constraint violation' in result.message, result.message


def test_a_restoration_failure_is_answered_naming_the_cause(acrobot, monkeypatch):
    broken = threading.Event()
    constraints = nlp.TrajectoryProblem.constraints

    def blowing_up(self, z):
        c = constraints(self, z)
        return np.full_like(c, np.nan) if broken.is_set() else c

    monkeypatch.setattr(nlp.TrajectoryProblem, 'constraints', blowing_up)

    def on_iteration(info):
        if info.iteration == HOLD_AT:
            broken.set()

    result = Planner().plan(PlanRequest(robot='acrobot', goal_position=short_goal(acrobot),
                                        timeout=3600.0, **SHORT), on_iteration=on_iteration)
    assert result.code == ErrorCode.SOLVER_FAILED
    assert result.stats.solver_status_text == 'Restoration_Failed'
    assert 'restoration phase found no feasible step' in result.message


# --------------------------------------------------------------------------- the node


class FullDisk:
    """A log stream whose writes raise ENOSPC while ``full`` is set (the disk filled up)."""

    full = threading.Event()

    def __init__(self, path, mode):
        self._file = open(path, mode)

    def write(self, data):
        if self.full.is_set():
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return self._file.write(data)

    def flush(self):
        if self.full.is_set():
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return self._file.flush()

    def __getattr__(self, name):
        return getattr(self._file, name)


class Faults(NodeHarness):
    """The in-process node (acrobot, a log file per solve), its executor and a client."""

    SPIN_TIMEOUT = 90.0

    def __init__(self, context, node, log_dir, gate):
        from mctraj_msgs.msg import SolverIteration
        from mctraj_msgs.srv import PlanTrajectory
        from rclpy.qos import QoSProfile
        from rclpy.qos import ReliabilityPolicy

        super().__init__(context, node, 'faults_client')
        self.log_dir, self.gate = log_dir, gate
        self.plan = self.client.create_client(PlanTrajectory, f'{NODE}/plan')
        self.iterations = Recorder(self.client, SolverIteration, f'{NODE}/iterations',
                                   QoSProfile(depth=200,
                                              reliability=ReliabilityPolicy.BEST_EFFORT))
        assert self.plan.wait_for_service(timeout_sec=30.0), 'no ~/plan service'

    def request(self, goal, **fields):
        from test_node import plan_request
        return plan_request('acrobot', goal, **fields)

    def call_async(self, request):
        return self.plan.call_async(request)

    def call(self, request):
        future = self.call_async(request)
        assert self.spin_until(future.done, 600.0), 'no answer from ~/plan'
        return future.result()

    def log_error(self):
        """Return the log writer's part of the status ``last_error`` ('' if none)."""
        parts = self.node.status_msg('acrobot').last_error.split(' | ')
        return ' | '.join(part for part in parts if part.startswith('MCAP log'))

    def log_writer_state(self):
        array = self.node.diagnostics_msg()
        values = {item.key: item.value for item in array.status[0].values}
        return values.get('log_writer')


@pytest.fixture(scope='module')
def faults(tmp_path_factory):
    folder = tmp_path_factory.mktemp('faults')
    log_dir = folder / 'logs'
    gate = folder / 'gate'
    gate.mkdir()
    with own_context() as context:
        node = start_planner_node(
            context, NAMESPACE, {
                'robots': ['acrobot'], 'log_directory': str(log_dir),
                # A new file for every solve: a fault of the directory shows at the next solve.
                'log.max_solves': 1,
                # Plans must not fail for a slow (shared) machine: the longest time limit.
                'timeout': 3600.0},
            planner_spec=functools.partial(HeldPlanner, str(gate)))
        harness = Faults(context, node, log_dir, gate)
        try:
            yield harness
        finally:
            harness.close()


def logged(paths):
    """Return solve id -> solve of every solve in these log files (each checked strictly)."""
    solves = {}
    for path in paths:
        strict_mcap.check_log(path)
        solves.update({solve.solve_id: solve for solve in read_log(path).solves})
    return solves


def test_an_ipopt_failure_through_the_node_and_the_next_solve(faults, acrobot):
    failed = faults.call(faults.request(mechanism.default_goal(acrobot), **INFEASIBLE))
    assert failed.error_code == ErrorCode.SOLVER_FAILED, failed.message
    assert 'Infeasible_Problem_Detected' in failed.message
    assert 'cannot all hold together' in failed.message
    again = faults.call(faults.request(short_goal(acrobot), **SHORT))
    assert again.success, again.message
    solves = logged(faults.node.log_paths)
    for response in (failed, again):
        solve = solves[response.summary.solve_id]
        assert solve.complete and solve.summary.message == response.message


def test_log_directory_replaced_by_a_file_mid_run(faults, acrobot):
    """
    Planning goes on while the log cannot be written; the log resumes with a new file.

    The decision: a log fault never fails a plan (the caller gets its plan);
    it is reported in the status ``last_error``, ``/diagnostics``
    (``log_writer: error``) and the node's log until a solve is logged again.
    The solve that ran meanwhile is not in the log.
    """
    first = faults.call(faults.request(short_goal(acrobot), **SHORT))
    assert first.success, first.message
    moved = faults.log_dir.with_name('logs.moved')
    os.rename(faults.log_dir, moved)
    faults.log_dir.write_text('not a directory')
    try:
        during = faults.call(faults.request(short_goal(acrobot), **SHORT))
        assert during.success, during.message
        assert str(faults.log_dir) in faults.log_error(), faults.log_error()
        assert 'cannot start the file' in faults.log_error()
        assert 'not a directory' in faults.log_error()
        assert faults.log_writer_state() == 'error'
    finally:
        faults.log_dir.unlink()
        os.rename(moved, faults.log_dir)
    after = faults.call(faults.request(short_goal(acrobot), **SHORT))
    assert after.success, after.message
    assert faults.log_error() == '' and faults.log_writer_state() == 'ok'
    solves = logged(sorted(faults.log_dir.glob('*.mcap')))
    assert solves[first.summary.solve_id].complete and solves[after.summary.solve_id].complete
    assert during.summary.solve_id not in solves


def test_disk_full_mid_solve(faults, acrobot, monkeypatch):
    """
    ENOSPC during a solve: the plan is answered, the error reported, the log resumes.

    The solve is parked at iteration HOLD_AT while the disk "fills up"; its file
    keeps the request and the iterations written before (read back as an
    incomplete solve), every completed solve stays readable, and the next
    solve, with space again, is logged in a new file.
    """
    monkeypatch.setattr(log_files, 'open_stream',
                        lambda path, exclusive: FullDisk(path, 'xb' if exclusive else 'wb'))
    before = faults.call(faults.request(short_goal(acrobot), **SHORT))
    assert before.success, before.message
    hold(faults.gate)
    try:
        sent = time.monotonic()
        future = faults.call_async(faults.request(short_goal(acrobot), **SHORT))
        assert faults.spin_until(lambda: any(m.iteration == HOLD_AT for m in
                                             faults.iterations.messages(sent))), 'not parked'

        def on_disk_at_hold():
            # The node publishes an iteration, then logs it: wait for it in the file.
            solves = read_log(faults.node.log_paths[-1]).solves
            return any(solve.iterations and solve.iterations[-1].iteration == HOLD_AT
                       for solve in solves if not solve.complete)

        assert faults.spin_until(on_disk_at_hold), 'the parked iteration is not in the log'
        FullDisk.full.set()
    finally:
        release(faults.gate)
    try:
        assert faults.spin_until(future.done, 600.0), 'no answer from ~/plan'
        during = future.result()
        assert during.success, during.message
        assert 'No space left on device' in faults.log_error(), faults.log_error()
        assert faults.log_writer_state() == 'error'
    finally:
        FullDisk.full.clear()
    after = faults.call(faults.request(short_goal(acrobot), **SHORT))
    assert after.success, after.message
    assert faults.log_error() == ''
    solves = logged(sorted(faults.log_dir.glob('*.mcap')))
    assert solves[before.summary.solve_id].complete and solves[after.summary.solve_id].complete
    cut = solves[during.summary.solve_id]
    assert not cut.complete and cut.request is not None
    assert [info.iteration for info in cut.iterations][:HOLD_AT + 1] == list(range(HOLD_AT + 1))
    assert pathlib.Path(faults.node.log_paths[-1]).parent == faults.log_dir
