"""Shared fixtures: the repository root, the lab scene, and an isolated nbgrader course."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))  # the instructor-only package `autograder`
os.environ.setdefault("MUJOCO_GL", "osmesa")
# The hidden cases of the test run come from a fixed test secret, never a course's own.
os.environ["GRASPLAB_COURSE_SECRET"] = "grasplab-ci-test-secret"

import grasplab  # noqa: E402,F401  (selects OSMesa before mujoco is imported)

# The test files that take minutes, longest first (measured in CI). Under pytest-xdist (make test) each file
# runs on one worker and the workers take files in this order, so starting the long ones first keeps every
# core busy to the end instead of leaving one file running alone.
LONG_FILES = ("test_adversarial.py", "test_contract.py", "test_setup.py", "test_bad_input.py", "test_bench.py",
              "test_browser.py", "test_course_files.py", "test_feedback.py", "test_student_setup.py",
              "test_batch.py", "test_honest_variations.py", "test_mutants.py", "test_reference.py",
              "test_synthesis.py")


def pytest_collection_modifyitems(items):
    """Long files first; the others, and the tests inside each file, keep their order (the sort is stable)."""
    rank = {name: i for i, name in enumerate(LONG_FILES)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


@pytest.fixture
def scene():
    """(model, data) of the lab scene after mj_forward."""
    return grasplab.load_scene()
