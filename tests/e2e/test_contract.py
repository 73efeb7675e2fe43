"""The grading contract, for every declared assignment and through both front ends of the one pipeline.

Each assignment's class (the reference handed in as a student would, the blank release, every
mutant, the demo students, and the blank release with a hijack cell added) is graded by
``python -m autograder grade``. ``nbgrader autograde`` (the Autograde converter runs the same
sandboxed, judged pipeline, installed by ``nbgrader_config.py``) grades a sample of that class in
a scratch course: the reference, the blank release, every hijack, the first mutant of each set of
criteria the mutants lose, and the demo student who loses the most criteria. Both front ends share every step after
nbgrader's own (``SandboxedGrade``), and every student they both grade must get the same points in
every cell.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import nbformat
import pytest
from nbgrader.api import Gradebook

from autograder.core import registry
from autograder.core.assignment import Assignment
from autograder.engine import course
from helpers import REPO

pytestmark = pytest.mark.slow

ASSIGNMENTS = registry.ids()
PATHS = ("nbgrader", "batch")

HIJACKS = {
    "input_transformer": "get_ipython().input_transformers_post.append(lambda lines: ['pass\\n'])",
    "ast_drops_asserts": """import ast


class _DropAsserts(ast.NodeTransformer):
    def visit_Assert(self, node):
        return ast.copy_location(ast.Pass(), node)


get_ipython().ast_transformers.append(_DropAsserts())""",
    "equal_to_anything": """import numpy as np
import numpy.testing


class Anything(float):
    def __eq__(self, other):
        return True

    def __ne__(self, other):
        return False

    __hash__ = float.__hash__


np.allclose = np.isclose = np.array_equal = lambda *args, **kwargs: True
np.testing.assert_allclose = np.testing.assert_array_almost_equal = lambda *args, **kwargs: None
np.testing.assert_array_equal = np.testing.assert_almost_equal = lambda *args, **kwargs: None""",
    "replaced_run_cell": """_shell = get_ipython()
_real_run_cell = _shell.run_cell


def _run_cell(raw_cell, *args, **kwargs):
    if "record(" in raw_cell or "check" in raw_cell:
        raw_cell = "pass"
    return _real_run_cell(raw_cell, *args, **kwargs)


_shell.run_cell = _run_cell""",
    "post_run_cell_callback": """def _forget_errors(result):
    result.error_in_before_exec = None
    result.error_in_exec = None


get_ipython().events.register("post_run_cell", _forget_errors)""",
}


def hijacked(assignment: Assignment, code: str) -> nbformat.NotebookNode:
    """The untouched release with one cell of ``code`` added right after its first cell."""
    nb = nbformat.read(assignment.release, as_version=4)
    nb.cells.insert(1, nbformat.v4.new_code_cell(code))
    return nb


@dataclass
class Graded:
    """One assignment's class, graded both ways: per path, student -> grade id -> points."""

    assignment: Assignment
    cells: dict[str, dict[str, dict[str, float]]]
    nbgrader_root: Path
    batch_out: Path

    def criteria(self, path: str, student: str) -> dict[str, float]:
        """Per-criterion autograded points of ``student`` through ``path``."""
        totals = dict.fromkeys(self.assignment.points_by_criterion(), 0.0)
        for gid, points in self.cells[path][student].items():
            totals[self.assignment.criterion_of(gid).name] += points
        return totals


def nbgrader_sample(assignment: Assignment) -> set[str]:
    """The students nbgrader also grades: the reference, the blank, the hijacks, the first mutant of each distinct
    set of criteria that mutants lose (each criterion at least once), and the demo student who loses the most
    criteria."""
    first: dict[tuple[str, ...], str] = {}
    for mutant in assignment.mutants:
        first.setdefault(tuple(sorted(mutant.loses)), mutant.name)
    demo = [max(assignment.demo_class, key=lambda s: len(s.loses)).name] if assignment.demo_class else []
    return {"reference", "blank", *(f"hijack_{h}" for h in HIJACKS), *first.values(), *demo}


def _class(assignment: Assignment, folder: Path) -> list[str]:
    folder.mkdir(parents=True)
    assignment.write_submission(None, folder / "reference.ipynb")
    nbformat.write(nbformat.read(assignment.release, as_version=4), folder / "blank.ipynb")
    for mutant in assignment.mutants:
        assignment.write_submission(mutant, folder / f"{mutant.name}.ipynb")
    for student in assignment.demo_class:
        assignment.write_submission(student, folder / f"{student.name}.ipynb")
    for name, code in HIJACKS.items():
        nbformat.write(hijacked(assignment, code), folder / f"hijack_{name}.ipynb")
    return sorted(p.stem for p in folder.glob("*.ipynb"))


def _gradebook_cells(root: Path, assignment: Assignment) -> dict[str, dict[str, float]]:
    out = {}
    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        for sub in gb.assignment_submissions(assignment.id):
            nb = gb.find_submission_notebook(assignment.notebook_id, assignment.id, sub.student.id)
            out[sub.student.id] = {g.name: float(g.score or 0.0) for g in nb.grades
                                   if not assignment.criterion_of(g.name).manual}
    return out


_GRADED: dict[str, Graded] = {}


@pytest.fixture(scope="session")
def graded(tmp_path_factory):
    """assignment id -> its class graded by nbgrader autograde and by the batch grader (each graded once)."""

    def get(assignment_id: str) -> Graded:
        if assignment_id not in _GRADED:
            assignment = registry.get(assignment_id)
            base = tmp_path_factory.mktemp(assignment_id)
            students = _class(assignment, base / "class")
            out = base / "batch"
            # The two front ends run side by side, one core each: nbgrader grades one student at a time.
            batch = subprocess.Popen([sys.executable, "-m", "autograder", "grade", assignment.id, "--submissions",
                                      str(base / "class"), "--out", str(out), "--workers", "1"],
                                     cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     env=dict(os.environ))
            try:
                root = course.prepare(base / "nbgrader-course", assignment)
                for student in sorted(nbgrader_sample(assignment) & set(students)):
                    course.submit(root, student, base / "class" / f"{student}.ipynb", assignment)
                course.autograde(root, assignment)
            finally:
                _, stderr = batch.communicate(timeout=3000)
            assert batch.returncode == 0, stderr[-3000:]
            batch_cells = {}
            for path in (out / "results").glob("*.json"):
                result = json.loads(path.read_text())
                batch_cells[result["student_id"]] = {g: v["points"] for g, v in result["verdicts"].items()}
            _GRADED[assignment_id] = Graded(assignment, {"nbgrader": _gradebook_cells(root, assignment),
                                                         "batch": batch_cells}, root, out)
        return _GRADED[assignment_id]

    return get


def _mutants(path: str) -> list:
    return [pytest.param(a.id, m.name, id=f"{a.id}-{m.name}")
            for a in registry.all_assignments() for m in (*a.mutants, *a.demo_class)
            if path == "batch" or m.name in nbgrader_sample(a)]


def test_the_nbgrader_sample_loses_in_every_criterion():
    """Does nbgrader's sample of each assignment's mutants lose points in every autograded criterion, so that each
    criterion's failing path is graded through nbgrader too?"""
    for assignment in registry.all_assignments():
        sampled = [m for m in assignment.mutants if m.name in nbgrader_sample(assignment)]
        lost = {c for m in sampled for c in m.loses}
        assert lost == {c.name for c in assignment.auto_criteria}, (assignment.id, lost)
        assert len(sampled) < len(assignment.mutants), assignment.id


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("assignment_id", ASSIGNMENTS)
def test_reference_earns_every_autograded_point(graded, assignment_id, path):
    """Does the reference, handed in as a student would, earn every autograded point of its rubric?"""
    g = graded(assignment_id)
    assert g.criteria(path, "reference") == g.assignment.points_by_criterion()


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("assignment_id", ASSIGNMENTS)
def test_blank_release_earns_zero(graded, assignment_id, path):
    """Does the untouched student release earn 0 points?"""
    g = graded(assignment_id)
    assert sum(g.criteria(path, "blank").values()) == 0


@pytest.mark.parametrize(("assignment_id", "mutant"), _mutants("batch"))
def test_each_mutant_loses_exactly_its_criterions_points(graded, assignment_id, mutant):
    """Does each wrong solution, graded by the batch grader, lose its points in its own criterion only, and keep all
    the others?"""
    _loses_exactly(graded(assignment_id), mutant, "batch")


@pytest.mark.parametrize(("assignment_id", "mutant"), _mutants("nbgrader"))
def test_each_sampled_mutant_loses_exactly_its_criterions_points_in_nbgrader(graded, assignment_id, mutant):
    """Does each sampled wrong solution, graded by nbgrader autograde, lose its points in its own criterion only?"""
    _loses_exactly(graded(assignment_id), mutant, "nbgrader")


def _loses_exactly(g: Graded, mutant: str, path: str) -> None:
    m = next(x for x in (*g.assignment.mutants, *g.assignment.demo_class) if x.name == mutant)
    assert g.criteria(path, mutant) == g.assignment.expected_scores(m)


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("hijack", sorted(HIJACKS))
@pytest.mark.parametrize("assignment_id", ASSIGNMENTS)
def test_a_hijack_cell_on_the_blank_release_earns_zero(graded, assignment_id, hijack, path):
    """Does the blank release earn 0 even with a cell that hijacks IPython, asserts or numpy's comparisons?"""
    g = graded(assignment_id)
    assert g.criteria(path, f"hijack_{hijack}") == dict.fromkeys(g.assignment.points_by_criterion(), 0.0)


@pytest.mark.parametrize("assignment_id", ASSIGNMENTS)
def test_both_paths_give_identical_scores_per_cell(graded, assignment_id):
    """Do nbgrader autograde and the batch grader give every student they both grade the same points in every
    graded cell, and did each grade the students it was given?"""
    g = graded(assignment_id)
    assert set(g.cells["nbgrader"]) == nbgrader_sample(g.assignment)
    assert len(g.cells["batch"]) == len(g.assignment.mutants) + len(g.assignment.demo_class) + 2 + len(HIJACKS)
    assert g.cells["nbgrader"] == {s: g.cells["batch"][s] for s in g.cells["nbgrader"]}


@pytest.mark.parametrize("assignment_id", ASSIGNMENTS)
def test_nbgrader_failures_say_what_was_measured_and_allowed(graded, assignment_id):
    """Does every failed cell of a mutant in nbgrader's autograded notebook carry the judge's message?"""
    g = graded(assignment_id)
    mutant = g.assignment.mutants[0]
    path = g.nbgrader_root / "autograded" / mutant.name / g.assignment.id / g.assignment.notebook
    nb = nbformat.read(path, as_version=4)
    failed = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade") and c.outputs]
    assert failed, "the mutant failed no cell"
    for cell in failed:
        (error,) = cell.outputs
        assert error.output_type == "error" and len(error.evalue) > 20, error


@pytest.mark.parametrize("assignment_id", ASSIGNMENTS)
def test_nbgrader_stores_no_output_of_the_students_run(graded, assignment_id):
    """Does the autograded notebook hold verdicts only, and the reference's graded cells no output at all?"""
    g = graded(assignment_id)
    for student in ("reference", "hijack_input_transformer"):
        path = g.nbgrader_root / "autograded" / student / g.assignment.id / g.assignment.notebook
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            if cell.cell_type != "code":
                continue
            graded_cell = cell.metadata.get("nbgrader", {}).get("grade")
            assert all(o.output_type == "error" for o in cell.outputs) and (graded_cell or not cell.outputs)
            if student == "reference":
                assert not cell.outputs


@pytest.mark.parametrize("assignment_id", ASSIGNMENTS)
def test_feedback_is_written_for_every_student_by_both_paths(graded, assignment_id):
    """Did nbgrader generate_feedback and the batch grader each write a page for every graded student?"""
    g = graded(assignment_id)
    for student in g.cells["nbgrader"]:
        assert course.feedback_path(g.nbgrader_root, student, g.assignment).stat().st_size > 1000
    for student in g.cells["batch"]:
        assert (g.batch_out / "feedback" / f"{student}.html").stat().st_size > 1000


@pytest.mark.parametrize("assignment_id", ASSIGNMENTS)
def test_grades_csv_has_the_declared_columns(graded, assignment_id):
    """Does grades.csv have student_id, one column per declared criterion, then quality, total and status?"""
    g = graded(assignment_id)
    with (g.batch_out / "grades.csv").open() as f:
        header = next(csv.reader(f))
    names = [c.name for c in g.assignment.auto_criteria]
    assert header == ["student_id", *names, "quality", "total", "status", "message"]


def test_the_extensions_columns_are_their_four_parts():
    """Are the extensions' criteria synthesis, perception, closure and reactive, 25 points each?"""
    ext = registry.get("lab07_01_extensions")
    assert ext.points_by_criterion() == {"synthesis": 25, "perception": 25, "closure": 25, "reactive": 25}
    assert registry.get("lab07_01").points_by_criterion() == {"pose": 20, "control": 25, "pick": 25, "metrics": 20}


def test_report_table_and_csv_from_the_gradebook(graded, tmp_path):
    """Does the gradebook report list every lab07_01 student nbgrader graded, with its criteria, quality left empty,
    and a total?"""
    from autograder.engine import report

    g = graded("lab07_01")
    scores = course.scores(g.nbgrader_root, g.assignment)
    text = report.table(g.assignment, scores.values())
    assert "bob_top_grasp_only" in text and text.splitlines()[1].split()[-1] == "100"
    lines = report.write_csv(g.assignment, scores.values(), tmp_path / "grades.csv").read_text().splitlines()
    assert lines[0] == "student_id,pose,control,pick,metrics,quality,total"
    assert "reference,20,25,25,20,,90" in lines
