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

A quoted annotation and an import under ``if TYPE_CHECKING:`` never run, so a
typo or a rename there would go unnoticed: every name an annotation uses must
be defined in its module (imported, under ``TYPE_CHECKING`` or not, or
defined there), and every package name imported under ``TYPE_CHECKING`` must
be defined in the module it comes from.
"""

import ast
import builtins
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ('core', 'cli')
FUNCTIONS = (ast.FunctionDef, ast.AsyncFunctionDef)


def _is_public(name):
    return not name.startswith('_') or (name.startswith('__') and name.endswith('__'))


def _sources():
    for package in PACKAGES:
        for path in sorted((ROOT / 'mctraj_planner' / package).rglob('*.py')):
            yield path, ast.parse(path.read_text(), filename=str(path))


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
    for path, tree in _sources():
        for name, node, method in public_functions(tree):
            count += 1
            lacks = missing_hints(node, method)
            if lacks:
                where = path.relative_to(ROOT / 'mctraj_planner')
                missing.append(f'{where}:{node.lineno} {name}: {", ".join(lacks)}')
    assert count > 200, f'only {count} public functions found: is the walk right?'
    assert not missing, f'{len(missing)} public functions lack hints:\n' + '\n'.join(missing)


def defined_names(tree):
    """Names a module defines at its top level or imports anywhere, and the builtins."""
    names = set(dir(builtins))
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((alias.asname or alias.name).split('.')[0] for alias in node.names)
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names.update(n.id for t in targets for n in ast.walk(t) if isinstance(n, ast.Name))
    return names


def annotation_names(annotation):
    """Return the names an annotation uses, those inside quoted parts included."""
    names = []
    for node in ast.walk(annotation):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            names += annotation_names(ast.parse(node.value, mode='eval'))
        elif isinstance(node, ast.Name):
            names.append(node.id)
    return names


def undefined_annotation_names(tree):
    """Return (line, name) of every annotation name of a module that it does not define."""
    names = defined_names(tree)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, FUNCTIONS):
            args = node.args
            params = args.posonlyargs + args.args + [args.vararg] + args.kwonlyargs + [args.kwarg]
            annotations = [arg.annotation for arg in params if arg is not None and arg.annotation]
            annotations += [node.returns] if node.returns is not None else []
            found += [(node.lineno, name) for annotation in annotations
                      for name in annotation_names(annotation) if name not in names]
    return found


def test_the_name_checker_reads_quoted_annotations():
    tree = ast.parse('from typing import TYPE_CHECKING\nimport numpy as np\n'
                     'if TYPE_CHECKING:\n    from m import Model\n'
                     'def f(a: np.ndarray, b: "Model", c: "Optional[Modle]") -> Dict: ...\n')
    assert undefined_annotation_names(tree) == [(5, 'Optional'), (5, 'Modle'), (5, 'Dict')]


def test_every_name_in_an_annotation_is_defined():
    bad = [f'{path.relative_to(ROOT)}:{line} {name}' for path, tree in _sources()
           for line, name in undefined_annotation_names(tree)]
    assert not bad, 'annotations name what their module does not define: ' + ', '.join(bad)


def _module_names(module):
    """Names ``from module import name`` can take: its definitions, or a package's modules."""
    base = ROOT / module.replace('.', '/')
    if base.with_suffix('.py').exists():
        return defined_names(ast.parse(base.with_suffix('.py').read_text()))
    if (base / '__init__.py').exists():
        return defined_names(ast.parse((base / '__init__.py').read_text())) | {
            child.stem for child in base.glob('*.py')} | {
            child.name for child in base.iterdir() if (child / '__init__.py').exists()}
    return set()


def test_what_type_checking_imports_from_the_package_exists():
    bad = []
    for path, tree in _sources():
        for node in ast.walk(tree):
            if not (isinstance(node, ast.If) and 'TYPE_CHECKING' in ast.unparse(node.test)):
                continue
            for stmt in node.body:
                if isinstance(stmt, ast.ImportFrom) and (stmt.module or '').startswith(
                        'mctraj_planner.'):
                    bad += [f'{path.relative_to(ROOT)}:{stmt.lineno} {stmt.module}.{alias.name}'
                            for alias in stmt.names
                            if alias.name not in _module_names(stmt.module)]
    assert not bad, 'imported under TYPE_CHECKING but not defined there: ' + ', '.join(bad)
