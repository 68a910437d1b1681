# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
