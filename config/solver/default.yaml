# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
#
# Ipopt options used for every robot (config/robots/<name>.yaml names a set with `solver`;
# that set is merged over this one, and request/CLI/node overrides over both).
# tol and constr_viol_tol are the product's accuracy targets (issue 4 item 8): do not loosen
# them to make a benchmark.
tol: 1.0e-6
constr_viol_tol: 1.0e-6
max_iter: 1000
mu_strategy: adaptive
print_level: 0
sb: 'yes'
# Our own variable scaling (torques and joint forces as impulses h u, h lambda; see
# nlp.TrajectoryProblem.variable_scaling) instead of Ipopt's gradient-based row scaling.
nlp_scaling_method: user-scaling
# MUMPS: approximate minimum fill ordering (AMF) and its scaling option 8. Scaling 8: the arm
# reach 1.10-1.35 s instead of 1.53-1.90 s, same iterations and optimum. AMF instead of AMD:
# 24 % less CPU on the robot suite's first 3 goals of each robot (same iterations on 40 of 42),
# the paper acrobot 99 iterations instead of 98, the arm 16 instead of 19 (README "Linear solver").
mumps_pivot_order: 2
mumps_scaling: 8
# The linear solver: MUMPS, for every robot and size (a set without linear_solver means it too).
# linear_solver: pardiso (here, in a robot's set or as a request option) takes MKL PARDISO
# (libmctraj_pardiso, built by make setup; MUMPS if it is missing or fails). PARDISO factors
# 1.5-3x faster, but its static pivoting changes Ipopt's path (mctraj_planner/core/linsolve;
# README "Linear solver"): the paper acrobot 87 iterations instead of 98 to the same optimum,
# but the shipped arm at rest 246 instead of 106 (no convergence without MKL's matching), the
# acrobot at rest 181 instead of 168 to another optimum, and suite goals up to 3.6x the
# iterations, so it is not the default anywhere.
linear_solver: mumps
# PARDISO with approximate minimum degree ordering (measured on the arm: 24 ms per
# factorization and 30 ms analysis, against 70-100 ms and 130-330 ms with METIS).
pardiso_order: amd
fast_step_computation: 'yes'
