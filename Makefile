# Every target creates the virtual environment itself on a fresh machine.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test test-unit bench lint clean

# pip byte-compiles what it installs one file after another (~22 s of CPU for these
# packages, measured with empty caches); compileall does it on every core (-j 0), leaving
# out the packages' own test folders, which nothing here imports (11 s of CPU). Every
# module launchtool and the suite use still has its bytecode before the first run, also
# where PYTHONDONTWRITEBYTECODE keeps a run from writing it. pip is upgraded first: the
# venv's bundled pip installs these packages with ~6 s more CPU than the current one.
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet --no-compile -e '.[dev]'
	$(BIN)/python -m compileall -q -j 0 -x '/tests/' $(VENV)/lib
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/launchtool optimize missions/heavy_185km.yaml
	@echo "Read the report: out/heavy_185km/optimize/report.md"

# The suite runs in TEST_WORKERS processes (pytest-xdist), a test file per worker at a
# time; the workers and the commands they start share one numba cache (tests/conftest.py).
# Bytecode is written even where the environment says not to (PYTHONDONTWRITEBYTECODE):
# else every test worker, command and pool or Dask worker the suite starts compiles
# launchtool's source anew (0.15 s of CPU for each process that imports the command
# line) and pytest rewrites every test module in each worker (3-4 s a worker, measured).
TEST_WORKERS ?= 2
test: $(STAMP)
	env -u PYTHONDONTWRITEBYTECODE $(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

# The fast tier alone (tests/unit: no slow test, no separate command-line process).
test-unit: $(STAMP)
	env -u PYTHONDONTWRITEBYTECODE $(BIN)/python -m pytest -q tests/unit

bench: $(STAMP)
	$(BIN)/python benchmarks/run_benchmarks.py

lint: $(STAMP)
	$(BIN)/ruff check launchtool tests benchmarks

clean:
	rm -rf $(VENV) out build *.egg-info
