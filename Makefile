# esc-ros: every target does its own set-up first (idempotent), so each works on a fresh clone.
SHELL := /bin/bash
.DEFAULT_GOAL := help
ENV := source scripts/env.sh &&
# Tests run one ROS domain per test; keep discovery on this host.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: help setup build demo test lint pytest sample-bag clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-11s %s\n", $$1, $$2}'

setup:  ## create .venv, install the pinned requirements, patch the ROS wheels, colcon build
	@bash scripts/setup.sh

build: setup  ## same as setup (colcon build is incremental)

demo: setup  ## run the whole graph on the simulated house; prints a result, writes results/demo/demo.png
	@$(ENV) esc demo --out results/demo

lint: setup  ## ruff, mypy, and the import layering contracts (pyproject.toml)
	@$(ENV) ruff check src esc_sim_bridge esc_perception esc_mapping esc_reasoning esc_planner test scripts
	@$(ENV) mypy
	@$(ENV) PYTHONPATH="$$PWD/src:$$PWD/esc_sim_bridge:$$PWD/esc_perception:$$PWD/esc_mapping:$$PWD/esc_reasoning:$$PWD/esc_planner:$$PYTHONPATH" \
	  lint-imports --no-cache

# Two passes: the core tests with ROS hidden from Python (test/no_ros: they need none of it),
# then the tests marked ros. Together they are every test (`python -m pytest` runs them in one).
# The core pass runs on two pytest-xdist workers (each test has its own tmp_path); the ROS pass
# stays serial, one live graph at a time, so that its timings are not halved by a neighbour.
pytest: setup  ## the test suite only: core tests without ROS, then the ROS tests
	@$(ENV) PYTHONPATH="$$PWD/test/no_ros:$$PYTHONPATH" python -m pytest -p esc_no_ros -m "not ros" -n 2 --durations=10
	@$(ENV) python -m pytest -m ros --durations=15

test: lint pytest  ## everything CI runs: set-up, lint, the full test suite

sample-bag: setup  ## re-record bags/sample (see bags/README.md)
	@rm -rf bags/sample
	@$(ENV) esc launch --params bags/sample_params.yaml --goal toilet --duration 15 \
	  --lockstep --record bags/sample --compression zstd
	@$(ENV) esc bag info bags/sample

clean:  ## remove build outputs (keeps .venv)
	rm -rf build install log results .stamps/colcon
