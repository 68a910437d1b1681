# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The core never loads ROS (layer 0 of README "Architecture"; test_layers reads the imports).

Every module of ``mctraj_planner.core``, plus ``mctraj_planner.errors`` and
``mctraj_planner.cli``, is imported one after the other in a fresh
interpreter, which reports the ``rclpy`` modules loaded after each import.
"""

import json
import os
import pathlib
import pkgutil
import subprocess
import sys

import mctraj_planner.core

ROOT = pathlib.Path(__file__).resolve().parents[1]
TIMEOUT = 120.0
EXTRA_MODULES = ('mctraj_planner.errors', 'mctraj_planner.cli', 'mctraj_planner.cli.output',
                 'mctraj_planner.cli.arguments',
                 *(f'mctraj_planner.cli.{verb}' for verb in
                   ('plan', 'bench', 'goal', 'call', 'demo', 'replay')))

# Runs in the child: import each named module, then list the rclpy modules loaded so far.
PROBE = """
import importlib
import json
import sys

report = []
for name in sys.argv[1:]:
    importlib.import_module(name)
    ros = sorted(m for m in sys.modules if m == 'rclpy' or m.startswith('rclpy.'))
    report.append([name, ros])
print(json.dumps(report))
"""


def core_modules():
    """Names of all modules of mctraj_planner.core (found without importing them)."""
    return sorted(f'mctraj_planner.core.{info.name}'
                  for info in pkgutil.iter_modules(mctraj_planner.core.__path__))


def test_core_modules_are_found():
    names = core_modules()
    for expected in ('dynamics', 'mechanism', 'quaternion', 'simulate', 'solve'):
        assert f'mctraj_planner.core.{expected}' in names, f'core modules found: {names}'


def test_importing_core_errors_and_cli_loads_no_rclpy():
    names = core_modules() + list(EXTRA_MODULES)
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(
        [str(ROOT)] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    proc = subprocess.run([sys.executable, '-c', PROBE, *names], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert proc.returncode == 0, f'importing {names} failed:\n{proc.stderr}'
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert [name for name, _ in report] == names, f'probe imported {report}'
    offenders = [(name, ros) for name, ros in report if ros]
    assert not offenders, \
        f'first import that loaded rclpy: {offenders[0][0]} (loaded {offenders[0][1][:5]})'
