# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark of the solve log: serialisation cost and the iteration-callback overhead.

Run ``.venv/bin/python test/bench_log.py`` (not collected by pytest). Prints:

1. per record kind, microseconds per message of rclpy's ``serialize_message``
   (whose buffer can be longer than the message) and of the log's exact
   ``cdr.serialize``;
2. microseconds per :meth:`SolveLog.iteration` call on a real file (message
   build + exact serialisation + write + hand-off to the OS);
3. a real acrobot solve timed with an iteration callback that only builds the
   message (logging off) and one that also logs it (logging on): wall time,
   iterations, and the callback's mean cost per iteration, median of
   ``--repeat`` runs each.
"""

import argparse
import pathlib
import statistics
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import log_samples  # noqa: E402


def _per_call(function, repeat):
    start = time.perf_counter()
    for _ in range(repeat):
        function()
    return (time.perf_counter() - start) / repeat * 1e6


def serialisation(repeat):
    """Print rclpy's and the exact serialiser's cost per record kind."""
    from mctraj_planner.log import cdr
    from rclpy.serialization import serialize_message

    records = log_samples.solve_records(log_samples.robot_model('arm'), seed=1)
    print('kind               bytes(rclpy) bytes(exact)  rclpy us  exact us')
    for kind in ('request', 'iterations', 'joint_trajectory', 'link_poses', 'markers',
                 'summary'):
        msg = records[kind][0] if kind == 'iterations' else records[kind]
        raw, exact = serialize_message(msg), cdr.serialize(msg)
        print(f'{kind:<18} {len(raw):>12} {len(exact):>12} '
              f'{_per_call(lambda: serialize_message(msg), repeat):>9.1f} '
              f'{_per_call(lambda: cdr.serialize(msg), repeat):>9.1f}')


def iteration_writes(repeat):
    """Print the cost of one SolveLog.iteration call on a real file."""
    from mctraj_planner.log.writer import SolveLog

    model = log_samples.robot_model('arm')
    records = log_samples.solve_records(model, seed=1)
    with tempfile.TemporaryDirectory() as directory:
        with SolveLog(directory, max_solves=0) as log:
            log.add_robot(model.name, model.urdf, model.settings)
            log.begin_solve(records['request'])
            msg = records['iterations'][0]
            cost = _per_call(lambda: log.iteration(msg), repeat)
            log.end_solve(summary=records['summary'])
    print(f'SolveLog.iteration: {cost:.1f} us per call (serialise, write, flush to the OS)')


def solve_overhead(repeat):
    """Print a real acrobot solve with the iteration callback logging off and on."""
    from mctraj_planner.core import mechanism
    from mctraj_planner.core import settings as robot_settings
    from mctraj_planner.core.solve import Planner
    from mctraj_planner.core.types import PlanRequest
    from mctraj_planner.log.writer import SolveLog
    from mctraj_planner.ros import convert
    from mctraj_planner.ros import result_msgs

    model = mechanism.load_robot('acrobot')
    planner = Planner(robots=[model])
    results = {'off': [], 'on': []}
    with tempfile.TemporaryDirectory() as directory:
        log = SolveLog(directory, max_solves=0)
        log.add_robot(model.name, model.urdf, robot_settings.thaw(model.settings))
        for k in range(repeat):
            for mode in ('off', 'on'):
                request = PlanRequest(robot='acrobot',
                                      goal_position=mechanism.default_goal(model),
                                      solve_id=f'bench-{mode}-{k}')
                spent = []

                def on_iteration(info, mode=mode, request=request, spent=spent):
                    start = time.perf_counter()
                    msg = result_msgs.iteration_msg(info, request.solve_id, request.robot)
                    if mode == 'on':
                        log.iteration(msg)
                    spent.append(time.perf_counter() - start)

                if mode == 'on':
                    log.begin_solve(convert.request_to_msg(request, 'cli'))
                result = planner.plan(request, on_iteration=on_iteration)
                if mode == 'on':
                    log.end_solve(summary=result_msgs.summary_msg(result))
                results[mode].append((result.stats.wall_time, result.stats.iterations,
                                      sum(spent) / max(len(spent), 1) * 1e6))
        log.close()
    for mode in ('off', 'on'):
        wall = statistics.median(r[0] for r in results[mode])
        iterations = statistics.median(r[1] for r in results[mode])
        callback = statistics.median(r[2] for r in results[mode])
        print(f'acrobot solve, logging {mode:>3}: wall {wall:.3f} s, {iterations:.0f} '
              f'iterations, iteration callback {callback:.1f} us per iteration '
              f'(median of {repeat})')


def main(argv=None):
    """Run the three benchmarks and print their figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeat', type=int, default=5, help='solves per mode')
    parser.add_argument('--calls', type=int, default=500, help='calls per micro-benchmark')
    args = parser.parse_args(argv)
    serialisation(args.calls)
    iteration_writes(args.calls)
    solve_overhead(args.repeat)
    return 0


if __name__ == '__main__':
    sys.exit(main())
