# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
List, republish, re-solve or plot logged solves.

The handler is still :func:`mctraj_planner.log.replay.run_replay` until the
replay verb moves here (issue 16, log part).
"""

import argparse

from mctraj_planner.cli.arguments import add_json_argument


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``mctraj replay``."""
    parser.add_argument('files', nargs='+', metavar='FILE')
    parser.add_argument('--publish', action='store_true', help='replay the topics onto ROS')
    parser.add_argument('--rate', type=float, default=1.0, help='playback rate for --publish')
    parser.add_argument('--resolve', action='store_true',
                        help='re-run every logged request and report differences')
    parser.add_argument('--plots', metavar='DIR', help='write convergence/torque/path PNGs here')
    parser.add_argument('--cost-rtol', type=float, default=1e-3,
                        help='--resolve: allowed relative cost difference')
    parser.add_argument('--traj-atol', type=float, default=1e-3,
                        help='--resolve: allowed max joint-angle difference, rad')
    parser.add_argument('--iter-tol', type=int, default=10,
                        help='--resolve: allowed iteration-count difference')
    add_json_argument(parser)


def main(args: argparse.Namespace) -> int:
    """Run ``mctraj replay``."""
    from mctraj_planner.log.replay import run_replay

    return run_replay(args)
