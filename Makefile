# prfplan — the two commands of the README:
#   make demo   set up .venv, install, regenerate the paper's figures into demo-output/
#   make test   set up .venv with the test extras; ruff, mypy, import-linter, then the whole
#               test suite with coverage (floor in COVERAGE_FLOOR)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

COVERAGE_FLOOR ?= 88

.PHONY: demo test lint typecheck bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/prfplan demo --out demo-output

lint: $(STAMP)
	$(BIN)/ruff check src tests
	$(BIN)/lint-imports --no-cache

typecheck: $(STAMP)
	$(BIN)/mypy

test: $(STAMP) lint typecheck
	$(BIN)/python -m pytest -q --cov --cov-report= --cov-fail-under=$(COVERAGE_FLOOR)

bench: $(STAMP)
	$(BIN)/prfplan bench core

clean:
	rm -rf $(VENV) demo-output .pytest_cache build src/*.egg-info
