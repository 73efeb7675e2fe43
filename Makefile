# Two commands do everything on a fresh machine:
#   make demo   grade the bundled demo class with nbgrader and print the per-criterion table
#   make test   run the whole test suite (make test-fast skips notebooks and nbgrader runs)
# make test-range runs the reference and the measured claims on the other end of the MuJoCo range (scripts/range.sh);
# make upgrade re-locks, re-runs both ends and says what moved (scripts/upgrade.sh)
# make release regenerates release/ (scripts/release.sh); make course registers the assignments in the gradebook
export MUJOCO_GL := osmesa
PYTHON ?= .venv/bin/python
export PATH := $(CURDIR)/.venv/bin:$(PATH)
# one worker per core; each test file stays on one worker, so its module fixtures are built once, and the files
# go out in the collected order (conftest.LONG_FILES first), not largest-first as xdist would
PARALLEL ?= -n auto --dist loadfile --no-loadscope-reorder

.PHONY: setup demo test test-fast test-range upgrade release course

.setup-done: environment.lock pyproject.toml scripts/setup.sh
	./scripts/setup.sh

setup: .setup-done

demo: .setup-done
	$(PYTHON) -m autograder demo --out out/demo

test: .setup-done
	$(PYTHON) -m pytest $(PARALLEL)

test-fast: .setup-done
	$(PYTHON) -m pytest -m "not slow" $(PARALLEL)

test-range: .setup-done
	./scripts/range.sh

upgrade: .setup-done
	./scripts/upgrade.sh

release: .setup-done
	./scripts/release.sh

course: .setup-done
	$(PYTHON) -m autograder setup-course
