#!/usr/bin/env bash
# Install what the course needs on a fresh Debian machine: system packages (OSMesa, bubblewrap,
# util-linux and mount for the sandbox's privilege drop, and Chromium with its WebDriver for the
# browser tests), then environment.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
PACKAGES=(libosmesa6 bubblewrap util-linux mount chromium chromium-driver)
if ! dpkg -s "${PACKAGES[@]}" >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq "${PACKAGES[@]}" >/dev/null
fi
python3 -m pip install -q --disable-pip-version-check -r environment.txt
touch .setup-done
