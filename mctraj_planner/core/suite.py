# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Real arms from ``example-robot-data``, planned as a user's URDF, with seeded goals.

The robot suite of issue 17 (Done when) and issue 9: serial arms shipped by
the pinned ``example-robot-data`` wheel (URDFs under its ``cmeel.prefix``
share folder), each loaded with :meth:`MechanismModel.from_urdf` and the
default settings of its URDF, as ``mctraj plan --urdf FILE`` does. The only
settings given are those a user of today's planner must give for that URDF
(:data:`ARMS`): a gripper's prismatic fingers locked, the end effector on the
flange instead of a finger, a start inside the limits where zero is not.

Goals are the end-effector positions of seeded random configurations within
the joint limits (reachable by construction; joints with ranges wider than
+-pi are drawn within +-pi so that a goal is not several turns away).
:func:`run` plans them and reports, per plan, the figures of issue 17: the
outcome, iterations, wall time, the fidelity figure, limit excesses and the
final speed.
"""

import dataclasses
import importlib.metadata
import pathlib

from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core import settings as robot_settings
from mctraj_planner.core.types import PlanRequest
import numpy as np

SUITE_SEED = 2026
DATA_DISTRIBUTION = 'example-robot-data'
DATA_ROBOTS = 'cmeel.prefix/share/example-robot-data/robots'

# name -> (URDF below DATA_ROBOTS, settings a user must give for it).
ARMS = {
    'ur3': ('ur_description/urdf/ur3_robot.urdf', {}),
    'ur5': ('ur_description/urdf/ur5_robot.urdf', {}),
    'ur10': ('ur_description/urdf/ur10_robot.urdf', {}),
    'xarm7': ('xarm_description/urdf/xarm7.urdf', {}),
    'panda': ('panda_description/urdf/panda.urdf',
              {'locked_joints': {'panda_finger_joint1': 0.0, 'panda_finger_joint2': 0.0},
               'ee_link': 'panda_link8', 'start': {'panda_joint4': -1.5708}}),
    'z1': ('z1_description/urdf/z1.urdf',
           {'locked_joints': {'jointGripper': 0.0}, 'ee_link': 'link06'}),
    'so101': ('so_arm_description/urdf/so101.urdf',
              {'locked_joints': {'gripper': 0.0}, 'ee_link': 'gripper_link'}),
}


def data_dir():
    """Return the folder of ``example-robot-data``'s robots (installed by ``make setup``)."""
    dist = importlib.metadata.distribution(DATA_DISTRIBUTION)
    return pathlib.Path(dist.locate_file(DATA_ROBOTS))


def load_arm(name):
    """
    Load a suite arm as a user's URDF: default settings plus :data:`ARMS`' few keys.

    Parameters
    ----------
    name : str
        A key of :data:`ARMS`.

    Returns
    -------
    MechanismModel

    """
    path, given = ARMS[name]
    urdf = data_dir() / path
    settings = robot_settings.default_settings(urdf)
    for joint in given.get('locked_joints', {}):
        settings['start'].pop(joint, None)
        if joint in settings['actuated_joints']:
            settings['actuated_joints'].remove(joint)
    for key, value in given.items():
        if key == 'start':
            settings['start'].update(value)
        else:
            settings[key] = value
    settings['name'] = name
    return mechanism.MechanismModel.from_urdf(urdf, settings)


def random_configurations(model, count, rng):
    """
    Seeded configurations within the joint limits (wide ranges within +-pi); (count, nj).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    count : int
        How many.
    rng : numpy.random.Generator
        The random source.

    """
    lo = np.maximum(np.where(np.isfinite(model.lower), model.lower, -np.pi), -np.pi)
    hi = np.minimum(np.where(np.isfinite(model.upper), model.upper, np.pi), np.pi)
    return rng.uniform(lo, hi, size=(count, model.nj))


def random_goals(model, count, seed=SUITE_SEED):
    """End-effector positions of :func:`random_configurations`; (count, 3)."""
    theta = random_configurations(model, count, np.random.default_rng(seed))
    return kinematics.end_effector_position(model, kinematics.forward_kinematics(model, theta))


@dataclasses.dataclass
class SuitePlan:
    """One planned goal of the suite and its figures."""

    robot: str
    goal: np.ndarray
    result: object

    def row(self):
        """Return the figures as a plain dict (for tables and JSON)."""
        r = self.result
        v = r.validation
        return {'robot': self.robot, 'goal': [round(float(g), 4) for g in self.goal],
                'status': r.code.name, 'iterations': r.stats.iterations,
                'wall_time_s': round(r.stats.wall_time, 3), 'fidelity': r.stats.fidelity,
                'position_excess': v.position_excess, 'velocity_excess': v.velocity_excess,
                'effort_excess': v.effort_excess, 'final_speed': v.final_speed,
                'failures': list(v.failures)}


def run(planner, names=None, goals_per_robot=5, seed=SUITE_SEED, terminal='', timeout=0.0):
    """
    Plan seeded goals for suite arms with default settings.

    Parameters
    ----------
    planner : Planner
        The planner (arms are added to it).
    names : sequence of str, optional
        Keys of :data:`ARMS`; default all.
    goals_per_robot : int
        Goals per arm.
    seed : int
        Seed of the goals (the same seed gives the same goals).
    terminal : str
        Request field (``''``: the settings' default, rest).
    timeout : float
        Request timeout (0: default).

    Returns
    -------
    list of SuitePlan

    """
    plans = []
    for name in names or ARMS:
        model = load_arm(name)
        planner.add_robot(model)
        for i, goal in enumerate(random_goals(model, goals_per_robot, seed)):
            result = planner.plan(PlanRequest(robot=name, goal_position=goal, terminal=terminal,
                                              timeout=timeout, solve_id=f'suite-{name}-{i}'))
            plans.append(SuitePlan(name, goal, result))
    return plans


KNOT_FACTORS = (0.5, 1.0, 2.0)
SHIPPED = ('acrobot', 'arm')


def _figures(result):
    s = result.stats
    return {'status': result.code.name, 'iterations': s.iterations,
            'wall_time_s': round(s.wall_time, 3), 'cost': s.cost, 'fidelity': s.fidelity,
            'final_speed': result.validation.final_speed, 'knots': int(result.times.size)}


def shipped_figures(planner, robots=SHIPPED, factors=KNOT_FACTORS, timeout=0.0):
    """
    Figures of issue 17 for the shipped robots at their default goals.

    Each robot in both terminal modes at its default knots (iterations, wall
    time, fidelity), then the fidelity figure at rest with ``factor * (N - 1) + 1``
    knots for each of ``factors`` (0.5x, 1x, 2x the default intervals, the same
    horizon).

    Parameters
    ----------
    planner : Planner
        The planner.
    robots : sequence of str
        Shipped robot names.
    factors : sequence of float
        Knot-interval factors of the fidelity study.
    timeout : float
        Request timeout of every solve (0: the default).

    Returns
    -------
    dict
        ``{robot: {'rest': figures, 'free': figures, 'knots': {N: figures}}}``.

    """
    out = {}
    for robot in robots:
        model = planner.robot(robot)
        goal = mechanism.default_goal(model)
        entry = {}
        for terminal in ('rest', 'free'):
            entry[terminal] = _figures(planner.plan(PlanRequest(
                robot=robot, goal_position=goal, terminal=terminal, timeout=timeout,
                solve_id=f'figures-{robot}-{terminal}')))
        base = int(model.settings['knots']) - 1
        entry['knots'] = {}
        for factor in factors:
            knots = int(round(factor * base)) + 1
            entry['knots'][knots] = _figures(planner.plan(PlanRequest(
                robot=robot, goal_position=goal, knots=knots, terminal='rest',
                timeout=timeout, solve_id=f'figures-{robot}-{knots}')))
        out[robot] = entry
    return out
