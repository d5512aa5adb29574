# Two commands: `make run` (studies -> results/) and `make test` (pytest).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# make run needs the package alone; make test adds the test tools (pytest, scipy, Pinocchio)
RUN_STAMP := $(VENV)/.installed-run

.PHONY: run pitching test test-unit test-e2e bench install clean

$(PY):
	$(PYTHON) -m venv $(VENV)

$(RUN_STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e .
	touch $(RUN_STAMP)

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP) $(RUN_STAMP)

install: $(STAMP)

# the studies in two parallel lanes (studies/run_all.py: every line prefixed with its study;
# Ctrl-C stops them all); `$(PY) studies/run_all.py --serial` runs them one after another
run: $(RUN_STAMP)
	MPLBACKEND=Agg $(PY) studies/run_all.py

# the pitching validation study alone (make run runs it too)
pitching: $(RUN_STAMP)
	MPLBACKEND=Agg $(PY) studies/pitching.py

# --dist loadfile: a test file's module-scoped fixtures (the studies' --quick runs) run once
test: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -n auto --dist loadfile

# the tiers (tests/conftest.py): library tests alone (under a minute), end-to-end runs alone
test-unit: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -n auto --dist loadfile -m unit

test-e2e: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -n auto --dist loadfile -m e2e

bench: $(STAMP)
	$(PY) -m pip install --quiet -e '.[bench]'
	$(PY) benchmarks/forward.py
	@if [ -f benchmarks/ocp.py ]; then $(PY) benchmarks/ocp.py; fi
	@for b in benchmarks/mesh_scaling.py benchmarks/sweep.py; do if [ -f $$b ]; then $(PY) $$b; fi; done

clean:
	rm -rf $(VENV) .pytest_cache
