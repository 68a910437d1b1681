# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Plan offline, no ROS graph needed.

One solve of a shipped robot, a robot YAML or any revolute-joint URDF; the
human summary goes to stderr, ``--json`` prints :func:`~.output.summary_dict`.
"""

import argparse
import math
import time
from typing import List, Optional, TYPE_CHECKING, Union

from mctraj_planner.cli import output
from mctraj_planner.cli.arguments import add_goal_arguments
from mctraj_planner.cli.arguments import add_motion_arguments
from mctraj_planner.core import ipopt_options
from mctraj_planner.errors import ErrorCode
from mctraj_planner.errors import MctrajError

if TYPE_CHECKING:  # for the annotations only (the core loads when a verb runs)
    from mctraj_planner.core.mechanism import MechanismModel
    from mctraj_planner.core.solve import Planner
    from mctraj_planner.core.types import IterationInfo, PlanRequest, PlanResult


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``mctraj plan``."""
    parser.add_argument('--robot', help='shipped robot (acrobot, arm) or a robot YAML path')
    parser.add_argument('--urdf', help='any revolute-joint URDF, planned with default settings')
    parser.add_argument('--ee-link', help='end-effector link of --urdf')
    parser.add_argument('--ee-offset', nargs=3, type=float, default=None,
                        metavar=('X', 'Y', 'Z'),
                        help='end-effector point in the --ee-link frame, m')
    add_goal_arguments(parser)
    add_motion_arguments(parser)
    parser.add_argument('--gravity', type=float, default=None,
                        help='gravity magnitude along -z in m/s^2 (0 turns it off)')
    parser.add_argument('--hessian', choices=('exact', 'lbfgs'), default=None,
                        help='exact (default for maximal coordinates) or lbfgs (the only one, '
                        'and the default, for minimal coordinates)')
    parser.add_argument('--coordinates', choices=('maximal', 'minimal'), default='maximal',
                        help='formulation: link poses (default) or joint angles (the baseline)')
    parser.add_argument('--initial-guess', default='auto',
                        help='auto, paper, gravity_compensation, interpolation or rest_to_rest')
    parser.add_argument('--option', action='append', default=[], metavar='NAME=VALUE',
                        help='Ipopt option override (repeatable)')
    parser.add_argument('--mcap', metavar='FILE',
                        help='also write the solve log to this MCAP file')
    parser.add_argument('--verbose', action='store_true', help='print every Ipopt iteration')


def load_model(planner: 'Planner', robot: Optional[str], urdf: Optional[str],
               ee_link: Optional[str], ee_offset: Optional[List[float]]) -> 'MechanismModel':
    """
    Return the model that ``--robot`` or ``--urdf`` names, added to ``planner``.

    Raises
    ------
    MctrajError
        ``INVALID_REQUEST`` for a combination of flags that does not go
        together, ``UNKNOWN_ROBOT`` or a loader error otherwise.

    """
    from mctraj_planner.core import mechanism
    from mctraj_planner.core import settings as robot_settings

    if urdf:
        if not ee_link:
            raise MctrajError(ErrorCode.INVALID_REQUEST, '--urdf needs --ee-link')
        settings = robot_settings.default_settings(urdf)
        settings['ee_link'] = ee_link
        if ee_offset is not None:
            settings['ee_offset'] = list(ee_offset)
        model = mechanism.MechanismModel.from_urdf(urdf, settings)
    elif robot:
        if ee_link or ee_offset is not None:
            raise MctrajError(ErrorCode.INVALID_REQUEST, '--ee-link/--ee-offset go with --urdf')
        is_file = '/' in robot or robot.endswith(('.yaml', '.yml'))
        model = mechanism.load_robot(robot) if is_file else planner.robot(robot)
    else:
        raise MctrajError(ErrorCode.INVALID_REQUEST, 'give --robot NAME or --urdf FILE')
    planner.add_robot(model)
    return model


def _request(args, planner):
    from mctraj_planner.core import mechanism
    from mctraj_planner.core.types import PlanRequest
    import numpy as np

    model = load_model(planner, args.robot, args.urdf, args.ee_link, args.ee_offset)
    goal = args.goal if args.goal is not None else mechanism.default_goal(model)
    if goal is None:
        raise MctrajError(ErrorCode.INVALID_REQUEST,
                          f'robot {model.name!r} has no default goal: give --goal X Y Z')
    return model, PlanRequest(
        robot=model.name, goal_position=np.array(goal, dtype=float),
        goal_orientation=None if args.orientation is None else np.array(args.orientation),
        duration=args.duration, knots=args.knots, timeout=args.timeout,
        terminal=args.terminal, max_velocity_scaling=args.max_velocity_scaling,
        hessian=args.hessian or ('lbfgs' if args.coordinates == 'minimal' else 'exact'),
        coordinates=args.coordinates, initial_guess=args.initial_guess, gravity=args.gravity,
        options=ipopt_options.parse(args.option, field='--option'),
        solve_id=f'cli-{time.time_ns()}')


def human(result: 'PlanResult') -> str:
    """Return the human summary of a core result (three lines)."""
    s = result.stats
    head = 'OK' if result.success else result.code.name
    return (f'{result.robot}: {head} - {result.message}\n'
            f'  {s.iterations} iterations, {s.wall_time:.3f} s (build {s.time_build:.3f}, '
            f'guess {s.time_guess:.3f}, '
            f'callbacks {s.time_callbacks:.3f}, Ipopt {s.time_ipopt:.3f}); cost {s.cost:.6g}; '
            f'ee error {s.ee_error:.2e} m; max violation {s.max_violation:.1e}\n'
            f'  {s.n_variables} variables, {s.n_constraints} constraints, '
            f'nnz(jac) {s.nnz_jac}, nnz(hess) {s.nnz_hess}')


def _print_iteration(info):
    output.say(f'  iter {info.iteration:4d}  f {info.objective:12.6e}  inf_pr {info.inf_pr:.2e}'
               f'  inf_du {info.inf_du:.2e}  lg(mu) {math.log10(max(info.mu, 1e-300)):5.1f}'
               f'  alpha {info.alpha_pr:.2e}')


def write_mcap(path: str, request: 'PlanRequest', outcome: Union['PlanResult', MctrajError],
               model: 'MechanismModel', iterations: List['IterationInfo']) -> int:
    """Write one solve's log to ``path``; return 0, or 3 after saying why not."""
    from mctraj_planner.core import settings as robot_settings
    from mctraj_planner.log.plan_record import record_plan
    from mctraj_planner.log.writer import SolveLog

    try:
        with SolveLog.to_file(path) as log:
            log.add_robot(model.name, model.urdf, robot_settings.thaw(model.settings))
            record_plan(log, request, outcome, model=model, iterations=iterations)
            if log.last_error:
                raise OSError(log.last_error)
    except (OSError, MctrajError) as exc:
        output.say(f'mctraj plan: cannot write {path}: {exc}')
        return output.EXIT_ENVIRONMENT
    output.say(f'solve log written to {path}')
    return output.EXIT_OK


def _report_error(exc, json_out, robot=''):
    output.say(f'mctraj plan: {exc}')
    if json_out:
        output.print_json(output.summary_dict(exc, robot=robot))
    return output.exit_code(exc.code)


def main(args: argparse.Namespace) -> int:
    """Run ``mctraj plan``: exit 0 on success, 1 if the solve failed, 2 for bad input."""
    from mctraj_planner.core.solve import Planner

    planner = Planner()
    try:
        model, request = _request(args, planner)
    except MctrajError as exc:
        return _report_error(exc, args.json)
    iterations = []

    def on_iteration(info):
        iterations.append(info)
        if args.verbose:
            _print_iteration(info)

    try:
        outcome = planner.plan(request, on_iteration=on_iteration)
    except MctrajError as exc:
        outcome = exc
    if args.mcap:
        code = write_mcap(args.mcap, request, outcome, model, iterations)
        if code:
            return code
    if isinstance(outcome, MctrajError):
        return _report_error(outcome, args.json, robot=request.robot)
    output.say(human(outcome))
    if args.json:
        output.print_json(output.summary_dict(outcome))
    return output.EXIT_OK if outcome.success else output.EXIT_FAILED
