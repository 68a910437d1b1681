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
# MUMPS: approximate minimum degree ordering and its scaling option 8 (measured here: the arm
# reach 1.10-1.35 s instead of 1.53-1.90 s, same iterations and optimum).
mumps_pivot_order: 0
mumps_scaling: 8
# The linear solver: MUMPS. linear_solver: pardiso (here, in a robot's set or as a request
# option) takes MKL PARDISO (libmctraj_pardiso, built by make setup; MUMPS if it is missing or
# fails), and a set without linear_solver lets mctraj_planner.core.linsolve choose by size.
# PARDISO factors 1.6-3.5x faster, but its static pivoting changes Ipopt's path on these
# problems (acrobot 51 -> 82-91 iterations; the arm with terminal rest and limits: 106
# iterations on MUMPS, no convergence on PARDISO), so it is not the default.
linear_solver: mumps
# PARDISO with approximate minimum degree ordering (measured on the arm: 24 ms per
# factorization and 30 ms analysis, against 70-100 ms and 130-330 ms with METIS).
pardiso_order: amd
fast_step_computation: 'yes'
