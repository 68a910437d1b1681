# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Plain dataclasses that cross the core boundary (numpy only, no ROS).

Shapes use N knots, nb bodies (moving links), nj revolute joints and nu
actuated joints. Quaternions are scalar-first (w, x, y, z) everywhere.

The limits and defaults of a request, and the checks that enforce them, are
in :mod:`~mctraj_planner.core.request_limits`.
"""

import dataclasses
from typing import Optional

from mctraj_planner.errors import ErrorCode
import numpy as np


@dataclasses.dataclass
class JointStart:
    """
    A start state in joint space; any joint not named keeps its default.

    Attributes
    ----------
    names : tuple of str
        URDF joint names.
    positions : ndarray, shape (len(names),)
        Joint angles in radians.
    velocities : ndarray, shape (len(names),) or None
        Joint rates in rad/s; None means at rest.

    """

    names: tuple
    positions: np.ndarray
    velocities: Optional[np.ndarray] = None


@dataclasses.dataclass
class PlanRequest:
    """
    What to plan: the core's view of a goal, topic or service alike.

    Attributes
    ----------
    robot : str
        Name of a loaded robot (``acrobot``, ``arm``, or a URDF's name).
    goal_position : ndarray, shape (3,)
        End-effector target in the planning frame, metres.
    goal_orientation : ndarray, shape (4,) or None
        Target end-effector attitude (w, x, y, z); None leaves it free.
    start : JointStart or None
        Start state; None means the robot's configured start, at rest.
    duration : float
        Horizon in seconds; 0 means the robot's default.
    knots : int
        Number of knots N; 0 means the robot's default.
    timeout : float
        Wall-time limit of the solve in seconds; 0 means the default.
    hessian : str
        ``'exact'`` (default) or ``'lbfgs'`` (Ipopt's quasi-Newton, as the paper).
    coordinates : str
        ``'maximal'`` (default, :mod:`.nlp`) or ``'minimal'`` (joint angles,
        :mod:`.minimal`, the paper's baseline; limited-memory Hessian only).
    initial_guess : str
        ``'auto'`` or a name from :data:`mctraj_planner.core.guess.INITIAL_GUESSES`.
    gravity : float or None
        Override of the gravity magnitude (m/s^2, along -z); None keeps the
        robot's setting.
    terminal : str
        ``'rest'`` (the goal reached at rest), ``'free'`` (final velocity
        free, the paper's problems), or ``''`` for the robot's setting.
    max_velocity_scaling : float
        Factor in (0, 1] on the URDF velocity limits; 0 means 1.
    options : dict
        Ipopt option overrides, name -> value.
    warm_start : PlanResult or None
        A previous result of the same robot and shape to start from.
    solve_id : str
        Caller's identifier, copied into the result and the logs.

    """

    robot: str
    goal_position: np.ndarray
    goal_orientation: Optional[np.ndarray] = None
    start: Optional[JointStart] = None
    duration: float = 0.0
    knots: int = 0
    timeout: float = 0.0
    hessian: str = 'exact'
    coordinates: str = 'maximal'
    initial_guess: str = 'auto'
    gravity: Optional[float] = None
    terminal: str = ''
    max_velocity_scaling: float = 0.0
    options: dict = dataclasses.field(default_factory=dict)
    warm_start: Optional['PlanResult'] = None
    solve_id: str = ''


@dataclasses.dataclass
class IterationInfo:
    """
    One Ipopt iteration, as streamed to ``on_iteration`` callbacks.

    ``restoration`` is true inside Ipopt's feasibility restoration phase; the
    iteration that leaves it is reported twice, once in each mode.
    """

    iteration: int
    objective: float
    inf_pr: float
    inf_du: float
    mu: float
    d_norm: float
    regularization_size: float
    alpha_du: float
    alpha_pr: float
    ls_trials: int
    elapsed: float
    restoration: bool = False


@dataclasses.dataclass
class SolveStats:
    """
    Figures of one solve.

    Times are wall seconds: ``wall_time`` is the whole ``plan`` call,
    ``time_build`` building (or fetching from the cache) the NLP structure
    and the Ipopt problem, ``time_guess`` the initial guess (inverse
    kinematics, forward simulation), ``time_callbacks`` inside our Ipopt
    callbacks, ``time_ipopt`` the rest of the solve (Ipopt, MUMPS and
    the value copies); ``time_callbacks_cpu`` is the process CPU time of the
    callbacks and ``time_solve_cpu`` that of the whole Ipopt solve, callbacks
    included (both robust to a loaded machine). ``regularised_iterations``
    counts the iterations whose KKT matrix needed an inertia correction.
    ``fidelity`` is the RMS gap between the planned torques and those
    pinocchio's RNEA needs for the planned joint trajectory, relative to the
    RMS planned torque (:mod:`mctraj_planner.core.fidelity`; nan when not
    computed).
    """

    iterations: int = 0
    wall_time: float = 0.0
    time_build: float = 0.0
    time_guess: float = 0.0
    time_callbacks: float = 0.0
    time_ipopt: float = 0.0
    time_callbacks_cpu: float = 0.0
    time_solve_cpu: float = 0.0
    n_variables: int = 0
    n_constraints: int = 0
    nnz_jac: int = 0
    nnz_hess: int = 0
    cost: float = float('nan')
    max_violation: float = float('nan')
    ee_error: float = float('nan')
    solver_status: int = 0
    solver_status_text: str = ''
    regularised_iterations: int = 0
    fidelity: float = float('nan')
    options: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class Validation:
    """
    The checks every plan passes before it is called a success.

    Attributes
    ----------
    ok : bool
        All checks passed.
    ee_error : float
        Terminal end-effector position error, metres.
    max_violation : float
        Largest constraint violation (dynamics, joints, norms, goal box).
    max_joint_step : float
        Largest joint-angle change between consecutive knots, radians.
    sim_error : float
        Largest joint-angle gap between the plan and a forward simulation of
        its torques over the first quarter of the horizon, radians.
    position_excess, velocity_excess, effort_excess : float
        Largest amount by which a joint leaves its URDF position limit (rad),
        its (scaled) velocity limit (rad/s, per knot interval) or its effort
        limit (N m); 0 within the limits.
    final_speed : float
        Largest joint rate over the last knot interval, rad/s (0 at rest).
    failures : list of str
        One line per failed check.

    """

    ok: bool = False
    ee_error: float = float('nan')
    max_violation: float = float('nan')
    max_joint_step: float = float('nan')
    sim_error: float = float('nan')
    position_excess: float = float('nan')
    velocity_excess: float = float('nan')
    effort_excess: float = float('nan')
    final_speed: float = float('nan')
    failures: list = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class PlanResult:
    """
    What a solve produced. A failed solve is a result, not an exception.

    Attributes
    ----------
    success : bool
        Ipopt converged and :attr:`validation` passed.
    code : ErrorCode
        ``OK``, ``SOLVER_FAILED``, ``TIMEOUT`` or ``CANCELLED``.
    message : str
        One line for humans.
    times : ndarray, shape (N,)
        Time of every knot from the start, seconds.
    link_names : tuple of str
    link_poses : ndarray, shape (N, nb, 7)
        Pose (position, quaternion w-first) of every body's centre-of-mass
        frame at every knot, planning frame.
    joint_names : tuple of str
        Revolute joints in model order.
    joint_positions, joint_velocities, joint_accelerations : ndarray, shape (N, nj)
        Angles tracked through their winding from the start angles, and the
        knot rates and accelerations of the discrete trajectory
        (:func:`mctraj_planner.core.joint_limits.knot_derivatives`).
    terminal : str
        ``'rest'`` or ``'free'``, as planned.
    actuated_joint_names : tuple of str
    torques : ndarray, shape (N-1, nu)
        Torque of each actuated joint, held on [t_k, t_{k+1}].
    joint_forces : ndarray, shape (N-2, nj, 5)
        Joint constraint forces at every interior knot.
    ee_positions : ndarray, shape (N, 3)
        End-effector path.
    stats : SolveStats
    validation : Validation
    solution : dict
        Raw primal and dual vectors (``z``, ``mult_g``, ``mult_x_l``,
        ``mult_x_u``) and the problem ``shape`` key, for warm starts.

    """

    solve_id: str
    robot: str
    success: bool
    code: ErrorCode
    message: str
    times: np.ndarray
    link_names: tuple
    link_poses: np.ndarray
    joint_names: tuple
    joint_positions: np.ndarray
    joint_velocities: np.ndarray
    actuated_joint_names: tuple
    torques: np.ndarray
    joint_forces: np.ndarray
    ee_positions: np.ndarray
    stats: SolveStats
    validation: Validation
    solution: dict = dataclasses.field(default_factory=dict)
    joint_accelerations: Optional[np.ndarray] = None
    terminal: str = 'free'
