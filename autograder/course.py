"""A scratch nbgrader course: generate, autograde and give feedback with the real nbgrader CLI.

The course's working files live in ``root`` (``GRASPLAB_COURSE_ROOT``); the source notebooks and
``nbgrader_config.py`` stay in the repository.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from nbgrader.api import Gradebook

from autograder.mutants import CRITERIA, NOTEBOOK, REPO

ASSIGNMENT = "lab07_01"
PREFIXES = {"pose_": "pose", "control_": "control", "pick_": "pick", "metrics_": "metrics", "quality_": "quality"}


class NbgraderFailed(RuntimeError):
    """An nbgrader command exited non-zero; the message holds its output."""


@dataclass(frozen=True)
class StudentScores:
    """Per-criterion points of one student, from the gradebook.

    ``quality`` is None until an instructor grades it by hand.
    """

    student: str
    pose: float
    control: float
    pick: float
    metrics: float
    quality: float | None

    @property
    def autograded(self) -> float:
        return self.pose + self.control + self.pick + self.metrics

    def criteria(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in CRITERIA}


def nbgrader(root: Path, *args: str) -> str:
    """Run ``nbgrader *args`` for the course in ``root``; return its output or raise."""
    env = dict(os.environ, GRASPLAB_COURSE_ROOT=str(root))
    proc = subprocess.run([sys.executable, "-m", "nbgrader", *args], cwd=REPO, env=env,
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise NbgraderFailed(f"nbgrader {' '.join(args)} exited {proc.returncode}:\n{proc.stdout}\n{proc.stderr}")
    return proc.stdout + proc.stderr


def prepare(root: Path, assignment: str = ASSIGNMENT) -> Path:
    """Make ``root`` a course with ``assignment`` generated into its gradebook."""
    root.mkdir(parents=True, exist_ok=True)
    nbgrader(root, "generate_assignment", assignment, "--force")
    return root


def submit(root: Path, student: str, notebook: Path, assignment: str = ASSIGNMENT,
           name: str = NOTEBOOK) -> Path:
    """Place ``notebook`` where nbgrader expects student ``student``'s submission, as ``name``."""
    dest = root / "submitted" / student / assignment / name
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(notebook, dest)
    return dest


def autograde(root: Path, *, feedback: bool = True, assignment: str = ASSIGNMENT) -> None:
    """Autograde every submitted student of ``assignment``, then write their feedback HTML."""
    nbgrader(root, "autograde", assignment, "--create", "--force")
    if feedback:
        nbgrader(root, "generate_feedback", assignment, "--force")


def _graded_cells(root: Path, assignment: str, notebook: str, prefixes: dict[str, str]):
    """(student id, [(criterion, nbgrader Grade), ...]) of each student with a submission, sorted by id."""
    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        for student in sorted(gb.students, key=lambda s: s.id):
            try:
                nb = gb.find_submission_notebook(notebook.removesuffix(".ipynb"), assignment, student.id)
            except Exception:  # noqa: BLE001 - a student without a submission has no row
                continue
            cells = []
            for grade in nb.grades:
                name = next((n for p, n in prefixes.items() if grade.name.startswith(p)), None)
                if name is None:
                    raise ValueError(f"grade cell {grade.name!r} has no rubric prefix ({sorted(prefixes)})")
                cells.append((name, grade))
            yield student.id, cells


def criterion_points(root: Path, assignment: str, notebook: str, prefixes: dict[str, str]) -> dict[str, dict]:
    """student -> {criterion: autograded points} of ``assignment``, from the gradebook, by grade-id prefix."""
    result = {}
    for student, cells in _graded_cells(root, assignment, notebook, prefixes):
        totals = dict.fromkeys(prefixes.values(), 0.0)
        for name, grade in cells:
            totals[name] += grade.score or 0.0
        result[student] = totals
    return result


def scores(root: Path) -> dict[str, StudentScores]:
    """Per-criterion scores of every student in the course's gradebook (Code Quality: its manual score)."""
    result = {}
    for student, cells in _graded_cells(root, ASSIGNMENT, NOTEBOOK, PREFIXES):
        totals: dict[str, float | None] = dict.fromkeys(PREFIXES.values(), 0.0)
        for name, grade in cells:
            if name == "quality":
                totals[name] = grade.manual_score
            else:
                totals[name] += grade.score or 0.0
        result[student] = StudentScores(student, **totals)
    return result


def feedback_path(root: Path, student: str) -> Path:
    """Where nbgrader wrote ``student``'s feedback."""
    return root / "feedback" / student / ASSIGNMENT / NOTEBOOK.replace(".ipynb", ".html")
