# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""flake8 with ament_flake8's rules (99 columns, google import order)."""

from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
PATHS = [ROOT / 'mctraj_planner', ROOT / 'test', ROOT / 'setup.py']
# In a fresh interpreter: flake8 forks its checker processes, and a fork of this pytest
# process (which holds rclpy's DDS threads once a ROS test has run) once segfaulted.
RUN_FLAKE8 = 'import sys; from ament_flake8.main import main; sys.exit(main(sys.argv[1:]))'


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    run = subprocess.run([sys.executable, '-c', RUN_FLAKE8, *map(str, PATHS)],
                         capture_output=True, text=True, cwd=str(ROOT))
    assert run.returncode == 0, f'code style errors / warnings:\n{run.stdout}\n{run.stderr}'
