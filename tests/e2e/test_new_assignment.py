"""A new assignment needs no engine change: a tiny one is graded end to end by nbgrader and by the batch grader.

The course is copied (every tracked file, as it is in the working tree) to a scratch folder; the
fixture package ``tests/fixtures/tiny_lift`` goes into the copy's ``autograder/assignments/`` as
``tiny_lift``, beside an instructor notebook written here. Nothing else of the copy changes.
"""

from __future__ import annotations

import filecmp
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from nbgrader.api import Gradebook

from helpers import REPO

pytestmark = pytest.mark.slow

FIXTURE = REPO / "tests" / "fixtures" / "tiny_lift"
SOLUTION = '''import mujoco


def raise_gripper(model, data, height):
    """Raise gripper_base by ``height`` m with the gantry's z servo, then wait 1 s."""
    ### BEGIN SOLUTION
    z = model.actuator("gantry_z").id
    data.ctrl[z] = data.ctrl[z] + height
    mujoco.mj_step(model, data, nstep=500)
    ### END SOLUTION
'''
TEST = '''# Hidden tests: does the gripper rise by the height asked? (10 points)
### BEGIN HIDDEN TESTS
from autograder.engine import inkernel

inkernel.check("tiny_lift", "lift_rises", raise_gripper)
### END HIDDEN TESTS
'''


def _notebook() -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    intro = nbformat.v4.new_markdown_cell("# Tiny lift\n\nRaise the gripper by the height asked.")
    setup = nbformat.v4.new_code_cell("import grasplab  # noqa: F401")
    answer = nbformat.v4.new_code_cell(SOLUTION)
    answer.metadata["nbgrader"] = {"grade": False, "solution": True, "locked": False, "grade_id": "lift_solution",
                                   "schema_version": 3}
    test = nbformat.v4.new_code_cell(TEST)
    test.metadata["nbgrader"] = {"grade": True, "solution": False, "locked": True, "points": 10,
                                 "grade_id": "lift_rises", "schema_version": 3}
    nb.cells = [intro, setup, answer, test]
    return nb


def _copy_course(dest: Path) -> None:
    tracked = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout
    for name in tracked.decode().split("\0"):
        if name and (REPO / name).is_file():
            target = dest / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, target)


def _run(cwd: Path, *args: str, env: dict) -> str:
    proc = subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, f"{args}:\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """(copy, per path: student -> points) after grading reference, blank and a mutant both ways."""
    base = tmp_path_factory.mktemp("tiny")
    copy = base / "course-repo"
    _copy_course(copy)
    shutil.copytree(FIXTURE, copy / "autograder" / "assignments" / "tiny_lift",
                    ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "notebooks" / "tiny_lift").mkdir(parents=True)
    nbformat.write(_notebook(), copy / "notebooks" / "tiny_lift" / "tiny_lift.ipynb")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "GRASPLAB_COURSE_ROOT")}
    env["PYTHONPATH"] = str(copy)
    _run(copy, "-m", "nbgrader", "generate_assignment", "tiny_lift", "--force",
         env=dict(env, GRASPLAB_COURSE_ROOT=str(copy)))
    students = base / "class"
    _run(copy, "-c", f"""
from pathlib import Path
import nbformat
from autograder.core import registry
a = registry.get("tiny_lift")
a.write_submission(None, Path({str(students)!r}) / "reference.ipynb")
a.write_submission(a.mutants[0], Path({str(students)!r}) / "half_height.ipynb")
nbformat.write(nbformat.read(a.release, as_version=4), Path({str(students)!r}) / "blank.ipynb")
""", env=env)
    scores = {}
    root = base / "nbgrader-course"
    root.mkdir()
    course_env = dict(env, GRASPLAB_COURSE_ROOT=str(root))
    _run(copy, "-m", "nbgrader", "generate_assignment", "tiny_lift", "--force",
         f"--CourseDirectory.release_directory={base / 'scratch-release'}", env=course_env)
    for nb in students.glob("*.ipynb"):
        dest = root / "submitted" / nb.stem / "tiny_lift" / "tiny_lift.ipynb"
        dest.parent.mkdir(parents=True)
        shutil.copyfile(nb, dest)
    _run(copy, "-m", "nbgrader", "autograde", "tiny_lift", "--create", "--force", env=course_env)
    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        scores["nbgrader"] = {s.student.id: float(s.score) for s in gb.assignment_submissions("tiny_lift")}
    out = base / "batch"
    _run(copy, "-m", "autograder", "grade", "tiny_lift", "--submissions", str(students), "--out", str(out),
         "--workers", "2", env=env)
    scores["batch"] = {p.stem: json.loads(p.read_text())["autograded"] for p in (out / "results").glob("*.json")}
    return copy, scores, out


@pytest.mark.parametrize("path", ["nbgrader", "batch"])
def test_the_tiny_assignment_grades_by_physics(graded, path):
    """Does the tiny assignment's reference earn its 10 points, and do the blank and the half-height mutant earn 0?"""
    _, scores, _ = graded
    assert scores[path] == {"reference": 10.0, "blank": 0.0, "half_height": 0.0}


def test_the_mutant_is_told_what_was_measured(graded):
    """Does the half-height mutant's feedback say how far the gripper rose against what was asked?"""
    _, _, out = graded
    page = (out / "feedback" / "half_height.html").read_text()
    assert "rose" in page and "it must rise" in page and "/ 10" in page


def test_no_engine_file_changed(graded):
    """Are the copy's engine, core, CLI and nbgrader configuration byte for byte the repository's?"""
    copy, _, _ = graded
    for folder in ("autograder/engine", "autograder/core"):
        names = sorted(p.name for p in (REPO / folder).glob("*.py"))
        match, mismatch, errors = filecmp.cmpfiles(REPO / folder, copy / folder, names, shallow=False)
        assert not mismatch and not errors and len(match) == len(names) > 5
    for name in ("autograder/__main__.py", "nbgrader_config.py"):
        assert filecmp.cmp(REPO / name, copy / name, shallow=False)
