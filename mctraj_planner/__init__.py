# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""Trajectory optimisation in maximal coordinates, as a ROS 2 planner."""

__version__ = '0.1.0'
