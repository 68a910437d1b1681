# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The n-link chains of the scaling suite: solid cylinders in a row, as URDF text.

:func:`chain_urdf` writes a chain of ``links`` equal cylinders whose joint
axes alternate between y and x, so that it moves in space; the suite plans
it as a user's URDF (:func:`mctraj_planner.core.comparison_jobs.chain_model`).
"""

import math

from mctraj_planner.errors import ErrorCode, MctrajError

CHAIN_LENGTH = 1.0
CHAIN_RADIUS = 0.02
CHAIN_DENSITY = 2700.0
CHAIN_EFFORT = 50.0


def chain_urdf(links: int, length: float = CHAIN_LENGTH, radius: float = CHAIN_RADIUS,
               density: float = CHAIN_DENSITY, effort: float = CHAIN_EFFORT) -> str:
    """
    URDF text of an n-link chain of solid cylinders (the scaling suite's robots).

    Link i has length ``length / links`` along its z axis, joint i sits at its
    parent's tip, and the axes alternate between y and x so that the chain
    moves in space. Every joint is revolute within +-pi and actuated within
    ``effort``. The end effector is the last link's tip, ``(0, 0, l)`` in its
    frame.

    Parameters
    ----------
    links : int
        Number of links, >= 1.
    length, radius, density, effort : float
        Total length (m), cylinder radius (m), density (kg/m^3), effort limit (N m).

    Returns
    -------
    str

    """
    links = int(links)
    if links < 1:
        raise MctrajError(ErrorCode.INVALID_REQUEST, f'a chain needs >= 1 link, got {links}',
                          field='links')
    seg = length / links
    mass = math.pi * radius ** 2 * seg * density
    ixx = mass * (3 * radius ** 2 + seg ** 2) / 12.0
    izz = mass * radius ** 2 / 2.0
    parts = ['<?xml version="1.0"?>', f'<robot name="chain{links}">', '  <link name="world"/>']
    for i in range(1, links + 1):
        parent = 'world' if i == 1 else f'link{i - 1}'
        z = 0.0 if i == 1 else seg
        axis = '0 1 0' if i % 2 else '1 0 0'
        parts += [
            f'  <joint name="joint{i}" type="revolute">',
            f'    <parent link="{parent}"/>', f'    <child link="link{i}"/>',
            f'    <origin xyz="0 0 {z!r}" rpy="0 0 0"/>', f'    <axis xyz="{axis}"/>',
            f'    <limit lower="{-math.pi!r}" upper="{math.pi!r}" effort="{effort!r}" '
            'velocity="100.0"/>',
            '  </joint>',
            f'  <link name="link{i}">', '    <inertial>',
            f'      <origin xyz="0 0 {seg / 2.0!r}" rpy="0 0 0"/>',
            f'      <mass value="{mass!r}"/>',
            f'      <inertia ixx="{ixx!r}" iyy="{ixx!r}" izz="{izz!r}" ixy="0" ixz="0" '
            'iyz="0"/>',
            '    </inertial>', '  </link>']
    parts.append('</robot>')
    return '\n'.join(parts) + '\n'
