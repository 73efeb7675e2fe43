"""autograder.engine.assemble: the student's answers and own cells are taken from a submission, and nothing else.

The honest variations (helper and import cells, split answers, stripped metadata, other editors) are
built in ``tests/test_honest_variations.py``, which grades them end to end; here they are assembled only."""

from __future__ import annotations

import copy

import nbformat
import pytest
from test_honest_variations import VARIATIONS, added, file_round_trip, index_of, replaced, strip_like_colab, variation

from autograder.core import registry
from autograder.engine import assemble as assembly
from autograder.engine.assemble import KERNEL_MODULE, answer_sources, assemble, harness_line

LAB = registry.get("lab07_01")
EXT = registry.get("lab07_01_extensions")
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


# -- the student's own cells, and how answers are found -------------------------------------------

EDITED = {  # variation -> the answers it writes differently from the reference
    "helper_cell": {"pick_solution"}, "import_cell": {"metrics_solution"}, "split_answer": {"control_solution"},
    "split_by_command": {"control_solution"}, "ext_helper_cell": {"perception_solution"},
}
ADDED = {"helper_cell": 1, "import_cell": 1, "split_answer": 1, "split_by_command": 1, "broken_then_fixed": 1,
         "ext_helper_cell": 1}


def _reference(assignment) -> dict[str, str]:
    return {_gid(c): c.source for c in assignment.submission(None).cells
            if c.metadata.get("nbgrader", {}).get("solution")}


def _own(nb) -> list:
    """The student's own cells of an assembled notebook."""
    return [c for c in nb.cells if str(c.get("id", "")).startswith("student-")]


def _course(nb) -> list:
    """The course's cells of an assembled notebook."""
    return [c for c in nb.cells if not str(c.get("id", "")).startswith("student-")]


def _at(nb, gid) -> int:
    return next(k for k, c in enumerate(nb.cells) if _gid(c) == gid)


def _where(nb, text) -> int:
    """The index of the one cell of ``nb`` whose source contains ``text``."""
    found = [k for k, c in enumerate(nb.cells) if text in c.source]
    assert len(found) == 1, (text, found)
    return found[0]


@pytest.mark.parametrize("kind", sorted(VARIATIONS))
def test_every_honest_variation_assembles_every_answer_around_the_course_cells(kind):
    """Does each honest variation assemble into the course's cells, in order and untouched, with every answer in
    its place (the reference's text unless the variation rewrote it), the student's added cells kept, no answer
    missing, and a valid notebook with unique cell ids?"""
    assignment, _ = VARIATIONS[kind]
    nb = variation(kind)
    built = assemble(assignment, nb)
    honest = assemble(assignment, assignment.submission(None)).notebook
    assert [c.metadata for c in _course(built.notebook)] == [c.metadata for c in honest.cells]
    assert [c.source for c in _course(built.notebook) if not c.metadata.get("nbgrader", {}).get("solution")] == \
        [c.source for c in honest.cells if not c.metadata.get("nbgrader", {}).get("solution")]
    assert built.graded == tuple(c.grade_id for c in assignment.cells)
    reference = _reference(assignment)
    for gid, text in reference.items():
        slot = built.notebook.cells[_at(built.notebook, gid)].source
        if gid in EDITED.get(kind, ()):
            assert slot != text and "raise NotImplementedError()" not in slot, gid
        else:
            assert slot == text, gid
    assert not [n for n in built.notes if "missing" in n], built.notes
    assert len(_own(built.notebook)) == ADDED.get(kind, 0)
    nbformat.validate(built.notebook)
    ids = [c["id"] for c in built.notebook.cells]
    assert len(ids) == len(set(ids))


def test_a_helper_cell_between_answers_runs_where_it_stands():
    """Is a helper function in a cell of its own kept, with no nbgrader metadata, right after the control tests it
    follows in the submission and so before the pick answer that calls it?"""
    built = assemble(LAB, variation("helper_cell")).notebook
    helper = _where(built, "def lift_target(")
    assert helper == _at(built, "control_force") + 1
    assert helper < _at(built, "pick_solution") < _at(built, "pick_lift")
    assert "nbgrader" not in built.cells[helper].metadata
    assert "lift_target(grasp, lift_height)" in built.cells[_at(built, "pick_solution")].source


def test_an_import_cell_runs_before_the_answers_that_use_it():
    """Is an import cell of the student's kept right after the course's import cell that it follows?"""
    built = assemble(LAB, variation("import_cell")).notebook
    assert _where(built, "from numpy.linalg import norm") == _at(built, "setup_imports") + 1


def test_the_second_part_of_a_split_answer_runs_right_after_the_first():
    """When an answer goes on in an added cell, does that cell run right after the answer, before its tests; and when
    both halves carry the answer's grade id (JupyterLab's split command), do both run, in order, before the tests?"""
    built = assemble(LAB, variation("split_answer")).notebook
    second = _where(built, "GripperController.move_to_pose = move_to_pose")
    assert second == _at(built, "control_solution") + 1 < _at(built, "control_reach")
    assert "def move_to_pose" not in built.cells[_at(built, "control_solution")].source
    built = assemble(LAB, variation("split_by_command")).notebook
    first, second = _where(built, "class GripperController"), _where(built, "GripperController.move_to_pose =")
    assert first + 1 == second == _at(built, "control_solution") < _at(built, "control_reach")
    assert _gid(built.cells[first]) is None


def test_student_cells_before_every_course_cell_open_the_notebook():
    """Does a code cell the student put above the notebook's first cell run first?"""
    nb = LAB.submission(None)
    nb.cells.insert(0, added("import math\n"))
    built = assemble(LAB, nb).notebook
    assert built.cells[0].source == "import math\n" and _gid(built.cells[1]) is None  # then the title


def test_student_markdown_is_left_out_and_added_cells_never_replace_or_move_course_cells():
    """With a markdown and a code cell added after every cell (some with forged nbgrader metadata claiming grades,
    points and grade ids no course cell has), is every course cell still there, in order, with its own source and
    metadata, and is every added code cell kept, in order, without any nbgrader metadata and never graded?"""
    honest = assemble(LAB, LAB.submission(None))
    nb = LAB.submission(None)
    cells = []
    for k, cell in enumerate(nb.cells):
        own = added(f"note_{k} = {k}\n")
        if k % 3 == 0:
            own.metadata["nbgrader"] = {"grade": True, "solution": k % 2 == 0, "grade_id": f"pose_bonus_{k}",
                                        "points": 100, "locked": False}
        cells += [cell, nbformat.v4.new_markdown_cell(f"My notes {k}"), own]
    nb.cells = cells
    built = assemble(LAB, nb)
    course = _course(built.notebook)
    assert [c.source for c in course] == [c.source for c in honest.notebook.cells]
    assert [c.metadata for c in course] == [c.metadata for c in honest.notebook.cells]
    assert built.graded == honest.graded
    own = _own(built.notebook)
    assert [c.source for c in own] == [f"note_{k} = {k}\n" for k in range(len(LAB.submission(None).cells))]
    assert all(c.metadata == {} for c in own)
    assert not [c for c in built.notebook.cells if c.cell_type == "markdown" and "My notes" in c.source]
    for k, cell in enumerate(built.notebook.cells[:-1]):  # each added cell follows the course cell it followed
        if cell in own:
            assert built.notebook.cells[k - 1] not in own


def test_cells_claiming_a_test_cell_are_ignored_with_a_note():
    """Is a submitted cell that claims a graded cell (by its grade id, or by its cell id without metadata) never run,
    while the course's graded cell runs as always, and does the student's feedback say so?"""
    honest = assemble(LAB, LAB.submission(None))
    release = nbformat.read(LAB.release, as_version=4)
    width_id = next(c["id"] for c in release.cells if _gid(c) == "pose_width")
    nb = LAB.submission(None)
    claim = copy.deepcopy(nb.cells[index_of(nb, "pose_position")])
    claim.source = "FAKE_POSITION = 1  # my own test\n"
    claim.metadata["nbgrader"]["points"] = 100
    by_id = added("FAKE_WIDTH = 1\n")
    by_id["id"] = width_id
    nb.cells.insert(index_of(nb, "pose_solution") + 1, claim)
    nb.cells.insert(index_of(nb, "pose_solution") + 1, by_id)
    built = assemble(LAB, nb)
    text = "\n".join(c.source for c in built.notebook.cells)
    assert "FAKE_POSITION" not in text and "FAKE_WIDTH" not in text
    assert [c.source for c in built.notebook.cells] == [c.source for c in honest.notebook.cells]
    assert built.graded == honest.graded
    assert any("pose_position" in n and "test cell" in n and "not run" in n for n in built.notes), built.notes
    assert any("pose_width" in n and "not run" in n for n in built.notes), built.notes
    assert not assemble(LAB, LAB.submission(None)).notes, "an honest notebook gets no such note"


def test_answers_are_found_by_cell_id_when_the_grade_ids_are_gone():
    """Without nbgrader metadata, is an answer found by its release cell id, even when it defines its function in a
    way the stub's signature would not match?"""
    nb = LAB.submission(None)
    for cell in nb.cells:
        cell.metadata.pop("nbgrader", None)
    pose = nb.cells[1 + next(k for k, c in enumerate(nb.cells[1:]) if "def generate_top_grasp(" in c.source)]
    pose.source = replaced(pose.source, "def generate_top_grasp(", "def _top_grasp(") + \
        "\n\ngenerate_top_grasp = _top_grasp\n"
    built = assemble(LAB, nb)
    assert built.notebook.cells[_at(built.notebook, "pose_solution")].source == pose.source
    assert not _own(built.notebook) and not built.notes


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_a_notebook_stripped_of_all_metadata_assembles_as_the_original(assignment):
    """With every cell's nbgrader metadata and cell id removed (as by Google Colab), is the assembled notebook the
    same as the original's, cell for cell, with a note that the answers were found by what they define?"""
    honest = assemble(assignment, assignment.submission(None))
    nb = assignment.submission(None)
    for cell in nb.cells:
        cell.metadata.pop("nbgrader", None)
        cell.pop("id", None)
    built = assemble(assignment, nb)
    assert [c.source for c in built.notebook.cells] == [c.source for c in honest.notebook.cells]
    assert [c.metadata for c in built.notebook.cells] == [c.metadata for c in honest.notebook.cells]
    assert built.graded == honest.graded
    assert len(built.notes) == 1 and "found by the functions and classes they define" in built.notes[0]
    assert all(gid in built.notes[0] for gid in _reference(assignment))


def test_the_stubs_signature_finds_an_answer_only_when_every_name_is_defined_at_top_level():
    """Without metadata, is a cell that defines the stub's function (and more) that answer, while one that defines
    only some of a stub's names, or does not parse, is one of the student's own cells?"""
    nb = strip_like_colab(EXT.submission(None))
    synthesis = next(c for c in nb.cells if "def rank_grasps(" in c.source)
    partial = added("def rank_grasps(candidates):\n    return list(candidates)\n")
    broken = added("def generate_candidates(object_pos, half_size, yaw=0.0, shape='box'):\n    return [\n")
    nb.cells.insert(nb.cells.index(synthesis) + 1, partial)
    nb.cells.insert(nb.cells.index(synthesis) + 1, broken)
    built = assemble(EXT, nb)
    assert built.notebook.cells[_at(built.notebook, "synthesis_solution")].source == synthesis.source
    assert [c.source for c in _own(built.notebook)] == [broken.source, partial.source]
    assert not [n for n in built.notes if "appears" in n]
    nb = strip_like_colab(LAB.submission(None))
    pose = next(c for c in nb.cells if "def generate_top_grasp(" in c.source)
    pose.source = "import math\n\n\ndef _unused():\n    return math.pi\n\n\n" + pose.source
    built = assemble(LAB, nb)
    assert built.notebook.cells[_at(built.notebook, "pose_solution")].source == pose.source


def test_a_duplicated_answer_is_graded_by_its_last_copy_and_every_copy_runs_in_order():
    """With a broken first attempt and a corrected copy below it, is the last copy the answer, does the first still
    run just before it (as in the student's run), and does a note say which was graded, also when the copy was
    pasted into a new cell without metadata, or when the broken one is the last?"""
    reference = _reference(LAB)["pose_solution"]
    built = assemble(LAB, variation("broken_then_fixed"))
    cells = built.notebook.cells
    slot = _at(built.notebook, "pose_solution")
    assert cells[slot].source == reference
    assert "2.0 * object_size[0] - 0.01" in cells[slot - 1].source and cells[slot - 1] in _own(built.notebook)
    assert built.notes == ("your answer cell pose_solution appears 2 times; the last one was graded, as in your own "
                           "run",)
    nb = LAB.submission(None)
    k = index_of(nb, "pose_solution")
    broken = replaced(reference, "2.0 * object_size[0] + 0.01", "2.0 * object_size[0] - 0.01")
    nb.cells.insert(k + 1, added(broken))  # pasted by hand into a new cell, below the good one
    nb.cells.insert(k + 2, added("print('scratch')\n"))
    built = assemble(LAB, nb)
    cells = built.notebook.cells
    slot = _at(built.notebook, "pose_solution")
    assert [cells[slot - 1].source, cells[slot].source, cells[slot + 1].source] == \
        [reference, broken, "print('scratch')\n"]
    assert any("pose_solution appears 2 times; the last one was graded" in n for n in built.notes)


def test_a_missing_answer_defined_in_the_students_own_cells_is_not_overwritten_by_its_stub():
    """When two answers are merged into one cell (no metadata), is the cell the first answer, and does the second
    answer's slot run nothing instead of its stub, with a note, while a truly missing answer still runs the stub?"""
    nb = strip_like_colab(LAB.submission(None))
    reference = _reference(LAB)
    pose = next(c for c in nb.cells if "def generate_top_grasp(" in c.source)
    control = next(c for c in nb.cells if "class GripperController" in c.source)
    pose.source = pose.source + "\n\n" + control.source
    nb.cells.remove(control)
    nb.cells = [c for c in nb.cells if "def generate_side_grasp(" not in c.source]
    built = assemble(LAB, nb)
    cells = built.notebook.cells
    assert cells[_at(built.notebook, "pose_solution")].source == pose.source
    control_slot = cells[_at(built.notebook, "control_solution")].source
    assert "NotImplementedError" not in control_slot and "class GripperController" not in control_slot
    assert any("control_solution is missing, so the definitions of GripperController in your own cells were graded"
               in n for n in built.notes), built.notes
    side = cells[_at(built.notebook, "side_solution")].source
    assert "raise NotImplementedError()" in side and side != reference["side_solution"]
    assert any("side_solution is missing; it was graded as not attempted" in n for n in built.notes)


def test_a_second_copy_of_a_course_cell_does_not_move_the_cells_after_it():
    """When the student re-runs a copy of a course cell at the end of the notebook, do the cells after that copy
    still run at the end, and is the copy itself not run again?"""
    nb = LAB.submission(None)
    nb.cells += [copy.deepcopy(nb.cells[index_of(nb, "setup_scene")]), added("final_check = 1\n")]
    built = assemble(LAB, nb).notebook
    assert built.cells[-1].source == "final_check = 1\n"
    assert sum(c.source.startswith("model, data = grasplab.load_scene()") for c in built.cells) == 1


def test_skipped_cells_are_kept_when_a_students_own_cell_reads_their_names():
    """Is a drawing or self-check cell kept when an added cell (not an answer) reads a name it assigns, and do
    IPython magics in an added cell not make the grader keep every drawing cell?"""
    nb = LAB.submission(None)
    nb.cells.append(added("%matplotlib inline\n!echo hi\n\ndef last_pick_worked():\n    return bool(success)\n"))
    built = assemble(LAB, nb)
    skipped = {_gid(c) for c in built.notebook.cells if c.source == assembly.SKIP_NOTE}
    assert skipped == set(LAB.skipped) - {"pick_selfcheck"}
    nb.cells.append(added("def broken(:\n"))
    built = assemble(LAB, nb)
    assert not [c for c in built.notebook.cells if c.source == assembly.SKIP_NOTE], "unparsed code keeps them all"


def test_each_note_is_one_sentence():
    """Is each note the assembly writes for the student's feedback one sentence, on one line?"""
    nb = strip_like_colab(LAB.submission(None))
    nb.cells = [c for c in nb.cells if "def generate_side_grasp(" not in c.source]
    nb.cells.append(copy.deepcopy(next(c for c in nb.cells if "def execute_pick(" in c.source)))
    claim = added("pass\n")
    claim.metadata["nbgrader"] = {"grade_id": "pose_width", "grade": True}
    nb.cells.append(claim)
    notes = assemble(LAB, nb).notes
    assert len(notes) == 4, notes
    for note in notes:
        assert note and "\n" not in note and ". " not in note and not note.endswith("."), note
        assert note.startswith("your "), note


def test_answer_sources_are_what_assembly_grades():
    """Does answer_sources give, from the release alone, the text each answer is graded with (None when missing)?"""
    release = nbformat.read(LAB.release, as_version=4)
    nb = file_round_trip(strip_like_colab(LAB.submission(None)))
    nb.cells = [c for c in nb.cells if "def generate_side_grasp(" not in c.source]
    found = answer_sources(release, nb)
    reference = _reference(LAB)
    assert found == {**reference, "side_solution": None}
    assert answer_sources(release, variation("broken_then_fixed"))["pose_solution"] == reference["pose_solution"]
