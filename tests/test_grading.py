"""End to end through the real nbgrader CLI: generate, autograde, feedback, in a scratch course.

One class is graded once for the whole module: the reference (as a student would hand it in),
the blank release, every mutant and the bundled demo class.
"""

from __future__ import annotations

import nbformat
import pytest

from autograder import course, mutants, report
from autograder.demo import SUBMISSIONS
from autograder.mutants import NOTEBOOK, RELEASE

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """(course root, per-student scores) after one nbgrader autograde of the whole class."""
    root = course.prepare(tmp_path_factory.mktemp("course"))
    staging = root.parent / "staging"
    course.submit(root, "reference", mutants.write_submission(None, staging / "reference.ipynb"))
    course.submit(root, "blank", RELEASE)
    for m in mutants.MUTANTS:
        course.submit(root, m.name, mutants.write_submission(m, staging / f"{m.name}.ipynb"))
    for nb in SUBMISSIONS.glob("*.ipynb"):
        course.submit(root, nb.stem, nb)
    course.autograde(root)
    return root, course.scores(root)


def test_reference_earns_every_autograded_point(graded):
    """Does the reference, handed in as a student would, earn 90/90 with Code Quality left to grade?"""
    _, scores = graded
    ref = scores["reference"]
    assert ref.criteria() == mutants.CRITERIA and ref.autograded == 90
    assert ref.quality is None


def test_blank_release_earns_zero(graded):
    """Does the untouched student release earn 0 points?"""
    _, scores = graded
    assert scores["blank"].autograded == 0


@pytest.mark.parametrize("mutant", mutants.MUTANTS, ids=lambda m: m.name)
def test_each_mutant_loses_exactly_its_criterions_points(graded, mutant):
    """Does each wrong solution lose its points in its own criterion, and keep all the others?"""
    _, scores = graded
    assert scores[mutant.name].criteria() == mutants.expected_scores(mutant)


@pytest.mark.parametrize("student", mutants.DEMO_CLASS, ids=lambda m: m.name)
def test_demo_class_gets_its_expected_scores(graded, student):
    """Does each bundled demo student get the per-criterion scores their mistakes deserve?"""
    _, scores = graded
    assert scores[student.name].criteria() == mutants.expected_scores(student)


def test_top_grasp_only_sees_exactly_20(graded):
    """Does a student who got only the top grasp right get exactly 20 points?"""
    _, scores = graded
    assert scores["bob_top_grasp_only"].autograded == 20


def test_failures_say_what_was_measured_and_allowed(graded):
    """Does a failed hidden test tell the student the measured value and the allowed range?"""
    root, _ = graded
    for student, grade_id in (("narrow_width", "pose_width"), ("force_ignored", "control_force"),
                              ("move_lies", "control_reach")):
        nb = nbformat.read(root / "autograded" / student / "lab07_01" / NOTEBOOK, as_version=4)
        cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == grade_id)
        text = " ".join(o.get("evalue", "") for o in cell.outputs if o.output_type == "error")
        assert "allowed" in text or "within" in text, text


def test_passing_cells_write_nothing_to_stderr(graded):
    """Are the reference's graded cells silent on stderr (nbgrader would zero them otherwise)?"""
    root, _ = graded
    nb = nbformat.read(root / "autograded" / "reference" / "lab07_01" / NOTEBOOK, as_version=4)
    for cell in nb.cells:
        if cell.metadata.get("nbgrader", {}).get("grade"):
            assert not [o for o in cell.outputs if o.output_type == "stream" and o.name == "stderr"]


def test_feedback_is_written_for_every_student(graded):
    """Did nbgrader generate_feedback write an HTML page for every graded student?"""
    root, scores = graded
    for student in scores:
        assert course.feedback_path(root, student).stat().st_size > 1000


def test_report_table_and_csv(graded, tmp_path):
    """Does the report list every student with five criteria and a total, quality left empty?"""
    _, scores = graded
    text = report.table(scores.values())
    assert "bob_top_grasp_only" in text and text.splitlines()[1].split()[-1] == "100"
    path = report.write_csv(scores.values(), tmp_path / "grades.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == "student_id,pose,control,pick,metrics,quality,total"
    assert "reference,20,25,25,20,,90" in lines
