"""Each declared assignment's mutants and demo students: real edits of its reference, one criterion per mutant."""

from __future__ import annotations

import nbformat
import pytest

from autograder.core import registry
from autograder.core.mutation import Mutant

ASSIGNMENTS = registry.all_assignments()
WITH_DEMO = [a for a in ASSIGNMENTS if a.demo_dir is not None]
SUBMISSIONS = [(a, m, kind) for a in ASSIGNMENTS
               for kind, group in (("mutant", a.mutants), ("demo", a.demo_class)) for m in group]


def _by_id(assignment) -> str:
    return assignment.id


def test_both_assignments_are_declared_and_parametrize_these_tests():
    """Does the registry declare the main lab (with its demo class) and its extensions, so no test below is empty?"""
    assert {"lab07_01", "lab07_01_extensions"} <= {a.id for a in ASSIGNMENTS}
    assert "lab07_01" in {a.id for a in WITH_DEMO}


@pytest.mark.parametrize(("assignment", "mutant", "kind"), SUBMISSIONS,
                         ids=[f"{a.id}/{m.name}" for a, m, _ in SUBMISSIONS])
def test_every_mutant_changes_a_cell_and_declares_a_loss_its_criterion_can_take(assignment, mutant, kind):
    """Does each mutant change at least one solution cell, and declare a loss of points that its criterion has, in
    exactly one criterion (a demo student may declare losses in several; only one who declares none may hand in
    the reference)? That grading takes them is test_contract.py's
    test_each_mutant_loses_exactly_its_criterions_points."""
    reference = assignment.submission(None)
    changed = assignment.submission(mutant)
    differs = [a.source != b.source for a, b in zip(reference.cells, changed.cells, strict=True)]
    assert any(differs) or (kind == "demo" and not mutant.loses), f"{mutant.name} is the reference"
    criteria = assignment.points_by_criterion()
    for criterion, points in mutant.loses.items():
        assert 0 < points <= criteria[criterion], (criterion, points)
    if kind == "mutant":
        assert len(mutant.loses) == 1, f"{mutant.name} loses in {sorted(mutant.loses)}"


@pytest.mark.parametrize("assignment", ASSIGNMENTS, ids=_by_id)
def test_an_edit_that_does_not_match_is_an_error(assignment):
    """Does an edit whose text is not in the reference raise instead of passing silently?"""
    target = assignment.mutants[0].edits[0][0]
    criterion = next(iter(assignment.points_by_criterion()))
    bad = Mutant("bad", "", {criterion: 1}, ((target, "no such text", ""),))
    with pytest.raises(ValueError, match="matches 0 times"):
        assignment.submission(bad)


@pytest.mark.parametrize("assignment", ASSIGNMENTS, ids=_by_id)
def test_at_least_eight_mutants_cover_every_criterion(assignment):
    """Are there at least 8 mutants, and does each autograded criterion have one?"""
    assert len(assignment.mutants) >= 8
    assert {c for m in assignment.mutants for c in m.loses} == set(assignment.points_by_criterion())


@pytest.mark.parametrize("assignment", WITH_DEMO, ids=_by_id)
def test_demo_submissions_are_up_to_date(assignment):
    """Are the committed demo notebooks what build-demo makes from the current reference?"""
    names = sorted(p.stem for p in assignment.demo_dir.glob("*.ipynb"))
    assert names == sorted(m.name for m in assignment.demo_class)
    for m in assignment.demo_class:
        committed = nbformat.read(assignment.demo_dir / f"{m.name}.ipynb", as_version=4)
        assert [c.source for c in committed.cells] == [c.source for c in assignment.submission(m).cells]
