# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Every public function of ``core`` and ``cli`` has full type hints.

Public: a module-level function whose name does not start with ``_``, and a
method of a class whose name does not start with ``_`` (its own name either
public or a dunder such as ``__init__``). Full: every parameter but a
method's ``self``/``cls`` (a ``staticmethod`` has none) is annotated,
``*args`` and ``**kwargs`` included, and so is the return (``-> None`` for
``__init__``). The modules are read with :mod:`ast`; nothing is imported.
"""

import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ('core', 'cli')
FUNCTIONS = (ast.FunctionDef, ast.AsyncFunctionDef)


def _is_public(name):
    return not name.startswith('_') or (name.startswith('__') and name.endswith('__'))


def public_functions(tree):
    """Yield (qualified name, node, is_method) for the public functions of one module."""
    for node in tree.body:
        if isinstance(node, FUNCTIONS) and not node.name.startswith('_'):
            yield node.name, node, False
        elif isinstance(node, ast.ClassDef) and not node.name.startswith('_'):
            for sub in node.body:
                if isinstance(sub, FUNCTIONS) and _is_public(sub.name):
                    yield f'{node.name}.{sub.name}', sub, True


def missing_hints(node, is_method):
    """Return the names of the unannotated parameters of ``node``, and 'return'."""
    args = node.args
    params = args.posonlyargs + args.args
    static = any(isinstance(d, ast.Name) and d.id == 'staticmethod'
                 for d in node.decorator_list)
    if is_method and not static:
        params = params[1:]
    params += [args.vararg] + args.kwonlyargs + [args.kwarg]
    missing = [arg.arg for arg in params if arg is not None and arg.annotation is None]
    return missing + (['return'] if node.returns is None else [])


def test_the_checker_sees_every_missing_hint():
    tree = ast.parse(
        'def f(a: int, *args, b, **kw) -> int: ...\n'
        'def g(a: int): ...\n'
        'def _private(a): ...\n'
        'class C:\n'
        '    def __init__(self, a: int): ...\n'
        '    def m(self, a: int) -> None: ...\n'
        '    @staticmethod\n'
        '    def s(p) -> bool: ...\n'
        '    def _helper(self, a): ...\n'
        'class _Private:\n'
        '    def m(self, a): ...\n')
    found = {name: missing_hints(node, method) for name, node, method in public_functions(tree)}
    assert found == {'f': ['args', 'b', 'kw'], 'g': ['return'], 'C.__init__': ['return'],
                     'C.m': [], 'C.s': ['p']}


def test_public_core_and_cli_functions_have_type_hints():
    missing, count = [], 0
    for package in PACKAGES:
        for path in sorted((ROOT / 'mctraj_planner' / package).rglob('*.py')):
            tree = ast.parse(path.read_text(), filename=str(path))
            for name, node, method in public_functions(tree):
                count += 1
                lacks = missing_hints(node, method)
                if lacks:
                    where = path.relative_to(ROOT / 'mctraj_planner')
                    missing.append(f'{where}:{node.lineno} {name}: {", ".join(lacks)}')
    assert count > 200, f'only {count} public functions found: is the walk right?'
    assert not missing, f'{len(missing)} public functions lack hints:\n' + '\n'.join(missing)
