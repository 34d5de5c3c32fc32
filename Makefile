# The two README commands. `make demo` sets everything up on a fresh machine and runs the
# main demo; `make test` runs the linters, the architecture contracts and the test suite.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-all bench lint docs setup fuzz soak

setup: $(STAMP)

$(STAMP): pyproject.toml
	bash .ci/setup
	touch $(STAMP)

# the kitting demo of seed 002: clear a pallet (3 alternators, 1 wrong part) into the kit in
# the simulated lab; prints every cycle and writes out/kitting_box.png
demo: $(STAMP)
	$(VENV)/bin/skiros run tasks/kitting_lab.yaml

# mypy: skiros/ (strict on skiros.world and skiros.skill) and the plugin libraries, as
# configured in pyproject.toml; its incremental cache in .mypy_cache/ makes a re-run fast
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/lint-imports
	$(VENV)/bin/mypy

# the API reference of skiros and the plugin libraries, from the docstrings (pdoc), into out/api;
# a pdoc warning or a cross-reference that does not resolve fails it (tools/api_docs.py)
docs: $(STAMP)
	$(PY) tools/api_docs.py out/api

test: lint docs
	$(PY) -m pytest

test-all: lint docs
	$(PY) -m pytest -m ""

bench: $(STAMP)
	$(VENV)/bin/skiros bench wm

# atheris fuzz targets (fuzz/, one per input format), FUZZ_SECONDS each (FUZZ_RUNS: stop a target
# after that many inputs); prints inputs tried and failures per target; new inputs go to fuzz/corpus
FUZZ_SECONDS ?= 60
FUZZ_RUNS ?=
fuzz: $(STAMP)
	$(PY) -m fuzz --seconds $(FUZZ_SECONDS) $(if $(FUZZ_RUNS),--runs $(FUZZ_RUNS))

# issue 16's soak: SOAK_CYCLES kitting cycles in one process (pallets reloaded; 1000 take hours),
# sampling RSS, PyBullet bodies, file handles, world-model and trace size, lost world-model changes;
# prints the table and writes SOAK_JSON (soak_cycles, soak_rss_growth_ratio, soak_lost_changes, ...)
SOAK_CYCLES ?= 1000
SOAK_JSON ?= out/soak.json
soak: $(STAMP)
	rm -f $(SOAK_JSON)
	$(VENV)/bin/skiros bench soak --cycles $(SOAK_CYCLES) --json $(SOAK_JSON)
