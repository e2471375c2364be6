# roadsim: `make run` runs the main job on the bundled defaults, `make test` the test suite.
# Both create .venv with python3 -m venv if it is missing and (re)install the project,
# which compiles the MuJoCo plugin, whenever its sources changed.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.roadsim-installed
SOURCES := pyproject.toml CMakeLists.txt __init__.py cli.py \
	$(wildcard hydraulics/*.py hydraulics/plugin/*.h hydraulics/plugin/*.cc assets/* benchmarks/*.py controllers/*.py envs/*.py envs/data/* train/*.py train/policies/*)
OUT ?= out

.PHONY: run test bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python $(SOURCES)
	$(BIN)/python -m pip install --quiet ".[test,train]"
	touch $@

run: $(STAMP)
	$(BIN)/roadsim experiment open-loop-step --lines none full close_coupled --json $(OUT)/open_loop_step.json --plot-dir $(OUT)
	$(BIN)/roadsim experiment line-frf --json $(OUT)/line_frf.json --plot-dir $(OUT)

test: $(STAMP)
	$(BIN)/python -m pytest -q tests

bench: $(STAMP)
	$(BIN)/roadsim bench --json $(OUT)/bench.json

clean:
	rm -rf $(VENV) build $(OUT)
