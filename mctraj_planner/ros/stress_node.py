# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The planner node a stress run starts, and what ``/proc`` says of its processes.

:class:`NodeProcess` runs ``planner_node`` as a child process (its own
namespace and domain id, ``LOCALHOST`` discovery, MCAP logs in a folder of the
run); :func:`process_usage` reads the resident memory, open file descriptors
and threads of the node and of every process below it (the solver workers and
multiprocessing's helper) from ``/proc/PID/status``, ``/proc/PID/fd`` and
``/proc/PID/task``. :class:`UsageSampler` samples the total in a thread, so a
scenario can report its peak. Linux only (``/proc``).
"""

import os
import pathlib
import signal
import subprocess
import sys
import threading
import time
from typing import Dict, List, Optional, Sequence

PROC = pathlib.Path('/proc')
# Seconds between two samples of UsageSampler.
SAMPLE_PERIOD = 0.05


def _children(pid: int) -> List[int]:
    """Return the direct children of ``pid`` (``/proc/PID/task/*/children``)."""
    children = []
    for task in (PROC / str(pid) / 'task').glob('*'):
        try:
            children.extend(int(c) for c in (task / 'children').read_text().split())
        except (OSError, ValueError):
            continue
    return children


def process_tree(pid: int) -> List[int]:
    """
    Return ``pid`` and every process below it, ``pid`` first.

    Parameters
    ----------
    pid : int
        The root (the node's process).

    Returns
    -------
    list of int
        Empty if ``pid`` is gone.

    """
    if not (PROC / str(pid)).exists():
        return []
    tree, todo = [], [pid]
    while todo:
        current = todo.pop(0)
        if current in tree:
            continue
        tree.append(current)
        todo.extend(_children(current))
    return tree


def _rss_kib(pid: int) -> Optional[int]:
    try:
        for line in (PROC / str(pid) / 'status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return 0  # a zombie has no VmRSS line


def _count(folder: pathlib.Path) -> Optional[int]:
    try:
        return len(os.listdir(folder))
    except OSError:
        return None


def process_usage(pid: int) -> Dict[str, object]:
    """
    Return the memory, file descriptors and threads of ``pid`` and its descendants.

    Parameters
    ----------
    pid : int
        The node's process.

    Returns
    -------
    dict
        ``node`` and ``workers`` (the descendants together), each with
        ``rss_mb`` (resident MB), ``fds`` (entries of ``/proc/PID/fd``),
        ``threads`` (entries of ``/proc/PID/task``) and ``processes``;
        ``total_rss_mb``; ``pids``. A process that ends while it is read
        counts as nothing.

    """
    tree = process_tree(pid)
    groups = {'node': tree[:1], 'workers': tree[1:]}
    out = {'pids': tree}
    for name, pids in groups.items():
        rss = fds = threads = processes = 0
        for member in pids:
            kib = _rss_kib(member)
            nfd = _count(PROC / str(member) / 'fd')
            ntask = _count(PROC / str(member) / 'task')
            if kib is None or nfd is None or ntask is None:
                continue
            rss, fds, threads, processes = rss + kib, fds + nfd, threads + ntask, processes + 1
        out[name] = {'rss_mb': round(rss / 1024.0, 1), 'fds': fds, 'threads': threads,
                     'processes': processes}
    out['total_rss_mb'] = round(out['node']['rss_mb'] + out['workers']['rss_mb'], 1)
    return out


class UsageSampler:
    """
    Sample the total resident memory of a process tree every :data:`SAMPLE_PERIOD` s.

    Parameters
    ----------
    pid : int
        The node's process.

    """

    def __init__(self, pid: int):
        self.pid = pid
        self._samples = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='stress-sampler', daemon=True)

    def start(self) -> None:
        """Start sampling."""
        self._thread.start()

    def stop(self) -> None:
        """Stop sampling (waits for the thread)."""
        self._stop.set()
        self._thread.join(5.0)

    def _run(self):
        while not self._stop.is_set():
            usage = process_usage(self.pid)
            with self._lock:
                self._samples.append((time.monotonic(), usage['total_rss_mb']))
            self._stop.wait(SAMPLE_PERIOD)

    def peak(self, since: float = 0.0, until: float = float('inf')) -> Optional[float]:
        """Return the largest total RSS (MB) sampled in [since, until], or None."""
        with self._lock:
            values = [rss for t, rss in self._samples if since <= t <= until]
        return max(values) if values else None


def planner_node_command() -> List[str]:
    """Return the command that runs ``planner_node`` with this interpreter."""
    return [sys.executable, '-m', 'mctraj_planner.ros.node']


class NodeProcess:
    """
    A ``planner_node`` child process of the stress run.

    Parameters
    ----------
    namespace : str
        ``__ns`` of the node (unique per run), e.g. ``/mctraj_stress_1234``.
    domain_id : int
        ``ROS_DOMAIN_ID`` of the node.
    parameters : sequence of str
        ``NAME:=VALUE`` items after the shipped ``config/planner.yaml``.
    output : pathlib.Path
        File that receives the node's stdout and stderr.

    """

    def __init__(self, namespace: str, domain_id: int, parameters: Sequence[str],
                 output: pathlib.Path):
        from mctraj_planner.core import mechanism

        self.namespace = namespace
        self.output = output
        command = planner_node_command() + [
            '--ros-args', '--params-file', str(mechanism.config_dir() / 'planner.yaml')]
        for item in parameters:
            command += ['-p', item]
        command += ['-r', f'__ns:={namespace}']
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                   ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        self._output_file = open(output, 'w')
        self.process = subprocess.Popen(command, stdout=self._output_file,
                                        stderr=subprocess.STDOUT, env=env)

    @property
    def pid(self) -> int:
        """Return the node's process id."""
        return self.process.pid

    @property
    def fqn(self) -> str:
        """Return the node's fully qualified name."""
        return f'{self.namespace.rstrip("/")}/mctraj_planner'

    def alive(self) -> bool:
        """Tell whether the node process still runs."""
        return self.process.poll() is None

    def usage(self) -> Dict[str, object]:
        """Return :func:`process_usage` of the node."""
        return process_usage(self.pid)

    def stop(self, signum: int = signal.SIGINT, wait: float = 60.0) -> Optional[int]:
        """
        Send ``signum`` (if the node still runs) and wait for it to exit.

        Parameters
        ----------
        signum : int
            ``SIGINT`` or ``SIGTERM``: the node answers what is open and exits 0.
        wait : float
            Seconds before the node is killed.

        Returns
        -------
        int or None
            The exit code (negative: killed by a signal).

        """
        if self.process.poll() is None:
            self.process.send_signal(signum)
        try:
            self.process.wait(wait)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self._output_file.close()
        return self.process.returncode

    def tail(self, lines: int = 20) -> str:
        """Return the last ``lines`` lines the node printed."""
        try:
            text = self.output.read_text(errors='replace')
        except OSError:
            return ''
        return '\n'.join(text.splitlines()[-lines:])
