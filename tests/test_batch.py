"""python -m autograder grade: the demo class through the sandboxed batch grader."""

from __future__ import annotations

import csv
import subprocess
import sys

import pytest
from nbgrader.api import Gradebook

from autograder import mutants
from autograder.demo import SUBMISSIONS
from helpers import REPO

pytestmark = pytest.mark.slow


def _grade(out, course, *extra):
    return subprocess.run([sys.executable, "-m", "autograder", "grade", "lab07_01", "--submissions", str(SUBMISSIONS),
                           "--out", str(out), "--course", str(course), *extra],
                          cwd=REPO, capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """The demo class graded with 2 workers, then regraded from scratch with 1."""
    base = tmp_path_factory.mktemp("batch")
    first = _grade(base / "out", base / "course", "--workers", "2")
    second = _grade(base / "out", base / "course", "--workers", "1", "--force")
    return base, first, second


def test_demo_class_scores_through_the_sandbox(graded):
    """Does every demo student get their expected per-criterion scores, with exit status 0?"""
    base, first, _ = graded
    assert first.returncode == 0, first.stderr[-3000:]
    rows = {r["student_id"]: r for r in csv.DictReader((base / "out" / "grades.csv").open())}
    for student in mutants.DEMO_CLASS:
        want = mutants.expected_scores(student)
        got = {c: float(rows[student.name][c]) for c in want}
        assert got == want, student.name
        assert rows[student.name]["status"] == "ok" and rows[student.name]["quality"] == ""


def test_one_and_two_workers_give_byte_identical_grades(graded, tmp_path):
    """Does regrading with 1 worker instead of 2 give the very same grades.csv, byte for byte?"""
    base, first, second = graded
    assert second.returncode == 0, second.stderr[-3000:]
    assert "grading 5 of 5" in second.stderr and "grading 5 of 5" in first.stderr
    again = _grade(base / "out", base / "course", "--workers", "2")
    assert "grading 0 of 5" in again.stderr, "finished students are not regraded without --force"
    third = _grade(tmp_path / "out", tmp_path / "course", "--workers", "2")
    assert third.returncode == 0
    assert (tmp_path / "out" / "grades.csv").read_bytes() == (base / "out" / "grades.csv").read_bytes()


def test_gradebook_has_one_submission_per_student_with_the_scores(graded):
    """After two gradings, does the gradebook hold each student once, with the CSV's scores?"""
    base, _, _ = graded
    rows = {r["student_id"]: r for r in csv.DictReader((base / "out" / "grades.csv").open())}
    with Gradebook(f"sqlite:///{base / 'course' / 'gradebook.db'}") as gb:
        subs = gb.assignment_submissions("lab07_01")
        assert sorted(s.student.id for s in subs) == sorted(rows)
        for sub in subs:
            assert sub.score == float(rows[sub.student.id]["total"])


def test_feedback_pages_show_results_but_no_test_code(graded):
    """Is there a feedback page per student with measured values and frames, and no hidden test code?"""
    base, _, _ = graded
    page = (base / "out" / "feedback" / "carol_never_converges.html").read_text()
    assert "Gripper Control: 15 / 25" in page and "allowed" in page and "data:image/png;base64," in page
    for secret in ("checks.check_", "BEGIN HIDDEN TESTS", "autograder_harness", "def judge"):
        assert secret not in page
    bob = (base / "out" / "feedback" / "bob_top_grasp_only.html").read_text()
    assert "Autograded: <b>20 / 90</b>" in bob


def test_refuses_without_bubblewrap(tmp_path):
    """Without bwrap on PATH, does the grader refuse and say how to install it or opt out?"""
    env_path = "/nonexistent"
    proc = subprocess.run([sys.executable, "-m", "autograder", "grade", "lab07_01", "--submissions", str(SUBMISSIONS),
                           "--out", str(tmp_path / "o"), "--course", str(tmp_path / "c")],
                          cwd=REPO, capture_output=True, text=True, env={"PATH": env_path, "HOME": str(tmp_path)})
    assert proc.returncode == 2 and "apt-get install bubblewrap" in proc.stderr and "--unsafe" in proc.stderr
