# The two README commands. `make demo` sets everything up on a fresh machine and runs the
# main demo; `make test` runs the linters, the architecture contracts and the test suite.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-all bench lint docs setup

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
