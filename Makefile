# Quick start: `make study` then `make test`. Needs only Python 3.11 and make.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
TSTAMP := $(VENV)/.installed-test

.PHONY: install study test test-fast bench clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e .
	touch $@

$(TSTAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e '.[test,bench]'
	touch $@

install: $(STAMP)

study: $(STAMP)
	$(PY) studies/vu2017_reproduction.py --out out/vu2017

test: $(STAMP) $(TSTAMP)
	TRENCHOPT_SLOW=1 $(PY) -m pytest -q

test-fast: $(STAMP) $(TSTAMP)
	$(PY) -m pytest -q -m "not slow"

bench: $(TSTAMP)
	$(PY) studies/bench_sizing.py

clean:
	rm -rf out .pytest_cache
