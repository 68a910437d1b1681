# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Every Python file starts with the project's copyright and license header.

ament_copyright is not available from PyPI, so this is a small check of our
own for the one header the project uses.
"""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEADER = [
    '# Copyright 2026 The mctraj_planner authors.',
    '# SPDX-License-Identifier: Apache-2.0',
]


def python_files():
    """Return the project's Python sources (package, tests, setup.py)."""
    files = [ROOT / 'setup.py']
    for folder in ('mctraj_planner', 'test'):
        files += (path for path in (ROOT / folder).rglob('*.py')
                  if '__pycache__' not in path.parts)
    return sorted(files)


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    missing = []
    for path in python_files():
        lines = path.read_text(encoding='utf-8').splitlines()
        if lines[:len(HEADER)] != HEADER:
            missing.append(str(path.relative_to(ROOT)))
    assert not missing, 'Files without the copyright header:\n' + '\n'.join(missing)
