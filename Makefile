# Two commands for a new user (see README): `make bench` and `make test`.
# Both create .venv if it is missing and install what they need into it.

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
EXTRAS := rl,plot,bench

.PHONY: bench test lint perf clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --upgrade pip

# torch first, pinned, so that stable-baselines3 does not pull a multi-GB CUDA build.
$(VENV)/.installed: $(PY) pyproject.toml
	$(PIP) install torch==2.13.0
	$(PIP) install -e ".[$(EXTRAS)]"
	touch $@

$(VENV)/.installed-dev: $(VENV)/.installed
	$(PIP) install -e ".[$(EXTRAS),zoo,dev,video,ray]"
	touch $@

# The main job: Table 2 reproduced (every scripted policy, then the shipped learned ones:
# ppo, ppo-general, il-general; 7 workspaces x 15 trials) into results/.
bench: $(VENV)/.installed
	$(VENV)/bin/hvff-bench
	cat results/table.md

# pytest-xdist: one worker per core of the 2-core machine the suite is sized for (tests/conftest.py
# gives each worker one torch/BLAS/numba thread). loadgroup keeps each xdist_group in one
# worker: the Ray tests and the fixtures they share. The 25 slowest tests are listed, to keep
# the slow marker honest (2 s or more).
TEST_WORKERS ?= 2

test: $(VENV)/.installed-dev lint
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadgroup --durations=25

lint: $(VENV)/.installed-dev
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy

# Throughput figures for the README's Performance section.
perf: $(VENV)/.installed
	$(PY) benchmarks/perf_env.py
	$(PY) benchmarks/perf_policies.py

clean:
	rm -rf $(VENV) examples/out .pytest_cache .mypy_cache .ruff_cache
