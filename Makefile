# The two commands: `make run` and `make test`. Each creates .venv if missing and installs what it needs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: run test test-lowest lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed-run: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	$(BIN)/python -m stablefuzzy._compile
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test,control,dask]'
	$(BIN)/python -m stablefuzzy._compile
	touch $@ $(VENV)/.installed-run

run: $(VENV)/.installed-run
	$(BIN)/stablefuzzy run --out results

test: $(VENV)/.installed-test
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy src
	$(BIN)/python -m pytest -q

# The suite once more at the lowest supported versions (ci/lowest.txt = pyproject's lower bounds), in its own venv.
LOWEST := .venv-lowest
$(LOWEST)/.installed: pyproject.toml ci/lowest.txt
	$(PYTHON) -m venv $(LOWEST)
	$(LOWEST)/bin/python -m pip install --quiet --upgrade pip
	$(LOWEST)/bin/python -m pip install --quiet -c ci/lowest.txt -e '.[test,control,dask]'
	touch $@

test-lowest: $(LOWEST)/.installed
	NUMBA_CACHE_DIR=$(CURDIR)/$(LOWEST)/numba-cache $(LOWEST)/bin/python -m pytest -q -p no:cacheprovider

bench: $(VENV)/.installed-test
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	$(BIN)/python benchmarks/fuzzy_engine.py

clean:
	rm -rf $(VENV) $(LOWEST) results
