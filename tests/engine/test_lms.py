"""autograder.engine.lms and ``python -m autograder export``: grades out to Canvas and Moodle.

autograder.engine.lms on a hand-made OUT folder: every function, without grading a class first.

The OUT folder is what ``python -m autograder grade`` leaves (see autograder/engine/batch.py): ``grades.csv``
with the columns student_id, one per autograded criterion, quality, total, status, message, and
``results/<student>.json`` naming the assignment. The expected files are written out row by row.
"""

from __future__ import annotations

import csv
import io
import json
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



@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
def test_without_a_roster_moodle_matches_by_username(graded):
    """Without a roster, are students matched by username, the grader's own id?"""
    assert _export(graded, "--format", "moodle", "--to", str(graded / "m.csv")).returncode == 0
    rows = _rows(graded / "m.csv")
    assert rows[0][0] == "Username" and sorted(r[0] for r in rows[1:]) == sorted(_grades(graded))


@pytest.mark.slow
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


@pytest.mark.slow
def test_a_roster_student_with_no_grade_is_said_and_kept_blank(graded, tmp_path):
    """Is a roster student who was never graded kept as a blank row, and said on stderr, rather than dropped?"""
    path = tmp_path / "roster.csv"
    path.write_text("student_id\n" + "\n".join([*sorted(_grades(graded)), "absent_student"]) + "\n")
    proc = _export(graded, "--format", "canvas", "--roster", str(path), "--to", str(tmp_path / "c.csv"))
    assert proc.returncode == 0 and "absent_student" in proc.stderr and "left blank" in proc.stderr
    row = next(r for r in _rows(tmp_path / "c.csv") if r[0] == "absent_student")
    assert row[5:] == [""] * len(TITLES)


@pytest.mark.slow
def test_a_student_twice_in_the_grades_is_refused(graded, tmp_path):
    """Is a grades.csv that holds a student twice refused with the line it happens on?"""
    copy = tmp_path / "out"
    shutil.copytree(graded, copy)
    lines = (copy / "grades.csv").read_text().splitlines(keepends=True)
    (copy / "grades.csv").write_text("".join(lines + [lines[1]]))
    with pytest.raises(lms.ExportError, match=f"line {len(lines) + 1}: student .* appears twice"):
        lms.read_grades(copy)


@pytest.mark.slow
def test_no_grades_yet_says_which_command_to_run(tmp_path):
    """Does exporting a folder with no grades.csv say to run the grader first?"""
    proc = _export(tmp_path, "--format", "csv")
    assert proc.returncode == 2 and "python -m autograder grade" in proc.stderr


HEADER = "student_id,pose,control,pick,metrics,quality,total,status,message\n"
ROWS = ("ada,20,25,12.5,20,8,85.5,ok,\n"
        "bob,10,0,25,5,,40,ok,\n"
        "cy,0,0,0,0,,0,error,the kernel died\n")
CSV_TITLES = ("Lab 07-01: Grasp Pose Generation,Lab 07-01: Gripper Control,Lab 07-01: Pick Execution,"
          "Lab 07-01: Quality Evaluation,Lab 07-01: Code Quality,Lab 07-01: Total")
ROSTER = ("student_id,name,canvas_id,sis_user_id,sis_login_id,section,email,username\n"
          "ada,Ada Lovelace,1001,S-01,alovelace,Mon,ada@uni.example,alove\n"
          "bob,,1002,S-02,,Tue,bob@uni.example,\n"
          "dee,Dee Dee,1004,S-04,ddee,Mon,dee@uni.example,ddee\n"
          "cy,Cy Young,1003,,cyoung,,cy@uni.example,cyoung\n")
UNGRADED_DEE = "1 student(s) of the roster have no grade, and their rows are left blank: dee"
ALL_LAB07 = {"ada": "lab07_01", "bob": "lab07_01", "cy": "lab07_01"}
NO_EMAIL = "some roster rows have no email, so students are matched by username instead"


def _out(tmp_path, grades=HEADER + ROWS, assignments=None):
    """An OUT folder holding ``grades`` as grades.csv and one results JSON per student naming its assignment."""
    out = tmp_path / "out"
    (out / "results").mkdir(parents=True)
    (out / "grades.csv").write_bytes(grades.encode("utf-8"))
    for student, assignment in (ALL_LAB07 if assignments is None else assignments).items():
        result = {"assignment": assignment, "student_id": student, "status": "ok", "message": "", "notes": [],
                  "criteria": {}, "autograded": 0.0}
        if assignment is None:
            del result["assignment"]
        (out / "results" / f"{student}.json").write_text(json.dumps(result), encoding="utf-8")
    return out


def _roster(tmp_path, text=ROSTER, name="roster.csv"):
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8"))
    return path


def _locale_is_ascii(monkeypatch):
    """Make a text file opened without an encoding use ASCII, as on a machine whose locale is not UTF-8."""
    def locale_is_ascii(encoding, stacklevel=2):
        return "ascii" if encoding is None else encoding

    monkeypatch.setattr(io, "text_encoding", locale_is_ascii)


def _error(call, *args):
    with pytest.raises(lms.ExportError) as caught:
        call(*args)
    return str(caught.value)


def test_read_grades_gives_the_assignment_and_every_row_in_file_order(tmp_path):
    """Does read_grades give the assignment the results name and the rows of grades.csv, in file order and as
    written?"""
    grades = lms.read_grades(_out(tmp_path))
    assert grades.assignment is registry.get("lab07_01")
    assert grades.rows == (
        {"student_id": "ada", "pose": "20", "control": "25", "pick": "12.5", "metrics": "20", "quality": "8",
         "total": "85.5", "status": "ok", "message": ""},
        {"student_id": "bob", "pose": "10", "control": "0", "pick": "25", "metrics": "5", "quality": "",
         "total": "40", "status": "ok", "message": ""},
        {"student_id": "cy", "pose": "0", "control": "0", "pick": "0", "metrics": "0", "quality": "",
         "total": "0", "status": "error", "message": "the kernel died"},
    )


def test_a_message_spanning_lines_comes_back_as_written(tmp_path):
    """Does a quoted message holding a Windows line break and a non-ASCII letter come back from grades.csv
    unchanged (the file is read as CSV wants it, newline='' and UTF-8)?"""
    out = _out(tmp_path, HEADER + 'ada,20,25,12.5,20,8,85.5,error,"cell 3 failed:\r\nZeroDivisionError — é"\n',
               {"ada": "lab07_01"})
    (row,) = lms.read_grades(out).rows
    assert row["message"] == "cell 3 failed:\r\nZeroDivisionError — é" and row["status"] == "error"


def test_the_out_folder_is_read_as_utf8_where_the_locale_is_not(tmp_path, monkeypatch):
    """Where the locale is not UTF-8, are a grades.csv and a results JSON holding non-ASCII letters still read
    (both are UTF-8 whatever the machine)?"""
    out = _out(tmp_path, HEADER + "ada,20,25,12.5,20,8,85.5,error,ZeroDivisionError — é\n", {})
    (out / "results" / "ada.json").write_bytes('{"assignment": "lab07_01", "message": "— é"}'.encode())
    _locale_is_ascii(monkeypatch)
    grades = lms.read_grades(out)
    assert grades.assignment is registry.get("lab07_01")
    assert [row["message"] for row in grades.rows] == ["ZeroDivisionError — é"]


def test_no_grades_csv_says_which_command_to_run(tmp_path):
    """Without a grades.csv, is the instructor told, with the folder's own paths, to run the grader first?"""
    out = tmp_path / "empty"
    (out / "results").mkdir(parents=True)
    assert _error(lms.read_grades, out) == (
        f"{out / 'grades.csv'} does not exist: run 'python -m autograder grade ASSIGNMENT --out {out}' first")


@pytest.mark.parametrize("assignments, names", [
    ({"ada": "lab07_01", "bob": "lab07_01_extensions"}, "['lab07_01', 'lab07_01_extensions']"),
    ({}, "[]"),
    ({"ada": "lab07_01", "bob": None}, "['None', 'lab07_01']"),
])
def test_results_must_name_exactly_one_assignment(tmp_path, assignments, names):
    """Are results that name two assignments, none, or one and a result without an assignment refused with the
    results folder and the sorted names it holds?"""
    out = _out(tmp_path, assignments=assignments)
    assert _error(lms.read_grades, out) == f"{out / 'results'} should name one assignment, and names {names}"


@pytest.mark.parametrize(("header", "missing"), [
    ("id,pose,control,pick,metrics,quality,total,status,message\n", "['student_id']"),
    ("student_id,pose,control,metrics,quality,total,status,message\n", "['pick']"),
    ("student_id,pose,control,pick,metrics,quality,status,message\n", "['total']"),
], ids=["student_id", "a criterion", "total"])
def test_a_grades_csv_without_a_needed_column_is_refused(tmp_path, header, missing):
    """Is a grades.csv that lacks the student_id, a criterion's or the total's column refused with the missing
    column(s), the columns it has and what to do, instead of a traceback or an upload of blank grades?"""
    out = _out(tmp_path, header + "ada,20,25,12.5,20,8,85.5,ok,\n")
    has = header.strip().split(",")
    assert _error(lms.read_grades, out) == (
        f"{out / 'grades.csv'} lacks the column(s) {missing} (it has {has}); it must be the grades.csv that "
        "'python -m autograder grade lab07_01' wrote: grade again, or restore the file")


def test_an_empty_student_id_in_grades_csv_is_refused_with_its_line(tmp_path):
    """Is a grades.csv row with an empty (or blank) student_id refused with the path and its line?"""
    out = _out(tmp_path, HEADER + ROWS + "  ,1,1,1,1,,4,ok,\n")
    assert _error(lms.read_grades, out) == f"{out / 'grades.csv'}, line 5: the student_id is empty"


def test_a_student_twice_in_grades_csv_is_refused_with_its_line(tmp_path):
    """Is a grades.csv holding a student twice refused with the path, the line of the second row and the id?"""
    out = _out(tmp_path, HEADER + ROWS + "bob,1,1,1,1,,4,ok,\n")
    assert _error(lms.read_grades, out) == f"{out / 'grades.csv'}, line 5: student 'bob' appears twice"


def test_the_columns_are_every_criterion_then_the_total_with_their_points():
    """Is there one column per rubric criterion (its grades.csv name, 'Title: criterion title', its points),
    then the total with the sum of the points?"""
    assert lms._columns(registry.get("lab07_01")) == [
        ("pose", "Lab 07-01: Grasp Pose Generation", 20.0),
        ("control", "Lab 07-01: Gripper Control", 25.0),
        ("pick", "Lab 07-01: Pick Execution", 25.0),
        ("metrics", "Lab 07-01: Quality Evaluation", 20.0),
        ("quality", "Lab 07-01: Code Quality", 10.0),
        ("total", "Lab 07-01: Total", 100.0),
    ]


def test_read_roster_gives_every_lms_field_stripped_and_blank_when_absent(tmp_path):
    """Does read_roster, on a roster saved with a byte-order mark (as Excel does), give each student every LMS
    field, stripped of spaces, and '' for a field the roster does not have or a row leaves short?"""
    path = _roster(tmp_path, "\ufeffname,student_id,email,section\n"
                             " Ada Lovelace , ada ,ada@uni.example,Mon\n"
                             "Bob,bob\n")
    empty = dict.fromkeys(lms.ROSTER_FIELDS, "")
    assert lms.read_roster(path) == {
        "ada": {**empty, "name": "Ada Lovelace", "email": "ada@uni.example", "section": "Mon"},
        "bob": {**empty, "name": "Bob"},
    }


def test_a_roster_field_spanning_lines_comes_back_as_written(tmp_path):
    """Does a quoted roster field holding a Windows line break come back unchanged (the roster is read as CSV
    wants it, newline=''), rather than with the break turned into a bare newline?"""
    path = _roster(tmp_path, 'student_id,name,section\r\nada,"Ada\r\nLovelace",Mon\r\n')
    empty = dict.fromkeys(lms.ROSTER_FIELDS, "")
    assert lms.read_roster(path) == {"ada": {**empty, "name": "Ada\r\nLovelace", "section": "Mon"}}


@pytest.mark.parametrize("text, has", [("name,email\nAda,ada@uni.example\n", "['name', 'email']"),
                                       ("", "None")])
def test_a_roster_without_a_student_id_column_is_refused(tmp_path, text, has):
    """Is a roster whose header has no student_id column (or that is empty) refused with the column it needs,
    the fields it may have, and the header it has?"""
    path = _roster(tmp_path, text)
    assert _error(lms.read_roster, path) == (
        f"{path}: the header must have a 'student_id' column (the ids the grader used), besides any of "
        f"name, canvas_id, sis_user_id, sis_login_id, section, email, username, idnumber; it has {has}")


@pytest.mark.parametrize("text, line", [
    ("student_id,name\nada,Ada\n,Nobody\n", 3),
    ("student_id,name\nada,Ada\nbob,Bob\n   ,Blank\n", 4),
    ("name,student_id\nAda,ada\nShort\n", 3),
])
def test_an_empty_student_id_in_the_roster_is_refused_with_its_line(tmp_path, text, line):
    """Is a roster row whose student_id is empty, only spaces, or missing from a short row refused with its line?"""
    path = _roster(tmp_path, text)
    assert _error(lms.read_roster, path) == f"{path}, line {line}: the student_id is empty"


def test_a_student_twice_in_the_roster_is_refused_with_its_line(tmp_path):
    """Is a roster naming a student twice (once with spaces around the id) refused with the second line?"""
    path = _roster(tmp_path, "student_id\nada\nbob\n bob \n")
    assert _error(lms.read_roster, path) == f"{path}, line 4: student 'bob' is in the roster twice"


def test_graded_students_missing_from_the_roster_are_named_with_the_advice(tmp_path):
    """Are the graded students the roster lacks counted and named, with the advice to add them or drop --roster?"""
    grades = lms.read_grades(_out(tmp_path))
    roster = lms.read_roster(_roster(tmp_path, "student_id\nada\n"))
    assert _error(lms.render, grades, "canvas", roster) == (
        "2 graded student(s) are not in the roster: bob, cy. Add them to the roster, or export without --roster")


def test_matched_keeps_roster_order_and_says_who_has_no_grade(tmp_path):
    """With a roster, are the students given in roster order with their grades row ({} when ungraded) and
    fields, and are the ungraded ones said; without one, the grades rows in file order with no fields?"""
    grades = lms.read_grades(_out(tmp_path))
    roster = lms.read_roster(_roster(tmp_path))
    students, told = lms._matched(grades, roster)
    assert [(s, row.get("total"), who["canvas_id"]) for s, row, who in students] == [
        ("ada", "85.5", "1001"), ("bob", "40", "1002"), ("dee", None, "1004"), ("cy", "0", "1003")]
    assert students[2][1] == {} and told == [UNGRADED_DEE]
    assert lms._matched(grades, None) == ([("ada", grades.rows[0], {}), ("bob", grades.rows[1], {}),
                                           ("cy", grades.rows[2], {})], [])


def test_every_ungraded_roster_student_is_named_in_roster_order(tmp_path):
    """With two roster students ungraded, are both counted and named, comma-separated in roster order?"""
    grades = lms.read_grades(_out(tmp_path))
    roster = lms.read_roster(_roster(tmp_path, "student_id\neve\nada\nbob\ndee\ncy\n"))
    assert lms._matched(grades, roster)[1] == [
        "2 student(s) of the roster have no grade, and their rows are left blank: eve, dee"]


def test_the_canvas_file_with_a_roster(tmp_path):
    """Does the Canvas file give each student their name, Canvas id, SIS ids and section from the roster (the
    grader's id where the name or SIS login is blank), then one column per criterion and the total, after a
    Points Possible row, with a blank row for the roster student who has no grade?"""
    grades = lms.read_grades(_out(tmp_path))
    text, told = lms.render(grades, "canvas", lms.read_roster(_roster(tmp_path)))
    assert text == (f"Student,ID,SIS User ID,SIS Login ID,Section,{CSV_TITLES}\n"
                    "Points Possible,,,,,20,25,25,20,10,100\n"
                    "Ada Lovelace,1001,S-01,alovelace,Mon,20,25,12.5,20,8,85.5\n"
                    "bob,1002,S-02,bob,Tue,10,0,25,5,,40\n"
                    "Dee Dee,1004,S-04,ddee,Mon,,,,,,\n"
                    "Cy Young,1003,,cyoung,,0,0,0,0,,0\n")
    assert told == [UNGRADED_DEE]


def test_the_canvas_file_without_a_roster(tmp_path):
    """Without a roster, does the Canvas file use the grader's id as the name and the SIS login, leave the
    Canvas id, SIS user id and section blank, and say nothing?"""
    text, told = lms.render(lms.read_grades(_out(tmp_path)), "canvas")
    assert text == (f"Student,ID,SIS User ID,SIS Login ID,Section,{CSV_TITLES}\n"
                    "Points Possible,,,,,20,25,25,20,10,100\n"
                    "ada,,,ada,,20,25,12.5,20,8,85.5\n"
                    "bob,,,bob,,10,0,25,5,,40\n"
                    "cy,,,cy,,0,0,0,0,,0\n")
    assert told == []


def test_the_moodle_file_matches_by_email_when_every_roster_student_has_one(tmp_path):
    """When every roster student has an email, does the Moodle file match by 'Email address', with one grade
    item per criterion and the total, a blank row for the ungraded student, and no warning about emails?"""
    text, told = lms.render(lms.read_grades(_out(tmp_path)), "moodle", lms.read_roster(_roster(tmp_path)))
    assert text == (f"Email address,{CSV_TITLES}\n"
                    "ada@uni.example,20,25,12.5,20,8,85.5\n"
                    "bob@uni.example,10,0,25,5,,40\n"
                    "dee@uni.example,,,,,,\n"
                    "cy@uni.example,0,0,0,0,,0\n")
    assert told == [UNGRADED_DEE]


def test_the_moodle_file_falls_back_to_usernames_and_warns_when_some_emails_are_missing(tmp_path):
    """When some roster students have an email and some do not, does the Moodle file match by 'Username' (the
    roster's username, else the grader's id) and warn that emails were not used?"""
    roster = lms.read_roster(_roster(tmp_path, "student_id,email,username\n"
                                               "ada,ada@uni.example,alove\n"
                                               "bob,,\n"
                                               "cy,cy@uni.example,cyoung\n"))
    text, told = lms.render(lms.read_grades(_out(tmp_path)), "moodle", roster)
    assert text == (f"Username,{CSV_TITLES}\n"
                    "alove,20,25,12.5,20,8,85.5\n"
                    "bob,10,0,25,5,,40\n"
                    "cyoung,0,0,0,0,,0\n")
    assert told == [NO_EMAIL]


def test_the_moodle_file_matches_by_username_without_a_warning_when_no_one_has_an_email(tmp_path):
    """When no roster student has an email, does the Moodle file match by 'Username' and say nothing about
    emails?"""
    roster = lms.read_roster(_roster(tmp_path, "student_id,username\nada,alove\nbob,\ncy,cyoung\n"))
    text, told = lms.render(lms.read_grades(_out(tmp_path)), "moodle", roster)
    assert text == (f"Username,{CSV_TITLES}\n"
                    "alove,20,25,12.5,20,8,85.5\n"
                    "bob,10,0,25,5,,40\n"
                    "cyoung,0,0,0,0,,0\n")
    assert told == []


def test_the_moodle_file_without_a_roster_uses_the_graders_ids_as_usernames(tmp_path):
    """Without a roster, is every student matched by 'Username', the grader's own id?"""
    text, told = lms.render(lms.read_grades(_out(tmp_path)), "moodle")
    assert text == (f"Username,{CSV_TITLES}\n"
                    "ada,20,25,12.5,20,8,85.5\n"
                    "bob,10,0,25,5,,40\n"
                    "cy,0,0,0,0,,0\n")
    assert told == []


def test_the_plain_csv_file_keeps_the_graders_ids_and_column_names(tmp_path):
    """Does the plain csv format give the grader's id and the grades.csv column names, with a blank row for a
    roster student who has no grade?"""
    grades = lms.read_grades(_out(tmp_path))
    assert lms.render(grades, "csv") == ("student_id,pose,control,pick,metrics,quality,total\n"
                                         "ada,20,25,12.5,20,8,85.5\n"
                                         "bob,10,0,25,5,,40\n"
                                         "cy,0,0,0,0,,0\n", [])
    roster = lms.read_roster(_roster(tmp_path, "student_id\ncy\ndee\nada\nbob\n"))
    assert lms.render(grades, "csv", roster) == ("student_id,pose,control,pick,metrics,quality,total\n"
                                                 "cy,0,0,0,0,,0\n"
                                                 "dee,,,,,,\n"
                                                 "ada,20,25,12.5,20,8,85.5\n"
                                                 "bob,10,0,25,5,,40\n", [UNGRADED_DEE])


@pytest.mark.parametrize("fmt", ["blackboard", "Canvas", ""])
def test_an_unknown_format_is_refused_with_the_list_of_formats(tmp_path, fmt):
    """Is a format other than canvas, moodle or csv refused with the formats there are?"""
    grades = lms.read_grades(_out(tmp_path))
    assert _error(lms.render, grades, fmt) == f"unknown format {fmt!r}: use one of canvas, moodle, csv"


def test_export_writes_to_out_grades_fmt_csv_by_default(tmp_path):
    """Without a target, does export write OUT/grades-<fmt>.csv and return that path and the notes?"""
    out = _out(tmp_path)
    path, told = lms.export(out, "csv")
    assert path == out / "grades-csv.csv" and told == []
    assert path.read_bytes() == (b"student_id,pose,control,pick,metrics,quality,total\n"
                                 b"ada,20,25,12.5,20,8,85.5\nbob,10,0,25,5,,40\ncy,0,0,0,0,,0\n")


def test_export_writes_to_an_explicit_target_with_the_roster(tmp_path):
    """With a roster and an explicit target, does export write the roster's file there in UTF-8, return that
    path and the notes, and leave OUT/grades-<fmt>.csv unwritten?"""
    out = _out(tmp_path)
    roster = _roster(tmp_path, "student_id,name,email\nada,Ádá,ada@uni.example\nbob,Bob,bob@uni.example\n"
                               "cy,Cy,cy@uni.example\ndee,Dee,\n")
    target = tmp_path / "upload" / "canvas.csv"
    target.parent.mkdir()
    path, told = lms.export(out, "canvas", roster, target)
    assert path == target and told == [UNGRADED_DEE]
    assert target.read_bytes().decode("utf-8") == (f"Student,ID,SIS User ID,SIS Login ID,Section,{CSV_TITLES}\n"
                                                   "Points Possible,,,,,20,25,25,20,10,100\n"
                                                   "Ádá,,,ada,,20,25,12.5,20,8,85.5\n"
                                                   "Bob,,,bob,,10,0,25,5,,40\n"
                                                   "Cy,,,cy,,0,0,0,0,,0\n"
                                                   "Dee,,,dee,,,,,,,\n")
    assert not (out / "grades-canvas.csv").exists()
    path, told = lms.export(out, "moodle", roster, tmp_path / "m.csv")
    assert (path.read_text(encoding="utf-8").splitlines()[0], told) == (f"Username,{CSV_TITLES}",
                                                                        [UNGRADED_DEE, NO_EMAIL])


def test_export_writes_utf8_where_the_locale_is_not(tmp_path, monkeypatch):
    """Where the locale is not UTF-8, does export still write a roster's non-ASCII name, as UTF-8?"""
    out = _out(tmp_path, HEADER + "ada,20,25,12.5,20,8,85.5,ok,\n", {"ada": "lab07_01"})
    roster = _roster(tmp_path, "student_id,name\nada,Ádá Lovelace\n")
    _locale_is_ascii(monkeypatch)
    path, told = lms.export(out, "canvas", roster)
    assert path == out / "grades-canvas.csv" and told == []
    assert path.read_bytes().decode("utf-8") == (f"Student,ID,SIS User ID,SIS Login ID,Section,{CSV_TITLES}\n"
                                                 "Points Possible,,,,,20,25,25,20,10,100\n"
                                                 "Ádá Lovelace,,,ada,,20,25,12.5,20,8,85.5\n")
