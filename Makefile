# Two entry points (see README): `make bench` runs the default benchmark, `make test` the tests.
# Both create the virtual environment .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: bench test lint install firmware-check

$(VENV)/.installed: pyproject.toml setup.py
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $@

install: $(VENV)/.installed

bench: $(VENV)/.installed
	$(BIN)/forcedist bench

test: $(VENV)/.installed
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest -q

# the generated C on a Cortex-M7: strict gcc/clang builds, the cross build, the test vectors on an
# emulated board (QEMU), the README footprint (firmware/check.py); installs its tools (apt)
firmware-check: $(VENV)/.installed
	firmware/toolchain.sh
	$(BIN)/python firmware/check.py

lint: $(VENV)/.installed
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .
