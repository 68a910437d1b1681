# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""Packaging: manifests, console scripts, and what an install puts in share/."""

from importlib import metadata
import os
from pathlib import Path
import shutil
import subprocess
import sys

from catkin_pkg.package import parse_package
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = 'mctraj_planner'

# What setup.py needs to build the package, copied to a scratch tree so that
# the install test leaves no build/ or egg-info behind in the checkout.
SOURCE_ITEMS = ('setup.py', 'setup.cfg', 'package.xml', 'resource', 'config', 'launch',
                PACKAGE)


def config_files(config_dir):
    """Return the files under ``config_dir`` as sorted POSIX paths relative to it."""
    return sorted(
        path.relative_to(config_dir).as_posix()
        for path in config_dir.rglob('*')
        if path.is_file() and not path.name.startswith('.'))


def test_planner_manifest():
    package = parse_package(str(ROOT))
    assert package.name == PACKAGE
    assert package.package_format == 3
    assert package.get_build_type() == 'ament_python'
    exec_depends = {dep.name for dep in package.exec_depends}
    required = {'rclpy', 'std_msgs', 'geometry_msgs', 'sensor_msgs', 'trajectory_msgs',
                'visualization_msgs', 'mctraj_msgs', 'python3-numpy', 'python3-scipy',
                'action_msgs', 'diagnostic_msgs', 'launch', 'launch_ros'}
    assert required <= exec_depends, f'missing exec_depend: {sorted(required - exec_depends)}'
    import mctraj_planner
    assert mctraj_planner.__version__ == package.version, \
        'package.xml and mctraj_planner.__version__ disagree'


def test_msgs_manifest():
    package = parse_package(str(ROOT / 'msg_defs'))
    assert package.name == 'mctraj_msgs'
    assert package.package_format == 3
    assert package.get_build_type() == 'ament_cmake'
    assert 'rosidl_interface_packages' in {group.name for group in package.member_of_groups}
    assert 'rosidl_default_generators' in {dep.name for dep in package.buildtool_depends}
    assert 'rosidl_default_runtime' in {dep.name for dep in package.exec_depends}
    depends = {dep.name for dep in package.build_depends}
    assert {'builtin_interfaces', 'geometry_msgs', 'sensor_msgs', 'std_msgs',
            'trajectory_msgs'} <= depends


def test_console_scripts_declared():
    distribution = metadata.distribution(PACKAGE)
    scripts = {entry.name: entry.value for entry in distribution.entry_points
               if entry.group == 'console_scripts'}
    assert scripts == {
        'planner_node': 'mctraj_planner.ros.node:main',
        'mctraj': 'mctraj_planner.cli:main',
    }


def test_ament_index_finds_both_packages():
    from ament_index_python.packages import get_package_share_directory

    planner_share = Path(get_package_share_directory(PACKAGE))
    assert (planner_share / 'package.xml').is_file()
    assert (planner_share / 'launch' / 'planner.launch.py').is_file()
    assert (Path(get_package_share_directory('mctraj_msgs')) / 'package.xml').is_file()


def test_install_puts_manifest_and_config_in_share(tmp_path):
    """A real (non-editable) install, as colcon runs it, exercises data_files."""
    source = tmp_path / 'src'
    source.mkdir()
    for item in SOURCE_ITEMS:
        origin = ROOT / item
        if origin.is_dir():
            shutil.copytree(origin, source / item,
                            ignore=shutil.ignore_patterns('__pycache__', '*.egg-info'))
        elif origin.exists():
            shutil.copy2(origin, source / item)
    prefix = tmp_path / 'install'
    result = subprocess.run(
        [sys.executable, 'setup.py', '--quiet', 'install', f'--prefix={prefix}',
         '--single-version-externally-managed', f'--record={tmp_path / "record.txt"}'],
        cwd=source, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, f'setup.py install failed:\n{result.stderr}'

    share = prefix / 'share' / PACKAGE
    assert (share / 'package.xml').read_bytes() == (ROOT / 'package.xml').read_bytes()
    marker = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / PACKAGE
    assert marker.is_file()
    expected = config_files(ROOT / 'config')
    if not expected:
        pytest.fail('config/ holds no files, so there is nothing to install')
    assert (share / 'config').is_dir()
    assert config_files(share / 'config') == expected
    launch = share / 'launch' / 'planner.launch.py'
    assert launch.read_bytes() == (ROOT / 'launch' / 'planner.launch.py').read_bytes()
    for script in ('planner_node', 'mctraj'):
        assert (prefix / 'lib' / PACKAGE / script).is_file(), \
            f'{script} is not in lib/{PACKAGE}, where ros2 run looks'


@pytest.mark.ros
def test_venv_needs_nothing_sourced(tmp_path):
    """In the project venv, rclpy and mctraj_msgs work from an empty environment."""
    if not (Path(sys.prefix) / 'lib' / 'python3.11' / 'site-packages' / 'mctraj_env.pth').exists():
        pytest.skip('not the venv made by `make setup` (e.g. a colcon workspace)')
    code = '\n'.join([
        'from ament_index_python.packages import get_package_share_directory',
        'from mctraj_msgs.msg import LinkTrajectory',
        'import rclpy',
        'from rclpy.context import Context',
        'context = Context()',
        'rclpy.init(context=context)',
        "node = rclpy.create_node('mctraj_env_probe', context=context)",
        "node.create_publisher(LinkTrajectory, 'probe', 1)",
        'node.destroy_node()',
        'rclpy.try_shutdown(context=context)',
        "print(get_package_share_directory('mctraj_planner'))",
    ])
    clean_env = {'PATH': '/usr/bin:/bin', 'HOME': str(tmp_path),
                 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                 'ROS_DOMAIN_ID': os.environ.get('ROS_DOMAIN_ID', '73')}
    result = subprocess.run([sys.executable, '-c', code], cwd=tmp_path, env=clean_env,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, f'failed with nothing sourced:\n{result.stderr}'
    assert result.stdout.strip() == str(Path(sys.prefix) / 'share' / PACKAGE)
    for script in ('mctraj', 'planner_node'):
        assert os.access(Path(sys.prefix) / 'bin' / script, os.X_OK), f'no .venv/bin/{script}'


def _venv_mtimes(venv):
    """Return path -> mtime_ns of what ``make setup`` writes: stamps, scripts, libraries."""
    site = venv / 'lib' / 'python3.11' / 'site-packages'
    paths = [*venv.iterdir(), *(venv / 'bin').iterdir(), *(venv / 'lib').glob('*.so'),
             *site.glob('mctraj_env.*'), *site.glob('__editable__*mctraj_planner*'),
             *(venv / 'share' / PACKAGE).iterdir()]
    return {str(path): path.lstat().st_mtime_ns for path in paths}


def test_second_make_setup_does_nothing():
    """
    On a set-up tree ``make setup`` is a no-op: ``make -q`` says so and a real run writes nothing.

    The README promises that a second ``make setup`` does nothing and needs
    no network: ``pip`` is given no index (it would fail at once instead of
    downloading), and the modification times of the stamps, scripts and
    libraries of ``.venv`` must not change.
    """
    venv = ROOT / '.venv'
    if Path(sys.prefix).resolve() != venv.resolve():
        pytest.skip('not the venv made by `make setup` (e.g. a colcon workspace)')
    make = shutil.which('make')
    assert make, 'make is not installed'
    # A `make test` parent passes its flags and variables down; this must be a plain run.
    env = {key: value for key, value in os.environ.items()
           if key not in ('MAKEFLAGS', 'MFLAGS', 'MAKELEVEL', 'MAKEOVERRIDES')}
    env.update(PIP_NO_INDEX='1', PIP_CONFIG_FILE=os.devnull)
    before = _venv_mtimes(venv)
    query = subprocess.run([make, '-q', 'setup'], cwd=ROOT, env=env, capture_output=True,
                           text=True, timeout=120)
    assert query.returncode == 0, f'make -q setup: exit {query.returncode} (not up to date)'
    again = subprocess.run([make, 'setup'], cwd=ROOT, env=env, capture_output=True, text=True,
                           timeout=120)
    assert again.returncode == 0, again.stderr
    assert "Nothing to be done for 'setup'" in again.stdout, again.stdout
    assert _venv_mtimes(venv) == before


def test_make_test_fails_when_pytest_collects_nothing():
    """README: pytest exiting with "no tests collected" (its exit 5) makes ``make test`` fail."""
    venv = ROOT / '.venv'
    if Path(sys.prefix).resolve() != venv.resolve():
        pytest.skip('not the venv made by `make setup` (e.g. a colcon workspace)')
    env = {key: value for key, value in os.environ.items()
           if key not in ('MAKEFLAGS', 'MFLAGS', 'MAKELEVEL', 'MAKEOVERRIDES')}
    env.update(PIP_NO_INDEX='1', PIP_CONFIG_FILE=os.devnull)
    run = subprocess.run([shutil.which('make'), 'test',
                          'PYTEST_ARGS=test/test_copyright.py -q -k no_test_has_this_name'],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode != 0, run.stdout
    assert 'error: pytest collected no tests' in run.stderr, run.stderr
