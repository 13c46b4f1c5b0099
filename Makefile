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

# the lock is made for CPython 3.11 (torch 2.13.0+cpu's wheel, the golden files' numpy): a
# python3.11 on PATH is taken first; another Python stops here, before anything is installed
PYTHON ?= $(or $(shell command -v python3.11 2>/dev/null),python3)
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

ifeq ($(wildcard $(PY)),)
ifneq ($(filter-out clean,$(or $(MAKECMDGOALS),install)),)
PYTHON_VERSION := $(shell $(PYTHON) -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null)
ifneq ($(PYTHON_VERSION),3.11)
$(error robench installs from a lock made for Python 3.11, and $(PYTHON) is $(if $(PYTHON_VERSION),Python $(PYTHON_VERSION),not found): install Python 3.11 and run `make $(or $(MAKECMDGOALS),install) PYTHON=python3.11`)
endif
endif
endif

$(STAMP): pyproject.toml $(LOCK) examples/robench-worst-half/pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --require-hashes --no-deps $(PIP_INDEX) -r $(LOCK) || { \
	  echo "make: the lock did not install (above). Where the CPU build of torch" \
	    "(torch==2.13.0+cpu) is not on this machine, take it from PyTorch's index:" \
	    "make $(or $(MAKECMDGOALS),install)" \
	    "PIP_INDEX=\"--extra-index-url https://download.pytorch.org/whl/cpu\" (README)" >&2; \
	  exit 1; }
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
