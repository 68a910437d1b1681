# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The ``mctraj`` command: plan, bench, goal, call, replay, demo.

``--json`` prints exactly one JSON object on stdout; human-readable text goes
to stderr. Exit codes: 0 ok; 1 the solve ran but failed; 2 usage or input
error (argparse's own code); 3 environment (no graph, no service, I/O).
Only ``goal``, ``call``, ``demo`` and ``replay --publish`` import rclpy, lazily,
after ``remove_ros_args``.
"""

import argparse
import importlib
import sys

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_ENVIRONMENT = 3

# Subcommand -> 'module:function'; each function takes the parsed args and
# returns an exit code. Modules are imported only when their command runs.
COMMANDS = {
    'plan': 'mctraj_planner.core.plan_cli:run_plan',
    'bench': 'mctraj_planner.core.plan_cli:run_bench',
    'goal': 'mctraj_planner.ros.client:run_goal',
    'call': 'mctraj_planner.ros.client:run_call',
    'demo': 'mctraj_planner.ros.client:run_demo',
    'replay': 'mctraj_planner.log.replay:run_replay',
}


def _add_goal_args(p, required=False):
    p.add_argument('--xyz', '--goal', dest='goal', nargs=3, type=float, metavar=('X', 'Y', 'Z'),
                   required=required, help='end-effector goal position in the planning frame, m')
    p.add_argument('--orientation', nargs=4, type=float, metavar=('W', 'X', 'Y', 'Z'),
                   help='also constrain the end-effector attitude (scalar-first quaternion)')
    p.add_argument('--duration', type=float, default=0.0, help='horizon in s (0: robot default)')
    p.add_argument('--knots', type=int, default=0, help='number of knots (0: robot default)')
    p.add_argument('--timeout', type=float, default=0.0, help='solve time limit in s (0: default)')
    p.add_argument('--json', action='store_true', help='print one JSON object on stdout')


def build_parser():
    """Return the argparse parser of ``mctraj`` (one subparser per command)."""
    parser = argparse.ArgumentParser(
        prog='mctraj', description='Maximal-coordinate trajectory optimisation planner.')
    sub = parser.add_subparsers(dest='command', required=True)

    p = sub.add_parser('plan', help='plan offline, no ROS graph needed')
    p.add_argument('--robot', help='shipped robot (acrobot, arm) or a robot YAML path')
    p.add_argument('--urdf', help='any revolute-joint URDF, planned with default settings')
    p.add_argument('--ee-link', help='end-effector link of --urdf')
    p.add_argument('--ee-offset', nargs=3, type=float, default=None, metavar=('X', 'Y', 'Z'),
                   help='end-effector point in the --ee-link frame, m')
    _add_goal_args(p)
    p.add_argument('--gravity', type=float, default=None,
                   help='gravity magnitude along -z in m/s^2 (0 turns it off)')
    p.add_argument('--hessian', choices=('exact', 'lbfgs'), default=None,
                   help='exact (default for maximal coordinates) or lbfgs (the only one, and '
                   'the default, for minimal coordinates)')
    p.add_argument('--coordinates', choices=('maximal', 'minimal'), default='maximal',
                   help='formulation: link poses (default) or joint angles (the baseline)')
    p.add_argument('--initial-guess', default='auto',
                   help='auto, paper, gravity_compensation or interpolation')
    p.add_argument('--option', action='append', default=[], metavar='NAME=VALUE',
                   help='Ipopt option override (repeatable)')
    p.add_argument('--mcap', metavar='FILE', help='also write the solve log to this MCAP file')
    p.add_argument('--verbose', action='store_true', help='print every Ipopt iteration')

    p = sub.add_parser('bench', help='benchmark the paper problems and print figures')
    p.add_argument('--robot', action='append', choices=('acrobot', 'arm', 'arm_nograv'),
                   help='problems to run (repeatable; default all)')
    p.add_argument('--repeat', type=int, default=3, help='solves per problem (median reported)')
    p.add_argument('--hessian', choices=('exact', 'lbfgs'), default='exact')
    p.add_argument('--json', action='store_true')

    for name, text in (('goal', 'publish a goal on ~/<robot>/goal and wait for the plan'),
                       ('call', 'call the ~/plan service and print the summary')):
        p = sub.add_parser(name, help=text)
        p.add_argument('--robot', required=True)
        _add_goal_args(p)
        p.add_argument('--frame', default='', help='goal frame_id (empty: planning frame)')
        p.add_argument('--node', default='/mctraj_planner', help='planner node name')
        p.add_argument('--wait', type=float, default=60.0,
                       help='how long to wait for the planner, s')

    p = sub.add_parser('demo', help='the main job: start the node, plan both robots via ~/plan')
    p.add_argument('--params-file', help='node parameters (default: the shipped planner.yaml)')
    p.add_argument('--json', action='store_true')

    p = sub.add_parser('replay', help='list, republish, re-solve or plot logged solves')
    p.add_argument('files', nargs='+', metavar='FILE')
    p.add_argument('--publish', action='store_true', help='replay the topics onto ROS')
    p.add_argument('--rate', type=float, default=1.0, help='playback rate for --publish')
    p.add_argument('--resolve', action='store_true',
                   help='re-run every logged request and report differences')
    p.add_argument('--plots', metavar='DIR', help='write convergence/torque/path PNGs here')
    p.add_argument('--cost-rtol', type=float, default=1e-3,
                   help='--resolve: allowed relative cost difference')
    p.add_argument('--traj-atol', type=float, default=1e-3,
                   help='--resolve: allowed max joint-angle difference, rad')
    p.add_argument('--iter-tol', type=int, default=10,
                   help='--resolve: allowed iteration-count difference')
    p.add_argument('--json', action='store_true')
    return parser


def main(argv=None):
    """Entry point of ``mctraj``; returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    # Strip --ros-args ... so that argparse never sees them; rclpy gets argv whole.
    user_argv = argv
    if '--ros-args' in argv:
        user_argv = argv[:argv.index('--ros-args')]
    args = build_parser().parse_args(user_argv)
    args.ros_argv = argv
    module_name, func_name = COMMANDS[args.command].split(':')
    func = getattr(importlib.import_module(module_name), func_name)
    return int(func(args))


if __name__ == '__main__':
    sys.exit(main())
