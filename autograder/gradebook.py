"""Writing batch-grading results into nbgrader's gradebook, so formgrader and export keep working.

Only the grader's parent process writes here, one student per transaction, so parallel workers
can neither lose nor duplicate an update.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import nbformat
from nbgrader.api import Gradebook, MissingEntry
from sqlalchemy.exc import SAWarning

from autograder import course
from autograder.mutants import NOTEBOOK

ASSIGNMENT = "lab07_01"
NOTEBOOK_ID = NOTEBOOK.removesuffix(".ipynb")


def db_url(root: Path) -> str:
    return f"sqlite:///{root / 'gradebook.db'}"


def ensure_assignment(root: Path) -> None:
    """Make sure the course in ``root`` knows the assignment (runs generate_assignment once)."""
    root.mkdir(parents=True, exist_ok=True)
    with Gradebook(db_url(root)) as gb:
        try:
            gb.find_notebook(NOTEBOOK_ID, ASSIGNMENT)
            return
        except MissingEntry:
            pass
    course.prepare(root)


def record(root: Path, student: str, points: dict[str, float], notebook: nbformat.NotebookNode | None) -> None:
    """Set ``student``'s autograded points (grade_id -> points) and store their graded notebook.

    Code Quality is left for manual grading. Regrading overwrites; it never adds a second row.
    """
    if notebook is not None:
        path = root / "autograded" / student / ASSIGNMENT / NOTEBOOK
        path.parent.mkdir(parents=True, exist_ok=True)
        nbformat.write(notebook, path)
    with warnings.catch_warnings(), Gradebook(db_url(root)) as gb:
        warnings.simplefilter("ignore", SAWarning)  # nbgrader's own relationship warnings, not ours to fix
        gb.update_or_create_student(student)
        try:
            gb.find_submission(ASSIGNMENT, student)
        except MissingEntry:
            gb.add_submission(ASSIGNMENT, student)
        for grade_id, value in points.items():
            grade = gb.find_grade(grade_id, NOTEBOOK_ID, ASSIGNMENT, student)
            grade.auto_score = float(value)
            grade.needs_manual_grade = False
        gb.db.commit()
