# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
#
# Ipopt options for the acrobot swing-up, merged over default.yaml.
# The affine (Mehrotra-type) corrector halves the swing-up's iterations here:
# 51 instead of 79 (to a local optimum of cost 567 instead of 547; both pass validation).
corrector_type: affine
# MUMPS, not the automatic MKL PARDISO: PARDISO's static pivoting meets (near-)singular KKT
# matrices from iteration 12 on where MUMPS delays pivots, and the swing-up then takes 82-91
# iterations instead of 51 (per factorization PARDISO is about 2x faster: 8.8-10 ms against
# 20 ms, measured on a shared 2-core machine, mctraj_planner.core.linsolve).
linear_solver: mumps
