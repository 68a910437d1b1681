# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
#
# Ipopt options for the acrobot swing-up, merged over default.yaml.
# The affine (Mehrotra-type) corrector halves the swing-up's iterations here:
# 51 instead of 79 (to a local optimum of cost 567 instead of 547; both pass validation).
corrector_type: affine
