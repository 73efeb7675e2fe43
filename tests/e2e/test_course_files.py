"""Grading leaves the course's own files alone: from a fresh clone, every grading command, and no tracked change."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from autograder.core import registry
from helpers import REPO

pytestmark = pytest.mark.slow


def _fresh_clone(dest: Path) -> Path:
    """A new git repository holding every tracked file of the course as it is now, committed."""
    tracked = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout
    for name in tracked.decode().split("\0"):
        if name and (REPO / name).is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, dest / name)
    git = ["git", "-c", "user.name=course", "-c", "user.email=course@example.org"]
    for args in (["init", "-q"], ["add", "-A"], ["commit", "-qm", "course"]):
        subprocess.run([*git, *args], cwd=dest, check=True, capture_output=True)
    return dest


def _status(clone: Path) -> str:
    return subprocess.run(["git", "status", "--porcelain"], cwd=clone, capture_output=True, text=True,
                          check=True).stdout


def _run(clone: Path, *args: str) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "GRASPLAB_COURSE_ROOT")}
    env["PYTHONPATH"] = str(clone)
    proc = subprocess.run([sys.executable, *args], cwd=clone, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, f"{args}:\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"


def test_grading_from_a_fresh_clone_changes_no_tracked_file(tmp_path):
    """After the README's release, course setup and grading commands, both assignments, is a fresh clone's git status
    empty?"""
    clone = _fresh_clone(tmp_path / "clone")
    assert _status(clone) == ""
    subprocess.run(["bash", "scripts/release.sh"], cwd=clone, check=True, capture_output=True)  # instructor step 3
    _run(clone, "-m", "autograder", "setup-course")  # step 3's course setup: the gradebook nbgrader autograde reads
    for assignment in registry.all_assignments():
        students = tmp_path / f"class-{assignment.id}"
        assignment.write_submission(None, students / "ada.ipynb")
        _run(clone, "-m", "autograder", "grade", assignment.id, "--submissions", str(students), "--out",
             f"out/{assignment.id}", "--workers", "1")
        submitted = clone / "submitted" / "ada" / assignment.id / assignment.notebook
        submitted.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(students / "ada.ipynb", submitted)
        _run(clone, "-m", "nbgrader", "autograde", assignment.id, "--create")
        _run(clone, "-m", "nbgrader", "generate_feedback", assignment.id)
    _run(clone, "-m", "autograder", "suggest-quality", "lab07_01")
    assert _status(clone) == ""
    for assignment in registry.all_assignments():
        wheels = sorted((clone / "release" / assignment.id).glob("grasplab-*.whl"))
        assert wheels, f"the release of {assignment.id} lost its wheel"
    assert (clone / "gradebook.db").is_file() and (clone / "out" / "lab07_01" / "course" / "gradebook.db").is_file()
