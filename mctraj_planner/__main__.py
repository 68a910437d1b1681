# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""``python3 -m mctraj_planner`` runs the ``mctraj`` command."""

import sys

from mctraj_planner.cli import main

sys.exit(main())
