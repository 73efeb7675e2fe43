"""Writing batch-grading results into nbgrader's gradebook, so formgrader and export keep working.

Only the grader's parent process writes here, one student per transaction, so parallel workers
can neither lose nor duplicate an update.
"""

from __future__ import annotations

import copy
import warnings
from dataclasses import dataclass
from pathlib import Path

import nbformat
from nbgrader.api import Gradebook, MissingEntry
from sqlalchemy.exc import SAWarning

from autograder.core.assignment import Assignment
from autograder.engine import course, outputs, quality


@dataclass(frozen=True)
class QualityGrade:
    """The Code Quality grade that stands in the gradebook after a suggestion was offered.

    Attributes:
        points: the manual score of ``quality_code`` now in the gradebook, 0 to 10.
        comment: its manual comment.
        suggested: what the autograder suggested this time.
        kept: True when an instructor's own score was there and was left as it was.
    """

    points: float
    comment: str
    suggested: float
    kept: bool


def db_url(root: Path) -> str:
    return f"sqlite:///{root / 'gradebook.db'}"


def ensure_assignment(root: Path, assignment: Assignment) -> None:
    """Make sure the course in ``root`` knows ``assignment`` (runs generate_assignment once)."""
    root.mkdir(parents=True, exist_ok=True)
    with Gradebook(db_url(root)) as gb:
        try:
            gb.find_notebook(assignment.notebook_id, assignment.id)
            return
        except MissingEntry:
            pass
    course.prepare(root, assignment)


def record(root: Path, assignment: Assignment, student: str, points: dict[str, float],
           notebook: nbformat.NotebookNode | None) -> None:
    """Set ``student``'s autograded points (grade_id -> points) and store their graded notebook.

    ``notebook`` is what formgrader and ``nbgrader generate_feedback`` will show: build it with
    :func:`autograder.engine.outputs.stored_notebook` (verdicts and the student's own handed-in
    outputs only), never pass the executed notebook. See :func:`store_notebook`. Code Quality is
    set apart, by :func:`record_quality`. Regrading overwrites; it never adds a second row.
    """
    if notebook is not None:
        store_notebook(root, assignment, student, notebook)
    with warnings.catch_warnings(), Gradebook(db_url(root)) as gb:
        warnings.simplefilter("ignore", SAWarning)  # nbgrader's own relationship warnings, not ours to fix
        gb.update_or_create_student(student)
        try:
            gb.find_submission(assignment.id, student)
        except MissingEntry:
            gb.add_submission(assignment.id, student)
        for grade_id, value in points.items():
            grade = gb.find_grade(grade_id, assignment.notebook_id, assignment.id, student)
            grade.auto_score = float(value)
            grade.needs_manual_grade = False
        gb.db.commit()


def autograded_path(root: Path, assignment: Assignment, student: str) -> Path:
    """Where the course keeps ``student``'s autograded notebook (the same place nbgrader autograde writes it)."""
    return root / "autograded" / student / assignment.id / assignment.notebook


def store_notebook(root: Path, assignment: Assignment, student: str, notebook: nbformat.NotebookNode) -> Path:
    """Write ``notebook`` as ``student``'s autograded notebook, each output passed through ``safe_outputs`` again.

    The second pass cannot tell the graded run's outputs from the student's (the caller's
    :func:`autograder.engine.outputs.stored_notebook` does that); it only makes sure that no
    markup or script reaches formgrader whatever a caller hands in.
    """
    notebook = copy.deepcopy(notebook)
    for cell in notebook.cells:
        if cell.get("cell_type") == "code":
            cell.outputs = outputs.safe_outputs(cell.get("outputs", []))
    path = autograded_path(root, assignment, student)
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(notebook, path)
    return path


def _hand_graded(manual_score: float | None, manual_comment: str | None) -> bool:
    """Whether the Code Quality grade was set or changed by a person, not by the last suggestion."""
    if manual_score is None:
        return False
    last = quality.suggested_points(manual_comment)
    return last is None or last != manual_score


def record_quality(root: Path, assignment: Assignment, student: str, suggestion: quality.Suggestion) -> QualityGrade:
    """Offer ``suggestion`` as ``student``'s manual Code Quality score and comment in formgrader.

    The score and comment are written unless an instructor already graded the cell by hand:
    a manual score with no suggestion comment, or one that differs from the score its
    suggestion comment names, is kept together with its comment. The cell stays flagged as
    needing a manual grade, so formgrader lists it for review until an instructor saves it.
    The student must already have a submission (see :func:`record`).
    """
    with warnings.catch_warnings(), Gradebook(db_url(root)) as gb:
        warnings.simplefilter("ignore", SAWarning)
        where = (assignment.quality_cell, assignment.notebook_id, assignment.id, student)
        grade, comment = gb.find_grade(*where), gb.find_comment(*where)
        if _hand_graded(grade.manual_score, comment.manual_comment):
            return QualityGrade(float(grade.manual_score), comment.manual_comment or "", suggestion.points, True)
        grade.manual_score = suggestion.points
        comment.manual_comment = suggestion.comment
        gb.db.commit()
        return QualityGrade(suggestion.points, suggestion.comment, suggestion.points, False)


def suggest_quality(root: Path, assignment: Assignment) -> dict[str, QualityGrade]:
    """Suggest Code Quality for every submission of the course in ``root`` (after ``nbgrader autograde``).

    Each student's notebook is read from ``submitted/`` (or, failing that, ``autograded/``);
    a student with neither gets the suggestion for an empty submission, 0. The points each
    criterion earned come from the gradebook (:func:`autograder.engine.course.scores`): a
    function counts as answered only where its criterion earned points (see
    :func:`autograder.engine.quality.suggest`); a student without scores has earned none.
    """
    with Gradebook(db_url(root)) as gb:
        students = sorted(s.student.id for s in gb.assignment_submissions(assignment.id))
    out = {}
    scores = course.scores(root, assignment)
    nothing = dict.fromkeys(assignment.points_by_criterion(), 0.0)
    for student in students:
        candidates = [root / folder / student / assignment.id / assignment.notebook
                      for folder in ("submitted", "autograded")]
        path = next((p for p in candidates if p.is_file()), None)
        try:
            nb = nbformat.read(path, as_version=4) if path else None
        except (OSError, ValueError):  # unreadable: graded as an empty submission
            nb = None
        earned = scores[student].criteria if student in scores else nothing
        out[student] = record_quality(root, assignment, student, quality.suggest(nb, assignment, earned=earned))
    return out
