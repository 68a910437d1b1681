# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
#
# Planning settings of problem A (docs/method.md §20, paper Table I): acrobot swing-up.
# Loaded by mctraj_planner.core.mechanism.load_robot('acrobot'); the schema (and every default)
# is documented in that module's docstring. An unknown key is an error.
#   urdf             the robot's URDF, relative to this file
#   ee_link          URDF link carrying the end effector (may be a fixed child of a moving link)
#   ee_offset        end-effector point in ee_link's URDF link frame [m]
#   actuated_joints  joints with a motor; the rest are passive (torque 0). Default: all
#   start            start joint angles [rad] by joint name (at rest); missing joints start at 0
#   gravity          gravity vector in the planning frame [m/s^2]; [0, 0, 0] switches it off
#   duration         default horizon [s]
#   knots            default number of knots N (time step h = duration / (N - 1))
#   goal             default end-effector goal in the planning frame [m] (demos, CLI)
#   goal_tolerance   end-effector goal box half-width per component [m] (eq. 29,
#                    docs/method.md §15)
#   max_joint_step   largest joint-angle change between two knots [rad] (plan validation)
#   cost             weights: ee (end-effector distance), velocity_linear and velocity_angular
#                    (link midpoint velocities), control (torques), attitude (1 - |q . q_ref|)
#   solver           name of an Ipopt option set in config/solver/
#   terminal         rest (default): the goal is reached at rest, every link still at the end
#                    (a real swing-up to upright); free: final velocity free (the paper's problem
#                    A, which `mctraj bench` plans with terminal free and the paper's guess)
#   initial_guess    method (gravity_compensation: x_0 at every knot with the torques and lambda
#                    that hold it, measured 168 iterations to the swing-up at rest against 794
#                    from the paper's guess; paper: x_0 at every knot, u(t) = torque_slope * t,
#                    lambda from a forward simulation) and the paper guess's torque slope
urdf: acrobot.urdf
ee_link: link2
ee_offset: [0.0, 0.0, 0.5]
actuated_joints: [joint2]
start:
  joint1: -3.141592653589793
  joint2: 0.0
gravity: [0.0, 0.0, -9.81]
duration: 2.0
knots: 101
goal: [0.0, 0.0, 1.0]
goal_tolerance: 1.0e-4
max_joint_step: 0.5
cost:
  ee: 1.0
  velocity_linear: 0.0
  velocity_angular: 0.0
  control: 0.1
  attitude: 0.0
solver: acrobot
terminal: rest
initial_guess:
  method: gravity_compensation
  torque_slope: 5.0
