# The README's two commands: `make demo` and `make test`. Each creates .venv on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= egl

.PHONY: demo test test-slow lint docs docs-check docs-physics docs-bench clean

# Naming mujoco with --upgrade installs the newest MuJoCo the pin allows, also in a venv that
# has an older one (pip keeps a dependency that still satisfies a widened pin). compileall does
# for the editable package what pip does for every other one it installs: the bytecode, written
# once here, not in each test worker and subprocess (CI's PYTHONDONTWRITEBYTECODE, see below).
$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --upgrade -e '.[dev]' mujoco
	$(PY) -m compileall -q -j 0 deformbench
	touch $@

# The paper's Fig. 2 rod in physics into a stable folder; the run prints where its video, figure
# and data went.
demo: $(VENV)/.installed
	$(VENV)/bin/deformbench run experiments/paper_fig2_rod.yaml --out runs/demo --force

# The fast suite; `make test-slow` runs the tests marked slow (CI runs both). Both clear
# PYTHONDONTWRITEBYTECODE (set on CI's machines) for pytest only: the xdist workers, the CLI's
# subprocesses and the second step then reuse the compiled, assertion-rewritten modules
# (__pycache__ is git-ignored) instead of compiling them again in every process.
TEST_ENV := PYTHONDONTWRITEBYTECODE=
test: $(VENV)/.installed
	$(TEST_ENV) $(PY) -m pytest -n 2 -q -m "not slow"

# ruff with pyproject.toml's [tool.ruff] rules: zero findings (CI runs it after the tests).
lint: $(VENV)/.installed
	$(VENV)/bin/ruff check deformbench tests tools examples

# The slow tests, and every property test (pytest's hypothesis mark) again with the "thorough"
# profile's 200 examples (tests/conftest.py) instead of the fast suite's 10.
test-slow: $(VENV)/.installed
	$(TEST_ENV) $(PY) -m pytest -n 2 -q -m "slow or hypothesis" --hypothesis-profile=thorough

# The generated parts of README.md and docs/ (deformbench/docs.py): the experiments list,
# docs/schema.md, and the check-physics and bench tables rendered from their committed JSON.
docs: $(VENV)/.installed
	$(PY) -m deformbench.docs

# CI: regenerate, then fail if a generated file differs from the commit, naming it.
GENERATED := README.md docs/*.md
docs-check: docs
	@stale=$$(git diff --name-only -- $(GENERATED)); \
	if [ -n "$$stale" ]; then \
		for f in $$stale; do echo "$$f is stale: run 'make docs' and commit it"; done; \
		git --no-pager diff --stat -- $(GENERATED); exit 1; \
	fi

# Remeasure what docs/physics.md and docs/performance.md render (slow), then regenerate.
docs-physics: $(VENV)/.installed
	$(VENV)/bin/deformbench check-physics --json docs/check-physics.json
	$(MAKE) docs

docs-bench: $(VENV)/.installed
	$(VENV)/bin/deformbench bench --json docs/bench.json
	$(MAKE) docs

clean:
	rm -rf $(VENV) runs .pytest_cache .hypothesis
