# The README's two commands: `make demo` and `make test`. Each creates .venv on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= egl

.PHONY: demo test test-slow clean

# Naming mujoco with --upgrade installs the newest MuJoCo the pin allows, also in a venv that
# has an older one (pip keeps a dependency that still satisfies a widened pin).
$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --upgrade -e '.[dev]' mujoco
	touch $@

# The paper's Fig. 2 rod in physics into a stable folder; the run prints where its video, figure
# and data went.
demo: $(VENV)/.installed
	$(VENV)/bin/deformbench run experiments/paper_fig2_rod.yaml --out runs/demo --force

# The fast suite; `make test-slow` runs the tests marked slow (CI runs both).
test: $(VENV)/.installed
	$(PY) -m pytest -n 2 -q -m "not slow"

test-slow: $(VENV)/.installed
	$(PY) -m pytest -n 2 -q -m slow

clean:
	rm -rf $(VENV) runs .pytest_cache .hypothesis
