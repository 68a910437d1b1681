# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The package's layers point one way, and no modules import each other in a circle.

Every import of every module of ``mctraj_planner`` is read with :mod:`ast`,
those inside functions and classes included, relative imports resolved
against the module's package. The layers (README "Architecture"), lowest
first; a module may import its own layer and those below it only:

0. ``errors``, ``core/*``: numerics, and no ROS (no rclpy, no message
   package, no rosidl, no bag or MCAP library);
1. ``ros/convert``, ``ros/result_msgs``, ``ros/markers``, ``ros/qos``: the
   only message <-> core translation (markers are results drawn as messages),
   the QoS table;
2. ``log/*``;
3. the other ``ros/*`` modules: node, worker, parameters, client, republish;
4. ``cli/*`` and ``__main__``: nothing else imports ``cli``.

An import under ``if TYPE_CHECKING:`` never runs (it names a type for the
annotations only), so it is an edge for the layers and the no-ROS rule but
not for the cycle test: ``constraints`` may name ``nlp.TrajectoryProblem``,
which imports it.
"""

import ast
import functools
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = 'mctraj_planner'
SOURCE = ROOT / PACKAGE
LAYER_NAMES = ('core', 'translation', 'log', 'ros', 'cli')
# Third-party packages that layer 0 must not import (top-level names, or suffixes).
ROS_PACKAGES = ('rclpy', 'rosidl_runtime_py', 'rosidl_parser', 'rosidl_pycommon', 'rosbag2_py',
                'builtin_interfaces', 'mcap', 'mcap_ros2')
TRANSLATION = ([], ['convert'], ['markers'], ['qos'], ['result_msgs'])
# Edges against the layers that are being removed right now, each with who removes it.
# Nothing may be added here; an entry whose edge is gone is an error to clean up.
KNOWN_WRONG_WAY = {}
ROS_SUFFIXES = ('_msgs', '_interfaces')


def module_name(path):
    """``mctraj_planner/ros/node.py`` -> ``mctraj_planner.ros.node`` (a package: its name)."""
    parts = list(path.relative_to(ROOT).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


def package_modules():
    """Name -> path of every module of the package."""
    return {module_name(path): path for path in sorted(SOURCE.rglob('*.py'))}


def layer(name):
    """Return the layer number, 0 to 4, of a package module."""
    parts = name.split('.')[1:]
    if not parts or parts[0] in ('errors', 'core'):
        return 0
    if parts[0] == 'ros':
        return 1 if parts[1:] in TRANSLATION else 3
    if parts[0] == 'log':
        return 2
    if parts[0] in ('cli', '__main__'):
        return 4
    raise AssertionError(f'module {name} has no layer: add it to test_layers.layer')


def _absolute(node, name, is_package):
    """Return the module an ``ImportFrom`` names, relative levels resolved."""
    if not node.level:
        return node.module
    base = name.split('.')
    base = base[:len(base) - node.level + (1 if is_package else 0)]
    return '.'.join(base + ([node.module] if node.module else []))


def _type_checking_only(tree):
    """Return the import nodes in the body of an ``if TYPE_CHECKING:`` (never run)."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and (
                isinstance(node.test, ast.Name) and node.test.id == 'TYPE_CHECKING'
                or isinstance(node.test, ast.Attribute) and node.test.attr == 'TYPE_CHECKING'):
            found.update(sub for stmt in node.body for sub in ast.walk(stmt)
                         if isinstance(sub, (ast.Import, ast.ImportFrom)))
    return found


def imports(name, path, modules, run_time_only=False):
    """
    Return every import of one module as (line, target, is_ours).

    ``target`` is the package module imported (``from pkg import mod`` names
    ``pkg.mod`` when that is a module) or, for a third-party import, its
    dotted name. ``run_time_only`` leaves out the imports under
    ``if TYPE_CHECKING:``.
    """
    tree = ast.parse(path.read_text(), filename=str(path))
    skip = _type_checking_only(tree) if run_time_only else set()
    found = []
    for node in ast.walk(tree):
        if node in skip:
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, name, path.name == '__init__.py')
            targets = [f'{base}.{alias.name}' if f'{base}.{alias.name}' in modules else base
                       for alias in node.names]
        else:
            continue
        for target in targets:
            ours = target == PACKAGE or target.startswith(PACKAGE + '.')
            if ours:
                while target not in modules:  # 'pkg.mod.attr' -> 'pkg.mod'
                    target = target.rpartition('.')[0]
            found.append((node.lineno, target, ours))
    return found


@functools.lru_cache(maxsize=None)
def import_graph(run_time_only=False):
    """
    Return {module: {imported package module: first line}} and the third-party imports.

    ``run_time_only``: without the imports under ``if TYPE_CHECKING:``.
    """
    modules = package_modules()
    graph, external = {}, {}
    for name, path in modules.items():
        graph[name], external[name] = {}, {}
        for line, target, ours in imports(name, path, modules, run_time_only):
            bucket = graph[name] if ours else external[name]
            if target != name:
                bucket.setdefault(target, line)
    return graph, external


def cycles(graph):
    """Return the strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def wrong_way_edges(graph):
    """Return {'a -> b': 'line n: layer x imports layer y'} for every upward edge."""
    bad = {}
    for source, targets in sorted(graph.items()):
        for target, line in sorted(targets.items()):
            if layer(target) > layer(source):
                bad[f'{source} -> {target}'] = (
                    f'line {line}: {LAYER_NAMES[layer(source)]} imports '
                    f'{LAYER_NAMES[layer(target)]}')
    return bad


def test_the_walker_sees_imports_inside_functions_and_relative_ones(tmp_path):
    modules = {'mctraj_planner.core.a': None, 'mctraj_planner.core.b': None,
               'mctraj_planner.ros.node': None, 'mctraj_planner.core': None}
    path = tmp_path / 'a.py'
    path.write_text('import numpy\nfrom . import b\n\n\ndef f():\n'
                    '    from ..ros.node import PlannerNode\n    import rclpy.qos\n')
    found = imports('mctraj_planner.core.a', path, modules)
    assert found == [(1, 'numpy', False), (2, 'mctraj_planner.core.b', True),
                     (6, 'mctraj_planner.ros.node', True), (7, 'rclpy.qos', False)]


def test_the_walker_marks_the_imports_that_only_type_checking_sees(tmp_path):
    modules = {'mctraj_planner.core.a': None, 'mctraj_planner.core.b': None,
               'mctraj_planner.core.c': None, 'mctraj_planner.core': None}
    path = tmp_path / 'a.py'
    path.write_text('import typing\nfrom typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n'
                    '    from . import b\nif typing.TYPE_CHECKING:\n    import rclpy\n'
                    'else:\n    from mctraj_planner.core import c\n')
    assert imports('mctraj_planner.core.a', path, modules) == [
        (1, 'typing', False), (2, 'typing', False), (5, 'mctraj_planner.core.b', True),
        (7, 'rclpy', False), (9, 'mctraj_planner.core.c', True)]
    assert imports('mctraj_planner.core.a', path, modules, run_time_only=True) == [
        (1, 'typing', False), (2, 'typing', False), (9, 'mctraj_planner.core.c', True)]


def test_the_cycle_finder_finds_a_cycle_through_three_modules():
    assert cycles({'a': {'b': 1}, 'b': {'c': 1}, 'c': {'a': 1}, 'd': {'a': 1}}) == [
        ['a', 'b', 'c']]
    assert cycles({'a': {'b': 1}, 'b': {}}) == []


def test_every_module_has_a_layer():
    for name in package_modules():
        assert 0 <= layer(name) <= 4


def test_no_import_points_up_a_layer():
    graph, _ = import_graph()
    bad = wrong_way_edges(graph)
    new = [f'{edge} ({why})' for edge, why in bad.items() if edge not in KNOWN_WRONG_WAY]
    assert not new, 'imports against the layers:\n' + '\n'.join(new)
    gone = [edge for edge in KNOWN_WRONG_WAY if edge not in bad]
    assert not gone, f'fixed, remove from KNOWN_WRONG_WAY: {gone}'


def test_no_import_cycle_between_modules():
    graph, _ = import_graph(run_time_only=True)
    found = cycles(graph)
    assert not found, 'modules that import each other in a circle: ' + '; '.join(
        ' <-> '.join(component) for component in found)


def test_nothing_but_cli_imports_cli():
    graph, _ = import_graph()
    bad = [f'{source} -> {target}' for source, targets in graph.items() for target in targets
           if target.startswith(f'{PACKAGE}.cli') and layer(source) != 4]
    assert not bad, bad


@pytest.mark.parametrize('name', sorted(n for n in package_modules() if layer(n) == 0))
def test_the_core_imports_no_ros(name):
    _, external = import_graph()
    bad = [f'{target} (line {line})' for target, line in sorted(external[name].items())
           if target.split('.')[0] in ROS_PACKAGES
           or target.split('.')[0].endswith(ROS_SUFFIXES)]
    assert not bad, f'{name} imports ROS: {bad}'


def _needs_a_line(path):
    """Every module but a package ``__init__`` that holds nothing but its docstring."""
    body = [node for node in ast.parse(path.read_text()).body
            if not (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant))]
    return path.name != '__init__.py' or bool(body)


def test_readme_architecture_lists_every_module_under_its_layer():
    text = (ROOT / 'README.md').read_text()
    section = text.split('\n## Architecture\n', 1)[1].split('\n## ', 1)[0]
    documented = {}
    for number, block in re.findall(r'^### Layer (\d): \w+\n(.*?)(?=^### |\Z)', section,
                                    flags=re.M | re.S):
        for path in re.findall(r'^- `([\w/]+\.py)`: \S', block, flags=re.M):
            assert path not in documented, f'{path} is listed twice'
            documented[path] = int(number)
    expected = {str(path.relative_to(ROOT)): layer(module_name(path))
                for path in package_modules().values() if _needs_a_line(path)}
    assert set(documented) == set(expected), (
        f'README lists modules that do not exist: {sorted(set(documented) - set(expected))}; '
        f'and lacks: {sorted(set(expected) - set(documented))}')
    wrong = {path: (documented[path], expected[path]) for path in expected
             if documented[path] != expected[path]}
    assert not wrong, f'README layer, actual layer: {wrong}'
