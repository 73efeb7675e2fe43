#!/usr/bin/env bash
# Re-lock the grading environment: environment.txt (the list people read) -> environment.lock (every package of
# the grading environment at one version, with the sha256 of each of its files), made by pip-compile (pip-tools).
# It also makes environment.range.lock: the same with the newest MuJoCo that environment.txt allows, the other end
# of the supported range, which scripts/range.sh tests. The project itself (-e .) is installed from the working
# tree by setup.sh and is in neither lock. MUJOCO_LOCKED names the MuJoCo that grades (default: the one locked now).
#   scripts/lock.sh              keep every pin that still satisfies environment.txt (after an edit of it)
#   scripts/lock.sh --upgrade    take the newest release of everything that environment.txt allows
#   scripts/lock.sh --upgrade-package mujoco    only that one (pip-compile's own option; repeat it for several)
set -euo pipefail
cd "$(dirname "$0")/.."
# pip-compile picks releases for the Python it runs on, so it runs on the oldest Python the lock must install on:
# Debian 12's own python3 (3.11.2), in a venv of its own with the pip-tools that environment.lock pins.
LOCK_PYTHON="${LOCK_PYTHON:-/usr/bin/python3}"
if [ ! -x "$LOCK_PYTHON" ]; then
  echo "lock: $LOCK_PYTHON is missing: set LOCK_PYTHON to the oldest Python 3.11 the course must install on" >&2
  exit 1
fi
tools=$(grep -o '^pip-tools==[^ ]*' environment.lock 2>/dev/null || echo pip-tools)
if [ ! -x .venv-lock/bin/pip-compile ]; then
  rm -rf .venv-lock
  "$LOCK_PYTHON" -m venv .venv-lock
  .venv-lock/bin/python -m pip install -q --disable-pip-version-check "$tools"
fi
PIP_COMPILE=.venv-lock/bin/pip-compile
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
grep -v '^-e ' environment.txt > "$work/environment.in"
newest=$(.venv-lock/bin/python -m pip index versions mujoco 2>/dev/null | sed -n 's/^Available versions: //p' | tr -d ' ' |
         tr ',' '\n' | .venv-lock/bin/python -c "
import sys
from packaging.requirements import Requirement
spec = Requirement([l for l in open('$work/environment.in') if l.startswith('mujoco')][0].split('#')[0]).specifier
print(max((v for v in sys.stdin.read().split() if spec.contains(v)), key=lambda v: tuple(map(int, v.split('.')))))")
locked=${MUJOCO_LOCKED:-$(grep -o '^mujoco==[^ ]*' environment.lock 2>/dev/null | cut -d= -f3 || true)}
locked=${locked:-$newest}

lock() {  # lock FILE MUJOCO_VERSION HEADER [pip-compile options]
  local file=$1 version=$2 header=$3
  shift 3
  echo "mujoco==$version" > "$work/mujoco.txt"
  [ -f "$file" ] && cp "$file" "$work/body" || rm -f "$work/body"
  "$PIP_COMPILE" --quiet --generate-hashes --strip-extras --allow-unsafe --no-header --no-emit-index-url \
    --no-emit-find-links --resolver=backtracking -c "$work/mujoco.txt" "$@" -o "$work/body" "$work/environment.in"
  {
    echo "# $header: made from environment.txt by scripts/lock.sh; do not edit."
    echo "# Installed with pip install --require-hashes; compiled on Python $(.venv-lock/bin/python -c \
      'import platform; print(platform.python_version())') (it installs on 3.11.2 and newer), Linux."
    sed -e "s#$work/environment.in#environment.txt#g" -e "s#$work/mujoco.txt#scripts/lock.sh (mujoco==$version)#g" \
      "$work/body"
  } > "$file"
  echo "lock: $file holds $(grep -c '^[A-Za-z0-9].*==' "$file") packages; mujoco $version," \
       "numpy $(grep -o '^numpy==[^ ]*' "$file" | cut -d= -f3)"
}
lock environment.lock "$locked" "The grading environment of Lab 07-01, locked (scripts/setup.sh installs it)" "$@"
lock environment.range.lock "$newest" "The newest end of the MuJoCo range environment.txt allows (scripts/range.sh)" "$@"
