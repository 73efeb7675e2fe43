#!/usr/bin/env bash
# Re-lock the grading environment: environment.txt (the list people read) -> environment.lock (every package of
# the grading environment at one version, with the sha256 of each of its files), made by pip-compile (pip-tools).
# The project itself (-e .) is installed from the working tree by setup.sh and is not in the lock.
#   scripts/lock.sh              keep every pin that still satisfies environment.txt (after an edit of it)
#   scripts/lock.sh --upgrade    take the newest release of everything that environment.txt allows
#   scripts/lock.sh --upgrade-package mujoco    only that one (pip-compile's own option; repeat it for several)
set -euo pipefail
cd "$(dirname "$0")/.."
PIP_COMPILE="${PIP_COMPILE:-.venv/bin/pip-compile}"
if [ ! -x "$PIP_COMPILE" ]; then
  echo "lock: $PIP_COMPILE is missing: run scripts/setup.sh first (it installs pip-tools into .venv)" >&2
  exit 1
fi
requirements=$(mktemp --suffix=.in)
trap 'rm -f "$requirements"' EXIT
grep -v '^-e ' environment.txt > "$requirements"
body=$(mktemp)
trap 'rm -f "$requirements" "$body"' EXIT
[ -f environment.lock ] && cp environment.lock "$body"
"$PIP_COMPILE" --quiet --generate-hashes --strip-extras --allow-unsafe --no-header --no-emit-index-url \
  --no-emit-find-links --resolver=backtracking "$@" -o "$body" "$requirements"
{
  echo "# The grading environment of Lab 07-01, locked: made from environment.txt by scripts/lock.sh; do not edit."
  echo "# Installed by scripts/setup.sh with pip install --require-hashes (Python 3.11, Linux)."
  sed -e "s#$requirements#environment.txt#g" "$body" | grep -v '^# The grading environment\|^# Installed by'
} > environment.lock
echo "lock: environment.lock holds $(grep -c '^[A-Za-z0-9].*==' environment.lock) packages;" \
     "mujoco $(grep -o '^mujoco==[^ ]*' environment.lock | cut -d= -f3)," \
     "numpy $(grep -o '^numpy==[^ ]*' environment.lock | cut -d= -f3)"
