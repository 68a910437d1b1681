# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
#
# Planning settings of problem B (docs/method.md §21, paper Table II): 6-DOF arm reach.
# Loaded by mctraj_planner.core.mechanism.load_robot('arm'); the schema (and every default)
# is documented in that module's docstring. An unknown key is an error.
#   urdf             the robot's URDF, relative to this file
#   ee_link          URDF link carrying the end effector (may be a fixed child of a moving link)
#   ee_offset        end-effector point in ee_link's URDF link frame [m]; (0, 0, 0.10) in link6's
#                    frame is the (0, 0, 0.05) in its COM frame of docs/method.md §21
#   actuated_joints  joints with a motor. Default (used here): all six
#   start            start joint angles [rad] by joint name (at rest); missing joints start at 0
#   gravity          gravity vector [m/s^2]. On, as for a real arm; the paper's case is [0, 0, 0]
#   duration         default horizon [s]
#   knots            default number of knots N (time step h = duration / (N - 1))
#   goal_angles_deg  the default goal is the end-effector position at these joint angles
#                    [degrees] (mechanism.default_goal computes it; `goal` would give it directly)
#   goal_tolerance   end-effector goal box half-width per component [m] (eq. 29,
#                    docs/method.md §15)
#   max_joint_step   largest joint-angle change between two knots [rad] (plan validation)
#   cost             weights: ee (end-effector distance), velocity_linear and velocity_angular
#                    (link midpoint velocities), control (torques), attitude (1 - |q . q_ref|,
#                    q_ref from a joint-space line to the goal angles; docs/method.md §17)
#   solver           name of an Ipopt option set in config/solver/
#   initial_guess    method (interpolation: joint angles on a straight line from the start to an
#                    inverse-kinematics goal configuration, with the torques and lambda of the
#                    static gravity compensation at every knot; docs/method.md §19 is why lambda
#                    is seeded)
urdf: arm.urdf
ee_link: link6
ee_offset: [0.0, 0.0, 0.10]
start:
  joint1: 0.0
  joint2: 0.0
  joint3: 0.0
  joint4: 0.0
  joint5: 0.0
  joint6: 0.0
gravity: [0.0, 0.0, -9.81]
duration: 1.0
knots: 51
goal_angles_deg: [0.0, 45.0, 90.0, -70.0, 90.0, 45.0]
goal_tolerance: 1.0e-4
max_joint_step: 0.5
cost:
  ee: 10.0
  velocity_linear: 0.1
  velocity_angular: 0.1
  control: 0.1
  attitude: 0.1
solver: arm
initial_guess:
  method: interpolation
