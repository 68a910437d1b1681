# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
#
# Ipopt options for the acrobot swing-up, merged over default.yaml.
{}
