# Every target builds .venv itself from nothing but python3.11 and make.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
PIP := $(BIN)/python -m pip

.PHONY: reproduce test lint typecheck bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --upgrade pip

# Stamp files record which extras are installed, so a second run installs nothing.
$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(PIP) install -e .
	touch $@

$(VENV)/.installed-dev: pyproject.toml | $(BIN)/python
	$(PIP) install -e ".[dev]"
	touch $@ $(VENV)/.installed

reproduce: $(VENV)/.installed
	$(BIN)/sgeval reproduce quick --out runs/quick

test: $(VENV)/.installed-dev
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples
	$(BIN)/mypy
	$(BIN)/python -m pytest -q

bench: $(VENV)/.installed-dev
	uptime
	$(BIN)/python benchmarks/bench_predictors.py
	$(BIN)/python benchmarks/bench_batched.py
	$(BIN)/python benchmarks/profile_predictors.py
	$(BIN)/python benchmarks/bench_evaluator.py

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
