# robench: two commands do all the set-up on a fresh machine.
#   make run   create .venv if absent, install, run the smoke suite and its report
#              (--replace: a smoke store left by an older robench is taken over, not refused;
#              the report also as one page, results/smoke-report/report.html)
#   make test  create .venv if absent, install, run the tests (what CI runs)
#
# Both install from the lock, requirements/lock.txt: the exact versions, with their hashes, of
# every runtime and development dependency, the simulator, numpy, gymnasium and torch included
# (the CPU build of PyTorch 2.13.0: on the development machine a wheel on local disk; elsewhere
# `make test PIP_INDEX="--extra-index-url https://download.pytorch.org/whl/cpu"`). These are the
# versions the golden files and the reference stores were made with (docs/reproducibility.md).
#   make lock  refresh the lock after a change of pyproject.toml's dependencies or of
#              requirements/pins.txt; what is already locked stays (UPGRADE=--upgrade moves all)

PYTHON ?= python3
VENV ?= .venv
LOCK := requirements/lock.txt
PIP_INDEX ?=
UPGRADE ?=
# where the lock's torch wheel is found when it is refreshed (the development machine's disk)
LOCK_SOURCES ?= --find-links /opt/wheels
PY := $(VENV)/bin/python
STAMP := $(VENV)/.robench-installed
PYTEST_ARGS ?= -m "not slow"

.PHONY: run test install lint clean lock

$(STAMP): pyproject.toml $(LOCK) examples/robench-worst-half/pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --require-hashes --no-deps $(PIP_INDEX) -r $(LOCK)
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e examples/robench-worst-half
	$(PY) -m robench.environment
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(VENV)/bin/robench run suites/smoke.yaml --results results --replace
	$(VENV)/bin/robench report --results results --suite smoke --paper --out results/smoke-report \
		--html results/smoke-report/report.html
	@echo
	@echo "make run: the smoke suite's trials are in results/smoke/; its report:"
	@echo "  results/smoke-report/report.html  one page with every table and figure"
	@echo "  results/smoke-report/report.md    the same as text, figures beside it"
	@echo "  robench report --results results --suite smoke --full   every table here"

test: $(STAMP)
	$(PY) -m pytest $(PYTEST_ARGS)

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

lock: $(STAMP)
	$(PY) -m pip install --quiet "uv>=0.9"
	$(VENV)/bin/uv pip compile pyproject.toml --extra dev --extra ray --extra tracking \
		--extra fast -c requirements/pins.txt --generate-hashes --python-version 3.11 \
		--python-platform x86_64-manylinux_2_28 $(LOCK_SOURCES) --no-emit-find-links \
		--custom-compile-command "make lock" $(UPGRADE) -o $(LOCK)

clean:
	rm -rf $(VENV) build *.egg-info
