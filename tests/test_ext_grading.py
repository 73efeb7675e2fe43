"""The extensions assignment end to end through the real nbgrader CLI: the reference, the blank release and
every mutant, graded once for the whole module in a scratch course."""

from __future__ import annotations

import nbformat
import pytest

from autograder import course, ext_mutants
from autograder.ext_mutants import ASSIGNMENT, CRITERIA, NOTEBOOK, PREFIXES, RELEASE

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """(course root, student -> per-part points) after one nbgrader autograde of the whole class."""
    root = course.prepare(tmp_path_factory.mktemp("course"), ASSIGNMENT)
    staging = root.parent / "staging"

    def submit(student, path):
        course.submit(root, student, path, ASSIGNMENT, NOTEBOOK)

    submit("reference", ext_mutants.write_submission(None, staging / "reference.ipynb"))
    submit("blank", RELEASE)
    for m in ext_mutants.MUTANTS:
        submit(m.name, ext_mutants.write_submission(m, staging / f"{m.name}.ipynb"))
    course.autograde(root, assignment=ASSIGNMENT)
    return root, course.criterion_points(root, ASSIGNMENT, NOTEBOOK, PREFIXES)


def _cell_outputs(root, student: str, grade_id: str) -> list:
    nb = nbformat.read(root / "autograded" / student / ASSIGNMENT / NOTEBOOK, as_version=4)
    (cell,) = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == grade_id]
    return cell.outputs


def test_reference_earns_all_100_points(graded):
    """Does the reference, handed in as a student would, earn 25 points in each of the four parts?"""
    _, scores = graded
    assert scores["reference"] == CRITERIA


def test_blank_release_earns_zero(graded):
    """Does the untouched release earn 0 points in every part?"""
    _, scores = graded
    assert scores["blank"] == dict.fromkeys(CRITERIA, 0.0)


def test_there_are_at_least_two_mutants_per_part():
    """Does every part have at least two mutants that lose points in it?"""
    for part in CRITERIA:
        assert sum(part in m.loses for m in ext_mutants.MUTANTS) >= 2, part


@pytest.mark.parametrize("mutant", ext_mutants.MUTANTS, ids=lambda m: m.name)
def test_each_mutant_loses_exactly_its_points_in_its_part(graded, mutant):
    """Does each wrong solution lose exactly its points, in its own part only?"""
    _, scores = graded
    assert set(mutant.loses) <= set(CRITERIA) and len(mutant.loses) == 1
    assert scores[mutant.name] == ext_mutants.expected_scores(mutant)


def test_failures_say_what_was_measured_and_allowed(graded):
    """Does a failed hidden test tell the student the measured value against what is allowed?"""
    root, _ = graded
    for student, grade_id, words in (("yaw_in_degrees", "perception_yaw", "deg off"),
                                     ("always_squeezes", "reactive_gentle", "allowed 36 N"),
                                     ("prefers_shallow", "synthesis_ranking", "at least 5 needed"),
                                     ("pinch_crashes", "closure_degenerate", "Closure(False, 0.0")):
        text = " ".join(o.get("evalue", "") for o in _cell_outputs(root, student, grade_id)
                        if o.output_type == "error")
        assert words in text, (student, text)


def test_passing_cells_write_nothing_to_stderr(graded):
    """Are the reference's graded cells silent on stderr (nbgrader would zero them otherwise)?"""
    root, _ = graded
    nb = nbformat.read(root / "autograded" / "reference" / ASSIGNMENT / NOTEBOOK, as_version=4)
    for cell in nb.cells:
        if cell.metadata.get("nbgrader", {}).get("grade"):
            assert not [o for o in cell.outputs if o.output_type == "stream" and o.name == "stderr"]
            assert not [o for o in cell.outputs if o.output_type == "error"]


def test_the_sweep_does_not_run_while_grading(graded):
    """Is the robustness study skipped in graded runs, so that grading stays fast?"""
    root, _ = graded
    text = "".join(o.get("text", "") for o in _cell_outputs(root, "reference", "sweep_study"))
    assert "the sweep is off here" in text
