"""python -m autograder grade: the demo class through the sandboxed batch grader, and the tables it writes."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time

import nbformat
import pytest
from nbgrader.api import Gradebook

from autograder.__main__ import run_like_a_student
from autograder.core import registry
from autograder.core.verdict import Verdict
from autograder.engine import batch, quality, report
from autograder.engine.assemble import KERNEL_MODULE
from autograder.engine.worker import summarize
from helpers import REPO, open_folder

LAB = registry.get("lab07_01")
EXT = registry.get("lab07_01_extensions")
SUBMISSIONS = LAB.demo_dir


# -- what the batch grader's tables take from the assignment's declaration -------------------


def _results(assignment) -> list[dict]:
    """ben passed every check; ann's notebook could not be read. In the lab, ben's Code Quality stands at 7."""
    ben = summarize(assignment, "ben", "ok", "", {g: Verdict(g, True) for g in assignment.cell_points()})
    if assignment.quality_cell is not None:
        ben["quality"] = {"points": 7.0, "suggested": 7.0, "comment": "", "kept": False}
    return [ben, summarize(assignment, "ann", "invalid", "ann.ipynb is empty", {})]


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_csv_columns_are_the_declared_criteria(assignment):
    """Are each assignment's grades.csv columns the student, its declared criteria in order, quality, total,
    status and message?"""
    criteria = tuple(c.name for c in assignment.auto_criteria)
    assert batch.csv_columns(assignment) == ("student_id", *criteria, "quality", "total", "status", "message")


def test_csv_columns_of_the_lab_and_the_extensions():
    """Are the lab's criteria columns pose, control, pick, metrics, and the extensions' synthesis, perception,
    closure, reactive?"""
    assert batch.csv_columns(LAB)[1:5] == ("pose", "control", "pick", "metrics")
    assert batch.csv_columns(EXT) == ("student_id", "synthesis", "perception", "closure", "reactive", "quality",
                                      "total", "status", "message")


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_grades_csv_rows_follow_the_declaration_and_read_back(tmp_path, assignment):
    """Does grades.csv hold one row per student, sorted, with each declared criterion's points, the gradebook's
    Code Quality (blank where there is none) in the total, and is it read back by the report as this assignment?"""
    path = batch.write_grades(assignment, _results(assignment), tmp_path / "grades.csv")
    rows = list(csv.DictReader(path.open(encoding="utf-8")))
    assert tuple(rows[0]) == batch.csv_columns(assignment)
    assert [r["student_id"] for r in rows] == ["ann", "ben"]
    ann, ben = rows
    assert {c.name: ben[c.name] for c in assignment.auto_criteria} == {c.name: f"{c.points:g}"
                                                                       for c in assignment.auto_criteria}
    quality_points = 7.0 if assignment.quality_cell is not None else 0.0
    assert ben["quality"] == (f"{quality_points:g}" if assignment.quality_cell is not None else "")
    assert ben["total"] == f"{assignment.auto_points + quality_points:g}" and ben["status"] == "ok"
    assert (ann["total"], ann["quality"], ann["status"], ann["message"]) == ("0", "", "invalid", "ann.ipynb is empty")
    read, _ = report.read_grades(path)
    assert read is assignment


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_summary_tables_max_row_is_the_rubric(assignment):
    """Is the summary table's (max) row each declared criterion's points, the autograded sum, the hand-graded
    points (only where the rubric has some) and the rubric's total?"""
    lines = batch.summary_table(assignment, _results(assignment)).splitlines()
    names = [c.name for c in assignment.auto_criteria]
    assert lines[0].split() == ["student_id", *names, "auto", "quality", "total", "status"]
    manual = [f"{c.points:g}" for c in assignment.manual_criteria]
    assert lines[1].split() == ["(max)", *(f"{c.points:g}" for c in assignment.auto_criteria),
                                f"{assignment.auto_points:g}", *manual, f"{assignment.total_points:g}"]
    assert [line.split()[0] for line in lines[2:]] == ["ann", "ben", "(mean)"]


def test_summary_table_of_the_extensions_has_no_quality_number():
    """Is the extensions' (max) row 25 per criterion and 100 with no Code Quality number, and the lab's 90 + 10?"""
    ext = batch.summary_table(EXT, _results(EXT)).splitlines()
    assert ext[1].split() == ["(max)", "25", "25", "25", "25", "100", "100"]
    assert ext[3].split() == ["ben", "25", "25", "25", "25", "100", "100", "ok"], "no quality for ben either"
    lab = batch.summary_table(LAB, _results(LAB)).splitlines()
    assert lab[1].split() == ["(max)", "20", "25", "25", "20", "90", "10", "100"]
    assert lab[3].split() == ["ben", "20", "25", "25", "20", "90", "7", "97", "ok"]


# -- the demo class through the sandbox ------------------------------------------------------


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


@pytest.mark.slow
def test_demo_class_scores_through_the_sandbox(graded):
    """Does every demo student get their expected per-criterion scores, with exit status 0?"""
    base, first, _ = graded
    assert first.returncode == 0, first.stderr[-3000:]
    rows = {r["student_id"]: r for r in csv.DictReader((base / "out" / "grades.csv").open())}
    assert len(LAB.demo_class) == 5
    for student in LAB.demo_class:
        want = LAB.expected_scores(student)
        got = {c: float(rows[student.name][c]) for c in want}
        assert got == want, student.name
        assert rows[student.name]["status"] == "ok"
        handed_in = nbformat.read(SUBMISSIONS / f"{student.name}.ipynb", as_version=4)
        suggested = quality.suggest(handed_in, LAB, earned=want).points  # with the points it earned here
        assert float(rows[student.name]["quality"]) == suggested, student.name


@pytest.mark.slow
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


@pytest.mark.slow
def test_the_extensions_grades_are_byte_identical_at_one_and_two_workers(tmp_path):
    """Does a small class of the extensions (the reference and two mutants) give the very same grades.csv, byte for
    byte, graded with 1 worker and with 2?"""
    submissions = tmp_path / "class"
    EXT.write_submission(None, submissions / "reference.ipynb")
    for mutant in EXT.mutants[:2]:
        EXT.write_submission(mutant, submissions / f"{mutant.name}.ipynb")
    grades = []
    for workers in ("1", "2"):
        out = tmp_path / f"out-{workers}"
        proc = subprocess.run([sys.executable, "-m", "autograder", "grade", EXT.id, "--submissions", str(submissions),
                               "--out", str(out), "--course", str(tmp_path / f"course-{workers}"),
                               "--workers", workers], cwd=REPO, capture_output=True, text=True, timeout=900)
        assert proc.returncode == 0, proc.stderr[-3000:]
        grades.append((out / "grades.csv").read_bytes())
    assert grades[0] == grades[1]
    rows = {r["student_id"]: r for r in csv.DictReader(grades[0].decode().splitlines())}
    full = EXT.points_by_criterion()
    assert {c: float(rows["reference"][c]) for c in full} == full
    for mutant in EXT.mutants[:2]:
        assert {c: float(rows[mutant.name][c]) for c in EXT.points_by_criterion()} == EXT.expected_scores(mutant)


@pytest.mark.slow
def test_gradebook_has_one_submission_per_student_with_the_scores(graded):
    """After two gradings, does the gradebook hold each student once, with the CSV's scores?"""
    base, _, _ = graded
    rows = {r["student_id"]: r for r in csv.DictReader((base / "out" / "grades.csv").open())}
    with Gradebook(f"sqlite:///{base / 'course' / 'gradebook.db'}") as gb:
        subs = gb.assignment_submissions("lab07_01")
        assert sorted(s.student.id for s in subs) == sorted(rows)
        for sub in subs:
            assert sub.score == float(rows[sub.student.id]["total"])


@pytest.mark.slow
def test_feedback_pages_show_results_but_no_test_code(graded):
    """Is there a feedback page per student with measured values and frames, and no hidden test code?"""
    base, _, _ = graded
    page = (base / "out" / "feedback" / "carol_never_converges.html").read_text()
    assert "Gripper Control: 15 / 25" in page and "allowed" in page
    assert "handed in without rendered frames" in page, "the bundled submissions carry no outputs"
    for secret in ("checks.check_", "inkernel", "BEGIN HIDDEN TESTS", "autograder_harness", KERNEL_MODULE,
                   "def judge"):
        assert secret not in page
    bob = (base / "out" / "feedback" / "bob_top_grasp_only.html").read_text()
    assert "Autograded: <b>20 / 90</b>" in bob


@pytest.mark.slow
def test_refuses_without_bubblewrap(tmp_path):
    """Without bwrap on PATH, does the grader refuse and say how to install it or opt out?"""
    env_path = "/nonexistent"
    proc = subprocess.run([sys.executable, "-m", "autograder", "grade", "lab07_01", "--submissions", str(SUBMISSIONS),
                           "--out", str(tmp_path / "o"), "--course", str(tmp_path / "c")],
                          cwd=REPO, capture_output=True, text=True, env={"PATH": env_path, "HOME": str(tmp_path)})
    assert proc.returncode == 2 and "apt-get install bubblewrap" in proc.stderr and "--unsafe" in proc.stderr


@pytest.mark.slow
def test_a_kernel_that_forbids_user_namespaces_is_said_in_one_line(tmp_path):
    """Where bubblewrap cannot make its namespaces (a bwrap that fails as on a kernel that forbids unprivileged user
    namespaces), does the grader refuse with one line that says so and what to do, before grading anyone?"""
    fake = open_folder() / "bwrap"  # the probe runs it as nobody when the grader is root
    fake.write_text("#!/bin/sh\necho 'bwrap: setting up uid map: Permission denied' >&2\nexit 1\n")
    fake.chmod(0o755)
    proc = subprocess.run([sys.executable, "-m", "autograder", "grade", "lab07_01", "--submissions", str(SUBMISSIONS),
                           "--out", str(tmp_path / "o"), "--course", str(tmp_path / "c")], cwd=REPO,
                          capture_output=True, text=True,
                          env={"PATH": f"{fake.parent}:/usr/bin:/bin", "HOME": str(tmp_path)}, timeout=300)
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert proc.returncode == 2 and len(errors) == 1, proc.stderr
    assert "cannot create the sandbox's namespaces" in errors[0] and "setting up uid map" in errors[0]
    assert "--unsafe" in errors[0] and not (tmp_path / "o" / "results").exists()


@pytest.mark.slow
def test_kill_9_mid_batch_then_resume(tmp_path):
    """After kill -9 mid-batch, does the same command finish the rest, regrading no one and losing nothing?"""
    out, course = tmp_path / "out", tmp_path / "course"
    command = [sys.executable, "-m", "autograder", "grade", "lab07_01", "--submissions", str(SUBMISSIONS),
               "--out", str(out), "--course", str(course), "--workers", "1"]
    first = subprocess.Popen(command, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
    try:
        deadline = time.monotonic() + 600
        while not list((out / "results").glob("*.json")) and time.monotonic() < deadline:
            assert first.poll() is None, "the grader finished before it could be killed"
            time.sleep(0.1)
        os.kill(first.pid, signal.SIGKILL)
        first.wait()
        finished = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in (out / "results").glob("*.json")}
        assert 1 <= len(finished) < len(LAB.demo_class), finished.keys()
        assert not (out / "grades.csv").exists()
        again = _grade(out, course, "--workers", "2")
    finally:
        try:
            os.killpg(first.pid, signal.SIGKILL)  # the killed grader's orphaned workers, if any
        except ProcessLookupError:
            pass
    assert again.returncode == 0, again.stderr[-3000:]
    left = len(LAB.demo_class) - len(finished)
    assert f"grading {left} of {len(LAB.demo_class)} submissions" in again.stderr
    for name, (content, mtime) in finished.items():
        path = out / "results" / name
        assert (path.read_bytes(), path.stat().st_mtime_ns) == (content, mtime), f"{name} was regraded or changed"
    rows = {r["student_id"]: r for r in csv.DictReader((out / "grades.csv").open())}
    for student in LAB.demo_class:
        assert {c: float(rows[student.name][c]) for c in LAB.points_by_criterion()} == LAB.expected_scores(student)
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        subs = gb.assignment_submissions("lab07_01")
        assert sorted(s.student.id for s in subs) == sorted(rows)
        assert all(sub.score == float(rows[sub.student.id]["total"]) for sub in subs)


@pytest.mark.slow
def test_a_demo_students_kernel_prints_no_warning_of_plain_text_tcp(capfd):
    """Does a demo student's run (`python -m autograder demo` runs one per student) reach its kernel over unix
    sockets, so that ipykernel warns of no TCP 'without encryption', and still hand back what the cell printed?"""
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("print(6 * 7)")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    ran = run_like_a_student(LAB, nb)
    assert [o.get("text") for o in ran.cells[0].outputs] == ["42\n"]
    assert "without encryption" not in capfd.readouterr().err
