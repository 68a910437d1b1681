# mctraj_planner: the one build entry point (README.md explains the targets).
#
#   make setup   create .venv, install requirements.txt, build and install the
#                mctraj_msgs interfaces and the mctraj_planner package into it, and
#                build libmctraj_pardiso (Ipopt's run-time PARDISO) into .venv/lib
#   make run     the README's main job (setup; see README.md for its state)
#   make test    setup, then the whole pytest suite on localhost-only DDS
#   make clean   remove .venv and every build product
#
# Every step leaves a stamp named after a hash of its inputs, so a second
# `make setup` does nothing and needs no network.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := setup

# The interpreter the venv is made from: CPython 3.11 (the ROS 2 wheels are cp311).
PYTHON ?= python3
# DDS settings for tests: discovery stays on this machine, on its own domain.
TEST_DOMAIN_ID ?= 73
# Test processes (pytest-xdist): one per core, at most 4 (a container may show the host's
# cores; each worker runs ROS nodes and solves). Worker k uses domain TEST_DOMAIN_ID + k
# (test/conftest.py); a test file's tests stay on one worker.
TEST_JOBS ?= $(shell n=$$(nproc 2>/dev/null || echo 1); echo $$(( n < 4 ? n : 4 )))
PYTEST_ARGS ?=

ROOT := $(CURDIR)
VENV := $(ROOT)/.venv
VPY := $(VENV)/bin/python
SITE := $(VENV)/lib/python3.11/site-packages
MSG_BUILD := $(VENV)/build/mctraj_msgs

hash = $(shell cat $(1) | sha256sum | cut -c1-16)
REQ_HASH := $(call hash,requirements.txt)
ENV_HASH := $(call hash,Makefile)
MSG_HASH := $(call hash,$(sort $(shell find msg_defs -type f)))
PKG_HASH := $(call hash,setup.py setup.cfg package.xml resource/mctraj_planner)

STAMP_VENV := $(VENV)/pyvenv.cfg
STAMP_REQ := $(VENV)/.stamp-requirements-$(REQ_HASH)
STAMP_ENV := $(VENV)/.stamp-env-$(ENV_HASH)
STAMP_MSG := $(VENV)/.stamp-msgs-$(MSG_HASH)
STAMP_PKG := $(VENV)/.stamp-package-$(PKG_HASH)
# The pardiso-project API over MKL PARDISO that Ipopt loads at run time
# (mctraj_planner/core/linsolve/__init__.py); MKL itself is a requirements.txt wheel.
PARDISO_SRC := mctraj_planner/core/linsolve/mctraj_pardiso.c
PARDISO_LIB := $(VENV)/lib/libmctraj_pardiso.so

# The project environment, in one place: a module imported at the start of
# every interpreter of the venv (through mctraj_env.pth, which sorts before
# ros_wheels_bootstrapper.pth, so it runs before that hook re-executes Python
# with LD_LIBRARY_PATH set). `python -m mctraj_env CMD...` runs CMD in it.
define MCTRAJ_ENV_PY
# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""Environment of the mctraj_planner venv; written by the Makefile, do not edit.

Imported by mctraj_env.pth at the start of every Python process of the venv.
It puts the venv prefix, where the ROS 2 wheels and mctraj_msgs install their
share/ and lib/, on AMENT_PREFIX_PATH. ros_wheels_bootstrapper.pth then adds
the venv's lib/ to LD_LIBRARY_PATH. Run ``python -m mctraj_env CMD ARGS...``
to execute another program (cmake, a shell) in the same environment.
"""

import os
import sys


def prepend_path(name, path):
    """Put ``path`` first on the path-list variable ``name`` unless it is there."""
    parts = [part for part in os.environ.get(name, '').split(os.pathsep) if part]
    if path not in parts:
        os.environ[name] = os.pathsep.join([path, *parts])


prepend_path('AMENT_PREFIX_PATH', sys.prefix)

if __name__ == '__main__':
    if len(sys.argv) < 2:
        sys.stderr.write('usage: python -m mctraj_env CMD [ARGS...]\n')
        sys.exit(2)
    os.execvp(sys.argv[1], sys.argv[1:])
endef

.PHONY: setup run test clean

setup: $(STAMP_PKG) $(PARDISO_LIB)

$(STAMP_VENV):
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' || \
		{ echo "error: $(PYTHON) is not Python 3.11; run make PYTHON=/path/to/python3.11" >&2; \
		exit 1; }
	$(PYTHON) -m venv $(VENV)

$(STAMP_REQ): $(STAMP_VENV) requirements.txt
	rm -f $(VENV)/.stamp-requirements-*
	$(VPY) -m pip install --disable-pip-version-check --no-input -r requirements.txt
	$(VPY) -m pip check
	touch $@

$(STAMP_ENV): $(STAMP_REQ)
	rm -f $(VENV)/.stamp-env-*
	$(file >$(SITE)/mctraj_env.py,$(MCTRAJ_ENV_PY))
	echo 'import mctraj_env' > $(SITE)/mctraj_env.pth
	touch $@

# The wheels' exported include paths that do not exist here are dropped in
# msg_defs/CMakeLists.txt; nothing outside the repo is touched.
$(STAMP_MSG): $(STAMP_ENV)
	rm -f $(VENV)/.stamp-msgs-*
	rm -rf $(MSG_BUILD)
	$(VPY) -m mctraj_env cmake -S msg_defs -B $(MSG_BUILD) \
		-DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
		-DCMAKE_INSTALL_PREFIX=$(VENV) -DCMAKE_PREFIX_PATH=$(VENV) \
		-DPython3_EXECUTABLE=$(VPY)
	$(VPY) -m mctraj_env cmake --build $(MSG_BUILD) --parallel $$(nproc)
	$(VPY) -m mctraj_env cmake --install $(MSG_BUILD)
	$(VPY) -c 'import mctraj_msgs.msg, mctraj_msgs.srv'
	touch $@

# Editable install (PEP 660), so code changes need no reinstall; console
# scripts land in .venv/bin. An editable wheel carries no data_files, so the
# ament share is laid out here the way `colcon build --symlink-install` does:
# the index marker, and package.xml, config/ and launch/ linked to the source tree.
# (`pip install .` or colcon install the same files through setup.py.)
$(STAMP_PKG): $(STAMP_MSG)
	rm -f $(VENV)/.stamp-package-*
	$(VPY) -m pip install --disable-pip-version-check --no-input --no-deps \
		--no-build-isolation --use-pep517 -e .
	mkdir -p $(VENV)/share/ament_index/resource_index/packages $(VENV)/share/mctraj_planner
	cp resource/mctraj_planner $(VENV)/share/ament_index/resource_index/packages/
	ln -sfn $(ROOT)/package.xml $(VENV)/share/mctraj_planner/package.xml
	ln -sfn $(ROOT)/config $(VENV)/share/mctraj_planner/config
	ln -sfn $(ROOT)/launch $(VENV)/share/mctraj_planner/launch
	touch $@

$(PARDISO_LIB): $(PARDISO_SRC) $(STAMP_REQ)
	$(CC) -O2 -Wall -Wextra -std=c11 -fPIC -shared -o $@ $(PARDISO_SRC) -ldl

# The main job: start the node in-process and plan both robots through ~/plan.
# Discovery stays on this machine (the demo's client is in the same process).
run: setup
	ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST $(VENV)/bin/mctraj demo

# pytest exits 5 when it collected no test: that counts as a failure here.
test: setup
	@rc=0; ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=$(TEST_DOMAIN_ID) \
		$(VPY) -m pytest -n $(TEST_JOBS) --dist loadfile $(PYTEST_ARGS) || rc=$$?; \
	if [ $$rc -eq 5 ]; then echo 'error: pytest collected no tests' >&2; exit 1; fi; \
	exit $$rc

clean:
	rm -rf $(VENV) mctraj_planner.egg-info .pytest_cache
