# Quick start: `make study` then `make test`. Needs only Python 3.11 and make.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
TSTAMP := $(VENV)/.installed-test

.PHONY: install study test test-fast bench clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# after an install: the Newton and interior-point kernels compiled once into numba's cache
# (about 50 s), not in the first sizing (sizing/kkt_kernels.py, interior_kernels.py)
PRECOMPILE := $(PY) -c "from trenchopt.sizing.kkt_kernels import precompile; precompile()"

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e .
	$(PRECOMPILE)
	touch $@

$(TSTAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e '.[test,bench]'
	$(PRECOMPILE)
	touch $@

install: $(STAMP)

# The reference study end to end: the paper reproduction; the optimum's design-review report
# (beside the paper's Table 1 machine, with its reliability under the study's uncertain inputs);
# the Pareto fronts with their reports; the reference route: the single-point optimum's review
# with its operating envelope along the route's sections, and each section sized on its own.
study: $(STAMP)
	$(PY) studies/vu2017_reproduction.py --out out/vu2017
	$(VENV)/bin/trenchopt report studies/kiost_utv.toml --out out/kiost_utv --format html,md,pdf  # computes the first front
	$(VENV)/bin/trenchopt pareto studies/kiost_utv.toml --out out/kiost_utv --format html,md,pdf  # reuses it
	$(VENV)/bin/trenchopt report studies/kiost_route.toml --out out/kiost_route --no-front --format html,md,pdf  # its fronts are kiost_utv's
	$(VENV)/bin/trenchopt batch studies/kiost_route.toml --out out/kiost_route/batch
	$(VENV)/bin/trenchopt robust studies/kiost_route.toml --out out/kiost_route/robust --format html,md,pdf  # one machine for the route
	$(VENV)/bin/trenchopt reliable studies/kiost_utv.toml --beta-target drawbar_pull=3 --beta-target drive_torque=3 --out out/kiost_utv/reliable --format html,md,pdf  # reliability-based optimum, checked by 10^6 samples

# every core (pytest-xdist), each test file on one worker: its module fixtures are computed once
test: $(STAMP) $(TSTAMP)
	TRENCHOPT_SLOW=1 $(PY) -m pytest -q -n auto --dist loadfile

test-fast: $(STAMP) $(TSTAMP)
	$(PY) -m pytest -q -m "not slow" -n auto --dist loadfile

bench: $(TSTAMP)
	$(PY) studies/bench_sizing.py
	$(PY) studies/bench_pareto.py
	$(PY) studies/bench_reliability.py

clean:
	rm -rf out .pytest_cache
