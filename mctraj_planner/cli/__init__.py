# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The ``mctraj`` command: one module per verb, as ros2cli's verbs are laid out.

Each verb module (:data:`VERBS`) has a docstring whose first line is its help,
``add_arguments(parser)`` and ``main(args) -> int`` (the exit code, see
:mod:`mctraj_planner.cli.output`). The verbs hand off to library functions
that take explicit parameters. Only ``goal``, ``call``, ``demo``, ``stress`` and
``replay --publish`` import rclpy, inside ``main``; the ROS arguments
(``--ros-args ... [--]``) never reach argparse and go to rclpy whole.
"""

import argparse
import importlib
import sys
from typing import List, Optional

from mctraj_planner.cli.arguments import split_ros_args

VERBS = ('plan', 'bench', 'goal', 'call', 'demo', 'replay', 'stress')


def _verb_module(name):
    return importlib.import_module(f'{__name__}.{name}')


def build_parser() -> argparse.ArgumentParser:
    """Return the argparse parser of ``mctraj`` (one subparser per verb)."""
    parser = argparse.ArgumentParser(
        prog='mctraj', description='Maximal-coordinate trajectory optimisation planner.')
    sub = parser.add_subparsers(dest='command', required=True)
    for name in VERBS:
        module = _verb_module(name)
        verb = sub.add_parser(name, help=module.__doc__.strip().splitlines()[0].rstrip('.'))
        module.add_arguments(verb)
        verb.set_defaults(verb_main=module.main)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """
    Run ``mctraj`` (the console script and ``python3 -m mctraj_planner``).

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name; ``sys.argv[1:]`` if None.

    Returns
    -------
    int
        The exit code (argparse's usage errors exit 2 by ``SystemExit``).

    """
    argv = sys.argv[1:] if argv is None else [str(arg) for arg in argv]
    user_argv, ros_argv = split_ros_args(argv)
    args = build_parser().parse_args(user_argv)
    args.ros_argv = ros_argv
    return int(args.verb_main(args))
