"""Grades are physics: the MuJoCo range the course names everywhere, the versions it runs, and workers that differ.

In the main suite the installed MuJoCo must be the one of environment.lock; ``scripts/range.sh`` runs this file
(and the reference and the quoted numbers) again in a venv of environment.range.lock, the range's other end, with
``GRASPLAB_LOCK=environment.range.lock``.
"""

from __future__ import annotations

import os
import re

import pytest
from packaging.specifiers import SpecifierSet

from autograder.core import registry
from autograder.core.versions import MUJOCO_RANGE, describe, grading_versions
from autograder.engine import executor
from helpers import REPO

LOCK = os.environ.get("GRASPLAB_LOCK", "environment.lock")


def _pin(lock: str, package: str) -> str:
    found = re.search(rf"^{re.escape(package)}==(\S+)", (REPO / lock).read_text(encoding="utf-8"), re.M)
    assert found, f"{lock} pins no {package}"
    return found.group(1)


def _range_in(path: str) -> str:
    found = re.search(r"mujoco\s*([<>=!~][^\"#\n]*)", (REPO / path).read_text(encoding="utf-8"))
    assert found, f"{path} names no MuJoCo range"
    return found.group(1).strip().rstrip('",')


@pytest.mark.parametrize("path", ["environment.txt", "pyproject.toml", "notebooks/lab07_01/requirements.txt",
                                  "notebooks/lab07_01_extensions/requirements.txt", "release/lab07_01/requirements.txt",
                                  "release/lab07_01_extensions/requirements.txt"])
def test_every_install_names_the_tested_range(path):
    """Do the environment, the wheel's metadata and each student release ask for the MuJoCo range the course is
    tested on, and no other?"""
    assert SpecifierSet(_range_in(path)) == SpecifierSet(MUJOCO_RANGE), path


def test_the_two_locks_are_the_two_ends_of_the_range():
    """Is environment.lock's MuJoCo inside the range and environment.range.lock's another release inside it, with
    the rest of the two locks alike (so that a difference in the range lane is MuJoCo's)?"""
    spec = SpecifierSet(MUJOCO_RANGE)
    graded, other = _pin("environment.lock", "mujoco"), _pin("environment.range.lock", "mujoco")
    assert graded in spec and other in spec and graded != other
    for package in ("numpy", "scipy", "nbgrader", "jupyter-client", "ipykernel"):
        assert _pin("environment.lock", package) == _pin("environment.range.lock", package), package


def test_the_installed_versions_are_the_locks():
    """Is the MuJoCo and NumPy this suite runs on exactly what its lock pins (the grading environment, or the range's
    other end in the range lane)?"""
    versions = grading_versions()
    assert versions["mujoco"] == _pin(LOCK, "mujoco") and versions["numpy"] == _pin(LOCK, "numpy"), (LOCK, versions)


def test_the_bundle_covers_the_grading_code():
    """Does the bundle digest cover the replay, the pick checks, the assembly, the runner and the sandbox, not only the
    assignment's package and grasplab?"""
    names = {name for name, _ in executor._bundle_files(registry.get("lab07_01"))}
    for name in ("autograder/core/replay.py", "autograder/core/picks.py", "autograder/core/budget.py",
                 "autograder/engine/assemble.py", "autograder/engine/runner.py", "autograder/engine/sandbox.py",
                 "autograder/engine/confine.py", "package/judges.py", "grasplab/scene.py", "notebook"):
        assert name in names, name
    assert not any("lab07_01_extensions" in name for name in names), "another assignment's package is no part of it"


def test_the_digest_depends_on_the_versions(monkeypatch):
    """Does the same course on another MuJoCo give another bundle digest?"""
    mine = executor.bundle_digest("lab07_01")
    other = {**grading_versions(), "mujoco": "4.0.1"}
    monkeypatch.setattr(executor, "grading_versions", lambda: other)
    executor.bundle_digest.cache_clear()
    try:
        assert executor.bundle_digest("lab07_01") != mine
    finally:
        monkeypatch.undo()
        executor.bundle_digest.cache_clear()
    assert executor.bundle_digest("lab07_01") == mine


def test_a_worker_on_another_mujoco_refuses_naming_both():
    """Does a worker refuse a task made on another MuJoCo, with a message that names both sides' versions?"""
    theirs = {**grading_versions(), "mujoco": "4.0.1"}
    with pytest.raises(executor.BundleMismatch) as refused:
        executor.check_bundle("lab07_01", {"digest": "0" * 64, "versions": theirs})
    message = str(refused.value)
    assert "other versions" in message and describe(grading_versions()) in message and describe(theirs) in message
    assert "scripts/setup.sh" in message


def test_a_worker_with_the_same_bundle_grades():
    """Does a task made by this very checkout pass the worker's check?"""
    executor.check_bundle("lab07_01", executor.bundle("lab07_01"))


@pytest.mark.slow
@pytest.mark.parametrize("assignment_id", registry.ids())
def test_the_reference_earns_full_marks_on_this_mujoco(assignment_id):
    """On the MuJoCo installed here (each end of the range, in its own lane), does the reference earn every
    autograded point through the sandboxed pipeline, and does the result name that MuJoCo?"""
    from autograder.engine.sandbox import Limits
    from autograder.engine.worker import grade_notebook

    assignment = registry.get(assignment_id)
    result, _ = grade_notebook(assignment, "range-reference", assignment.submission(None), limits=Limits())
    failed = {g: v["message"] for g, v in result["verdicts"].items() if not v["passed"]}
    assert result["criteria"] == assignment.points_by_criterion(), failed
    assert result["graded_with"]["mujoco"] == _pin(LOCK, "mujoco")
