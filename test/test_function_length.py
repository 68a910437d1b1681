# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
No function over :data:`LIMIT` lines, no module over :data:`MODULE_LIMIT`, unless it says why.

A function's length: the lines from the ``def`` (or its first decorator) to
its last line, less its docstring's lines; blank lines and comments inside
count, nested functions count in their parent and on their own. A numpydoc
docstring is documentation, not length, so it is left out. A function may be
longer when its docstring gives the reason after the marker :data:`MARKER`
(e.g. one linear sequence of steps). A module may be longer when it is one
concern that reads top to bottom and its docstring says so
(:data:`MODULE_MARKER`); a reviewer judges whether it is.
"""

import ast
import pathlib
import textwrap

ROOT = pathlib.Path(__file__).resolve().parents[1]
SOURCE = ROOT / 'mctraj_planner'
LIMIT = 60
MARKER = 'Long because'
MODULE_LIMIT = 500
MODULE_MARKER = 'top to bottom'


def code_lines(node):
    """Return the length of a function by the measure above."""
    first = min([node.lineno] + [decorator.lineno for decorator in node.decorator_list])
    length = node.end_lineno - first + 1
    body = node.body[0] if node.body else None
    if (isinstance(body, ast.Expr) and isinstance(body.value, ast.Constant)
            and isinstance(body.value.value, str)):
        length -= body.end_lineno - body.lineno + 1
    return length


def too_long(text, name):
    """Return ``name:line function (N lines)`` for each function over the limit with no reason."""
    found = []
    for node in ast.walk(ast.parse(text)):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        length = code_lines(node)
        if length > LIMIT and MARKER not in (ast.get_docstring(node) or ''):
            found.append(f'{name}:{node.lineno} {node.name} ({length} lines)')
    return found


def _function(lines, docstring):
    body = '\n'.join(f'    x{i} = {i}' for i in range(lines - 1))
    return f'def f():\n{textwrap.indent(docstring, "    ")}\n{body}\n'


def test_the_measure_leaves_out_the_docstring_and_reads_the_marker():
    doc = '"""\nDo it.\n\nParameters\n----------\nnone\n"""'
    assert code_lines(ast.parse(_function(LIMIT, doc)).body[0]) == LIMIT
    assert too_long(_function(LIMIT, doc), 'ok') == []
    assert too_long(_function(LIMIT + 1, doc), 'long') == ['long:1 f (61 lines)']
    reason = f'"""\nDo it.\n\n{MARKER} it is one sequence of steps.\n"""'
    assert too_long(_function(LIMIT + 1, reason), 'reason') == []
    decorated = '@staticmethod\n' + _function(LIMIT, '"""Do it."""')
    assert code_lines(ast.parse(decorated).body[0]) == LIMIT + 1


def test_no_function_is_over_the_limit_without_a_reason():
    found = []
    for path in sorted(SOURCE.rglob('*.py')):
        found += too_long(path.read_text(), str(path.relative_to(ROOT)))
    assert not found, (f'functions over {LIMIT} lines (docstring excluded) whose docstring '
                       f'gives no reason ("{MARKER} ..."): split them along their seams, or '
                       f'say why: {found}')


def test_no_module_is_over_the_limit_unless_it_is_one_concern():
    found = []
    for path in sorted(SOURCE.rglob('*.py')):
        text = path.read_text()
        lines = len(text.splitlines())
        docstring = ast.get_docstring(ast.parse(text)) or ''
        if lines > MODULE_LIMIT and MODULE_MARKER not in docstring:
            found.append(f'{path.relative_to(ROOT)} ({lines} lines)')
    assert not found, (f'modules over {MODULE_LIMIT} lines whose docstring does not say they '
                       f'are one concern that reads "{MODULE_MARKER}": split them along a '
                       f'seam, or say so: {found}')
