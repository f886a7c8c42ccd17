# One command each, on a fresh machine: every target creates .venv and installs the project first.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-all bench lint clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# Exit 1 is a FAIL verdict with everything written (the report says why): the demo did its job.
demo: $(STAMP)
	$(PY) -m hrisafe demo --out runs/demo --overwrite || test $$? -eq 1

test: $(STAMP)
	$(PY) -m pytest -q

test-all: $(STAMP)
	$(PY) -m pytest -q -m ''

bench: $(STAMP)
	$(PY) benchmarks/run.py

lint: $(STAMP)
	$(VENV)/bin/ruff check hrisafe tests benchmarks
	$(VENV)/bin/ruff format --check hrisafe tests benchmarks

clean:
	rm -rf $(VENV) runs build *.egg-info
