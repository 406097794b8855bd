# Two entry points: `make demo` (the main job) and `make test` (lint + tests).
PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test lint format bench double-pendulum clean

$(PY):
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(PY) pyproject.toml constraints.txt
	$(PY) -m pip install --upgrade --quiet pip
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test,rl,dask,minari]"
	touch $(STAMP)

demo: $(STAMP)
	$(PY) -m lyapest.demo --out demo_output

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

test: lint
	$(PY) -m pytest

format: $(STAMP)
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

bench: $(STAMP)
	$(PY) benchmarks/bench_model_spectrum.py

# Issue 6's experiment in one command: both double-pendulum sweeps side by side
# (DP_WORKERS processes each, 8 + 8 on a 16-core machine: about 70 minutes, set
# by the six online runs), then their tables. Finished runs are skipped.
DP_WORKERS ?= 8
SUPLE := $(VENV)/bin/suple
double-pendulum: $(STAMP)
	$(SUPLE) sweep docs/results/sweep_double_pendulum.yaml --workers $(DP_WORKERS) --no-progress & \
	pid=$$!; \
	$(SUPLE) sweep docs/results/sweep_double_pendulum_random_reset.yaml --workers $(DP_WORKERS) \
		--no-progress; \
	rc=$$?; wait $$pid && test $$rc -eq 0
	$(SUPLE) table docs/results/runs/double_pendulum --out docs/results/double_pendulum --rollouts
	$(SUPLE) table docs/results/runs/double_pendulum_random_reset \
		--out docs/results/double_pendulum_random_reset --rollouts

clean:
	rm -rf $(VENV) demo_output
