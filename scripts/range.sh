#!/usr/bin/env bash
# The other end of the supported MuJoCo range: make .venv-range from environment.range.lock (the grading
# environment with the newest MuJoCo that environment.txt allows) and run there the tests that hold the course to
# its physics: the reference earning every point through the sandbox, the handout's measured numbers, the claims
# of the notebook and the scene. make test runs the same tests on environment.lock's MuJoCo, the range's other end.
#   scripts/range.sh [pytest options]   make .venv-range if it is missing or stale, then run the tests
#   scripts/range.sh --venv             only make .venv-range (a test runs a Dask worker from it)
#   scripts/range.sh --main [options]   run the same tests on .venv, environment.lock's end (scripts/upgrade.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
TESTS=(tests/core/test_versions.py tests/project/test_lock.py tests/grasplab/test_experiments.py tests/grasplab/test_handout.py
       tests/assignments/lab07_01/test_notebook_claims.py tests/grasplab/test_scene.py tests/assignments/lab07_01/test_reference.py)
if [ "${1:-}" = "--main" ]; then
  shift
  export PATH="$PWD/.venv/bin:$PATH" MUJOCO_GL=osmesa GRASPLAB_LOCK=environment.lock
  exec .venv/bin/python -m pytest -n auto --dist loadfile -p no:cacheprovider "$@" "${TESTS[@]}"
fi
PYTHON3="${PYTHON3:-python3}"
if [ ! -x .venv-range/bin/python ] || ! cmp -s environment.range.lock .venv-range/installed.lock; then
  rm -rf .venv-range
  "$PYTHON3" -m venv .venv-range
  .venv-range/bin/python -m pip install -q --disable-pip-version-check --require-hashes --no-deps \
    -r environment.range.lock
  .venv-range/bin/python -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e . \
    >/dev/null 2>&1
  cp environment.range.lock .venv-range/installed.lock
fi
[ "${1:-}" = "--venv" ] && exit 0
echo "range: $(.venv-range/bin/python -c 'import mujoco, numpy, platform; print(f"Python {platform.python_version()}, MuJoCo {mujoco.__version__}, NumPy {numpy.__version__}")')"
export PATH="$PWD/.venv-range/bin:$PATH" MUJOCO_GL=osmesa GRASPLAB_LOCK=environment.range.lock
exec .venv-range/bin/python -m pytest -n auto --dist loadfile -p no:cacheprovider "$@" "${TESTS[@]}"
