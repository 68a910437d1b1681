# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Nothing in the repository cites a document that its users do not have.

The method's corrections to the paper are written down in the repository
(``docs/method.md``, cited as ``docs/method.md §N``); no code, config, test or
README may cite the project's working notes outside it (``REFERENCE.md``,
``STYLE.md``, anything under ``../shared``).
"""

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUTSIDE = re.compile(r'\b(?:REFERENCE|STYLE)\.md\b|\.\./shared\b|/work/shared\b')
SUFFIXES = ('.py', '.yaml', '.yml', '.urdf', '.xml', '.md', '.txt', '.cfg', '.toml', '.msg',
            '.srv')
# Areas checked strictly now; the others are being rewritten to cite docs/method.md.
AREAS = ('mctraj_planner/cli', 'test', 'mctraj_planner/core', 'mctraj_planner/errors.py',
         'config', 'docs', 'README.md')


def files(area):
    """Every text file of an area (a folder or one file) of the repository."""
    base = ROOT / area
    paths = [base] if base.is_file() else sorted(base.rglob('*'))
    return [path for path in paths if path.is_file()
            and (path.suffix in SUFFIXES or path.name in ('Makefile', 'run'))
            and '__pycache__' not in path.parts]


def citations(path):
    """Return 'file:line: text' for every line of ``path`` that cites an outside document."""
    found = []
    for number, line in enumerate(path.read_text(errors='replace').splitlines(), 1):
        if OUTSIDE.search(line) and path.name != 'test_citations.py':
            found.append(f'{path.relative_to(ROOT)}:{number}: {line.strip()}')
    return found


def test_every_area_exists():
    assert all((ROOT / area).exists() for area in AREAS), [
        area for area in AREAS if not (ROOT / area).exists()]


def test_the_pattern_sees_the_forms_used():
    for text in ('REFERENCE.md note 14', '(STYLE.md section 2.2)', 'see ../shared/DESIGN.md'):
        assert OUTSIDE.search(text), text
    for text in ('REFERENCE_H = 1e-4', 'docs/method.md §3', 'a reference solution'):
        assert not OUTSIDE.search(text), text


@pytest.mark.parametrize('area', AREAS)
def test_no_citation_of_an_outside_document(area):
    found = [hit for path in files(area) for hit in citations(path)]
    assert not found, 'cite docs/method.md instead:\n' + '\n'.join(found)
