# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""Core: numpy/scipy/cyipopt/pinocchio only, never rclpy."""
