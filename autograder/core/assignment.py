"""An assignment, declared to the grading engine as data: its notebook, rubric, graded cells and content.

The engine never names an assignment. Everything it prints, totals, stores or stages comes from
an :class:`Assignment`: the criteria (title, CSV column, points), a table from each graded cell
to its criterion, question, student function, recorder and judge, the cells left out of graded
runs, and the files staged into the sandbox. An assignment package under
``autograder/assignments/`` declares one as ``ASSIGNMENT`` in its ``__init__``; see
:mod:`autograder.core.registry`.

The rule that ties a cell to its criterion is the rubric's: a cell's grade id starts with its
criterion's name and an underscore (``pose_width`` belongs to ``pose``).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import nbformat

from autograder.core import cells as nbgrader_cells  # the Assignment has a field called cells
from autograder.core import mutation
from autograder.core.budget import max_record_bytes, over_budget
from autograder.core.verdict import Verdict, judge

REPO = Path(__file__).resolve().parents[2]


class UnknownCell(KeyError):
    """A grade id that no criterion of the assignment claims; the message names the prefixes that exist."""


@dataclass(frozen=True)
class Criterion:
    """One rubric criterion.

    Attributes:
        name: its grade-id prefix without the underscore, and its column in ``grades.csv``.
        title: as the rubric names it, for reports and feedback.
        points: what it is worth.
        manual: graded by hand (formgrader), with an automated suggestion at most.
    """

    name: str
    title: str
    points: float
    manual: bool = False

    @property
    def prefix(self) -> str:
        """The grade-id prefix of its cells, e.g. ``'pose_'``."""
        return f"{self.name}_"


@dataclass(frozen=True)
class GradedCell:
    """One autograded cell: what it grades and how.

    Attributes:
        grade_id: the nbgrader grade id; its prefix names the criterion.
        question: what the cell asks, in a few words, for feedback.
        function: the student's name that the cell passes to the recorder.
        recorder: a function of the assignment's ``recorders`` module, ``recorder(fn, inputs, **options)``.
        judge: ``judge(cases, evidence) -> measured``, raising :class:`~autograder.core.verdict.Fail`.
        run: cells with the same run share one recording (default: the grade id alone).
        options: keyword arguments of the recorder (JSON types).
        stage: names of late files (``Assignment.late_files``) staged just before this cell runs.
        extra: more names of the student's notebook that the cell hands its recorder (each None if undefined).
    """

    grade_id: str
    question: str
    function: str
    recorder: str
    judge: Callable[[dict, object], dict]
    run: str | None = None
    options: Mapping = field(default_factory=dict)
    stage: tuple[str, ...] = ()
    extra: tuple[str, ...] = ()


@dataclass(frozen=True)
class LateFile:
    """A file staged into the sandbox only when the first cell that needs it starts.

    Attributes:
        make: ``make(cases) -> bytes``, computed by the trusted side.
        unless_passed: grade ids; when all of them have passed by then, the file is not staged at all
            (e.g. the course's controller is not handed to a student whose own controller passed).
        note_staged: what the student's feedback says when the file was staged ('' for nothing).
        note_withheld: what it says when it was not.
    """

    make: Callable[[dict], bytes]
    unless_passed: tuple[str, ...] = ()
    note_staged: str = ""
    note_withheld: str = ""


def judged_cell(judges, grade_id: str, question: str, function: str, recorder: str, run: str | None = None,
                **options) -> GradedCell:
    """A :class:`GradedCell` whose judge is the function named ``grade_id`` of the ``judges`` module."""
    return GradedCell(grade_id, question, function, recorder, getattr(judges, grade_id), run, **options)


def cases_only(cases: dict) -> dict[str, bytes]:
    """The default kernel inputs: the hidden cases alone, as ``cases.json``."""
    return {"cases.json": json.dumps(cases).encode()}


@dataclass(frozen=True)
class Assignment:
    """An assignment as the engine sees it (see the module docstring).

    Attributes:
        id: the nbgrader assignment id, also the folder under ``notebooks/`` and ``release/``.
        notebook: the notebook's file name.
        title: for feedback pages and reports.
        criteria: the rubric, in its order.
        cells: the autograded cells.
        package: the assignment's package; its ``recorders`` module is staged into the sandbox.
        make_cases: ``make_cases(student) -> cases``, plain JSON drawn from the course secret.
        kernel_inputs: ``kernel_inputs(cases) -> {file name: bytes}``, what the kernel is handed;
            it must hold ``cases.json``. Whatever only graders may compute is computed here.
        late_files: file name -> :class:`LateFile`, staged before the first cell whose ``stage`` names it.
        skipped: instructor cells left out of graded runs (they only draw or self-check).
        frame_cells: cells whose images show the student's grasp, for feedback.
        force_cells: cells whose images show the grip force, for feedback.
        quality_cell: the hand-graded cell that gets the automated Code Quality suggestion, if any.
        mutants: plausible wrong submissions, each losing points in its own criterion.
        demo_class: the bundled demo students.
        demo_dir: where the demo students' notebooks lie.
        root: the course repository (notebooks/ and release/ are found under it).
        record_budget_s: simulated seconds one graded cell's record may log (all its traces together);
            a record over it fails before any replay (:mod:`autograder.core.budget`). Set it about 10 times
            over the slowest honest answer (``tests/e2e/test_honest_variations.py`` checks the margin).
    """

    id: str
    notebook: str
    title: str
    criteria: tuple[Criterion, ...]
    cells: tuple[GradedCell, ...]
    package: str
    make_cases: Callable[[str], dict]
    kernel_inputs: Callable[[dict], dict[str, bytes]] = cases_only
    late_files: Mapping[str, LateFile] = field(default_factory=dict)
    skipped: tuple[str, ...] = ()
    frame_cells: tuple[str, ...] = ()
    force_cells: tuple[str, ...] = ()
    quality_cell: str | None = None
    mutants: tuple[mutation.Mutant, ...] = ()
    demo_class: tuple[mutation.Mutant, ...] = ()
    demo_dir: Path | None = None
    root: Path = field(default=REPO)
    record_budget_s: float = 300.0

    def __post_init__(self) -> None:
        for cell in self.cells:
            self.criterion_of(cell.grade_id)
            for name in cell.stage:
                if name not in self.late_files:
                    raise ValueError(f"{self.id}: cell {cell.grade_id} stages {name!r}, which late_files lacks")

    # -- paths -------------------------------------------------------------------------------

    @property
    def source(self) -> Path:
        """The instructor notebook, in nbgrader's source folder."""
        return self.root / "notebooks" / self.id / self.notebook

    @property
    def release(self) -> Path:
        """The student release of the notebook."""
        return self.root / "release" / self.id / self.notebook

    @property
    def notebook_id(self) -> str:
        """The notebook's name without ``.ipynb``, as nbgrader's gradebook knows it."""
        return self.notebook.removesuffix(".ipynb")

    # -- the rubric --------------------------------------------------------------------------

    @property
    def auto_criteria(self) -> tuple[Criterion, ...]:
        """The autograded criteria."""
        return tuple(c for c in self.criteria if not c.manual)

    @property
    def manual_criteria(self) -> tuple[Criterion, ...]:
        """The criteria graded by hand."""
        return tuple(c for c in self.criteria if c.manual)

    @property
    def auto_points(self) -> float:
        """The points the autograder gives."""
        return sum(c.points for c in self.auto_criteria)

    @property
    def total_points(self) -> float:
        """Every point of the rubric."""
        return sum(c.points for c in self.criteria)

    def points_by_criterion(self) -> dict[str, float]:
        """criterion name -> points, autograded criteria only."""
        return {c.name: c.points for c in self.auto_criteria}

    def criterion_of(self, grade_id: str) -> Criterion:
        """The criterion that a grade id belongs to, by its prefix; UnknownCell if none does."""
        for criterion in self.criteria:
            if grade_id.startswith(criterion.prefix):
                return criterion
        raise UnknownCell(f"{self.id}: grade id {grade_id!r} starts with none of the rubric's prefixes "
                          f"{[c.prefix for c in self.criteria]}; rename the cell or add its criterion")

    def cell(self, grade_id: str) -> GradedCell:
        """The graded cell ``grade_id``; KeyError naming the assignment if there is none."""
        for cell in self.cells:
            if cell.grade_id == grade_id:
                return cell
        raise KeyError(f"{self.id} has no graded cell {grade_id!r}")

    @property
    def record_budget_bytes(self) -> int:
        """The largest record the channel takes from one graded cell (room for :attr:`record_budget_s` of commands)."""
        return max_record_bytes(self.record_budget_s)

    def judge(self, grade_id: str, cases: dict, evidence) -> Verdict:
        """The verdict of the graded cell ``grade_id`` on ``evidence``: refused before any replay when the record
        logs more simulated time than :attr:`record_budget_s`, else its judge's."""
        why = over_budget(evidence, self.record_budget_s)
        if why:
            return Verdict(grade_id, False, why)
        return judge(grade_id, cases, evidence, self.judges)

    @cached_property
    def judges(self) -> dict[str, Callable]:
        """grade id -> judge."""
        return {cell.grade_id: cell.judge for cell in self.cells}

    @property
    def recorders(self) -> str:
        """The module name of the assignment's recorders, as the kernel imports it."""
        return f"{self.package}.recorders"

    def plan(self) -> dict:
        """What the kernel records for each graded cell (``plan.json`` in the sandbox)."""
        return {"recorders": self.recorders,
                "cells": {c.grade_id: {"recorder": c.recorder, "run": c.run or c.grade_id, "options": dict(c.options),
                                       "function": c.function, "extra": list(c.extra)}
                          for c in self.cells}}

    def cell_points(self) -> dict[str, float]:
        """grade id -> points of every autograded cell, read from the instructor notebook (once)."""
        return dict(self._cell_points)

    @cached_property
    def _cell_points(self) -> tuple[tuple[str, float], ...]:
        nb = nbformat.read(self.source, as_version=4)
        return tuple((nbgrader_cells.grade_id(c), nbgrader_cells.points(c))
                     for c in nb.cells if nbgrader_cells.is_graded(c) and c.cell_type == "code")

    # -- submissions made from the reference ------------------------------------------------

    def submission(self, mutant: mutation.Mutant | None = None) -> nbformat.NotebookNode:
        """The release with its solution cells filled in from the instructor notebook, edited as ``mutant`` says."""
        return mutation.make_submission(mutant, source=self.source, release=self.release)

    def write_submission(self, mutant: mutation.Mutant | None, path: Path) -> Path:
        """Write :meth:`submission` to ``path`` and return it."""
        path.parent.mkdir(parents=True, exist_ok=True)
        nbformat.write(self.submission(mutant), path)
        return path

    def expected_scores(self, mutant: mutation.Mutant) -> dict[str, float]:
        """Per-criterion autograded points that ``mutant`` must earn."""
        return {c.name: c.points - mutant.loses.get(c.name, 0.0) for c in self.auto_criteria}
