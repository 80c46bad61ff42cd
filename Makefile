# prfplan — the two commands of the README:
#   make demo   set up .venv, install, regenerate the paper's figures into demo-output/
#   make test   set up .venv with the test extras; ruff, mypy, import-linter, the docs site
#               (strict) and the first-run numba compilation side by side, then the whole
#               test suite with coverage (floor in COVERAGE_FLOOR), then the tutorial
#               notebook (executed by nbmake)
#   make docs   build the documentation site into site/ (mkdocs build --strict, offline)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

COVERAGE_FLOOR ?= 88

.PHONY: demo test lint typecheck docs notebook warm bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/prfplan demo --out demo-output

lint: $(STAMP)
	$(BIN)/ruff check src tests tools
	$(BIN)/lint-imports --no-cache

typecheck: $(STAMP)
	$(BIN)/mypy

docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet

notebook: $(STAMP)
	$(BIN)/python -m pytest -q -p no:cacheprovider --nbmake docs/tutorial.ipynb

# the linters, the docs build and the first-run numba compilation (tools/warm_kernels.py)
# share the two cores, then the tests run on compiled kernels
test: $(STAMP)
	$(MAKE) --no-print-directory -j2 --output-sync=target lint typecheck docs warm
	$(BIN)/python -m pytest -q --cov --cov-report= --cov-fail-under=$(COVERAGE_FLOOR)
	$(MAKE) --no-print-directory notebook

warm: $(STAMP)
	$(BIN)/python tools/warm_kernels.py

bench: $(STAMP)
	$(BIN)/prfplan bench core

clean:
	rm -rf $(VENV) demo-output .pytest_cache build site src/*.egg-info
