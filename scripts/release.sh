#!/usr/bin/env bash
# Regenerate the student releases from notebooks/ and put the grasplab wheel beside each of them.
# nbgrader generates each release in a scratch course with a gradebook of its own, so the course's gradebook is
# never read or written here (python -m autograder setup-course registers the assignments in it), and a release
# in release/ is replaced only once nbgrader has made its successor: a failure leaves it as it was.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp" build' EXIT
mkdir "$tmp/course"
SOURCE_DATE_EPOCH=1700000000 python -m pip wheel . --no-deps --no-build-isolation -q -w "$tmp"
for assignment in $(ls notebooks); do
  GRASPLAB_COURSE_ROOT="$tmp/course" python -m nbgrader generate_assignment "$assignment" --force
  cp "$tmp"/grasplab-*.whl "$tmp/course/release/$assignment/"
  rm -rf "release/.$assignment.new"
  cp -R "$tmp/course/release/$assignment" "release/.$assignment.new"
  rm -rf "release/$assignment"
  mv "release/.$assignment.new" "release/$assignment"
  echo "release/$assignment: $(ls "release/$assignment" | tr '\n' ' ')"
done
