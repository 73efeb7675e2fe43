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


@pytest.fixture
def scene():
    """(model, data) of the lab scene after mj_forward."""
    return grasplab.load_scene()
