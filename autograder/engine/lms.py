"""Grades out to the LMS: ``grades.csv`` as the import file of Canvas's gradebook or of Moodle's grade import.

Canvas (Grades > Import) reads a CSV whose first five columns identify the student (``Student``,
``ID``, ``SIS User ID``, ``SIS Login ID``, ``Section``), with one column per assignment after
them and an optional second row, ``Points Possible``. Moodle (Grades > Import > CSV file) reads a
header row and one row per student, and maps one column to a user field (``Email address``,
``Username`` or ``ID number``) and the others to grade items. Both files hold one column per
rubric criterion and the total, named as the rubric names them.

A roster (CSV, one row per student, a ``student_id`` column holding the grader's ids) supplies the
LMS's own fields: ``name``, ``canvas_id``, ``sis_user_id``, ``sis_login_id``, ``section`` and
``email``, ``username``, ``idnumber``; any of them may be absent. Without a roster the grader's
id is used as the SIS login (Canvas) and the username (Moodle).
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path

from autograder.core import registry
from autograder.core.assignment import Assignment

FORMATS = ("canvas", "moodle", "csv")
CANVAS_IDENTITY = ("Student", "ID", "SIS User ID", "SIS Login ID", "Section")
ROSTER_FIELDS = ("name", "canvas_id", "sis_user_id", "sis_login_id", "section", "email", "username", "idnumber")


class ExportError(ValueError):
    """The grades or the roster cannot be exported as asked; the message says what to change."""


@dataclass(frozen=True)
class Grades:
    """One graded class: its assignment and one row of ``grades.csv`` per student, in file order."""

    assignment: Assignment
    rows: tuple[dict[str, str], ...]


def read_grades(out: Path) -> Grades:
    """The grades a ``grade`` run wrote under ``out`` (its ``grades.csv`` and ``results/``)."""
    path = out / "grades.csv"
    if not path.is_file():
        raise ExportError(f"{path} does not exist: run 'python -m autograder grade ASSIGNMENT --out {out}' first")
    with path.open(newline="", encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        rows = tuple(reader)
        header = list(reader.fieldnames or [])
    ids = {json.loads(p.read_text(encoding="utf-8")).get("assignment") for p in (out / "results").glob("*.json")}
    if len(ids) != 1:
        raise ExportError(f"{out / 'results'} should name one assignment, and names {sorted(map(str, ids))}")
    assignment = registry.get(ids.pop())
    missing = [c for c in ["student_id", *(name for name, _, _ in _columns(assignment))] if c not in header]
    if missing:  # an absent column would upload as blank grades
        raise ExportError(f"{path} lacks the column(s) {missing} (it has {header}); it must be the grades.csv that "
                          f"'python -m autograder grade {assignment.id}' wrote: grade again, or restore the file")
    seen: set[str] = set()
    for number, row in enumerate(rows, start=2):
        if not row["student_id"].strip():
            raise ExportError(f"{path}, line {number}: the student_id is empty")
        if row["student_id"] in seen:
            raise ExportError(f"{path}, line {number}: student {row['student_id']!r} appears twice")
        seen.add(row["student_id"])
    return Grades(assignment, rows)


def read_roster(path: Path) -> dict[str, dict[str, str]]:
    """student_id -> that student's LMS fields, from the roster CSV at ``path``."""
    with path.open(newline="", encoding="utf-8-sig") as handle:
        reader = csv.DictReader(handle)
        if "student_id" not in (reader.fieldnames or []):
            raise ExportError(f"{path}: the header must have a 'student_id' column (the ids the grader used), "
                              f"besides any of {', '.join(ROSTER_FIELDS)}; it has {reader.fieldnames}")
        roster: dict[str, dict[str, str]] = {}
        for number, row in enumerate(reader, start=2):
            student = (row.get("student_id") or "").strip()
            if not student:
                raise ExportError(f"{path}, line {number}: the student_id is empty")
            if student in roster:
                raise ExportError(f"{path}, line {number}: student {student!r} is in the roster twice")
            roster[student] = {k: (row.get(k) or "").strip() for k in ROSTER_FIELDS}
    return roster


def _columns(assignment: Assignment) -> list[tuple[str, str, float]]:
    """(grades.csv column, LMS column title, points) of each criterion, then the total."""
    title = assignment.title
    cols = [(c.name, f"{title}: {c.title}", float(c.points)) for c in assignment.criteria]
    return cols + [("total", f"{title}: Total", float(sum(c.points for c in assignment.criteria)))]


Matched = tuple[list[tuple[str, dict, dict]], list[str]]


def _matched(grades: Grades, roster: dict[str, dict[str, str]] | None) -> Matched:
    """(student, grades row or {}, roster fields) in order, and what the caller must be told."""
    told: list[str] = []
    if roster is None:
        return [(r["student_id"], r, {}) for r in grades.rows], told
    graded = {r["student_id"]: r for r in grades.rows}
    unknown = [s for s in graded if s not in roster]
    if unknown:
        raise ExportError(f"{len(unknown)} graded student(s) are not in the roster: {', '.join(sorted(unknown))}. "
                          "Add them to the roster, or export without --roster")
    ungraded = [s for s in roster if s not in graded]
    if ungraded:
        told.append(f"{len(ungraded)} student(s) of the roster have no grade, and their rows are left blank: "
                    f"{', '.join(ungraded)}")
    return [(s, graded.get(s, {}), fields) for s, fields in roster.items()], told


def render(grades: Grades, fmt: str, roster: dict[str, dict[str, str]] | None = None) -> tuple[str, list[str]]:
    """The import file of ``fmt`` as text, and the notes to tell the instructor."""
    if fmt not in FORMATS:
        raise ExportError(f"unknown format {fmt!r}: use one of {', '.join(FORMATS)}")
    cols = _columns(grades.assignment)
    students, told = _matched(grades, roster)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    if fmt == "canvas":
        writer.writerow([*CANVAS_IDENTITY, *(t for _, t, _ in cols)])
        writer.writerow(["Points Possible", "", "", "", "", *(f"{p:g}" for _, _, p in cols)])
        for student, row, who in students:
            writer.writerow([who.get("name") or student, who.get("canvas_id", ""), who.get("sis_user_id", ""),
                             who.get("sis_login_id") or student, who.get("section", ""),
                             *(row.get(c, "") for c, _, _ in cols)])
    elif fmt == "moodle":
        key = "Email address" if roster and all(w.get("email") for _, _, w in students) else "Username"
        if roster and key == "Username" and any(w.get("email") for _, _, w in students):
            told.append("some roster rows have no email, so students are matched by username instead")
        writer.writerow([key, *(t for _, t, _ in cols)])
        for student, row, who in students:
            ident = who.get("email") if key == "Email address" else (who.get("username") or student)
            writer.writerow([ident, *(row.get(c, "") for c, _, _ in cols)])
    else:
        writer.writerow(["student_id", *(c for c, _, _ in cols)])
        for student, row, _ in students:
            writer.writerow([student, *(row.get(c, "") for c, _, _ in cols)])
    return buffer.getvalue(), told


def export(out: Path, fmt: str, roster_path: Path | None = None, target: Path | None = None) -> tuple[Path, list[str]]:
    """Write the ``fmt`` import file of the class graded under ``out``; its path and the notes for the instructor."""
    grades = read_grades(out)
    roster = read_roster(roster_path) if roster_path is not None else None
    text, told = render(grades, fmt, roster)
    target = target or out / f"grades-{fmt}.csv"
    target.write_text(text, encoding="utf-8")
    return target, told
