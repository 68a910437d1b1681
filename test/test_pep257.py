# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""Docstring conventions with ament_pep257's rules."""

from pathlib import Path

from ament_pep257.main import main
import pytest

ROOT = Path(__file__).resolve().parents[1]
PATHS = [ROOT / 'mctraj_planner', ROOT / 'test', ROOT / 'setup.py']


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = main(argv=[str(path) for path in PATHS])
    assert rc == 0, 'Found code style errors / warnings'
