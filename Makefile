# Two commands for a new user (see README): `make bench` and `make test`.
# Both create .venv if it is missing and install what they need into it, at the exact
# versions of constraints.txt (the lock). `make lock` refreshes the lock; `make test-latest`
# runs the suite on today's latest releases instead (its own venv, no lock).

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
EXTRAS := rl,plot,bench,maps
DEV_EXTRAS := $(EXTRAS),zoo,dev,video,ray,docs
LOCK   := constraints.txt
# pip's constraints option for the lock; empty (`make ... CONSTRAINTS=`) installs the newest
# releases that pyproject.toml's ranges admit.
CONSTRAINTS ?= -c $(LOCK)
# torch first, pinned, so that stable-baselines3 does not pull a multi-GB CUDA build. The
# lock pins the same version (.ci/check_lock.py checks the install against it).
TORCH  := torch==2.13.0

.PHONY: bench test test-latest lint lock check-lock perf docs docs-serve docs-figures clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install $(CONSTRAINTS) --upgrade pip

$(VENV)/.installed: $(PY) pyproject.toml $(LOCK)
	$(PIP) install $(CONSTRAINTS) $(TORCH)
	$(PIP) install $(CONSTRAINTS) -e ".[$(EXTRAS)]"
	touch $@

$(VENV)/.installed-dev: $(VENV)/.installed
	$(PIP) install $(CONSTRAINTS) -e ".[$(DEV_EXTRAS)]"
	touch $@

# The main job: Table 2 reproduced (the default scripted policies, then the shipped learned ones:
# ppo, ppo-general, il-general, il-partial-map, il-sensed, il-sensors; 7 workspaces x 15
# trials) into results/.
bench: $(VENV)/.installed
	$(VENV)/bin/hvff-bench
	cat results/table.md

# pytest-xdist: one worker per core of the 2-core machine the suite is sized for (tests/conftest.py
# gives each worker one torch/BLAS/numba thread). loadgroup keeps each xdist_group in one
# worker: the Ray tests and the fixtures they share. The 25 slowest tests are listed, to keep
# the slow marker honest (2 s or more).
TEST_WORKERS ?= 2

test: $(VENV)/.installed-dev lint docs
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadgroup --durations=25

# The documentation site (docs/, Sphinx + furo + MyST) into docs/_build/html, warnings as
# errors: a broken link, a missing reference or a docstring that does not render fails it
# (--keep-going lists them all first). `make test` builds it before the suite, whose
# tests/docs/test_site.py then opens it in headless Chromium.
DOCS_OUT := docs/_build/html
DOCS_PORT ?= 8000

docs: $(VENV)/.installed-dev
	rm -rf docs/api/_autosummary
	$(PY) -m sphinx -b html -W --keep-going -q docs $(DOCS_OUT)

# Serve the built site on http://localhost:$(DOCS_PORT)/ (Ctrl-C stops it).
docs-serve: docs
	$(PY) -m http.server $(DOCS_PORT) --bind 127.0.0.1 --directory $(DOCS_OUT)

# Regenerate the gallery (docs/gallery.py: every policy on a few workspaces, rgb_array,
# headless); the PNGs and the outcome table are committed, so `make docs` needs
# none of this.
docs-figures: $(VENV)/.installed-dev
	$(PY) docs/gallery.py

# The lock agrees with pyproject.toml, and (with the lock in use) every installed package is
# the locked version.
check-lock: $(VENV)/.installed-dev
	$(PY) .ci/check_lock.py $(if $(CONSTRAINTS),--installed)

lint: $(VENV)/.installed-dev check-lock
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy

# The suite on the newest releases pyproject.toml admits (no lock), in a venv of its own, so
# that an upgrade is a decision: if it passes, `make lock` takes the new versions.
test-latest:
	$(MAKE) test VENV=.venv-latest CONSTRAINTS=

# Re-resolve every dependency (no lock) in a scratch venv and freeze it into constraints.txt:
# exact pins, local labels such as torch's +cpu dropped (the public version pins the same
# wheel), pip and setuptools included, the project itself left out.
lock:
	rm -rf .venv-lock
	$(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --upgrade pip
	.venv-lock/bin/python -m pip install $(TORCH)
	.venv-lock/bin/python -m pip install -e ".[$(DEV_EXTRAS)]"
	{ echo "# The lock: exact versions for \`make bench\` and \`make test\` (pip -c). Made by"; \
	  echo "# \`make lock\` on $$(date -u +%Y-%m-%d), Python $$(.venv-lock/bin/python -c 'import platform; print(platform.python_version(), platform.machine())'); do not edit."; \
	  .venv-lock/bin/python -m pip freeze --all --exclude-editable \
	    | grep -v -i '^hvff-gym' | sed -E 's/\+[A-Za-z0-9.]+$$//'; } > $(LOCK).new
	mv $(LOCK).new $(LOCK)
	.venv-lock/bin/python .ci/check_lock.py --installed
	rm -rf .venv-lock

# Throughput figures for the Performance page (docs/performance.md).
perf: $(VENV)/.installed
	$(PY) benchmarks/perf_env.py
	$(PY) benchmarks/perf_policies.py

clean:
	rm -rf $(VENV) .venv-latest .venv-lock examples/out .pytest_cache .mypy_cache .ruff_cache \
	  docs/_build docs/api/_autosummary
