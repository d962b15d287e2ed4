# Two promises (see README): `make run` serves the shipped models, `make test` runs the test suite.
# Both create and then reuse a virtual environment in .venv.
PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: run test lint venv clean

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[train,dev]'
	@touch $(STAMP)

venv: $(STAMP)

run: $(STAMP)
	$(VENV)/bin/image2mesh serve

lint: $(STAMP)
	$(VENV)/bin/ruff check service training tests benchmarks
	$(VENV)/bin/mypy service

test: lint
	$(VENV)/bin/pytest

clean:
	rm -rf $(VENV) var .pytest_cache .mypy_cache .ruff_cache
