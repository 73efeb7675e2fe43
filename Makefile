# Two commands do everything on a fresh machine:
#   make demo   grade the bundled demo class with nbgrader and print the per-criterion table
#   make test   run the whole test suite (make test-fast skips notebooks and nbgrader runs)
export MUJOCO_GL := osmesa
PYTHON ?= .venv/bin/python
export PATH := $(CURDIR)/.venv/bin:$(PATH)
# one worker per core; each test file stays on one worker, so its module fixtures are built once, and the files
# go out in the collected order (conftest.LONG_FILES first), not largest-first as xdist would
PARALLEL ?= -n auto --dist loadfile --no-loadscope-reorder

.PHONY: setup demo test test-fast release

.setup-done: environment.lock pyproject.toml scripts/setup.sh
	./scripts/setup.sh

setup: .setup-done

demo: .setup-done
	$(PYTHON) -m autograder demo --out out/demo

test: .setup-done
	$(PYTHON) -m pytest $(PARALLEL)

test-fast: .setup-done
	$(PYTHON) -m pytest -m "not slow" $(PARALLEL)

release: .setup-done
	./scripts/release.sh
