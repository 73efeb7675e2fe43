"""An nbgrader course in a folder of its own: generate, autograde and give feedback with the real nbgrader CLI.

The course's working files (gradebook, submitted, autograded, feedback) live in ``root``
(``GRASPLAB_COURSE_ROOT``); the source notebooks and ``nbgrader_config.py`` stay in the
repository, and nothing here writes into it: :func:`prepare` puts the release it generates in
a scratch folder, so the committed ``release/`` and its wheel are never touched.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from nbgrader.api import Gradebook, MissingEntry

from autograder.core.assignment import REPO, Assignment


class NbgraderFailed(RuntimeError):
    """An nbgrader command exited non-zero; the message holds its output."""


@dataclass(frozen=True)
class StudentScores:
    """Per-criterion points of one student, from the gradebook.

    Attributes:
        student: the student id.
        criteria: autograded criterion -> points.
        quality: the hand-graded points (None until an instructor, or a suggestion, grades them).
    """

    student: str
    criteria: dict[str, float]
    quality: float | None

    @property
    def autograded(self) -> float:
        return sum(self.criteria.values())


def nbgrader(root: Path, *args: str, env: dict | None = None) -> str:
    """Run ``nbgrader *args`` for the course in ``root``; return its output or raise."""
    full_env = dict(os.environ, GRASPLAB_COURSE_ROOT=str(root), **(env or {}))
    proc = subprocess.run([sys.executable, "-m", "nbgrader", *args], cwd=REPO, env=full_env,
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise NbgraderFailed(f"nbgrader {' '.join(args)} exited {proc.returncode}:\n{proc.stdout}\n{proc.stderr}")
    return proc.stdout + proc.stderr


def prepare(root: Path, assignment: Assignment) -> Path:
    """Make ``root`` a course with ``assignment`` in its gradebook (its release goes to a scratch folder)."""
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="grasplab-release-") as scratch:
        nbgrader(root, "generate_assignment", assignment.id, "--force",
                 f"--CourseDirectory.release_directory={scratch}")
    return root


class CourseSetupError(RuntimeError):
    """The course's gradebook cannot take an assignment as its source notebook now is; the message says what to do."""


@dataclass(frozen=True)
class Registration:
    """What setting up the course did for one assignment.

    Attributes:
        assignment: the assignment id.
        status: 'registered' (it was not in the gradebook), 'updated' (its graded cells changed) or 'unchanged'.
        grade_cells: grade id -> max points of its graded cells (autograded, and hand-graded task cells), as the
            gradebook holds them now.
        submissions: how many submissions of it the gradebook holds (setting up never removes one).
    """

    assignment: str
    status: str
    grade_cells: dict[str, float]
    submissions: int

    @property
    def points(self) -> float:
        return sum(self.grade_cells.values())


def _registered(root: Path, assignment: Assignment) -> tuple[dict[str, float], int] | None:
    """(grade id -> max points, submissions) of ``assignment`` in the gradebook of ``root``; None if it is absent."""
    if not (root / "gradebook.db").exists():
        return None
    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        try:
            notebook = gb.find_notebook(assignment.notebook_id, assignment.id)
        except MissingEntry:
            return None
        return ({c.name: float(c.max_score) for c in (*notebook.grade_cells, *notebook.task_cells)},
                len(gb.find_assignment(assignment.id).submissions))


def register(root: Path, assignment: Assignment) -> Registration:
    """Put ``assignment`` into the gradebook of ``root`` as its source notebook is, without touching the release.

    nbgrader's ``generate_assignment`` runs with the release directory in a scratch folder (:func:`prepare`), so the
    committed ``release/`` is neither rewritten nor removed, whatever happens. Safe to repeat: an assignment whose
    graded cells are unchanged stays as it is, its submissions and grades included. nbgrader keeps the cells of an
    assignment that has submissions; when the source's cells differ from those, :class:`CourseSetupError` says so.
    """
    before = _registered(root, assignment)
    try:
        prepare(root, assignment)
    except NbgraderFailed as exc:
        if before is not None and before[1] and "submissions associated with" in str(exc):
            raise CourseSetupError(
                f"{assignment.id}: the gradebook {root / 'gradebook.db'} holds {before[1]} submission(s) of an earlier "
                f"version of {assignment.notebook}, whose graded cells differ from "
                f"notebooks/{assignment.id}/{assignment.notebook}; nbgrader keeps an assignment's cells once it has "
                "submissions. Grade those submissions with the version they were made for, or set the new version "
                "up in a course folder of its own: python -m autograder setup-course --course NEW_FOLDER") from exc
        raise
    after = _registered(root, assignment)
    if after is None:
        raise CourseSetupError(f"{assignment.id}: nbgrader generate_assignment ran, but {root / 'gradebook.db'} has "
                               f"no notebook {assignment.notebook_id!r}; check nbgrader_config.py's course settings")
    status = "registered" if before is None else "unchanged" if before[0] == after[0] else "updated"
    return Registration(assignment.id, status, after[0], after[1])


def submit(root: Path, student: str, notebook: Path, assignment: Assignment) -> Path:
    """Place ``notebook`` where nbgrader expects student ``student``'s submission of ``assignment``."""
    dest = root / "submitted" / student / assignment.id / assignment.notebook
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(notebook, dest)
    return dest


def autograde(root: Path, assignment: Assignment, *, feedback: bool = True, env: dict | None = None) -> str:
    """``nbgrader autograde`` every submitted student of ``assignment``, then write their feedback HTML."""
    out = nbgrader(root, "autograde", assignment.id, "--create", "--force", env=env)
    if feedback:
        out += nbgrader(root, "generate_feedback", assignment.id, "--force", env=env)
    return out


def scores(root: Path, assignment: Assignment) -> dict[str, StudentScores]:
    """Per-criterion scores of every student of ``assignment`` in the gradebook of ``root``, sorted by id.

    Autograded criteria sum their cells' scores by grade-id prefix; hand-graded ones their manual scores
    (None while none is set).
    """
    result = {}
    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        for student in sorted(gb.students, key=lambda s: s.id):
            try:
                nb = gb.find_submission_notebook(assignment.notebook_id, assignment.id, student.id)
            except Exception:  # noqa: BLE001 - a student without a submission has no row
                continue
            totals = dict.fromkeys((c.name for c in assignment.auto_criteria), 0.0)
            manual: float | None = None
            for grade in nb.grades:
                criterion = assignment.criterion_of(grade.name)
                if criterion.manual:
                    if grade.manual_score is not None:
                        manual = (manual or 0.0) + grade.manual_score
                else:
                    totals[criterion.name] += grade.score or 0.0
            result[student.id] = StudentScores(student.id, totals, manual)
    return result


def feedback_path(root: Path, student: str, assignment: Assignment) -> Path:
    """Where nbgrader wrote ``student``'s feedback on ``assignment``."""
    return root / "feedback" / student / assignment.id / f"{assignment.notebook_id}.html"
