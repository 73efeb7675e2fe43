"""autograder.engine.assemble: only the student's answers are taken from a submission."""

from __future__ import annotations

import copy

import pytest

from autograder.core import registry
from autograder.engine import assemble as assembly
from autograder.engine.assemble import KERNEL_MODULE, assemble, harness_line

LAB = registry.get("lab07_01")
HIDDEN = ("BEGIN HIDDEN TESTS", "autograder import", "inkernel", "autograder.engine", "autograder.assignments")


def _gid(cell):
    return cell.metadata.get("nbgrader", {}).get("grade_id")


def _gids(nb):
    return [_gid(c) for c in nb.cells]


def test_graded_cells_become_one_harness_line():
    """Does every graded cell run one harness call, with no hidden test code in the kernel?"""
    built = assemble(LAB, LAB.submission(None))
    assert len(built.graded) == 14
    for cell in built.notebook.cells:
        for hidden in HIDDEN:
            assert hidden not in cell.source, (_gid(cell), hidden)
    assert harness_line("pose_width", "generate_top_grasp") in "\n".join(c.source for c in built.notebook.cells)


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_each_declared_cell_runs_its_declared_function(assignment):
    """For every assignment, is each graded cell, and no other, the one harness line of its declared cell and
    function, calling the kernel module?"""
    built = assemble(assignment, assignment.submission(None))
    assert sorted(built.graded) == sorted(c.grade_id for c in assignment.cells)
    by_gid = {_gid(c): c for c in built.notebook.cells}
    for cell in assignment.cells:
        line = harness_line(cell.grade_id, cell.function, cell.extra)
        assert by_gid[cell.grade_id].source == f"# graded: {cell.grade_id}\n{line}"
    assert harness_line("g", "f") == f'__import__("{KERNEL_MODULE}", fromlist=["record"]).record("g", f)'
    assert KERNEL_MODULE == "autograder.core.kernel"
    for cell in built.notebook.cells:
        for hidden in HIDDEN:
            assert hidden not in cell.source, (_gid(cell), hidden)


def test_deleted_reordered_and_edited_cells_change_nothing():
    """Do deleted tests, shuffled cells, edited tests and raised points give the same notebook?"""
    honest = assemble(LAB, LAB.submission(None)).notebook
    tampered = LAB.submission(None)
    tampered.cells = [c for c in tampered.cells if c.metadata.get("nbgrader", {}).get("grade_id") != "pick_lift"]
    tampered.cells.reverse()
    for cell in tampered.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade"):
            cell.source = "pass  # test removed"
            meta["points"] = 1000
    built = assemble(LAB, tampered).notebook
    assert [c.source for c in built.cells] == [c.source for c in honest.cells]
    assert [c.metadata for c in built.cells] == [c.metadata for c in honest.cells]


def test_duplicated_and_missing_answers_are_noted():
    """Is a duplicated answer cell graded once, and a missing one graded as blank, with a note each?"""
    nb = LAB.submission(None)
    pose = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "pose_solution")
    nb.cells.insert(0, copy.deepcopy(pose))
    nb.cells = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") != "metrics_solution"]
    built = assemble(LAB, nb)
    assert any("pose_solution appears 2 times" in n for n in built.notes)
    assert any("metrics_solution is missing" in n for n in built.notes)
    metrics = next(c for c in built.notebook.cells if _gid(c) == "metrics_solution")
    assert "raise NotImplementedError()" in metrics.source
    assert _gids(built.notebook).count("pose_solution") == 1


def test_student_answers_are_what_is_run():
    """Is a student's own solution text the text that runs?"""
    assert LAB.mutants[1].name == "narrow_width"
    built = assemble(LAB, LAB.submission(LAB.mutants[1]))
    pose = next(c for c in built.notebook.cells if _gid(c) == "pose_solution")
    assert "2.0 * object_size[0] - 0.01" in pose.source


def test_drawing_and_self_check_cells_are_left_out_unless_an_answer_needs_them():
    """Are the drawing and self-check cells left out of a graded run, but kept when an answer reads their names?"""
    built = assemble(LAB, LAB.submission(None))
    skipped = {c.metadata["nbgrader"]["grade_id"] for c in built.notebook.cells if c.source == assembly.SKIP_NOTE}
    assert skipped == set(LAB.skipped)
    kept = [c for c in built.notebook.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "pick_filmstrip"]
    assert "GraspRenderer" in kept[0].source, "the student's own pick filmstrip still runs"
    leaning = LAB.submission(None)
    cell = next(c for c in leaning.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "metrics_solution")
    cell.source += "\n\ndef last_pick_worked():\n    return bool(success)  # set by the pick self-check\n"
    built = assemble(LAB, leaning)
    still = {c.metadata["nbgrader"]["grade_id"] for c in built.notebook.cells if c.source == assembly.SKIP_NOTE}
    assert still == set(LAB.skipped) - {"pick_selfcheck"}


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_the_declared_skipped_cells_are_the_ones_left_out(assignment):
    """For every assignment, are exactly its declared drawing and self-check cells left out of the reference's
    graded run, and all of them kept when drawing is not skipped?"""
    built = assemble(assignment, assignment.submission(None))
    skipped = {_gid(c) for c in built.notebook.cells if c.source == assembly.SKIP_NOTE}
    assert skipped == set(assignment.skipped) and skipped <= set(_gids(built.notebook))
    drawn = assemble(assignment, assignment.submission(None), skip_drawing=False)
    assert not [c for c in drawn.notebook.cells if c.source == assembly.SKIP_NOTE]


def test_extra_names_are_passed_when_defined_and_none_when_not():
    """Does a cell with extra names hand each one over as it is defined in the notebook, None when it is not?"""
    line = harness_line("pick_lift", "execute_pick", ("GripperController",))
    assert line.endswith("""record("pick_lift", execute_pick, globals().get('GripperController'))""")
