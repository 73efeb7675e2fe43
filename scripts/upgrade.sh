#!/usr/bin/env bash
# Upgrade the grading environment in one command: re-lock, re-run the reference and the measured claims on both
# ends of the MuJoCo range, and say what moved.
#   scripts/upgrade.sh                    newest releases of everything environment.txt allows; the MuJoCo that
#                                         grades stays as locked (the range's newest goes to environment.range.lock)
#   MUJOCO_LOCKED=4.2.0 scripts/upgrade.sh   grade on that MuJoCo from now on
# To widen the range (a new MuJoCo), edit mujoco's line in environment.txt, pyproject.toml, both
# notebooks/*/requirements.txt and MUJOCO_RANGE in autograder/core/versions.py, then run this.
# A claim that moved fails in tests/grasplab/test_experiments.py with the measured and the quoted number side by side.
set -euo pipefail
cd "$(dirname "$0")/.."
old=$(mktemp -d)
trap 'rm -rf "$old"' EXIT
cp environment.lock environment.range.lock "$old"/
./scripts/lock.sh --upgrade
pins() { grep -o '^[A-Za-z0-9][A-Za-z0-9._-]*==[^ ]*' "$1" | sort; }
for file in environment.lock environment.range.lock; do
  moved=$(join -j1 -t= <(pins "$old/$file" | sed 's/==/=/') <(pins "$file" | sed 's/==/=/') |
          awk -F= '$2 != $3 {print "  " $1 " " $2 " -> " $3}')
  added=$(comm -13 <(pins "$old/$file" | cut -d= -f1) <(pins "$file" | cut -d= -f1) | sed 's/^/  new: /')
  gone=$(comm -23 <(pins "$old/$file" | cut -d= -f1) <(pins "$file" | cut -d= -f1) | sed 's/^/  gone: /')
  echo "upgrade: $file: ${moved:+$'\n'$moved}${added:+$'\n'$added}${gone:+$'\n'$gone}"
  [ -z "$moved$added$gone" ] && echo "  (nothing moved)"
done
./scripts/setup.sh
status=0
echo "upgrade: the reference and the claims on environment.lock"
./scripts/range.sh --main -q || status=$?
echo "upgrade: the reference and the claims on environment.range.lock"
./scripts/range.sh -q || status=$?
if [ "$status" = 0 ]; then
  echo "upgrade: both ends hold; run make test, then commit environment.lock and environment.range.lock"
else
  echo "upgrade: something moved (above); fix the claim or the range before you commit the new locks" >&2
fi
exit "$status"
