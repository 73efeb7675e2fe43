"""autograder.engine.assemble: the student's answers and own cells are taken from a submission, and nothing else.

The honest variations (helper and import cells, split answers, stripped metadata, other editors) are
built in ``tests/e2e/test_honest_variations.py``, which grades them end to end; here they are assembled only."""

from __future__ import annotations

import copy
import sys
import warnings
from types import SimpleNamespace

import nbformat
import pytest

from autograder.core import registry
from autograder.engine import assemble as assembly
from autograder.engine.assemble import KERNEL_MODULE, answer_sources, assemble, harness_line
from variations import VARIATIONS, added, file_round_trip, index_of, replaced, strip_like_colab, variation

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


# -- a toy course, assembled in the test process: every rule, word for word ------------------------------

AREA = "def area(r):\n    return math.pi * r * r\n"
AREA_STUB = "def area(r):\n    raise NotImplementedError()\n"
BOX = ("class Box:\n    def __init__(self, size):\n        self.size = size\n\n\n"
       "def volume(box):\n    return box.size ** 3\n")
BOX_STUB = ("class Box:\n    def __init__(self, size):\n        raise NotImplementedError()\n\n\n"
            "def volume(box):\n    raise NotImplementedError()\n")
AREA_TEST = "assert area(1) == math.pi\n"
DRAW = "def draw():\n    return area(2)\n\n\npicture = draw()\n"
HIDDEN_TEST = AREA_TEST + "### BEGIN HIDDEN TESTS\nassert area(2) == 4 * math.pi\n### END HIDDEN TESTS\n"
RECORD = '__import__("autograder.core.kernel", fromlist=["record"]).record'
SKIPPED = "# Not run when graded: this cell only draws or self-checks. Run it yourself in JupyterLab.\n"
TOY_IDS = ["title", "setup", "area", "area-test", "box", "box-test", "draw", "essay"]
NOT_RUN = "the course's cells always run as released, so your changes were not run"


def _toy_cell(source: str, cid: str | None, cell_type: str = "code", **nbgrader) -> nbformat.NotebookNode:
    """A cell with the id ``cid`` (None: no id) and the nbgrader metadata ``nbgrader`` (none if empty)."""
    cell = nbformat.v4.new_code_cell(source) if cell_type == "code" else nbformat.v4.new_markdown_cell(source)
    cell.pop("id")
    if cid is not None:
        cell["id"] = cid
    if nbgrader:
        cell.metadata["nbgrader"] = nbgrader
    return cell


def _toy_notebook(release: bool) -> nbformat.NotebookNode:
    """The toy course's instructor notebook, or (``release``) the notebook its students get: a title, an import
    cell, two answers with a test cell each (the first with hidden tests), a drawing cell and a written answer."""
    solution = {"solution": True, "grade": False, "locked": False}
    test = {"solution": False, "grade": True, "locked": True, "points": 1}
    locked = {"solution": False, "grade": False, "locked": True}
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        _toy_cell("# Toy lab", "title", "markdown"),
        _toy_cell("import math\n", "setup", grade_id="setup", **locked),
        _toy_cell(AREA_STUB if release else AREA, "area", grade_id="area_solution", **solution),
        _toy_cell(AREA_TEST if release else HIDDEN_TEST, "area-test", grade_id="area_test", **test),
        _toy_cell(BOX_STUB if release else BOX, "box", grade_id="box_solution", **solution),
        _toy_cell("assert volume(Box(2)) == 8\n", "box-test", grade_id="box_test", **test),
        _toy_cell(DRAW, "draw", grade_id="draw", **locked),
        _toy_cell("YOUR ANSWER HERE" if release else "Because a circle is round.", "essay", "markdown",
                  grade_id="essay", solution=True, grade=True, locked=False, points=1),
    ]
    return nb


def _toy(tmp_path, edit=None, declared=("area_test", "box_test")) -> SimpleNamespace:
    """The toy course as an assignment (only what assembly reads of one), its notebooks written to ``tmp_path``
    after ``edit(source, release)`` changed them."""
    source, release = _toy_notebook(release=False), _toy_notebook(release=True)
    if edit is not None:
        edit(source, release)
    nbformat.write(source, tmp_path / "toy.ipynb")
    nbformat.write(release, tmp_path / "toy-release.ipynb")
    functions = {"area_test": ("area", ()), "box_test": ("volume", ("Box",))}
    cells = tuple(SimpleNamespace(grade_id=g, function=functions[g][0], extra=functions[g][1]) for g in declared)
    return SimpleNamespace(id="toy", source=tmp_path / "toy.ipynb", release=tmp_path / "toy-release.ipynb",
                           cells=cells, skipped=("draw",))


def _handed_in(**answers) -> nbformat.NotebookNode:
    """The release as a student hands it in: every answer written (``answers``: grade id -> another text)."""
    nb = _toy_notebook(release=True)
    texts = {"area_solution": AREA, "box_solution": BOX, "essay": "Because."} | answers
    for cell in nb.cells:
        if _gid(cell) in texts:
            cell.source = texts[_gid(cell)]
    return nb


def _stripped(nb, *indices) -> nbformat.NotebookNode:
    """``nb`` with the nbgrader metadata and the id of the cells at ``indices`` (default: all) gone."""
    for k in indices or range(len(nb.cells)):
        nb.cells[k].metadata.pop("nbgrader", None)
        nb.cells[k].pop("id", None)
    return nb


def _match(submission, source=None, release=None) -> assembly.Match:
    """How ``submission`` maps onto the toy course (or onto the course ``source`` released as ``release``)."""
    source = _toy_notebook(release=False) if source is None else source
    return assembly.match(source, _toy_notebook(release=True) if release is None else release, submission)


def test_a_toy_course_assembles_cell_for_cell(tmp_path):
    """Is an honest toy submission assembled into exactly the instructor's cells, ids and metadata: its answers'
    text, one harness line per test cell (with its extra names), the drawing cell replaced by the skip note, the
    written answer reset to the release's text, no outputs left and no notes?"""
    def edit(source, release):
        source.cells[1].outputs = [nbformat.v4.new_output("stream", text="ok\n")]
        source.cells[1].execution_count = 3
        source.cells[0]["outputs"] = []  # a stray key of a markdown cell (nbformat reads it as it is)

    toy = _toy(tmp_path, edit)
    built = assemble(toy, _handed_in())
    source = nbformat.read(toy.source, as_version=4)
    assert [c.source for c in built.notebook.cells] == [
        "# Toy lab", "import math\n", AREA, f'# graded: area_test\n{RECORD}("area_test", area)', BOX,
        f"# graded: box_test\n{RECORD}(\"box_test\", volume, globals().get('Box'))", SKIPPED, "YOUR ANSWER HERE"]
    assert assembly.SKIP_NOTE == SKIPPED
    assert [c["id"] for c in built.notebook.cells] == TOY_IDS
    assert [c.metadata for c in built.notebook.cells] == [c.metadata for c in source.cells]
    assert built.notes == () and built.graded == ("area_test", "box_test")
    code = [c for c in built.notebook.cells if c.cell_type == "code"]
    assert [(c.outputs, c.execution_count) for c in code] == [([], None)] * 6
    assert ["outputs" in c for c in built.notebook.cells if c.cell_type == "markdown"] == [False, False]
    assert built.notebook.metadata == source.metadata and built.notebook.nbformat_minor == 5
    nbformat.validate(built.notebook)


def test_only_code_solution_cells_are_answers_and_only_answers_have_stub_names():
    """Are the toy's cells of the kinds course, answer and graded as their type and nbgrader metadata say (a
    written answer is a course cell), with the names of its release stub on each answer and on nothing else (the
    drawing cell defines a function too)?"""
    found = _match(_handed_in())
    assert [c.kind for c in found.course] == ["course", "course", "answer", "graded", "answer", "graded", "course",
                                              "course"]
    assert [c.stub_names for c in found.course] == [frozenset(), frozenset(), {"area"}, frozenset(),
                                                    {"Box", "volume"}, frozenset(), frozenset(), frozenset()]
    assert [c.gid for c in found.course] == [None, "setup", "area_solution", "area_test", "box_solution",
                                             "box_test", "draw", "essay"]
    assert [c.release.source for c in found.course] == [c.source for c in _toy_notebook(release=True).cells]
    assert found.answer == {2: 2, 4: 4} and found.copies == {2: [2], 4: [4]} and found.own == {None: []}
    assert found.changed == [] and found.by_signature == []


def test_missing_answers_are_noted_word_for_word(tmp_path):
    """Is a missing answer graded as not attempted (its stub runs), and one whose names the student's own cell binds
    (inside an ``if``) replaced by a comment naming them, each with its note, word for word?"""
    nb = _handed_in()
    del nb.cells[4], nb.cells[2]  # both answer cells
    nb.cells.append(_toy_cell("if True:\n    class Box:\n        pass\n\n    def volume(box):\n        return 8\n",
                              "mine"))
    built = assemble(_toy(tmp_path), nb)
    assert built.notes == (
        "your answer cell area_solution is missing; it was graded as not attempted",
        "your answer cell box_solution is missing, so the definitions of Box and volume in your own cells were "
        "graded in its place")
    cells = built.notebook.cells
    assert cells[2].source == AREA_STUB
    assert cells[4].source == "# Your answer cell box_solution is missing; your own cells define Box and volume.\n"
    assert [c.source for c in cells[-2:]] == ["YOUR ANSWER HERE", nb.cells[-1].source]


def test_answers_found_by_what_they_define_get_one_note_in_the_singular_or_plural(tmp_path):
    """When nbgrader's metadata is gone from one answer cell, or from every cell, does one note name the answers
    found by their definitions, word for word, with 'cell ... was ... it defines' or 'cells ... were ... they
    define'?"""
    toy = _toy(tmp_path)
    built = assemble(toy, _stripped(_handed_in(), 4))
    assert built.notes == ("your answer cell box_solution was found by the functions and classes it defines, since "
                           "nbgrader's cell metadata was gone",)
    built = assemble(toy, _stripped(_handed_in()))
    assert built.notes == ("your answer cells area_solution and box_solution were found by the functions and "
                           "classes they define, since nbgrader's cell metadata was gone",)
    assert [c.source for c in built.notebook.cells] == [c.source for c in assemble(toy, _handed_in()).notebook.cells]


def test_edited_course_cells_are_noted_once_as_cells_or_test_cells(tmp_path):
    """Is an edited copy of a course code cell named a 'cell', and of a test cell a 'test cell', once each however
    many copies, word for word, while a written answer claimed by a code cell is never noted?"""
    nb = _handed_in()
    nb.cells[1].source = "import math\nmath.pi = 3\n"
    nb.cells[3].source = "assert True\n"
    essay = _toy_cell("print('my essay')\n", None, grade_id="essay")
    nb.cells += [copy.deepcopy(nb.cells[1]), essay]
    found = _match(nb)
    assert found.changed == [("setup", "course"), ("area_test", "graded")]
    built = assemble(_toy(tmp_path), nb)
    assert built.notes == (f"your copy of the course's cell setup was changed; {NOT_RUN}",
                           f"your copy of the course's test cell area_test was changed; {NOT_RUN}")
    assert [c.source for c in built.notebook.cells] == [c.source for c in assemble(_toy(tmp_path), _handed_in())
                                                        .notebook.cells]


def test_a_second_copy_places_nothing_and_blank_or_markdown_cells_are_not_the_students_own():
    """Do the student's cells follow the last course cell placed before them (cells above all of them open the
    notebook), with a second copy of a course cell placing nothing, and are blank code cells and markdown cells
    left out?"""
    nb = _handed_in()
    nb.cells.insert(0, _toy_cell("import os\n", "mine-0"))
    nb.cells += [copy.deepcopy(nb.cells[2]), _toy_cell("extra = 1\n", "mine-10"), _toy_cell("  \n\n", "blank"),
                 _toy_cell("my notes", "notes", "markdown")]
    found = _match(nb)
    assert found.own == {None: [0], 7: [10]}
    assert found.answer == {2: 3, 4: 5} and found.changed == []


def test_each_submitted_cell_gets_its_role_and_a_second_copy_blank_or_markdown_cell_is_dropped():
    """Is each submitted cell given its role: a copy of an answer ANSWER and a course cell's first copy COURSE, each
    with its course index, the student's code OWN, and a second copy of a course cell, a blank code cell and the
    student's markdown DROP, with no course index?"""
    nb = _handed_in()
    nb.cells.insert(0, _toy_cell("import os\n", "mine-0"))
    nb.cells += [copy.deepcopy(nb.cells[2]), _toy_cell("extra = 1\n", "mine-10"), _toy_cell("  \n\n", "blank"),
                 _toy_cell("my notes", "notes", "markdown")]
    course = assembly._course_cells(_toy_notebook(release=False), _toy_notebook(release=True))
    lookup = assembly._lookup(course)
    roles, changed = assembly._roles(course, nb, [assembly._claim(lookup, course, cell) for cell in nb.cells])
    placed, role = assembly.Placed, assembly.Role
    assert roles == [placed(role.OWN), *(placed(role.COURSE, k) for k in (0, 1)), placed(role.ANSWER, 2),
                     placed(role.COURSE, 3), placed(role.ANSWER, 4), *(placed(role.COURSE, k) for k in (5, 6, 7)),
                     placed(role.DROP), placed(role.OWN), placed(role.DROP), placed(role.DROP)]
    assert changed == []


def test_an_answer_is_found_by_its_grade_id_whatever_its_id_and_text():
    """Is a cell carrying an answer's grade id that answer, although its id is new and its text neither the stub's
    nor defines the stub's function?"""
    nb = _handed_in(area_solution="area = lambda r: math.pi * r * r\n")
    nb.cells[2]["id"] = "new-id"
    found = _match(nb)
    assert found.answer == {2: 2, 4: 4} and found.own == {None: []} and found.by_signature == []
    nb.cells[3].metadata.pop("nbgrader")  # by its cell id alone, a test cell's copy is still claimed
    nb.cells[3].source = "assert False\n"
    assert _match(nb).changed == [("area_test", "graded")] and _match(nb).own == {None: []}


def test_text_finds_the_stub_and_the_instructors_test_cells_but_never_a_solution(tmp_path):
    """Without metadata and ids, is a copy of the release stub its answer by its text, and a copy of the
    instructor's test cell (hidden tests and all) that test cell, never run; while the instructor's solution text
    finds its answer only by what it defines?"""
    nb = _handed_in(area_solution=AREA_STUB)
    nb.cells[3].source = HIDDEN_TEST
    _stripped(nb)
    found = _match(nb)
    assert found.answer == {2: 2, 4: 4} and found.own == {None: []}
    assert found.by_signature == ["box_solution"] and found.changed == []
    built = assemble(_toy(tmp_path), nb)
    assert not [c for c in built.notebook.cells if "HIDDEN" in c.source]


def test_twins_are_found_by_grade_id_then_id_then_place():
    """Is each instructor cell's release twin the release cell of its grade id, else of its id, else (same number
    of cells only) the cell in its place if of its type, else itself?"""
    def nb(*cells):
        return nbformat.NotebookNode(cells=list(cells))

    source = nb(_toy_cell("A", "a-id", grade_id="a"), _toy_cell("B", "b-id"), _toy_cell("C", None, "markdown"),
                _toy_cell("D", None))
    release = nb(_toy_cell("B'", "b-id"), _toy_cell("A'", "other", grade_id="a"), _toy_cell("E", None, "markdown"))
    assert [c.source for c in assembly._twins(source, release)] == ["A'", "B'", "C", "D"]
    source = nb(_toy_cell("A", None, grade_id="a"), _toy_cell("B", None, grade_id="b"), _toy_cell("C", None),
                _toy_cell("M", None, "markdown"))
    release = nb(_toy_cell("B'", None, grade_id="b"), _toy_cell("A'", None, grade_id="a"), _toy_cell("C'", None),
                 _toy_cell("N", None))
    assert [c.source for c in assembly._twins(source, release)] == ["A'", "B'", "C'", "M"]


def test_the_students_own_cells_get_ids_of_their_own_only_in_notebooks_with_ids(tmp_path):
    """Is a student's cell its code alone, with the id ``student-<index>`` (``-1``, ``-2``... when a cell has it
    already), and no id at all when the course's notebook format has no cell ids?"""
    taken = {"student-3"}
    cell = _toy_cell("", "mine", grade_id="area_solution", solution=True)
    cell.source = ["x = 1\n", "y = 2\n"]  # as in a notebook's JSON
    first, second = (assembly._own_cell(cell, 3, taken, True) for _ in range(2))
    assert (first["id"], second["id"]) == ("student-3-1", "student-3-2")  # checked before any free id is asked for
    assert assembly._own_cell(cell, 4, taken, True)["id"] == "student-4"
    assert taken == {"student-3", "student-3-1", "student-3-2", "student-4"}
    assert first.source == "x = 1\ny = 2\n" and first.metadata == {} and first.outputs == []
    assert "id" not in assembly._own_cell(cell, 3, taken, False)

    def first_is_student_0(source, release):
        source.cells[0]["id"] = "student-0"

    nb = _handed_in()
    nb.cells.insert(0, _toy_cell("import os\n", "mine"))
    built = assemble(_toy(tmp_path, first_is_student_0), nb).notebook
    assert [c.get("id") for c in built.cells[:2]] == ["student-0-1", "student-0"]

    def without_ids(source, release):
        source.nbformat_minor = release.nbformat_minor = 4
        for cell in source.cells + release.cells:
            cell.pop("id")

    built = assemble(_toy(tmp_path, without_ids), nb).notebook
    assert built.cells[0].source == "import os\n" and [c.get("id") for c in built.cells] == [None] * 9


class _CountedIds(set):
    """Taken cell ids that count the membership checks made on them, and end a search that would never stop."""

    checks = 0

    def __contains__(self, item):
        self.checks += 1
        assert self.checks <= 10, f"still looking for a free id after {self.checks - 1} checks"
        return super().__contains__(item)


def test_the_search_for_a_free_id_asks_once_per_id_and_stops_at_the_first_free_one():
    """Does the search for a student cell's id ask once about each candidate and stop at the first free one: one
    check when ``student-4`` is free, three when ``student-3`` and ``student-3-1`` are taken?"""
    cell = _toy_cell("x = 1\n", "mine")
    free = _CountedIds({"student-3"})
    assert assembly._own_cell(cell, 4, free, True)["id"] == "student-4" and free.checks == 1
    taken = _CountedIds({"student-3", "student-3-1"})
    assert assembly._own_cell(cell, 3, taken, True)["id"] == "student-3-2" and taken.checks == 3
    assert set(taken) == {"student-3", "student-3-1", "student-3-2"}


def test_an_undeclared_test_cell_is_an_error_naming_the_file_to_fix(tmp_path):
    """Is a test cell the assignment does not declare refused with a message naming it and the file to add it to?"""
    with pytest.raises(KeyError) as caught:
        assemble(_toy(tmp_path, declared=("area_test",)), _handed_in())
    assert caught.value.args == ("toy: the notebook's graded cell 'box_test' is not declared; add it to the cells of "
                                 "autograder/assignments/toy/__init__.py",)


def test_a_drawing_cell_is_kept_when_read_above_every_course_cell_or_when_it_does_not_parse(tmp_path):
    """Is the drawing cell kept when a cell above all course cells reads its name, or when the drawing cell does
    not parse, and skipped otherwise?"""
    nb = _handed_in()
    nb.cells.insert(0, _toy_cell("def show():\n    return picture\n", "mine"))
    assert assemble(_toy(tmp_path), nb).notebook.cells[7].source == DRAW

    def broken(source, release):
        source.cells[6].source = "picture = (\n"

    assert assemble(_toy(tmp_path, broken), _handed_in()).notebook.cells[6].source == "picture = (\n"
    assert assemble(_toy(tmp_path), _handed_in()).notebook.cells[6].source == SKIPPED


# -- the helpers, one by one ------------------------------------------------------------------------------------

def test_names_are_listed_with_commas_and_a_final_and():
    """Are one, two and three names written 'a', 'a and b' and 'a, b and c'?"""
    assert [assembly._names(n) for n in (["a"], ("a", "b"), iter(["a", "b", "c"]))] == ["a", "a and b",
                                                                                         "a, b and c"]


def test_a_cells_text_and_id_are_read_whatever_their_form():
    """Is a cell's text joined from a list, empty without a source; and is its id a string or None (missing, empty
    or not a string)? (Its grade id is read by autograder.core.cells, tests/core/test_cells.py.)"""
    assert [assembly._text(c) for c in ({"source": ["a\n", "b"]}, {"source": "c"}, {}, {"source": 7})] == \
        ["a\nb", "c", "", "7"]
    assert assembly._same("\n  a  \n\n b \n\n") == "a\n\n b"
    assert [assembly._cell_id(c) for c in ({}, {"id": 5}, {"id": ""}, {"id": "c"})] == [None, None, None, "c"]


def test_magics_become_python_and_without_ipython_a_pass():
    """Are IPython magics and shell escapes read as IPython's calls, and as ``pass`` lines when IPython is not
    there?"""
    text = "%matplotlib inline\nx = 1\n  !ls -l\n"
    assert assembly.python_source(text) == \
        "get_ipython().run_line_magic('matplotlib', 'inline')\nx = 1\n  get_ipython().system('ls -l')\n"
    assert assembly.assigned_names("%matplotlib inline\n!ls\nx = 1\n") == {"x"}
    assert assembly.defined_names("%time 1\ndef f(): pass") == {"f"}
    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(sys.modules, "IPython.core.inputtransformer2", None)
        assert assembly.python_source(text) == "pass\nx = 1\npass\n"


def test_global_reads_assigned_and_defined_names_are_exact():
    """Are the global names code reads (at top level and in nested functions and classes, not the ones it assigns
    or imports), the top-level names it binds, and the top-level functions and classes it defines exactly these,
    and None (or no definitions) when it does not parse?"""
    code = ("import math\nfrom os import path as p\nx = 1\nprint(math.pi, x, y, p)\n\n\ndef f(b):\n    c = b\n"
            "    return c + g\n\n\nclass K:\n    attr = z\n\n    def m(self):\n        def inner():\n"
            "            return deep\n        return inner\n")
    assert assembly.global_reads(code) == {"print", "y", "g", "z", "deep"}
    assert assembly.assigned_names(code) == {"math", "p", "x", "f", "K"}
    assert assembly.assigned_names("import os.path\nfor i in []:\n    pass\nif True:\n    class C:\n        pass\n") \
        == {"os", "i", "C"}
    assert assembly.defined_names("async def a():\n    pass\nclass B:\n    pass\ndef c():\n    pass\nd = 1\n"
                                  "if d:\n    def e():\n        pass\n") == {"a", "B", "c"}
    assert (assembly.global_reads("def (:"), assembly.assigned_names("def (:"), assembly.defined_names("def (:")) == \
        (None, None, frozenset())


def test_a_warning_on_the_students_code_names_the_code_it_was_reading():
    """When Python warns about a student's code while the grader reads it (an invalid escape sequence), does the
    warning, as the grader's log shows it, name the code '<answer>' when its global reads are read and '<cell>' when
    the names it binds are, at the line of the escape?"""
    category = SyntaxWarning if sys.version_info >= (3, 12) else DeprecationWarning
    code = 'import re\nDIGITS = re.compile("\\d+")\n'
    for read, name, found in ((assembly.global_reads, "<answer>", set()),
                              (assembly.assigned_names, "<cell>", {"re", "DIGITS"})):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            assert read(code) == found
        assert [(w.category, w.filename, w.lineno, str(w.message)) for w in caught] == \
            [(category, name, 2, "invalid escape sequence '\\d'")]


def test_a_harness_line_passes_every_extra_name():
    """Does a harness line with two extra names pass both, in order, each as it is defined or None?"""
    assert harness_line("g", "f", ("A", "B")) == \
        f"{RECORD}(\"g\", f, globals().get('A'), globals().get('B'))"


def test_a_code_cell_without_nbgrader_metadata_is_a_course_cell_never_noted():
    """Is a course code cell without nbgrader metadata a course cell, its edited copy claimed by its id, not run
    and never noted (it has no grade id to name)?"""
    def plus_plain(nb):
        nb.cells.append(_toy_cell("print(area(1))\n", "plain"))
        return nb

    nb = plus_plain(_handed_in())
    nb.cells[-1].source = "print(area(2))\n"
    found = _match(nb, plus_plain(_toy_notebook(release=False)), plus_plain(_toy_notebook(release=True)))
    assert (found.course[-1].kind, found.course[-1].gid) == ("course", None)
    assert found.changed == [] and found.own == {None: []}


def test_an_answer_whose_stub_defines_nothing_is_never_found_by_what_a_cell_defines():
    """Is an answer whose stub defines no function or class (``ANSWER = None``) found by its metadata only, never by
    what a cell defines: a helper cell without metadata, and the answer's own cell once its metadata is gone, are
    the student's own cells?"""
    def plus_number(nb, text):
        nb.cells.append(_toy_cell(text, "number", grade_id="number_solution", solution=True, grade=False,
                                  locked=False))
        return nb

    source = plus_number(_toy_notebook(release=False), "ANSWER = 42\n")
    release = plus_number(_toy_notebook(release=True), "ANSWER = None\n")
    nb = plus_number(_handed_in(), "ANSWER = 6 * 7\n")
    nb.cells.append(_toy_cell("def helper():\n    return ANSWER\n", None))
    found = _match(nb, source, release)
    assert found.course[8].stub_names == frozenset()
    assert found.answer == {2: 2, 4: 4, 8: 8} and found.own == {None: [], 8: [9]}
    found = _match(_stripped(nb, 8), source, release)
    assert found.answer == {2: 2, 4: 4} and found.own == {None: [], 7: [8, 9]} and found.by_signature == []
