# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Realistic solve records for the log and replay tests, and message comparison.

:func:`synthetic_result` builds a kinematically consistent
:class:`~mctraj_planner.core.types.PlanResult` of a shipped robot (a smooth
joint path through forward kinematics, torques, forces and statistics)
without running Ipopt; :func:`solve_records` turns it into the messages the
node logs, with ``mctraj_planner.ros.convert``. Also runnable as a script that
keeps writing solves, for the SIGTERM and ``kill -9`` tests (see :func:`main`).
"""

import argparse
import array
import math
import signal
import sys
import time

from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.core.types import IterationInfo
from mctraj_planner.core.types import PlanRequest
from mctraj_planner.core.types import PlanResult
from mctraj_planner.core.types import SolveStats
from mctraj_planner.core.types import Validation
from mctraj_planner.errors import ErrorCode
import numpy as np

_MODELS = {}


def robot_model(name='arm'):
    """Return a shipped robot's model, loaded once per process."""
    if name not in _MODELS:
        _MODELS[name] = mechanism.load_robot(name)
    return _MODELS[name]


def synthetic_result(model, knots=21, solve_id='solve-0001', seed=0, iterations=12):
    """
    Return a PlanResult whose arrays are consistent (poses from joint angles).

    Parameters
    ----------
    model : MechanismModel
        The robot.
    knots : int
        Number of knots N.
    solve_id : str
        Identifier copied into the result.
    seed : int
        Seed of the torques and statistics.
    iterations : int
        Iteration count reported in the statistics.

    Returns
    -------
    PlanResult

    """
    rng = np.random.default_rng(seed)
    duration = float(model.settings['duration'])
    times = np.linspace(0.0, duration, knots)
    s = times / duration
    blend = 3.0 * s**2 - 2.0 * s**3
    start = np.asarray(model.start_positions, dtype=float)
    goal = start + rng.uniform(-1.0, 1.0, model.nj)
    angles = start + blend[:, None] * (goal - start)
    velocities = np.gradient(angles, times, axis=0)
    poses = kinematics.forward_kinematics(model, angles)
    ee = kinematics.end_effector_position(model, poses)
    stats = SolveStats(
        iterations=iterations, wall_time=0.5 + rng.uniform(), time_build=0.01,
        time_callbacks=0.2, time_ipopt=0.25, n_variables=2514, n_constraints=2391,
        nnz_jac=40000, nnz_hess=30000, cost=float(rng.uniform(1.0, 10.0)),
        max_violation=1e-9, ee_error=5e-5, fidelity=0.03, solver_status=0,
        solver_status_text='Solve_Succeeded',
        options={'tol': 1e-8, 'linear_solver': 'mumps', 'max_iter': 400})
    return PlanResult(
        solve_id=solve_id, robot=model.name, success=True, code=ErrorCode.OK, message='ok',
        times=times, link_names=tuple(model.link_names), link_poses=poses,
        joint_names=tuple(model.joint_names), joint_positions=angles,
        joint_velocities=velocities,
        actuated_joint_names=tuple(model.joint_names[i] for i in model.actuated),
        torques=rng.normal(size=(knots - 1, model.nu)),
        joint_forces=rng.normal(size=(knots - 2, model.nj, 5)), ee_positions=ee,
        stats=stats, validation=Validation(ok=True, ee_error=5e-5, max_violation=1e-9))


def sample_request(model, solve_id='solve-0001', seed=0):
    """Return a core PlanRequest with every field set (start, options, gravity)."""
    rng = np.random.default_rng(seed + 100)
    return PlanRequest(
        robot=model.name, goal_position=rng.uniform(-0.5, 0.5, 3),
        goal_orientation=np.array([math.cos(0.3), 0.0, 0.0, math.sin(0.3)]),
        start=None, duration=float(model.settings['duration']), knots=21, timeout=5.0,
        hessian='exact', initial_guess='auto', gravity=9.5,
        options={'max_iter': 200, 'tol': 1e-7, 'mu_strategy': 'adaptive'},
        solve_id=solve_id)


def solve_records(model, seed=0, solve_id=None, iterations=12):
    """
    Return the messages of one solve, as the node builds them with convert.py.

    Parameters
    ----------
    model : MechanismModel
        The robot.
    seed : int
        Varies the numbers.
    solve_id : str, optional
        Default ``solve-<seed>``.
    iterations : int
        Number of SolverIteration messages.

    Returns
    -------
    dict
        ``request``, ``iterations`` (list), ``joint_trajectory``, ``link_poses``,
        ``markers``, ``summary`` (each through :func:`canonical`); plus the core
        ``core_request`` and ``result``.

    """
    from builtin_interfaces.msg import Time
    from mctraj_planner.ros import convert
    from mctraj_planner.ros import markers
    from mctraj_planner.ros import result_msgs

    solve_id = solve_id or f'solve-{seed:04d}'
    request = sample_request(model, solve_id, seed)
    result = synthetic_result(model, solve_id=solve_id, seed=seed, iterations=iterations)
    base = 1_700_000_000 + 10 * seed
    infos = [IterationInfo(iteration=k, objective=10.0 / (k + 1), inf_pr=10.0 ** -k,
                           inf_du=2.0 * 10.0 ** -k, mu=0.1 * 0.5 ** k, d_norm=1.0 / (k + 1),
                           regularization_size=0.0 if k % 3 else 1e-4, alpha_du=1.0,
                           alpha_pr=0.5, ls_trials=1 + k % 2, elapsed=0.01 * k)
             for k in range(iterations)]
    records = {
        'request': convert.request_to_msg(request, 'service', stamp=Time(sec=base, nanosec=1),
                                          frame_id=model.root_frame),
        'iterations': [result_msgs.iteration_msg(info, solve_id, model.name,
                                                 stamp=Time(sec=base, nanosec=1000 + k))
                       for k, info in enumerate(infos)],
        'joint_trajectory': result_msgs.result_to_joint_trajectory(
            result, stamp=Time(sec=base + 1, nanosec=5)),
        'link_poses': result_msgs.result_to_link_trajectory(
            result, model.root_frame, stamp=Time(sec=base + 1, nanosec=5), model=model),
        'markers': markers.result_to_markers(result, model, model.root_frame,
                                             stamp=Time(sec=base + 1, nanosec=5)),
        'summary': result_msgs.summary_msg(result, stamp=Time(sec=base + 1, nanosec=7)),
    }
    records = {kind: [canonical(m) for m in msg] if isinstance(msg, list) else canonical(msg)
               for kind, msg in records.items()}
    records['core_request'] = request
    records['result'] = result
    return records


def canonical(msg):
    """
    Return ``msg`` as it reads back from CDR (float32 fields rounded to float32).

    rclpy keeps a float32 field as the Python float it was given until it
    serialises it, so a message compares equal to its decoded copy only after
    one round trip.
    """
    from rclpy.serialization import deserialize_message
    from rclpy.serialization import serialize_message

    return deserialize_message(serialize_message(msg), type(msg))


def write_solve(log, records):
    """Write one solve's records through a SolveLog; returns True if all were written."""
    ok = log.begin_solve(records['request'])
    for msg in records['iterations']:
        ok = log.iteration(msg) and ok
    return log.end_solve(records['joint_trajectory'], records['link_poses'],
                         records['markers'], records['summary']) and ok


# --------------------------------------------------------------------------- comparison


def to_plain(value):
    """Turn an rclpy message, an mcap_ros2 object or a decoded dict into plain data."""
    if hasattr(value, 'get_fields_and_field_types'):
        return {name: to_plain(getattr(value, name))
                for name in value.get_fields_and_field_types()}
    if isinstance(value, dict):
        return {name: to_plain(item) for name, item in value.items()}
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (list, tuple, array.array, np.ndarray)):
        return [to_plain(item) for item in value]
    if isinstance(value, np.generic):
        return value.item()
    if hasattr(value, '__slots__') and not isinstance(value, (str, int, float)):
        return {name: to_plain(getattr(value, name)) for name in value.__slots__}
    return value


def assert_same(a, b, where='msg'):
    """Assert two plain values are equal, NaN equal to NaN; names the first difference."""
    if isinstance(a, dict) or isinstance(b, dict):
        assert isinstance(a, dict) and isinstance(b, dict), f'{where}: {a!r} vs {b!r}'
        assert set(a) == set(b), f'{where}: fields {sorted(a)} vs {sorted(b)}'
        for key in a:
            assert_same(a[key], b[key], f'{where}.{key}')
    elif isinstance(a, list) or isinstance(b, list):
        assert isinstance(a, list) and isinstance(b, list), f'{where}: {a!r} vs {b!r}'
        assert len(a) == len(b), f'{where}: {len(a)} vs {len(b)} elements'
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f'{where}[{i}]')
    elif isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        assert math.isnan(b), f'{where}: nan vs {b!r}'
    else:
        assert a == b, f'{where}: {a!r} vs {b!r}'


# --------------------------------------------------------------------------- child process


def main(argv=None):
    """
    Keep writing solves into a SolveLog until killed (for the signal tests).

    Prints ``done <k>`` after solve k ended (so it is durable) and, before the
    first solve, ``ready``. With ``--stop-after K`` it then begins one more
    solve (``records[0]``'s), writes ``--hold-after`` of its iterations, prints
    ``mid-solve`` and blocks there, holding the solve at that known point for
    the kill. SIGTERM raises SystemExit, so the ``with`` block closes the log.
    """
    from mctraj_planner.log.writer import SolveLog

    parser = argparse.ArgumentParser()
    parser.add_argument('directory')
    parser.add_argument('--stop-after', type=int, default=0)
    parser.add_argument('--pause', type=float, default=0.002)
    parser.add_argument('--hold-after', type=int, default=5)
    args = parser.parse_args(argv)

    def terminate(signum, frame):
        raise SystemExit(0)

    signal.signal(signal.SIGTERM, terminate)
    model = robot_model('arm')
    records = [solve_records(model, seed=k, iterations=20) for k in range(4)]
    with SolveLog(args.directory, max_solves=0) as log:
        log.add_robot(model.name, model.urdf, model.settings)
        print('ready', flush=True)
        k = 0
        while True:
            sample = records[k % len(records)]
            log.begin_solve(sample['request'])
            for msg in sample['iterations']:
                log.iteration(msg)
                time.sleep(args.pause)
            log.end_solve(sample['joint_trajectory'], sample['link_poses'],
                          sample['markers'], sample['summary'])
            print(f'done {k}', flush=True)
            k += 1
            if args.stop_after and k >= args.stop_after:
                log.begin_solve(records[0]['request'])
                for msg in records[0]['iterations'][:args.hold_after]:
                    log.iteration(msg)
                print('mid-solve', flush=True)
                signal.pause()


if __name__ == '__main__':
    sys.exit(main())
