"""autograder.core.mutation: submissions made from a reference (solved copies, mutants and demo students) by text
edits that must each match exactly once.

The declared assignments' own mutants are checked in tests/assignments/test_mutants.py.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

from autograder.core.mutation import Mutant, apply_edits, make_submission


def test_an_edit_replaces_the_one_place_its_text_occurs():
    """Is the text of an edit replaced where it occurs once, and the rest of the source kept?"""
    assert apply_edits("z = top + 0.02\nw = 0.1", "+ 0.02", "- 0.02", "lab/pose") == "z = top - 0.02\nw = 0.1"


@pytest.mark.parametrize(("source", "count"), [("w = 0.1", 0), ("z = 0.02 + 0.02", 2)])
def test_an_edit_that_matches_other_than_once_names_its_count(source, count):
    """Is an edit whose text occurs 0 or 2 times refused with where it was meant for, the count and the text?"""
    with pytest.raises(ValueError) as info:
        apply_edits(source, "0.02", "0.03", "off_by_two/pose_solution")
    assert str(info.value) == f"edit for off_by_two/pose_solution matches {count} times (needs exactly 1): '0.02'"


def test_a_mutant_defaults_to_no_edits_and_no_blanks():
    """Is a mutant declared with a name, description and losses alone one with no edits and no blank cells?"""
    mutant = Mutant("perfect", "everything right", {})
    assert (mutant.edits, mutant.blank) == ((), ())


def _cell(source: str, **nbgrader) -> nbformat.NotebookNode:
    return nbformat.v4.new_code_cell(source, metadata={"nbgrader": nbgrader} if nbgrader else {})


STUB = "def width():\n    # YOUR CODE HERE\n    raise NotImplementedError()"


@pytest.fixture
def notebooks(tmp_path) -> tuple[Path, Path]:
    """(source, release): an instructor notebook with two solution cells and a test, and its release."""
    source = nbformat.v4.new_notebook(cells=[
        _cell("import math"),
        _cell("def width():\n    return 2 * 0.02 + 0.01", grade_id="width_solution", solution=True),
        _cell("def height():\n    return 0.02", grade_id="height_solution", solution=True),
        _cell("assert width() == 0.05", grade_id="pose_width", grade=True, points=2),
    ])
    release = nbformat.v4.new_notebook(cells=[
        _cell("import math"),
        _cell(STUB, grade_id="width_solution", solution=True),
        _cell(STUB.replace("width", "height"), grade_id="height_solution", solution=True),
        _cell("assert width() == 0.05 # as released", grade_id="pose_width", grade=True, points=2),
    ])
    paths = tmp_path / "source.ipynb", tmp_path / "release.ipynb"
    for nb, path in zip((source, release), paths, strict=True):
        nbformat.write(nb, path)
    return paths


def _sources(nb) -> list[str]:
    return [cell.source for cell in nb.cells]


def test_without_a_mutant_every_solution_cell_is_the_reference(notebooks):
    """Does the submission of no mutant take each solution cell from the source, and keep the release's other cells
    as released (its test cell included)?"""
    source, release = notebooks
    assert _sources(make_submission(None, source=source, release=release)) == [
        "import math", "def width():\n    return 2 * 0.02 + 0.01", "def height():\n    return 0.02",
        "assert width() == 0.05 # as released"]


def test_a_mutant_edits_its_cells_and_leaves_its_blanks_as_the_stub(notebooks):
    """Does a mutant's submission carry each of its edits in its own cell, in order, and keep a blanked cell as the
    release's stub, without changing the release file?"""
    source, release = notebooks
    before = release.read_text()
    mutant = Mutant("narrow", "forgets the margin", {"pose": 2},
                    edits=(("width_solution", " + 0.01", ""), ("width_solution", "2 *", "3 *")),
                    blank=("height_solution",))
    assert _sources(make_submission(mutant, source=source, release=release))[1:3] == [
        "def width():\n    return 3 * 0.02", STUB.replace("width", "height")]
    assert release.read_text() == before


def test_an_edit_names_the_mutant_and_cell_it_failed_in(notebooks):
    """Is an edit that does not match its cell refused, naming the mutant and the cell?"""
    source, release = notebooks
    mutant = Mutant("wrong", "", {"pose": 2}, edits=(("height_solution", "0.5", "0.6"),))
    with pytest.raises(ValueError, match="^edit for wrong/height_solution matches 0 times"):
        make_submission(mutant, source=source, release=release)


@pytest.mark.parametrize(("edits", "blank"), [((("width_solutoin", "2 *", "3 *"),), ()),
                                              ((), ("pose_width",))])
def test_a_mutant_naming_no_solution_cell_is_refused(notebooks, edits, blank):
    """Is a mutant whose edit or blank names a grade id that is no solution cell (a typo, a test cell) refused with
    the names it may use, rather than graded as the reference in that cell?"""
    source, release = notebooks
    mutant = Mutant("typo", "", {"pose": 2}, edits=edits, blank=blank)
    with pytest.raises(ValueError, match=r"^mutant 'typo' names \['(width_solutoin|pose_width)'\], which are not "
                                         r"solution cells of the release; use one of \['height_solution', "
                                         r"'width_solution'\]$"):
        make_submission(mutant, source=source, release=release)
