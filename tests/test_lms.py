"""autograder.engine.lms and ``python -m autograder export``: grades out to Canvas and Moodle."""

from __future__ import annotations

import csv
import shutil
import subprocess
import sys

import pytest

from autograder.core import registry
from autograder.engine import lms
from helpers import REPO

LAB = registry.get("lab07_01")
TITLES = [f"Lab 07-01: {c.title}" for c in LAB.criteria] + ["Lab 07-01: Total"]


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """The demo class graded by the batch grader (its OUT folder)."""
    out = tmp_path_factory.mktemp("lms") / "out"
    proc = subprocess.run([sys.executable, "-m", "autograder", "grade", LAB.id, "--submissions", str(LAB.demo_dir),
                           "--out", str(out), "--workers", "2"], cwd=REPO, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out


def _export(out, *args):
    return subprocess.run([sys.executable, "-m", "autograder", "export", str(out), *args], cwd=REPO,
                          capture_output=True, text=True, timeout=120)


def _rows(path):
    with path.open(newline="") as handle:
        return list(csv.reader(handle))


def _grades(out):
    with (out / "grades.csv").open(newline="") as handle:
        return {r["student_id"]: r for r in csv.DictReader(handle)}


pytestmark = pytest.mark.slow


def test_the_canvas_file_has_canvas_columns_and_one_row_per_student(graded):
    """Does the Canvas file start with Canvas's five student columns, then one column per criterion and the total,
    a Points Possible row, and one row per demo student with the scores of grades.csv?"""
    proc = _export(graded, "--format", "canvas")
    assert proc.returncode == 0, proc.stderr
    rows = _rows(graded / "grades-canvas.csv")
    assert rows[0] == ["Student", "ID", "SIS User ID", "SIS Login ID", "Section", *TITLES]
    assert rows[1] == ["Points Possible", "", "", "", "", "20", "25", "25", "20", "10", "100"]
    grades = _grades(graded)
    assert sorted(r[3] for r in rows[2:]) == sorted(grades) and len(rows) == 2 + len(LAB.demo_class)
    for row in rows[2:]:
        want = grades[row[3]]
        assert row[5:] == [want[c.name] for c in LAB.criteria] + [want["total"]]


def test_the_moodle_file_maps_students_by_email_from_the_roster(graded, tmp_path):
    """With a roster of emails, does the Moodle file have an 'Email address' column, one grade item per criterion
    and the total, and one row per student?"""
    roster = tmp_path / "roster.csv"
    roster.write_text("student_id,name,email\n" + "".join(f"{s},{s.title()},{s}@example.org\n"
                                                         for s in sorted(_grades(graded))))
    proc = _export(graded, "--format", "moodle", "--roster", str(roster))
    assert proc.returncode == 0, proc.stderr
    rows = _rows(graded / "grades-moodle.csv")
    assert rows[0] == ["Email address", *TITLES]
    grades = _grades(graded)
    assert {r[0] for r in rows[1:]} == {f"{s}@example.org" for s in grades} and len(rows) == 1 + len(grades)
    for row in rows[1:]:
        assert row[-1] == grades[row[0].split("@")[0]]["total"]


def test_without_a_roster_moodle_matches_by_username(graded):
    """Without a roster, are students matched by username, the grader's own id?"""
    assert _export(graded, "--format", "moodle", "--to", str(graded / "m.csv")).returncode == 0
    rows = _rows(graded / "m.csv")
    assert rows[0][0] == "Username" and sorted(r[0] for r in rows[1:]) == sorted(_grades(graded))


@pytest.mark.parametrize("roster, message", [
    ("name\nx\n", "must have a 'student_id' column"),
    ("student_id\n@ALL@\n@FIRST@\n", "is in the roster twice"),
    ("student_id\n@ALL@\n,\n", "the student_id is empty"),
    ("student_id\n@ALL_BUT_FIRST@\n", "not in the roster: @FIRST@"),
])
def test_a_malformed_roster_is_refused_with_its_message(graded, tmp_path, roster, message):
    """Is each malformed roster (no student_id column, a student twice, an empty id, a graded student missing)
    refused with exit status 2, a message that says what to change, and no file written?"""
    students = sorted(_grades(graded))
    fill = {"@ALL_BUT_FIRST@": "\n".join(students[1:]), "@ALL@": "\n".join(students), "@FIRST@": students[0]}
    for key, value in fill.items():
        roster, message = roster.replace(key, value), message.replace(key, value)
    path = tmp_path / "roster.csv"
    path.write_text(roster)
    target = tmp_path / "out.csv"
    proc = _export(graded, "--format", "canvas", "--roster", str(path), "--to", str(target))
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr
    assert not target.exists()


def test_a_roster_student_with_no_grade_is_said_and_kept_blank(graded, tmp_path):
    """Is a roster student who was never graded kept as a blank row, and said on stderr, rather than dropped?"""
    path = tmp_path / "roster.csv"
    path.write_text("student_id\n" + "\n".join([*sorted(_grades(graded)), "absent_student"]) + "\n")
    proc = _export(graded, "--format", "canvas", "--roster", str(path), "--to", str(tmp_path / "c.csv"))
    assert proc.returncode == 0 and "absent_student" in proc.stderr and "left blank" in proc.stderr
    row = next(r for r in _rows(tmp_path / "c.csv") if r[0] == "absent_student")
    assert row[5:] == [""] * len(TITLES)


def test_a_student_twice_in_the_grades_is_refused(graded, tmp_path):
    """Is a grades.csv that holds a student twice refused with the line it happens on?"""
    copy = tmp_path / "out"
    shutil.copytree(graded, copy)
    lines = (copy / "grades.csv").read_text().splitlines(keepends=True)
    (copy / "grades.csv").write_text("".join(lines + [lines[1]]))
    with pytest.raises(lms.ExportError, match=f"line {len(lines) + 1}: student .* appears twice"):
        lms.read_grades(copy)


def test_no_grades_yet_says_which_command_to_run(tmp_path):
    """Does exporting a folder with no grades.csv say to run the grader first?"""
    proc = _export(tmp_path, "--format", "csv")
    assert proc.returncode == 2 and "python -m autograder grade" in proc.stderr
