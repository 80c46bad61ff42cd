# prfplan — the two commands of the README:
#   make demo   set up .venv, install, regenerate the paper's figures into demo-output/
#   make test   set up .venv with the test extras, lint with ruff, run the whole test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/prfplan demo --out demo-output

lint: $(STAMP)
	$(BIN)/ruff check src tests

test: $(STAMP) lint
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/prfplan bench core

clean:
	rm -rf $(VENV) demo-output .pytest_cache build src/*.egg-info
