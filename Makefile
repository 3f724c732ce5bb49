# One entry point for people and CI. `make demo` and `make test` work on a fresh machine with
# Python 3.11 and make: they create .venv, install the CPU build of torch and the package.
PYTHON ?= python3.11
VENV ?= .venv
BIN := $(VENV)/bin
TORCH ?= torch==2.13.0
STAMP := $(VENV)/.installed

.PHONY: install demo test test-fast lint type docs bench check clean

$(STAMP): setup.cfg pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	# CPU build first: an unpinned torch (asked for by SB3) would pull a multi-GB CUDA build.
	$(BIN)/python -m pip install --quiet "$(TORCH)"
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/sb3-latent-bonus demo --out runs/demo

test: $(STAMP)
	$(BIN)/python -m pytest

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check sb3_latent_bonus tests benchmarks examples docs/conf.py
	$(BIN)/ruff format --check sb3_latent_bonus tests benchmarks examples docs/conf.py

type: $(STAMP)
	$(BIN)/mypy

docs: $(STAMP)
	$(BIN)/sphinx-build -W --keep-going -b html -q docs docs/_build/html

bench: $(STAMP)
	$(BIN)/python benchmarks/env_speed.py

check: test lint type docs

clean:
	rm -rf docs/_build .pytest_cache .mypy_cache .ruff_cache
