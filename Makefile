# roadsim: `make run` runs the main job on the bundled defaults, `make test` the test suite.
# Both create .venv with python3 -m venv if it is missing and (re)install the project,
# which compiles the MuJoCo plugin, whenever its sources changed.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.roadsim-installed
SOURCES := pyproject.toml CMakeLists.txt __init__.py cli.py files.py plotting.py settings.py setups.py \
	$(wildcard hydraulics/*.py hydraulics/plugin/*.h hydraulics/plugin/*.cc envs/native/* assets/* assets/vehicles/* assets/rigs/* \
	benchmarks/*.py controllers/*.py envs/*.py roads/*.py runs/*.py metrics/*.py experiments/*.py experiments/sweeps/* \
	roads/data/* train/*.py train/policies/* commands/*.py)
OUT ?= out

.PHONY: run test bench docs clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python $(SOURCES)
	$(BIN)/python -m pip install --quiet ".[test,train,distributed,benchmark]"
	touch $@

RESULTS ?= results

# the headline: Tables 5-1 to 5-3 on the bundled IRI-170 road at 35 and 55 mph
run: $(STAMP)
	$(BIN)/roadsim experiment tables --json $(RESULTS)/ch5_tables.json --plot-dir $(RESULTS)

test: $(STAMP)
	$(BIN)/python -m pytest -q tests

bench: $(STAMP)
	$(BIN)/roadsim bench --json $(OUT)/bench.json

# docs/commands.md, the command reference, rendered from the parser (tests/test_docs.py checks it)
docs: $(STAMP)
	$(BIN)/python -c "import pathlib; from roadsim.cli import commands_markdown; \
	pathlib.Path('docs/commands.md').write_text(commands_markdown())"

clean:
	rm -rf $(VENV) build $(OUT) $(RESULTS)
