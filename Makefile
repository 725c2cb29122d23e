# Two entry points (see README): `make bench` runs the default benchmark, `make test` the tests.
# Both create the virtual environment .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
# the tests on every core (pytest-xdist), one test file per worker so that a file's fixtures are
# built once; `make test PYTEST_PARALLEL=` runs them in one process
PYTEST_PARALLEL ?= -n auto --dist loadfile

.PHONY: bench test lint install install-check results firmware-check fuzz lock test-latest docs docs-check mutation

#: inputs of the long sanitizer fuzz run of the generated C (make fuzz)
FUZZ_INPUTS ?= 1000000
#: the modules `make mutation` mutates (all ten by default), its mutmut workers and the time
#: limit of each module's run (s)
MUTATION_MODULES ?= forcedist/judging.py forcedist/feasibility.py forcedist/validate.py \
	forcedist/exported/driver.py forcedist/kernel/problem.py forcedist/kernel/bounds.py \
	forcedist/kernel/local.py forcedist/qp/dense.py forcedist/solvers/branch_bound.py \
	forcedist/springs.py
MUTATION_JOBS ?= 1
MUTATION_TIMEOUT ?= 3600

# the pinned versions of constraints.txt: a fresh clone installs what the tests and the committed
# results were run with, not whatever the registry serves that day
$(VENV)/.installed: pyproject.toml setup.py constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e '.[dev]'
	touch $@

install: $(VENV)/.installed

# the documentation's tools (the docs extra), on top of the dev install
$(VENV)/.docs-installed: $(VENV)/.installed
	$(BIN)/pip install --quiet -c constraints.txt -e '.[dev,docs]'
	touch $@

bench: $(VENV)/.installed
	$(BIN)/forcedist bench

# everything under results/: the default benchmark, the atlas of each built-in model and the
# four simulations (the per-row CSVs are not committed; see .gitignore)
MODELS := awiwi-index awiwi-thumb
SIMULATIONS := stiffness observer tendon cascade closed-loop
# the cascade and the closed loop on hands of their own MJCF files (results/simulations/NAME/<model>)
CASCADE_MODELS := examples/mjcf-finger/finger.toml examples/mjcf-thumb/thumb.toml
CLOSED_LOOP_MODELS := examples/mjcf-finger/finger.toml examples/mjcf-wrapped-finger/finger.toml \
	tests/data/published/myosuite/finger.toml
results: $(VENV)/.installed
	$(BIN)/forcedist bench
	for m in $(MODELS); do $(BIN)/forcedist atlas --model $$m || exit 1; done
	for s in $(SIMULATIONS); do $(BIN)/forcedist simulate $$s || exit 1; done
	for m in $(CASCADE_MODELS); do $(BIN)/forcedist simulate cascade --model $$m || exit 1; done
	for m in $(CLOSED_LOOP_MODELS); do \
		$(BIN)/forcedist simulate closed-loop --model $$m || exit 1; done

test: $(VENV)/.installed
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/basedpyright
	$(BIN)/python -m pytest -q $(PYTEST_PARALLEL)

# the documentation site into site/ (mkdocs.yml, docs/), offline, every warning an error
docs: $(VENV)/.docs-installed
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir site

# the built site in headless Chromium (Debian's /usr/bin/chromium: apt-get install chromium):
# every page loads without a console error, images render, the search works; the hooks tests
docs-check: docs
	$(BIN)/python -m pytest -q tests/docs

# the generated C on a Cortex-M7: strict gcc/clang builds, the cross build, the test vectors on an
# emulated board (QEMU), the README footprint (firmware/check.py); installs its tools (apt)
firmware-check: $(VENV)/.installed
	firmware/toolchain.sh
	$(BIN)/python firmware/check.py

# constraints.txt anew from the current .venv (after an upgrade made on purpose); with the docs
# extra installed, so that its pins stay
lock: $(VENV)/.docs-installed
	{ grep '^#' constraints.txt; $(BIN)/pip freeze --exclude-editable; } > constraints.tmp
	mv constraints.tmp constraints.txt

# the tests against the newest releases of every dependency, in their own .venv-latest: shows
# upstream drift before it reaches constraints.txt (not part of CI)
test-latest:
	rm -rf .venv-latest
	$(PYTHON) -m venv .venv-latest
	.venv-latest/bin/pip install --quiet --upgrade pip
	.venv-latest/bin/pip install --quiet -e '.[dev]'
	.venv-latest/bin/pip freeze --exclude-editable | grep -iE '^(casadi|jax|cvxpy|mujoco|numpy|scipy|highspy|qpsolvers)=='
	.venv-latest/bin/python -m pytest -q $(PYTEST_PARALLEL)

lint: $(VENV)/.installed
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

# pip install . into a fresh venv, then bench/codegen/atlas/simulate from a folder outside the
# checkout (a few minutes; not part of `make test`)
install-check:
	.ci/install-check $(PYTHON)

# the generated C under gcc -fsanitize=address,undefined, FUZZ_INPUTS hostile inputs (a tenth of
# them for Algorithm 2, which runs its 1000 iterations on each); make test runs 100,000
fuzz: $(VENV)/.installed
	FORCEDIST_FUZZ_INPUTS=$(FUZZ_INPUTS) $(BIN)/python -m pytest -q -s tests/hostile/test_c_fuzz.py


# mutation testing (mutmut, not part of `make test` or CI: about an hour on 2 cores): each module
# of MUTATION_MODULES mutated in turn, its mutants run against that module's own fast tests
# (tests/mutation/run.py), into mutants/<dotted module name>/ (a rerun tests only what changed);
# then the
# per-module counts with the equivalent mutants of tests/mutation/equivalent.toml set aside
# (fails below a 90 % kill rate), and the issue's hand-made sample (tests/mutation/hand_sample.py)
mutation: $(VENV)/.installed
	for m in $(MUTATION_MODULES); do \
		MUTATION_JOBS=$(MUTATION_JOBS) timeout $(MUTATION_TIMEOUT) \
			$(BIN)/python tests/mutation/run.py run $$m || exit 1; \
	done
	$(BIN)/python tests/mutation/run.py report
	$(BIN)/python tests/mutation/hand_sample.py
