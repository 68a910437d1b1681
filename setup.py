# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""Install the mctraj_planner ament_python package."""

import os
from xml.etree import ElementTree

from setuptools import find_packages
from setuptools import setup

package_name = 'mctraj_planner'
here = os.path.dirname(os.path.abspath(__file__))


def package_version():
    """Return the version declared in package.xml, the single source of truth."""
    root = ElementTree.parse(os.path.join(here, 'package.xml')).getroot()
    return root.findtext('version').strip()


def config_data_files():
    """List config/ recursively as (share/<pkg>/<dir>, [files]) pairs for data_files."""
    entries = []
    for dirpath, dirnames, filenames in os.walk(os.path.join(here, 'config')):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith('.'))
        files = sorted(
            os.path.relpath(os.path.join(dirpath, name), here)
            for name in filenames if not name.startswith('.'))
        if files:
            rel_dir = os.path.relpath(dirpath, here)
            entries.append((os.path.join('share', package_name, rel_dir), files))
    return entries


setup(
    name=package_name,
    version=package_version(),
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{package_name}']),
        (f'share/{package_name}', ['package.xml']),
        (f'share/{package_name}/launch', ['launch/planner.launch.py']),
        *config_data_files(),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='The mctraj_planner authors',
    maintainer_email='mctraj@example.com',
    description='Maximal-coordinate trajectory optimisation with Ipopt as a ROS 2 planner.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            f'planner_node = {package_name}.ros.node:main',
            f'mctraj = {package_name}.cli:main',
        ],
    },
)
