# One command each on a fresh machine: the virtual environment is created on first use.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-all lint format bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/dpcopt solve examples/scenarios/leader-three-followers.yaml

# Default run: the layer contracts (pyproject [tool.importlinter]) first, then the tests
# (excluding those marked slow; two workers for the two cores).
test: $(STAMP)
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -n 2 -m "not slow"

test-all: $(STAMP)
	$(BIN)/python -m pytest -n 2

lint: $(STAMP)
	$(BIN)/lint-imports
	$(BIN)/ruff check dpcopt formulations tests examples benchmarks
	$(BIN)/ruff format --check dpcopt formulations tests examples benchmarks

format: $(STAMP)
	$(BIN)/ruff check --fix dpcopt formulations tests examples benchmarks
	$(BIN)/ruff format dpcopt formulations tests examples benchmarks

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[bench]"
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
