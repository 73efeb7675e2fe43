"""autograder.core.cells: nbgrader's cell metadata, read whatever shape a handed-in notebook gives it."""

from __future__ import annotations

import nbformat
import pytest

from autograder.core import cells, registry

MALFORMED = [None, "x", {"nbgrader": "x"}, {"nbgrader": {}}, {"nbgrader": None}]  # metadata as a notebook may hold it


def test_a_grade_id_is_a_non_empty_string_or_none():
    """Is a cell's grade id read as the string it is, and as None when the metadata is missing, is no mapping, or
    holds no grade id, an empty one or one that is not a string?"""
    metas = [*MALFORMED, {"nbgrader": {"grade_id": 5}}, {"nbgrader": {"grade_id": ""}}, {"nbgrader": {"grade_id": "g"}}]
    assert [cells.grade_id({"metadata": m}) for m in metas] == [None] * 7 + ["g"]
    assert cells.grade_id({}) is None


@pytest.mark.parametrize("meta", MALFORMED)
def test_malformed_metadata_reads_as_a_plain_cell(meta):
    """Is a cell whose nbgrader metadata is missing or no mapping neither a solution nor graded, worth 0 points?"""
    cell = {"metadata": meta}
    assert (cells.is_solution(cell), cells.is_graded(cell), cells.points(cell)) == (False, False, 0.0)


def test_solution_graded_and_points_are_read_from_the_metadata():
    """Are a solution cell, a graded cell and its points read as nbgrader wrote them, and points that are no number
    (a string, a boolean) as 0?"""
    solution = {"metadata": {"nbgrader": {"solution": True, "grade": False, "grade_id": "a"}}}
    test = {"metadata": {"nbgrader": {"solution": False, "grade": True, "points": 2, "grade_id": "b"}}}
    assert (cells.is_solution(solution), cells.is_graded(solution)) == (True, False)
    assert (cells.is_solution(test), cells.is_graded(test), cells.points(test)) == (False, True, 2.0)
    assert [cells.points({"metadata": {"nbgrader": {"points": p}}}) for p in ("2", True, 1.5)] == [0.0, 0.0, 1.5]


@pytest.mark.parametrize("value", ["false", "true", 1, [True]])
def test_a_flag_that_is_no_boolean_reads_as_absent(value):
    """Is a ``solution`` or ``grade`` flag that is no JSON boolean (the string "false", a number, a list) read as
    absent, as the module promises of mistyped metadata?"""
    cell = {"metadata": {"nbgrader": {"solution": value, "grade": value, "grade_id": "a"}}}
    assert (cells.is_solution(cell), cells.is_graded(cell)) == (False, False)


def test_answer_ids_are_the_solution_cells_with_a_grade_id_in_order():
    """Are a notebook's answer ids the grade ids of its solution cells, in order, leaving out cells with no grade id
    and entries that are no cell?"""
    nb = {"cells": [{"metadata": {"nbgrader": {"solution": True, "grade_id": "second"}}},
                    {"metadata": {"nbgrader": {"solution": False, "grade_id": "test"}}},
                    {"metadata": {"nbgrader": {"solution": True}}}, "not a cell",
                    {"metadata": {"nbgrader": {"solution": True, "grade_id": "first"}}}]}
    assert cells.answer_ids(nb) == ("second", "first")
    assert cells.answer_ids({}) == cells.answer_ids({"cells": "x"}) == ()


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_the_releases_answer_ids_are_its_solution_cells(assignment):
    """Are a release's answer ids exactly the grade ids nbgrader marks as solution cells, and every instructor
    notebook's graded cell worth the points the assignment counts for it?"""
    release = nbformat.read(assignment.release, as_version=4)
    want = [c.metadata["nbgrader"]["grade_id"] for c in release.cells if c.metadata.get("nbgrader", {}).get("solution")]
    assert list(cells.answer_ids(release)) == want and want
    source = nbformat.read(assignment.source, as_version=4)
    graded = {c.metadata["nbgrader"]["grade_id"]: float(c.metadata["nbgrader"]["points"]) for c in source.cells
              if c.cell_type == "code" and c.metadata.get("nbgrader", {}).get("grade")}
    assert assignment.cell_points() == graded
