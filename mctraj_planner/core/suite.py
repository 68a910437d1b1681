# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The robot suite (issue 9): real arms planned as a user's URDF, with seeded goals.

Every fixed-base serial arm shipped by the pinned ``example-robot-data`` wheel
(URDFs under its ``cmeel.prefix`` share folder), the shipped arm's URDF and
``test/data/chain5.urdf``, each loaded with :meth:`MechanismModel.from_urdf`
and the default settings of its URDF alone (:data:`ARMS` holds paths only: no
per-robot setting). The defaults pick the end effector (the deepest revolute
joint off any gripper), lock what is off the chain to it (a gripper's joints:
the model's ``auto_locked``, reported per robot) and start at zero (mid-range
for a joint whose limits exclude zero).

Goals (:func:`suite_goals`) are forward kinematics of seeded configurations
within the joint limits, so reachable by construction, drawn from a seeded
pool per robot: most at random, some the farthest from the first joint (near
the workspace boundary), some with the smallest singular value of the
end-effector position Jacobian (near singular), and some with the end-effector
attitude imposed too (:data:`GOAL_PATTERN`). :func:`run` plans them and
:func:`table` summarises them per robot: DOF, variables, success rate,
median/p90/max iterations and wall time, time per iteration, factorizations
per iteration, and why the failures failed.
"""

import dataclasses
import importlib.metadata
import pathlib
import statistics
from typing import Callable, Dict, List, Mapping, Optional, Sequence
import zlib

from mctraj_planner.core import bench
from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core.request_limits import MAX_TIMEOUT
from mctraj_planner.core.solve import Planner
from mctraj_planner.core.types import PlanRequest, PlanResult
import numpy as np

SUITE_SEED = 2026
DEFAULT_GOALS = 20
DATA_DISTRIBUTION = 'example-robot-data'
DATA_ROBOTS = 'cmeel.prefix/share/example-robot-data/robots'
REPO = pathlib.Path(__file__).resolve().parents[2]

# name -> URDF: below DATA_ROBOTS, or ('repo', path in this repository). Every fixed-base serial
# arm of example-robot-data 6.0.0 with an actuated revolute chain, one file per arm (the UR
# *_joint_limited, *_gripper and bare ur3.urdf files repeat the same arms); the data's
# double_pendulum is left out (no actuated joint: effort limits 0), as are its legged robots,
# humanoids, hands, flying bases and the dual-arm Baxter (not serial arms).
ARMS = {
    'ur3': 'ur_description/urdf/ur3_robot.urdf',
    'ur5': 'ur_description/urdf/ur5_robot.urdf',
    'ur10': 'ur_description/urdf/ur10_robot.urdf',
    'panda': 'panda_description/urdf/panda.urdf',
    'xarm7': 'xarm_description/urdf/xarm7.urdf',
    'kinova': 'kinova_description/robots/kinova.urdf',
    'z1': 'z1_description/urdf/z1.urdf',
    'so100': 'so_arm_description/urdf/so100.urdf',
    'so101': 'so_arm_description/urdf/so101.urdf',
    'talos_left_arm': 'talos_data/robots/talos_left_arm.urdf',
    'finger_edu': 'finger_edu_description/robots/finger_edu.urdf',
    'twodof': 'asr_twodof_description/urdf/TwoDofs.urdf',
    'arm': ('repo', 'config/robots/arm.urdf'),
    'chain5': ('repo', 'test/data/chain5.urdf'),
}

# Goal kinds, repeated in this order: 20 goals are 12 random, 4 with orientation, 2 near the
# workspace boundary, 2 near a singular configuration.
GOAL_PATTERN = ('random', 'orientation', 'boundary', 'random', 'singular',
                'random', 'orientation', 'random', 'random', 'random')
POOL = 200  # configurations drawn per robot, from which the boundary and singular goals come
# Per-solve limit in s of CPU time (Ipopt's max_cpu_time, so that the load of a shared machine
# does not decide which goals succeed; the wall limit is request_limits.MAX_TIMEOUT). 40x the
# target median of 1.5 s, and above max_iter (1000) iterations of the largest suite arm on an
# idle core.
SUITE_CPU_LIMIT = 60.0


def data_dir() -> pathlib.Path:
    """Return the folder of ``example-robot-data``'s robots (installed by ``make setup``)."""
    dist = importlib.metadata.distribution(DATA_DISTRIBUTION)
    return pathlib.Path(dist.locate_file(DATA_ROBOTS))


def urdf_path(name: str) -> pathlib.Path:
    """Return the URDF file of suite robot ``name`` (a key of :data:`ARMS`)."""
    where = ARMS[name]
    if isinstance(where, tuple):
        return REPO / where[1]
    return data_dir() / where


def load_arm(name: str) -> mechanism.MechanismModel:
    """
    Load a suite robot as a user's URDF: its default settings, named ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`ARMS`.

    Returns
    -------
    MechanismModel

    """
    return mechanism.MechanismModel.from_urdf(urdf_path(name), {'name': name})


def random_configurations(model: mechanism.MechanismModel, count: int,
                          rng: np.random.Generator) -> np.ndarray:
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


def random_goals(model: mechanism.MechanismModel, count: int,
                 seed: int = SUITE_SEED) -> np.ndarray:
    """End-effector positions of :func:`random_configurations`; (count, 3)."""
    theta = random_configurations(model, count, np.random.default_rng(seed))
    return kinematics.end_effector_position(model, kinematics.forward_kinematics(model, theta))


def _position_jacobian_sigma(model, theta, eps=1e-6):
    """Smallest singular value of the end-effector position Jacobian; (count,)."""
    count, nj = theta.shape
    bumped = theta[:, None, :] + eps * np.eye(nj)[None]
    base = kinematics.end_effector_position(model, kinematics.forward_kinematics(model, theta))
    moved = kinematics.end_effector_position(
        model, kinematics.forward_kinematics(model, bumped.reshape(-1, nj))).reshape(count, nj, 3)
    jac = (moved - base[:, None, :]) / eps  # (count, nj, 3)
    return np.linalg.svd(jac, compute_uv=False)[:, -1]


@dataclasses.dataclass
class Goal:
    """A suite goal: the configuration it comes from, its kind and the request's goal."""

    kind: str
    theta: np.ndarray
    position: np.ndarray
    orientation: Optional[np.ndarray]  # (4,) (w, x, y, z)


def suite_goals(model: mechanism.MechanismModel, count: int, seed: int = SUITE_SEED) -> List[Goal]:
    """
    Seeded goals of one robot (:data:`GOAL_PATTERN`); the same seed gives the same goals.

    The pool of :data:`POOL` configurations within the limits is drawn from a
    generator seeded by ``seed`` and the robot's name, so a robot's goals do
    not depend on which other robots run.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    count : int
        How many goals.
    seed : int
        Suite seed.

    Returns
    -------
    list of Goal

    """
    rng = np.random.default_rng([seed, zlib.crc32(model.name.encode())])
    pool = random_configurations(model, POOL + count, rng)
    poses = kinematics.forward_kinematics(model, pool)
    ee = kinematics.end_effector_position(model, poses)
    reach = np.linalg.norm(ee - model.joint_p1[0], axis=-1)  # from the first joint
    order = {'boundary': iter(np.argsort(-reach[:POOL])),
             'singular': iter(np.argsort(_position_jacobian_sigma(model, pool[:POOL])))}
    fresh = iter(range(POOL, POOL + count))
    goals = []
    for i in range(count):
        kind = GOAL_PATTERN[i % len(GOAL_PATTERN)]
        k = next(order[kind]) if kind in order else next(fresh)
        orientation = poses[k, model.ee_body, 3:].copy() if kind == 'orientation' else None
        goals.append(Goal(kind, pool[k], ee[k], orientation))
    return goals


@dataclasses.dataclass
class SuitePlan:
    """One planned goal of the suite and its figures."""

    robot: str
    goal: Goal
    result: PlanResult
    split: dict  # bench.instrumented_split's CPU-time split and factorizations

    def row(self) -> dict:
        """Return the figures as a plain dict (for tables and JSON)."""
        r = self.result
        v = r.validation
        return {'robot': self.robot, 'kind': self.goal.kind,
                'goal': [round(float(g), 4) for g in self.goal.position],
                'goal_orientation': (None if self.goal.orientation is None else
                                     [round(float(g), 6) for g in self.goal.orientation]),
                'status': r.code.name, 'iterations': r.stats.iterations,
                'wall_time_s': round(r.stats.wall_time, 3),
                'cpu_time_s': round(r.stats.time_solve_cpu, 3),
                'factorizations': self.split['factorizations'],
                'n_variables': r.stats.n_variables, 'fidelity': r.stats.fidelity,
                'position_excess': v.position_excess, 'velocity_excess': v.velocity_excess,
                'effort_excess': v.effort_excess, 'final_speed': v.final_speed,
                'message': r.message, 'failures': list(v.failures)}


def run(planner: Planner, names: Optional[Sequence[str]] = None,
        goals_per_robot: int = DEFAULT_GOALS, seed: int = SUITE_SEED, terminal: str = '',
        cpu_limit: float = SUITE_CPU_LIMIT, options: Optional[dict] = None,
        on_plan: Optional[Callable[[SuitePlan], None]] = None) -> List[SuitePlan]:
    """
    Plan the seeded goals of suite robots with default settings.

    Parameters
    ----------
    planner : Planner
        The planner (robots are added to it).
    names : sequence of str, optional
        Keys of :data:`ARMS`; default all.
    goals_per_robot : int
        Goals per robot.
    seed : int
        Seed of the goals (the same seed gives the same goals).
    terminal : str
        Request field (``''``: the settings' default, rest).
    cpu_limit : float
        Per-solve limit, s of CPU time (Ipopt's ``max_cpu_time``; the
        request's wall-time limit is :data:`~.request_limits.MAX_TIMEOUT`).
    options : dict, optional
        Ipopt option overrides of every request (to measure a choice).
    on_plan : callable, optional
        Called with each :class:`SuitePlan` as it is done.

    Returns
    -------
    list of SuitePlan

    """
    plans = []
    for name in names or ARMS:
        model = load_arm(name)
        planner.add_robot(model)
        for i, goal in enumerate(suite_goals(model, goals_per_robot, seed)):
            request = PlanRequest(robot=name, goal_position=goal.position,
                                  goal_orientation=goal.orientation, terminal=terminal,
                                  timeout=MAX_TIMEOUT,
                                  options={'max_cpu_time': float(cpu_limit), **(options or {})},
                                  solve_id=f'suite-{name}-{i}')
            result, split = bench.instrumented_split(planner, request)
            plans.append(SuitePlan(name, goal, result, split))
            if on_plan is not None:
                on_plan(plans[-1])
    return plans


def _percentile(values, q):
    """Return the q-th percentile (linear interpolation) of a non-empty list."""
    return float(np.percentile(np.asarray(values, dtype=float), q))


def table(plans: Sequence[SuitePlan]) -> Dict[str, dict]:
    """
    Per-robot summary of suite plans (issue 9 item 5).

    Parameters
    ----------
    plans : list of SuitePlan
        What :func:`run` returned.

    Returns
    -------
    dict
        ``{'robots': {name: row}, 'all': row}``; a row has ``dof``,
        ``variables`` (median over the goals), ``auto_locked``, ``goals``,
        ``success_rate``, ``iterations``, ``wall_time_s`` and ``cpu_time_s``
        (the solve's CPU time, ``SolveStats.time_solve_cpu``, which holds
        under load; each ``{median, p90, max}``), ``time_per_iteration_s``
        (median, wall),
        ``factorizations_per_iteration`` (total over total) and ``failures``
        (``goal index: kind: message`` of each failed goal).

    """
    by_robot = {}
    for plan in plans:
        by_robot.setdefault(plan.robot, []).append(plan)
    out = {name: _row(group) for name, group in by_robot.items()}
    return {'robots': out, 'all': _row(plans) if plans else {}}


def _row(group):
    iters = [p.result.stats.iterations for p in group]
    walls = [p.result.stats.wall_time for p in group]
    cpus = [p.result.stats.time_solve_cpu for p in group]
    models = {p.robot: p.result for p in group}
    row = {'goals': len(group),
           'dof': (len(next(iter(models.values())).joint_names) if len(models) == 1 else None),
           'variables': int(statistics.median(p.result.stats.n_variables for p in group)),
           'success_rate': sum(p.result.success for p in group) / len(group)}
    for key, values in (('iterations', iters), ('wall_time_s', walls), ('cpu_time_s', cpus)):
        row[key] = {'median': _percentile(values, 50), 'p90': _percentile(values, 90),
                    'max': float(max(values))}
    row['time_per_iteration_s'] = float(statistics.median(
        w / max(i, 1) for w, i in zip(walls, iters)))
    row['factorizations_per_iteration'] = (sum(p.split['factorizations'] for p in group)
                                           / max(sum(iters), 1))
    row['failures'] = [f'{p.result.solve_id}: {p.goal.kind}: {p.result.message}'
                       for p in group if not p.result.success]
    return row


def markdown(summary: Dict[str, dict], auto_locked: Mapping[str, Sequence[str]]) -> List[str]:
    """
    Return the per-robot table of :func:`table` as Markdown lines.

    Parameters
    ----------
    summary : dict
        What :func:`table` returns.
    auto_locked : dict
        Robot name -> joints locked automatically (the model's ``auto_locked``).

    Returns
    -------
    list of str

    """
    lines = ['| robot | DOF | variables | success | iterations median / p90 / max | '
             'wall s median / p90 / max | CPU s median / p90 / max | s/it | fact./it | '
             'locked automatically |',
             '| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |']
    rows = list(summary['robots'].items()) + [('all', summary['all'])]
    for name, row in rows:
        if not row:
            continue
        it, wall, cpu = row['iterations'], row['wall_time_s'], row['cpu_time_s']
        lines.append(
            f'| {name} | {row["dof"] if row["dof"] is not None else ""} | {row["variables"]} | '
            f'{100 * row["success_rate"]:.0f} % ({row["goals"]}) | '
            f'{it["median"]:.0f} / {it["p90"]:.0f} / {it["max"]:.0f} | '
            f'{wall["median"]:.2f} / {wall["p90"]:.2f} / {wall["max"]:.2f} | '
            f'{cpu["median"]:.2f} / {cpu["p90"]:.2f} / {cpu["max"]:.2f} | '
            f'{row["time_per_iteration_s"]:.3f} | {row["factorizations_per_iteration"]:.2f} | '
            f'{", ".join(auto_locked.get(name, ())) if name != "all" else ""} |')
    return lines


KNOT_FACTORS = (0.5, 1.0, 2.0)
SHIPPED = ('acrobot', 'arm')


def _figures(result):
    s = result.stats
    return {'status': result.code.name, 'iterations': s.iterations,
            'wall_time_s': round(s.wall_time, 3), 'cost': s.cost, 'fidelity': s.fidelity,
            'final_speed': result.validation.final_speed, 'knots': int(result.times.size)}


def shipped_figures(planner: Planner, robots: Sequence[str] = SHIPPED,
                    factors: Sequence[float] = KNOT_FACTORS,
                    timeout: float = 0.0) -> Dict[str, dict]:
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
