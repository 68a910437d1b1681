# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
#
# Ipopt options for the acrobot swing-up, merged over default.yaml.
# The affine (Mehrotra-type) corrector halves the swing-up's iterations here:
# 51 instead of 79 (to a local optimum of cost 567 instead of 547; both pass validation).
corrector_type: affine
# MUMPS keeps AMD ordering here (default.yaml has AMF): the swing-up at rest, the acrobot's
# default request, takes 168 iterations to cost 577.26 with AMD and 219 to another optimum
# (581.65) with AMF; the paper problem 98 and 99 (measured 2026-12-16, README "Linear solver").
mumps_pivot_order: 0
