# Two commands set everything up on a fresh machine: `make demo` and `make test`.
# Both create .venv from the pinned requirements.txt on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
# DDS traffic stays on loopback, always; logs stay in the tree.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export ROS_LOG_DIR := $(CURDIR)/log/ros
export RCUTILS_COLORIZED_OUTPUT := 0
export FASTRTPS_DEFAULT_PROFILES_FILE := $(CURDIR)/config/fastdds_loopback.xml

.PHONY: venv demo test lint bench docs clean

venv: $(VENV)/.installed

# pip byte-compiles one file at a time; compileall -j 0 does it on every core (65 + 16 s, not 115).
$(VENV)/.installed: requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check --no-compile -r requirements.txt
	$(PY) -m compileall -q -j 0 $(VENV)/lib >/dev/null
	$(VENV)/bin/pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $@

demo: venv
	$(PY) -m vib_smoother_ros.nodes.demo --overwrite $(if $(VIEW),--view $(VIEW))

# compileall: the package's bytecode, once; where PYTHONDONTWRITEBYTECODE is set, every process
# the tests start (nodes, command lines) would otherwise compile it again, 0.3 s each.
test: venv lint
	-$(VENV)/bin/fastdds shm clean >/dev/null 2>&1
	$(PY) -m compileall -q vib_smoother_ros bench >/dev/null
	HYPOTHESIS_PROFILE=ci $(PY) -m pytest -q -n 2 --dist worksteal -m 'not serial' test
	$(PY) -m pytest -q -m serial test

lint: venv
	$(VENV)/bin/ruff check vib_smoother_ros test bench tools launch setup.py

bench: venv
	$(PY) -m bench.run

docs: venv
	$(PY) tools/readme_tables.py
	$(PY) tools/configs.py

clean:
	rm -rf build install log out .pytest_cache .ruff_cache .hypothesis
