# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Stress runs against a planner node started for the run (issue 10 items 2, 5, 6).

:func:`run` starts ``planner_node`` (:class:`~.stress_node.NodeProcess`: its
own namespace and domain id, ``LOCALHOST`` discovery, logs in the run's
folder), drives it with :class:`~.stress_client.Harness` through the scenarios
asked for, in this order, and stops it:

- ``storm``: goals on ``~/arm/goal`` as fast as a publisher with a queue as
  deep as the storm sends them, then goals spread evenly over a few seconds
  (one in ten names an unknown frame, so it is refused). Meanwhile a service
  request (one the node refuses at once: an unknown frame) and a parameter get
  go out back to back from a process of their own (:mod:`.stress_probe`);
  their latencies are the node's responsiveness (target
  :data:`LATENCY_TARGET`). At the end the node must have planned the last goal
  sent: its status names that goal's solve, and the last trajectory ends
  there.
- ``concurrency``: several service clients call at once for a while, each
  waiting for its answer before the next call, the robot changing every two
  calls; an answer is a plan or ``BUSY`` (each robot queues only
  ``queue_depth`` requests behind its solve); none may hang.
- ``soak``: consecutive solves through the :data:`SOAK_CYCLE` of ten cheap
  problems (both robots, five knot counts of the arm, two unreachable goals and
  a tiny timeout); resident memory, open file descriptors and threads of node
  and workers at the start, after the first cycle and at the end, the
  resident memory after every solve (``soak_rss.csv`` in the run's folder;
  :func:`rss_curve` of it in the report: whether it levels off), and the
  drift of the solve time (first against last :data:`DRIFT_WINDOW`).
- ``faults``: a worker killed with ``SIGKILL`` mid-solve (``ERROR_INTERNAL``,
  and the next call plans), a tiny timeout, an unreachable goal, and last
  ``SIGTERM`` to the node mid-solve (the caller gets ``ERROR_CANCELLED`` "the
  planner shut down", the node exits 0).

After the node exited, its MCAP logs are read: every solve that a call saw
start (any answer but ``BUSY``) must be there, complete, with the same error
code. Each scenario returns figures and checks; a check of kind ``answer``
is a guarantee (it fails the run), one of kind ``target`` is a goal that a
loaded machine may miss (reported only).

This module is the run itself and reads top to bottom: the plumbing, then one
method per scenario in the order above. What a run does and its fixed figures
are :mod:`.stress_options`'s, the problems :mod:`.stress_problems`'s, the
report, the probes' verdicts and the log check :mod:`.stress_report`'s.
"""

import math
import os
import signal
import statistics
import threading
import time
from typing import Dict, List, Optional, Tuple

from mctraj_planner.errors import ErrorCode
from mctraj_planner.ros import client as ros_client
from mctraj_planner.ros import stress_probe
from mctraj_planner.ros.stress_client import Answer
from mctraj_planner.ros.stress_client import Harness
from mctraj_planner.ros.stress_node import NodeProcess
from mctraj_planner.ros.stress_node import UsageSampler
from mctraj_planner.ros.stress_options import CALL_WAIT, DRIFT_WINDOW, LATENCY_TARGET
from mctraj_planner.ros.stress_options import LONG_KNOTS, NO_FRAME, NODE_TIMEOUT, PLAN_WAIT
from mctraj_planner.ros.stress_options import SCENARIOS, START_WAIT, STOP_WAIT, STORM_KNOTS
from mctraj_planner.ros.stress_options import StressOptions
from mctraj_planner.ros.stress_problems import Problems
from mctraj_planner.ros.stress_problems import SOAK_CYCLE
from mctraj_planner.ros.stress_problems import UNREACHABLE
from mctraj_planner.ros.stress_report import check_logs
from mctraj_planner.ros.stress_report import code_counts
from mctraj_planner.ros.stress_report import error_name
from mctraj_planner.ros.stress_report import percentiles
from mctraj_planner.ros.stress_report import probe_checks
from mctraj_planner.ros.stress_report import Report
from mctraj_planner.ros.stress_report import rss_curve
from mctraj_planner.ros.stress_report import write_rss
import numpy as np


class Run:
    """
    One stress run: the node, the clients, the sampler, the report.

    Parameters
    ----------
    options : StressOptions
        What to do.

    """

    def __init__(self, options: StressOptions):
        self.options = options
        self.report = Report()
        self.problems = Problems(options.seed)
        self.answers: List[Tuple[str, Answer]] = []
        self.node = None
        self.harness = None
        self.sampler = None
        self.exit_code = None

    # ----------------------------------------------------------------------- plumbing

    def start(self) -> bool:
        """Start the node and the clients; return whether the node answers."""
        options = self.options
        logs = options.workdir / 'logs'
        namespace = f'/mctraj_stress_{os.getpid()}'
        self.node = NodeProcess(namespace, options.domain_id, [
            'robots:=[acrobot, arm]', f'default_knots:={STORM_KNOTS}',
            f'timeout:={NODE_TIMEOUT}', f'log_directory:={logs}'], options.workdir / 'node.log')
        self.sampler = UsageSampler(self.node.pid)
        self.sampler.start()
        self.harness = Harness(self.node.fqn, options.domain_id, ['arm'], options.clients)
        started = time.monotonic()
        if not self.harness.wait_for_service(START_WAIT):
            return False
        ready = self.harness.wait_for(lambda: self._workers_ready(), START_WAIT)
        self.report.figure('node', 'start_s', round(time.monotonic() - started, 2))
        self.report.figure('node', 'usage_start', self.node.usage())
        return ready

    def _workers_ready(self):
        diagnostics = self.harness.diagnostics
        return all(diagnostics.get(robot, {}).get('worker_pid') for robot in ('arm', 'acrobot'))

    def _worker_pid(self, robot, since):
        """Return the worker pid of ``robot`` on a /diagnostics received after ``since``."""
        values = {}

        def fresh():
            values.update(self.harness.diagnostics.get(robot, {}))
            return values.get('received', -math.inf) > since and bool(values.get('worker_pid'))

        if not self.harness.wait_for(fresh, CALL_WAIT):
            return None
        return int(values['worker_pid'])

    def _call(self, scenario, request, client=0, label='', wait=CALL_WAIT):
        answer = self.harness.call(request, client=client, wait=wait, label=label)
        self.answers.append((scenario, answer))
        return answer

    def _usage_figures(self, scenario, before, since):
        after = self.node.usage()
        self.report.figure(scenario, 'rss_mb', {
            'before': before['total_rss_mb'], 'peak': self.sampler.peak(since),
            'after': after['total_rss_mb']})
        return after

    # ----------------------------------------------------------------------- storm

    def storm(self) -> None:
        """Send the goal storm and its probes; check the last goal was planned."""
        options, harness, report = self.options, self.harness, self.report
        count = options.storm + options.spread
        goals = [(self.problems.random_goal('arm'), i % 10 != 9 or i == count - 1)
                 for i in range(count)]
        publisher = harness.goal_publisher('arm', count)
        if not harness.wait_for(lambda: publisher.get_subscription_count() > 0, START_WAIT):
            report.check('storm', 'goal topic', False, 'the node does not subscribe')
            return
        # The probe process starts (and its DDS discovery ends) before the storm.
        probe = stress_probe.Prober(harness.fqn, options.domain_id, 'arm', NO_FRAME,
                                    self.problems.goal('arm', 0.5), STORM_KNOTS, CALL_WAIT)
        probe.start()
        before, since = self.node.usage(), time.monotonic()
        sent = []
        for position, valid in goals[:options.storm]:
            sent.append(self._publish(publisher, position, valid))
        burst = time.monotonic() - since
        interval = options.spread_time / max(1, options.spread)
        for position, valid in goals[options.storm:]:
            time.sleep(interval)  # pacing of the spread goals, not a wait for an event
            sent.append(self._publish(publisher, position, valid))
        probe.stop()
        last_goal, last_position = sent[-1], goals[-1][0]

        def outcome():
            statuses = [msg for _, msg in harness.statuses]
            return ros_client.goal_outcome(statuses, 'arm', last_goal.header.stamp)

        planned = harness.wait_for(lambda: outcome() is not None, PLAN_WAIT)
        result = outcome()
        self._usage_figures('storm', before, since)
        report.figure('storm', 'goals', {'burst': options.storm, 'spread': options.spread,
                                         'refused_frame': sum(not v for _, v in goals),
                                         'burst_s': round(burst, 3),
                                         'burst_rate_hz': round(options.storm / burst, 1)})
        probe_checks(report, 'storm', probe, LATENCY_TARGET)
        ok = planned and not isinstance(result, str) and result is not None and result.success
        detail = ('no outcome' if result is None else result if isinstance(result, str)
                  else f'{result.solve_id}: {result.message}')
        report.check('storm', 'last goal planned', ok, detail)
        if ok:
            self._check_end_point(last_position, since)
        report.figure('storm', 'last_solve_id', getattr(result, 'solve_id', ''))

    def _publish(self, publisher, position, valid):
        msg = ros_client.pose_stamped(self.problems.frame('arm') if valid else NO_FRAME,
                                      position)
        publisher.publish(msg)
        return msg

    def _check_end_point(self, position, since):
        """
        Check that the latest trajectory ends at ``position``.

        Trajectory and status are different topics, so the last plan's
        trajectory may arrive after its status: the wait is for the latest
        one to end there (nothing is published after the last plan, so the
        latest is eventually the last plan's), capped.
        """
        harness, problems = self.harness, self.problems
        tolerance = float(problems.models['arm'].settings['goal_tolerance']) * math.sqrt(3)
        distance = []

        def ends_there():
            arrived = [t for t in harness.trajectories['arm'] if t[0] >= since]
            if arrived:
                _, names, final = arrived[-1]
                end = problems.end_point('arm', names, final)
                distance[:] = [float(np.linalg.norm(np.subtract(end, position)))]
            return bool(distance) and distance[0] <= tolerance * 1.01

        ok = harness.wait_for(ends_there, CALL_WAIT)
        self.report.figure('storm', 'last_goal_distance_m', distance[0] if distance else None)
        self.report.check('storm', 'last trajectory ends at the last goal', ok,
                          f'{distance[0]:.2e} m from the last goal sent (tolerance '
                          f'{tolerance:.2e} m)' if distance else 'no trajectory arrived')

    # ----------------------------------------------------------------------- concurrency

    def concurrency(self) -> None:
        """Let the concurrent clients call for the duration; check every call was answered."""
        options, report = self.options, self.report
        before, since = self.node.usage(), time.monotonic()
        end = since + options.duration
        answers = [[] for _ in range(options.clients)]

        def client(index):
            calls = 0
            while time.monotonic() < end:
                # All start on the arm and change robot every two calls, so at times
                # three or four clients ask one robot and its queue overflows into BUSY.
                robot = ('arm', 'acrobot')[(calls // 2) % 2]
                calls += 1
                request = self.problems.request(robot, self.problems.random_goal(robot),
                                                STORM_KNOTS if robot == 'arm' else 31)
                answer = self._call('concurrency', request, client=index, label=robot)
                answers[index].append(answer)
                if answer.answered is None:
                    return

        threads = [threading.Thread(target=client, args=(i,), name=f'stress-client{i}')
                   for i in range(options.clients)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        elapsed = time.monotonic() - since
        self._usage_figures('concurrency', before, since)
        flat = [a for per in answers for a in per]
        hung = [a for a in flat if a.answered is None]
        codes = code_counts(flat)
        report.figure('concurrency', 'calls', len(flat))
        report.figure('concurrency', 'calls_per_s', round(len(flat) / elapsed, 2))
        report.figure('concurrency', 'answers', codes)
        report.figure('concurrency', 'latency', percentiles(
            [a.latency for a in flat if a.answered is not None]))
        report.figure('concurrency', 'plan_latency', percentiles(
            [a.latency for a in flat if a.answered is not None and a.code != ErrorCode.BUSY]))
        report.check('concurrency', 'every call answered', not hung,
                     f'{len(flat) - len(hung)} of {len(flat)} answered within {CALL_WAIT:g} s')
        allowed = {ErrorCode.OK, ErrorCode.BUSY, ErrorCode.SOLVER_FAILED}
        odd = {name: n for name, n in codes.items() if ErrorCode[name] not in allowed}
        report.check('concurrency', 'answers are plans or BUSY', not odd,
                     f'other codes: {odd}' if odd else 'OK, SOLVER_FAILED or BUSY only')

    # ----------------------------------------------------------------------- soak

    def soak(self) -> None:
        """Make the consecutive solves of the soak; record usage and drift."""
        options, report = self.options, self.report
        before, since = self.node.usage(), time.monotonic()
        usage = {'start': before}
        outcomes: Dict[str, set] = {}
        answers, rss = [], []
        for i in range(options.solves):
            label, robot, fraction, knots, timeout = SOAK_CYCLE[i % len(SOAK_CYCLE)]
            position = (UNREACHABLE[robot] if fraction is None
                        else self.problems.random_goal(robot) if options.vary_goals
                        else self.problems.goal(robot, fraction))
            answer = self._call('soak', self.problems.request(robot, position, knots, timeout),
                                label=label)
            answers.append(answer)
            outcomes.setdefault(label, set()).add(answer.code)
            if answer.answered is None:
                break
            now = self.node.usage()
            rss.append((now['node']['rss_mb'], now['workers']['rss_mb']))
            if i == len(SOAK_CYCLE) - 1:
                usage['first_cycle'] = self.node.usage()
        usage['end'] = self.node.usage()
        self._usage_figures('soak', before, since)
        report.figure('soak', 'solves', len(answers))
        report.figure('soak', 'answers', code_counts(answers))
        report.figure('soak', 'usage', {
            stage: {'node': value['node'], 'workers': value['workers'],
                    'total_rss_mb': value['total_rss_mb']} for stage, value in usage.items()})
        report.check('soak', 'every call answered', all(a.answered is not None for a in answers),
                     f'{sum(a.answered is not None for a in answers)} of {len(answers)}')
        mixed = {label: sorted(error_name(c) for c in codes) for label, codes in outcomes.items()
                 if len(codes) > 1}
        report.check('soak', 'each problem answers the same way every time', not mixed,
                     f'differing: {mixed}' if mixed else
                     ', '.join(f'{label}: {error_name(next(iter(codes)))}'
                               for label, codes in outcomes.items()))
        self._drift(answers)
        write_rss(options.workdir / 'soak_rss.csv', rss)
        report.figure('soak', 'rss_curve_mb', rss_curve(rss, len(SOAK_CYCLE)))
        warm = usage.get('first_cycle')
        if warm is not None:
            end = usage['end']
            growth = {key: end['node'][key] + end['workers'][key]
                      - warm['node'][key] - warm['workers'][key]
                      for key in ('rss_mb', 'fds', 'threads')}
            report.figure('soak', 'growth_after_first_cycle', growth)
            report.check('soak', 'no fd or thread growth after the first cycle',
                         growth['fds'] <= 0 and growth['threads'] <= 0,
                         f'fds {growth["fds"]:+d}, threads {growth["threads"]:+d}, RSS '
                         f'{growth["rss_mb"]:+.1f} MB', kind='target')

    def _drift(self, answers):
        window = min(DRIFT_WINDOW, len(answers) // 2)
        if window < len(SOAK_CYCLE):
            return
        solved = [a for a in answers if a.response is not None]

        def median(part, key):
            values = [key(a) for a in part if a.response is not None]
            return round(statistics.median(values), 4) if values else None

        first, last = solved[:window], solved[-window:]
        self.report.figure('soak', 'drift', {
            'window': window,
            'answer_s_first': median(first, lambda a: a.latency),
            'answer_s_last': median(last, lambda a: a.latency),
            'solver_wall_s_first': median(first, lambda a: a.response.summary.wall_time),
            'solver_wall_s_last': median(last, lambda a: a.response.summary.wall_time),
            'iterations_first': sum(a.response.summary.iterations for a in first),
            'iterations_last': sum(a.response.summary.iterations for a in last)})

    # ----------------------------------------------------------------------- faults

    def faults(self) -> None:
        """Run the fault rows; the last one stops the node with SIGTERM mid-solve."""
        report, problems = self.report, self.problems
        arm_goal = problems.goal('arm', 1.0)
        rows = {}
        # A worker killed mid-solve.
        answer, pid, killed_at = self._kill_worker_mid_solve(arm_goal)
        rows['worker SIGKILL mid-solve'] = self._fault_row(answer, ErrorCode.INTERNAL, killed_at)
        report.figure('faults', 'killed_pid', pid)
        nxt = self._call('faults', problems.request('arm', problems.goal('arm', 0.2),
                                                    STORM_KNOTS), label='after kill')
        rows['next call after the kill'] = self._fault_row(nxt, ErrorCode.OK, nxt.sent)
        timed = self._call('faults', problems.request('arm', arm_goal, LONG_KNOTS, 0.3),
                           label='tiny timeout')
        rows['timeout 0.3 s'] = self._fault_row(timed, ErrorCode.TIMEOUT, timed.sent)
        far = self._call('faults', problems.request('arm', UNREACHABLE['arm'], STORM_KNOTS),
                         label='unreachable')
        rows['unreachable goal'] = self._fault_row(far, ErrorCode.UNREACHABLE, far.sent)
        answer, signalled = self._sigterm_mid_solve(arm_goal)
        row = self._fault_row(answer, ErrorCode.CANCELLED, signalled)
        row['node_exit_code'] = self.exit_code
        rows['SIGTERM to the node mid-solve'] = row
        report.figure('faults', 'rows', rows)
        for name, row in rows.items():
            report.check('faults', name, row['ok'], f'{row["answer"]}: {row["message"]}')
        report.check('faults', 'node exits 0 after SIGTERM', self.exit_code == 0,
                     f'exit code {self.exit_code}')

    def _fault_row(self, answer, expected, since):
        ok = answer.code == int(expected)
        if expected == ErrorCode.CANCELLED and answer.response is not None:
            ok = ok and 'the planner shut down' in answer.response.message
        return {'expected': expected.name, 'answer': error_name(answer.code), 'ok': ok,
                'message': '' if answer.response is None else answer.response.message[:160],
                'answer_ms': None if answer.answered is None or since is None
                else round((answer.answered - since) * 1000.0, 1)}

    def _long_call(self, label, goal):
        """Start an arm solve of LONG_KNOTS in a thread; return (holder, thread, sent)."""
        holder = []
        sent = time.monotonic()
        request = self.problems.request('arm', goal, LONG_KNOTS)
        thread = threading.Thread(target=lambda: holder.append(
            self._call('faults', request, client=0, label=label)), name=f'stress-{label}')
        thread.start()
        return holder, thread, sent

    def _first_iteration(self, sent):
        """
        Wait for the first iteration of a new arm solve; return when it arrived.

        New: first seen after ``sent``, and not the solve of an earlier answer
        (whose last iterations may arrive after it answered).
        """
        found = []
        answered = {answer.solve_id for _, answer in self.answers}

        def iterating():
            found[:] = [seen['first'] for solve_id, seen in self.harness.iterations.items()
                        if seen['robot'] == 'arm' and seen['first'] > sent
                        and solve_id not in answered]
            return bool(found)

        return found[0] if self.harness.wait_for(iterating, PLAN_WAIT) else None

    def _kill_worker_mid_solve(self, goal):
        # The pid first (/diagnostics comes at 1 Hz), so the kill follows the first
        # iteration at once; the worker is idle until then, so it cannot change.
        pid = self._worker_pid('arm', time.monotonic())
        holder, thread, sent = self._long_call('worker SIGKILL', goal)
        iterating = self._first_iteration(sent)
        killed_at = None
        # Only a process of the node this run started is ever signalled.
        if iterating is not None and pid is not None and pid in self.node.usage()['pids'][1:]:
            os.kill(pid, signal.SIGKILL)
            killed_at = time.monotonic()
        thread.join()
        return holder[0], pid, killed_at

    def _sigterm_mid_solve(self, goal):
        holder, thread, sent = self._long_call('SIGTERM', goal)
        iterating = self._first_iteration(sent)
        signalled = time.monotonic()
        self.exit_code = self.node.stop(signal.SIGTERM, STOP_WAIT)
        thread.join()
        return holder[0], signalled if iterating is not None else None

    def check_log(self) -> None:
        """After the node exited: every started solve is in its logs (:func:`.check_logs`)."""
        check_logs(self.report, self.options.workdir / 'logs', self.answers,
                   'faults' in self.options.only)

    # ----------------------------------------------------------------------- run

    def close(self) -> None:
        """Stop the node (SIGINT, if still running), the clients and the sampler."""
        if self.node is not None and self.exit_code is None:
            self.exit_code = self.node.stop(signal.SIGINT, STOP_WAIT)
        if self.harness is not None:
            self.harness.close()
        if self.sampler is not None:
            self.sampler.stop()


def run(options: StressOptions) -> Tuple[Report, Optional[str]]:
    """
    Start a node, run the scenarios of ``options.only``, stop it, check its logs.

    Parameters
    ----------
    options : StressOptions
        What to do; ``options.workdir`` must exist.

    Returns
    -------
    report : Report
        Figures and checks.
    problem : str or None
        Why the run could not be made (the node did not start), else None.

    """
    stress = Run(options)
    try:
        if not stress.start():
            return stress.report, (f'the planner node did not come up within {START_WAIT:g} s:\n'
                                   f'{stress.node.tail()}')
        for scenario in SCENARIOS:
            if scenario in options.only:
                getattr(stress, scenario)()
    finally:
        stress.close()
    stress.report.figure('node', 'exit_code', stress.exit_code)
    if 'faults' not in options.only:
        stress.report.check('node', 'node exits 0 after SIGINT', stress.exit_code == 0,
                            f'exit code {stress.exit_code}')
    stress.check_log()
    return stress.report, None
