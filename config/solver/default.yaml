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
linear_solver: mumps
print_level: 0
sb: 'yes'
# Our own variable scaling (torques and joint forces as impulses h u, h lambda; see
# nlp.TrajectoryProblem.variable_scaling) instead of Ipopt's gradient-based row scaling.
nlp_scaling_method: user-scaling
# MUMPS: approximate minimum degree ordering and its scaling option 8 (measured here: the arm
# reach 1.10-1.35 s instead of 1.53-1.90 s, same iterations and optimum).
mumps_pivot_order: 0
mumps_scaling: 8
fast_step_computation: 'yes'
