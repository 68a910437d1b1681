# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
What a stress run reports: its checks and figures, latency percentiles, the soak's memory.

A :class:`Report` holds the figures (scenario -> name -> value) and the
:class:`Check` verdicts of a run (:mod:`.stress`); a check of kind
``answer`` is a guarantee, one of kind ``target`` a goal a loaded machine may
miss. :func:`rss_curve` summarises the soak's resident memory per solve,
which :func:`write_rss` writes out as CSV; :func:`probe_checks` judges the
storm's probes; :func:`check_logs` checks the stopped node's MCAP logs against
the answers of the run.
"""

import dataclasses
import math
import pathlib
from typing import Dict, List, Optional, Sequence, Tuple

from mctraj_planner.errors import ErrorCode
from mctraj_planner.log import reader as log_reader
import numpy as np


@dataclasses.dataclass
class Check:
    """One verdict of a scenario: ``kind`` ``answer`` (a guarantee) or ``target``."""

    scenario: str
    name: str
    ok: bool
    detail: str
    kind: str = 'answer'


class Report:
    """The figures (scenario -> name -> value) and checks of a run."""

    def __init__(self):
        self.figures: Dict[str, Dict[str, object]] = {}
        self.checks: List[Check] = []

    def figure(self, scenario: str, name: str, value) -> None:
        """Record one figure."""
        self.figures.setdefault(scenario, {})[name] = value

    def check(self, scenario: str, name: str, ok: bool, detail: str,
              kind: str = 'answer') -> None:
        """Record one check."""
        self.checks.append(Check(scenario, name, bool(ok), detail, kind))

    @property
    def success(self) -> bool:
        """Tell whether every guarantee held (targets do not count)."""
        return all(c.ok for c in self.checks if c.kind == 'answer')

    def as_dict(self) -> dict:
        """Return the JSON form: ``success``, ``figures``, ``checks``."""
        return {'success': self.success, 'figures': self.figures,
                'checks': [dataclasses.asdict(c) for c in self.checks]}


def percentiles(values: Sequence[float]) -> Dict[str, Optional[float]]:
    """Return p50, p90, p99 and max of ``values`` in ms (None if empty)."""
    if not values:
        return dict.fromkeys(('p50_ms', 'p90_ms', 'p99_ms', 'max_ms'))
    ordered = np.sort(np.asarray(values, dtype=float)) * 1000.0
    return {'p50_ms': round(float(np.percentile(ordered, 50)), 1),
            'p90_ms': round(float(np.percentile(ordered, 90)), 1),
            'p99_ms': round(float(np.percentile(ordered, 99)), 1),
            'max_ms': round(float(ordered[-1]), 1)}


def rss_curve(rss: Sequence[Tuple[float, float]], first: int,
              points: int = 8) -> Dict[str, object]:
    """
    Return the soak's resident memory at evenly spaced solves and its growth per half.

    Parameters
    ----------
    rss : sequence of (float, float)
        Node and workers' resident MB after each solve, in order.
    first : int
        Solves of the first cycle (the caches fill there; growth is counted after).
    points : int
        Solves sampled besides the end of the first cycle.

    Returns
    -------
    dict
        ``workers`` and ``node``: ``[solve, MB]`` pairs (solves counted from 1);
        ``growth_mb``: the workers' growth from the first cycle's end to the
        midpoint and from the midpoint to the end (a curve that levels off has a
        second half much smaller than the first); empty before a second cycle.

    """
    if len(rss) <= first:
        return {}
    spaced = np.linspace(first - 1, len(rss) - 1, points + 1)
    marks = sorted({first - 1, *(int(i) for i in spaced)})
    middle = (first - 1 + len(rss) - 1) // 2
    workers = [row[1] for row in rss]
    return {
        'workers': [[i + 1, workers[i]] for i in marks],
        'node': [[i + 1, rss[i][0]] for i in marks],
        'growth_mb': {'first_half': round(workers[middle] - workers[first - 1], 1),
                      'second_half': round(workers[-1] - workers[middle], 1)},
    }


def probe_checks(report: Report, scenario: str, probe, target: float) -> None:
    """
    Record the figures and checks of a storm's probes (a stopped :class:`.stress_probe.Prober`).

    Parameters
    ----------
    report : Report
        Where they go.
    scenario : str
        The scenario the probes ran in.
    probe : stress_probe.Prober
        Its ``service`` and ``parameter`` latencies (s), ``unanswered`` and ``problem``.
    target : float
        Latency target of both probes, s (a check of kind ``target``).

    """
    if probe.problem is not None:
        report.check(scenario, 'service request and parameter get answered during the storm',
                     False, f'the probes did not run: {probe.problem}')
        return
    service, parameter = percentiles(probe.service), percentiles(probe.parameter)
    report.figure(scenario, 'service_probe', {'count': len(probe.service), **service})
    report.figure(scenario, 'parameter_get', {'count': len(probe.parameter), **parameter})
    report.check(scenario, 'service request and parameter get answered during the storm',
                 not probe.unanswered and probe.service and probe.parameter,
                 f'{len(probe.service)} service, {len(probe.parameter)} parameter answers, '
                 f'{probe.unanswered} unanswered')
    worst = max(service['max_ms'] or math.inf, parameter['max_ms'] or math.inf)
    report.check(scenario, f'answered within {target * 1000:g} ms',
                 worst <= target * 1000.0, f'slowest {worst:g} ms', kind='target')


def write_rss(path: pathlib.Path, rss: Sequence[Tuple[float, float]]) -> None:
    """Write the soak's resident memory per solve (``solve,node_mb,workers_mb``)."""
    lines = ['solve,node_mb,workers_mb']
    lines += [f'{i + 1},{node},{workers}' for i, (node, workers) in enumerate(rss)]
    path.write_text('\n'.join(lines) + '\n')


def error_name(code) -> str:
    """Return the ``ErrorCode`` name of an answer's code (``NO_ANSWER`` for None)."""
    if code is None:
        return 'NO_ANSWER'
    try:
        return ErrorCode(code).name
    except ValueError:
        return f'ERROR_{code}'


def code_counts(answers) -> Dict[str, int]:
    """Return how many answers had each error code, by name."""
    counts = {}
    for answer in answers:
        counts[error_name(answer.code)] = counts.get(error_name(answer.code), 0) + 1
    return counts


def check_logs(report: Report, log_dir: pathlib.Path, answers: Sequence[Tuple[str, object]],
               faults: bool) -> None:
    """
    Check a stopped node's logs: every started solve is there, complete, with its answer's code.

    Parameters
    ----------
    report : Report
        Gets the ``log`` figures and checks.
    log_dir : pathlib.Path
        The node's MCAP log folder.
    answers : sequence of (str, Answer)
        The run's calls, by scenario (:class:`~.stress_client.Answer`).
    faults : bool
        Whether the faults scenario ran (its SIGTERM solve must be logged with
        its iterations).

    """
    files = sorted(log_dir.glob('*.mcap'))
    solves = {}
    for solve in log_reader.iter_solves(files):
        solves[solve.solve_id] = solve
    incomplete = [sid for sid, s in solves.items() if not s.complete]
    started = [(scenario, a) for scenario, a in answers
               if a.response is not None and a.code != ErrorCode.BUSY]
    missing = [a.solve_id for _, a in started if a.solve_id not in solves]
    differing = [a.solve_id for _, a in started if a.solve_id in solves
                 and solves[a.solve_id].complete
                 and int(solves[a.solve_id].summary.error_code) != a.code]
    sources = {}
    for solve in solves.values():
        source = solve.request.source if solve.request is not None else '?'
        sources[source] = sources.get(source, 0) + 1
    report.figure('log', 'files', len(files))
    report.figure('log', 'solves', len(solves))
    report.figure('log', 'solves_by_source', sources)
    report.figure('log', 'incomplete', len(incomplete))
    report.check('log', 'every started call is logged with its answer',
                 not missing and not differing,
                 f'{len(started)} calls started a solve; missing {missing[:5]}, '
                 f'different code {differing[:5]}')
    report.check('log', 'no incomplete solve', not incomplete, f'incomplete: {incomplete[:5]}')
    if faults:
        cancelled = [a for s, a in answers if s == 'faults' and a.label == 'SIGTERM']
        logged = solves.get(cancelled[0].solve_id) if cancelled else None
        ok = logged is not None and logged.complete and logged.summary.iterations > 0
        report.check('log', 'the solve stopped by SIGTERM is logged with its iterations',
                     ok, 'not logged' if logged is None else
                     f'{logged.summary.iterations} iterations, '
                     f'{logged.summary.wall_time:.2f} s')
