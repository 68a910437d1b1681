# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
``mctraj stress --quick`` against a planner node it starts (issue 10 item 6).

The short run of every scenario: a 50-goal storm plus 5 spread goals, four
clients for 3 s, a 20-solve soak (two cycles of its ten problems) and the
faults (a worker killed mid-solve, a tiny timeout, an unreachable goal,
SIGTERM mid-solve). Asserted: counts and answers only, never a time (the
latency and growth targets are figures of the full run in the README). The
node's logs stay in ``tmp_path``, so conftest checks them like every other log
a test leaves.
"""

import json
import os
import subprocess
import sys

from mctraj_planner.cli import stress as stress_cli
from mctraj_planner.ros import stress_report
import pytest


def _run(tmp_path, *args):
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', '73')
    return subprocess.run(
        [sys.executable, '-m', 'mctraj_planner', 'stress', '--workdir', str(tmp_path / 'run'),
         '--json', *args], capture_output=True, text=True, env=env, timeout=600)


@pytest.mark.slow
@pytest.mark.ros
def test_quick_stress_run_answers_everything(tmp_path):
    run = _run(tmp_path, '--quick')
    assert run.stdout.strip(), run.stderr
    result = json.loads(run.stdout)
    failed = [c for c in result['checks'] if c['kind'] == 'answer' and not c['ok']]
    assert not failed, (failed, run.stderr[-3000:])
    assert run.returncode == 0, run.stderr[-3000:]
    assert result['success'] is True
    figures = result['figures']
    names = {(c['scenario'], c['name']) for c in result['checks']}
    assert ('storm', 'last goal planned') in names
    assert ('storm', 'last trajectory ends at the last goal') in names
    assert ('log', 'every started call is logged with its answer') in names

    storm = figures['storm']
    assert storm['goals']['burst'] == 50 and storm['goals']['spread'] == 5
    assert storm['service_probe']['count'] >= 1 and storm['parameter_get']['count'] >= 1
    assert storm['last_goal_distance_m'] >= 0.0

    concurrency = figures['concurrency']
    assert concurrency['calls'] >= 4
    assert sum(concurrency['answers'].values()) == concurrency['calls']
    assert 'NO_ANSWER' not in concurrency['answers']

    soak = figures['soak']
    assert soak['solves'] == 20
    # Two cycles of ten: each unreachable goal twice, the tiny timeout twice.
    assert soak['answers'].get('UNREACHABLE') == 4, soak['answers']
    assert soak['answers'].get('TIMEOUT') == 2, soak['answers']
    assert sum(soak['answers'].values()) == 20
    for stage in ('start', 'first_cycle', 'end'):
        usage = soak['usage'][stage]
        assert usage['node']['fds'] > 0 and usage['workers']['processes'] >= 2, usage
    # Resident memory after every solve: the file has all 20, the curve runs from 10 to 20.
    rows = (tmp_path / 'run' / 'soak_rss.csv').read_text().split()
    assert rows[0] == 'solve,node_mb,workers_mb' and len(rows) == 21, rows
    curve = soak['rss_curve_mb']
    assert [solve for solve, _ in curve['workers']][::len(curve['workers']) - 1] == [10, 20]
    assert all(mb > 0 for _, mb in curve['workers'] + curve['node']), curve

    rows = figures['faults']['rows']
    assert rows['worker SIGKILL mid-solve']['answer'] == 'INTERNAL', rows
    assert rows['next call after the kill']['answer'] == 'OK', rows
    assert rows['timeout 0.3 s']['answer'] == 'TIMEOUT', rows
    assert rows['unreachable goal']['answer'] == 'UNREACHABLE', rows
    assert rows['SIGTERM to the node mid-solve']['answer'] == 'CANCELLED', rows
    assert figures['node']['exit_code'] == 0

    log = figures['log']
    assert log['incomplete'] == 0 and log['files'] >= 1
    # Every soak call and every fault call started a solve (none of them can be BUSY).
    assert log['solves_by_source'].get('service', 0) >= 20 + 5
    assert log['solves_by_source'].get('topic', 0) >= 1


def test_table_has_one_row_per_figure_and_check():
    report = stress_report.Report()
    report.figure('storm', 'goals', {'burst': 3, 'spread': 1})
    report.figure('faults', 'rows', {'worker SIGKILL mid-solve': {'answer': 'INTERNAL'}})
    report.check('storm', 'last goal planned', True, 'x-1: done')
    report.check('storm', 'answered within 200 ms', False, 'slowest 300 ms', kind='target')
    report.check('log', 'no incomplete solve', False, 'a|b')
    lines = stress_cli.table(report.as_dict())
    assert '| storm | goals | burst 3, spread 1 |' in lines
    assert '| faults | worker SIGKILL mid-solve | answer INTERNAL |' in lines
    assert '| storm | last goal planned | answer | ok | x-1: done |' in lines
    assert '| storm | answered within 200 ms | target | missed | slowest 300 ms |' in lines
    assert '| log | no incomplete solve | answer | FAILED | a/b |' in lines
    assert report.success is False


def test_rss_curve_samples_after_the_first_cycle_and_halves_the_growth():
    rss = [(100.0, 300.0 + min(i, 30) * 0.5) for i in range(90)]
    curve = stress_report.rss_curve(rss, first=10, points=4)
    assert [solve for solve, _ in curve['workers']] == [10, 30, 50, 70, 90]
    assert [mb for _, mb in curve['workers']] == [304.5, 314.5, 315.0, 315.0, 315.0]
    # From solve 10 to the midpoint (solve 50) +10.5 MB, then nothing: it levelled off.
    assert curve['growth_mb'] == {'first_half': 10.5, 'second_half': 0.0}
    assert json.loads(json.dumps(curve)) == curve  # --json prints it
    assert stress_report.rss_curve(rss[:10], first=10) == {}
    report = stress_report.Report()
    report.figure('soak', 'rss_curve_mb', curve)
    lines = stress_cli.table(report.as_dict())
    assert ('| soak | workers RSS after solve n, MB | 10: 304.5, 30: 314.5, 50: 315, 70: 315, '
            '90: 315 |') in lines
    assert '| soak | workers RSS growth, MB | first_half 10.5, second_half 0 |' in lines


@pytest.mark.parametrize('argv, needle', [
    (['--only', 'storm,nap'], 'unknown scenario nap'),
    (['--solves', '0'], 'must be > 0'),
    (['--domain-id', '999'], 'out of range'),
])
def test_bad_arguments_exit_2(tmp_path, argv, needle):
    run = _run(tmp_path, *argv)
    assert run.returncode == 2, run.stderr
    assert needle in run.stderr
