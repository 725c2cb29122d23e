# Two entry points (see README): `make bench` runs the default benchmark, `make test` the tests.
# Both create the virtual environment .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: bench test lint install install-check results firmware-check

$(VENV)/.installed: pyproject.toml setup.py
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $@

install: $(VENV)/.installed

bench: $(VENV)/.installed
	$(BIN)/forcedist bench

# everything under results/: the default benchmark, the atlas of each built-in model and the
# four simulations (the per-row CSVs are not committed; see .gitignore)
MODELS := awiwi-index awiwi-thumb
SIMULATIONS := stiffness observer tendon cascade closed-loop
results: $(VENV)/.installed
	$(BIN)/forcedist bench
	for m in $(MODELS); do $(BIN)/forcedist atlas --model $$m || exit 1; done
	for s in $(SIMULATIONS); do $(BIN)/forcedist simulate $$s || exit 1; done

test: $(VENV)/.installed
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/basedpyright
	$(BIN)/python -m pytest -q

# the generated C on a Cortex-M7: strict gcc/clang builds, the cross build, the test vectors on an
# emulated board (QEMU), the README footprint (firmware/check.py); installs its tools (apt)
firmware-check: $(VENV)/.installed
	firmware/toolchain.sh
	$(BIN)/python firmware/check.py

lint: $(VENV)/.installed
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

# pip install . into a fresh venv, then bench/codegen/atlas/simulate from a folder outside the
# checkout (a few minutes; not part of `make test`)
install-check:
	.ci/install-check $(PYTHON)

