#!/usr/bin/env bash
# Regenerate the student releases from notebooks/ and put the grasplab wheel beside each of them.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
SOURCE_DATE_EPOCH=1700000000 python -m pip wheel . --no-deps --no-build-isolation -q -w "$tmp"
for assignment in $(ls notebooks); do
  python -m nbgrader generate_assignment "$assignment" --force
  rm -f release/"$assignment"/grasplab-*.whl
  cp "$tmp"/grasplab-*.whl release/"$assignment"/
  echo "release/$assignment: $(ls release/"$assignment" | tr '\n' ' ')"
done
rm -rf "$tmp" build
