# Two entry points (see README): `make bench` runs the default benchmark, `make test` the tests.
# Both create the virtual environment .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: bench test lint install fuzz

#: inputs of the long sanitizer fuzz run of the generated C (make fuzz)
FUZZ_INPUTS ?= 1000000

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

lint: $(VENV)/.installed
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

# the generated C under gcc -fsanitize=address,undefined, FUZZ_INPUTS hostile inputs (a tenth of
# them for Algorithm 2, which runs its 1000 iterations on each); make test runs 100,000
fuzz: $(VENV)/.installed
	FORCEDIST_FUZZ_INPUTS=$(FUZZ_INPUTS) $(BIN)/python -m pytest -q -s tests/hostile/test_c_fuzz.py
