# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
The cheap problems of a stress run: goals by forward kinematics, the soak's cycle.

:class:`Problems` makes reachable goals of the shipped acrobot and arm at a
fraction of a motion, and the ``PlanTrajectory`` requests of them;
:data:`SOAK_CYCLE` is the soak's ten problems and :data:`UNREACHABLE` a goal
far outside each robot.
"""

from typing import List, Optional, Sequence

from mctraj_planner.core import kinematics
from mctraj_planner.core import mechanism
from mctraj_planner.ros import client as ros_client
import numpy as np


def _reach(model, fraction: float, angles_deg: Sequence[float]) -> List[float]:
    """Return the end-effector position at ``fraction`` of the joint angles (degrees)."""
    theta = np.deg2rad(np.asarray(angles_deg, dtype=float)) * fraction
    poses = kinematics.forward_kinematics(model, theta + _start_angles(model))
    return [float(v) for v in kinematics.end_effector_position(model, poses)]


def _start_angles(model) -> np.ndarray:
    start = model.settings.get('start') or {}
    return np.array([float(start.get(name, 0.0)) for name in model.joint_names])


class Problems:
    """
    The cheap problems of the run: goals by forward kinematics of joint angles.

    Arm goals are the end-effector positions at a fraction (at most 0.3) of
    the arm's default goal angles, reached at rest; acrobot goals at small
    swings from hanging down, with a free final velocity (at rest, an acrobot
    with one motor can hold only configurations with its centre of mass below
    the pivot). Few knots suffice for both. Unreachable goals lie far outside
    either robot.
    """

    ARM_ANGLES = (0.0, 45.0, 90.0, -70.0, 90.0, 45.0)
    ACROBOT_ANGLES = (16.0, 12.0)

    def __init__(self, seed: int):
        self.models = {name: mechanism.load_robot(name) for name in ('acrobot', 'arm')}
        self.rng = np.random.default_rng(seed)

    def frame(self, robot: str) -> str:
        """Return the planning frame of ``robot``."""
        return self.models[robot].root_frame

    def goal(self, robot: str, fraction: float) -> List[float]:
        """Return a reachable goal of ``robot`` at ``fraction`` of its motion."""
        angles = self.ARM_ANGLES if robot == 'arm' else self.ACROBOT_ANGLES
        return _reach(self.models[robot], fraction, angles)

    # Range of the random fractions of the motion per robot.
    FRACTIONS = {'arm': (0.1, 0.3), 'acrobot': (0.5, 1.0)}

    def random_goal(self, robot: str) -> List[float]:
        """Return a reachable goal at a random fraction in :data:`FRACTIONS`."""
        return self.goal(robot, float(self.rng.uniform(*self.FRACTIONS[robot])))

    def request(self, robot: str, position: Sequence[float], knots: int,
                timeout: float = 0.0, frame: Optional[str] = None):
        """Return a ``PlanTrajectory.Request`` (duration: the robot's default)."""
        goal = ros_client.pose_stamped(self.frame(robot) if frame is None else frame, position)
        return ros_client.plan_request(robot, goal, False, 0.0, knots, timeout,
                                       terminal='free' if robot == 'acrobot' else '')

    def end_point(self, robot: str, joint_names: Sequence[str],
                  positions: Sequence[float]) -> List[float]:
        """Return the end-effector position of a trajectory's final joint angles."""
        model = self.models[robot]
        by_name = dict(zip(joint_names, positions))
        theta = np.array([by_name.get(name, 0.0) for name in model.joint_names])
        return [float(v) for v in kinematics.end_effector_position(
            model, kinematics.forward_kinematics(model, theta))]


# Soak: (label, robot, fraction of the motion or None for unreachable, knots, timeout).
SOAK_CYCLE = (
    ('arm 21 knots', 'arm', 0.2, 21, 0.0),
    ('acrobot 31 knots', 'acrobot', 0.6, 31, 0.0),
    ('arm 15 knots', 'arm', 0.3, 15, 0.0),
    ('acrobot 41 knots', 'acrobot', 1.0, 41, 0.0),
    ('arm 25 knots', 'arm', 0.15, 25, 0.0),
    ('arm unreachable', 'arm', None, 21, 0.0),
    ('arm 11 knots', 'arm', 0.3, 11, 0.0),
    ('acrobot tiny timeout', 'acrobot', 1.0, 31, 0.01),
    ('arm 31 knots', 'arm', 0.15, 31, 0.0),
    ('acrobot unreachable', 'acrobot', None, 21, 0.0),
)
UNREACHABLE = {'arm': (5.0, 0.0, 0.0), 'acrobot': (0.0, 0.0, 3.0)}
