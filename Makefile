# One command each on a fresh machine: the virtual environment is created on first use.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-all lint format bench docs clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,docs]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/dpcopt solve examples/scenarios/leader-three-followers.yaml

# Default run: the layer contracts (pyproject [tool.importlinter]), the site (its CLI
# examples run at build time), then the tests (excluding those marked slow; two workers
# for the two cores), whose summary line closes the output.
test: $(STAMP)
	$(BIN)/lint-imports
	$(MAKE) docs
	$(BIN)/python -m pytest -n 2 -m "not slow"

# The Sphinx site, warnings as errors; CLI examples in it run at build time.
docs: $(STAMP)
	$(BIN)/sphinx-build -W --keep-going -q -b html docs docs/_build/html
	@echo "docs: docs/_build/html/index.html"

test-all: $(STAMP)
	$(BIN)/python -m pytest -n 2

lint: $(STAMP)
	$(BIN)/lint-imports
	$(BIN)/ruff check dpcopt formulations tests examples benchmarks tools docs/_ext docs/conf.py
	$(BIN)/ruff format --check dpcopt formulations tests examples benchmarks tools docs/_ext docs/conf.py

format: $(STAMP)
	$(BIN)/ruff check --fix dpcopt formulations tests examples benchmarks
	$(BIN)/ruff format dpcopt formulations tests examples benchmarks

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[bench]"
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info docs/_build docs/tour docs/api/generated
