#!/usr/bin/env bash
# Install what the course needs on a fresh Debian or Ubuntu machine:
#  1. system packages (OSMesa, bubblewrap, util-linux and mount for the sandbox's privilege drop,
#     Chromium with its WebDriver for the browser tests, python3-venv), with sudo when not root;
#  2. a virtual environment in .venv, made with python3 -m venv, holding environment.lock (environment.txt with
#     every version pinned and every file's hash checked; scripts/lock.sh makes it), then the course itself.
# It works with a stock system Python that refuses pip install (PEP 668): nothing is installed into it.
# PYTHON3 names the Python to make .venv with (default: python3 on PATH).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON3="${PYTHON3:-python3}"
PACKAGES=(libosmesa6 bubblewrap util-linux mount chromium chromium-driver)
if ! "$PYTHON3" -c "import ensurepip, venv" >/dev/null 2>&1; then
  PACKAGES+=(python3-venv)  # Debian and Ubuntu ship venv's pip bootstrap separately
fi

missing=()
for package in "${PACKAGES[@]}"; do
  dpkg -s "$package" >/dev/null 2>&1 || missing+=("$package")
done
if [ "${#missing[@]}" -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    SUDO=()
  elif command -v sudo >/dev/null 2>&1; then
    SUDO=(sudo)
  else
    echo "setup: these Debian packages are missing and there is no sudo to install them: ${missing[*]}" >&2
    echo "setup: ask an administrator to run 'apt-get install -y ${missing[*]}', then run this again." >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  if ! { "${SUDO[@]}" apt-get update -qq && "${SUDO[@]}" apt-get install -y -qq "${missing[@]}" >/dev/null; }; then
    echo "setup: could not install ${missing[*]}; install them as root ('apt-get install -y ${missing[*]}')," \
         "then run this again." >&2
    exit 1
  fi
fi

if [ ! -x .venv/bin/python ]; then
  "$PYTHON3" -m venv .venv
fi
.venv/bin/python -m pip install -q --disable-pip-version-check --require-hashes --no-deps -r environment.lock
# the course (grasplab), editable, built by the setuptools of the lock
.venv/bin/python -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e .
.venv/bin/python -m pip check >/dev/null || { .venv/bin/python -m pip check >&2;
  echo "setup: .venv does not hold what environment.lock promises; run scripts/lock.sh, then this again" >&2; exit 1; }
touch .setup-done
