# Two promises (see README): `make run` serves the shipped models, `make test` runs the test suite.
# Both create and then reuse a virtual environment in .venv, installed from the lock
# requirements/dev.txt (every package pinned with its hashes); `make lock` regenerates the locks.
PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
LOCK := requirements/dev.txt
SERVICE_LOCK := requirements/service.txt
CUDA_LOCK := requirements/service-cuda.txt
# Where uv finds the torch 2.13.0 CPU wheel when it locks (pip finds it through its own config):
# a folder or a page of wheels. On this project's machines pip's find-links already names it.
TORCH_WHEELS ?= $(PIP_FIND_LINKS)
COMPILE = UV_FIND_LINKS="$(TORCH_WHEELS)" $(VENV)/bin/uv pip compile --quiet --python-version 3.11 \
	--generate-hashes --custom-compile-command "make lock"

.PHONY: run test lint venv lock upgrade clean system bench

$(STAMP): $(LOCK) pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --require-hashes --no-deps -r $(LOCK)
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	@touch $(STAMP)

venv: $(STAMP)

run: $(STAMP)
	$(VENV)/bin/image2mesh serve

lint: $(STAMP)
	$(VENV)/bin/ruff check service training tests benchmarks
	$(VENV)/bin/mypy service

# axe-core for the page's accessibility check, from tests/page/package-lock.json (npm ci)
AXE := tests/page/node_modules/axe-core/axe.min.js
$(AXE): tests/page/package-lock.json
	@if command -v npm >/dev/null; then cd tests/page && npm ci --no-audit --no-fund --silent; \
	else echo "npm is not installed: the page's accessibility check will skip (fail under CI)"; fi

test: lint $(AXE)
	$(VENV)/bin/pytest

# The benchmark suite: BENCHMARKS.md, docs/benchmarks/ (about 25 minutes; needs wrk, `make system`)
bench: $(STAMP)
	$(PY) -m benchmarks.suite

# Debian's PostgreSQL, nginx, Chromium and wrk, which the registry, proxy, page and benchmark tests run (skipped without them
# outside CI); as root with apt-get.
system:
	bash .ci/system-packages

# The locks from pyproject.toml, keeping every pin that still satisfies it (after a range was
# edited); `make upgrade` takes the newest release of everything instead. The service lock is
# resolved within the full one, so that both hold the same versions; the CUDA image's lock is the
# service lock with onnxruntime-gpu in place of onnxruntime.
lock: $(STAMP)
	$(COMPILE) $(UPGRADE) pyproject.toml requirements/build.in --extra train --extra dev -o $(LOCK)
	$(COMPILE) pyproject.toml requirements/build.in -c $(LOCK) -o $(SERVICE_LOCK)
	$(COMPILE) pyproject.toml requirements/build.in requirements/cuda.in --no-emit-package onnxruntime \
		-c $(LOCK) -o $(CUDA_LOCK)

upgrade:
	$(MAKE) lock UPGRADE=--upgrade

clean:
	rm -rf $(VENV) var .pytest_cache .mypy_cache .ruff_cache tests/page/node_modules
