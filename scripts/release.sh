#!/usr/bin/env bash
# Regenerate the student release from notebooks/ and put the grasplab wheel beside it.
set -euo pipefail
cd "$(dirname "$0")/.."
python -m nbgrader generate_assignment lab07_01 --force
tmp=$(mktemp -d)
SOURCE_DATE_EPOCH=1700000000 python -m pip wheel . --no-deps --no-build-isolation -q -w "$tmp"
cp "$tmp"/grasplab-*.whl release/lab07_01/
rm -rf "$tmp" build
echo "release/lab07_01: $(ls release/lab07_01 | tr '\n' ' ')"
