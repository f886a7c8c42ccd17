# One command each, on a fresh machine: every target creates .venv and installs the project first.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-nocc test-all bench lint clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# hrisafe demo's exit status is its verdict's: 0 PASS, 1 FAIL, 3 INCONCLUSIVE (its small campaign
# is short of the 0.01 target: what the demo gives when nothing fails). make says which and
# where the report is; it fails on FAIL and on bad input, not on an INCONCLUSIVE demo.
DEMO_OUT := runs/demo
demo: $(STAMP)
	@status=0; $(PY) -m hrisafe demo --out $(DEMO_OUT) --overwrite || status=$$?; \
	if [ $$status -eq 1 ]; then \
	  echo "make demo: the verdict is FAIL; everything is written, $(DEMO_OUT)/report.pdf says why" >&2; \
	elif [ $$status -eq 3 ]; then \
	  echo "make demo: the verdict is INCONCLUSIVE: nothing failed, but the demo's few sampled worlds" \
	    "are short of the campaign's target (P(violation) <= 0.01 at 0.99 needs 459);" \
	    "$(DEMO_OUT)/report.pdf says so; 'hrisafe verify $(DEMO_OUT)' runs the full campaign" >&2; \
	  status=0; \
	fi; \
	exit $$status

# The suite runs on every core (pytest-xdist); a test file stays on one worker, so the fixtures
# a file shares are built once per worker that runs it.
PARALLEL := -n auto --dist loadfile

test: $(STAMP)
	$(PY) -m pytest -q $(PARALLEL)

# The fast suite as on a machine without a C compiler: PATH holds links to every program on it
# but the C compilers, $$CC is unset and the kernel cache is a new empty folder (a cached
# library would otherwise be loaded), so the loop runs its Python systems throughout.
test-nocc: $(STAMP)
	@set -e; tmp=$$(mktemp -d); mkdir "$$tmp/bin" "$$tmp/cache"; \
	for dir in $$(echo "$$PATH" | tr ':' ' '); do \
	  for prog in "$$dir"/*; do \
	    name=$${prog##*/}; \
	    case "$$name" in cc|c89*|c99*|gcc*|*-gcc*|clang*|tcc) continue;; esac; \
	    if [ -x "$$prog" ] && [ ! -e "$$tmp/bin/$$name" ]; then ln -s "$$prog" "$$tmp/bin/$$name"; fi; \
	  done; \
	done; \
	status=0; env -u CC PATH="$$tmp/bin" HRISAFE_CACHE_DIR="$$tmp/cache" \
	  $(PY) -m pytest -q $(PARALLEL) $(PYTEST_ARGS) || status=$$?; \
	rm -rf "$$tmp"; exit $$status

test-all: $(STAMP)
	$(PY) -m pytest -q -m '' $(PARALLEL)

bench: $(STAMP)
	$(PY) benchmarks/run.py

lint: $(STAMP)
	$(VENV)/bin/ruff check hrisafe tests benchmarks
	$(VENV)/bin/ruff format --check hrisafe tests benchmarks

clean:
	rm -rf $(VENV) runs build *.egg-info
