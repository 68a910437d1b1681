# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""Arguments shared by several verbs, and the split of ``--ros-args`` sections."""

import argparse
from typing import List, Optional, Sequence, Tuple

ROS_ARGS = '--ros-args'
ROS_ARGS_END = '--'


def split_ros_args(argv: List[str]) -> Tuple[List[str], List[str]]:
    """
    Split a command line into the verb's own arguments and the ROS arguments.

    As rcl reads them: every ``--ros-args`` opens a section of ROS arguments
    that runs to the next ``--`` (which ends it and is dropped) or to the end
    of the line; there can be several sections. A ``--`` outside a section is
    the verb's own (argparse's end of options).

    Parameters
    ----------
    argv : list of str
        The command line after the program name.

    Returns
    -------
    user_argv : list of str
        Everything outside the sections, in order, for argparse.
    ros_argv : list of str
        ``['--ros-args', *tokens]`` with the tokens of all sections, or ``[]``
        if there is none; what ``rclpy.init(args=...)`` is given.

    """
    user, ros, inside, seen = [], [], False, False
    for token in argv:
        if inside:
            if token == ROS_ARGS_END:
                inside = False
            elif token != ROS_ARGS:
                ros.append(token)
        elif token == ROS_ARGS:
            inside = seen = True
        else:
            user.append(token)
    return user, ([ROS_ARGS, *ros] if seen else [])


def add_goal_arguments(parser: argparse.ArgumentParser) -> None:
    """
    Add the goal and horizon arguments of ``plan``, ``goal`` and ``call``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The verb's parser; ``--json`` is added too.

    """
    parser.add_argument('--xyz', '--goal', dest='goal', nargs=3, type=float,
                        metavar=('X', 'Y', 'Z'),
                        help='end-effector goal position in the planning frame, m')
    parser.add_argument('--orientation', nargs=4, type=float, metavar=('W', 'X', 'Y', 'Z'),
                        help='also constrain the end-effector attitude (scalar-first quaternion)')
    parser.add_argument('--duration', type=float, default=0.0,
                        help='horizon in s (0: robot default)')
    parser.add_argument('--knots', type=int, default=0, help='number of knots (0: robot default)')
    parser.add_argument('--timeout', type=float, default=0.0,
                        help='solve time limit in s (0: default)')
    add_json_argument(parser)


def add_motion_arguments(parser: argparse.ArgumentParser) -> None:
    """
    Add the request fields of ``plan`` and ``call`` that a topic goal cannot carry.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The verb's parser.

    """
    parser.add_argument('--terminal', choices=('rest', 'free'), default='',
                        help='reach the goal at rest (every link still at the end) or with a '
                        "free final velocity (default: the robot's setting, rest unless its "
                        'settings say free)')
    parser.add_argument('--max-velocity-scaling', type=float, default=0.0, metavar='S',
                        help='factor in (0, 1] on the URDF velocity limits (0: 1)')


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--json`` (one JSON object on stdout)."""
    parser.add_argument('--json', action='store_true', help='print one JSON object on stdout')


def add_planner_arguments(parser: argparse.ArgumentParser) -> None:
    """Add what ``goal`` and ``call`` need to find a planner node."""
    parser.add_argument('--robot', required=True)
    add_goal_arguments(parser)
    parser.add_argument('--frame', default='', help='goal frame_id (empty: planning frame)')
    parser.add_argument('--node', default='/mctraj_planner', help='planner node name')
    parser.add_argument('--wait', type=float, default=60.0,
                        help='how long to wait for the planner, s')


def goal_position(robot: str, goal: Optional[Sequence[float]]) -> Optional[List[float]]:
    """
    Return the goal given, else the shipped robot's default goal.

    Parameters
    ----------
    robot : str
        Robot name, looked up among the shipped robots when ``goal`` is None.
    goal : sequence of 3 float or None
        ``--xyz``.

    Returns
    -------
    list of 3 float or None
        None if no goal was given and the robot has no shipped default.

    """
    if goal is not None:
        return [float(v) for v in goal]
    from mctraj_planner.core import mechanism
    from mctraj_planner.errors import MctrajError
    try:
        default = mechanism.default_goal(mechanism.load_robot(robot))
    except MctrajError:
        return None
    return None if default is None else default.tolist()
