"""autograder.mutants: the mutants are real edits of the reference."""

from __future__ import annotations

import nbformat
import pytest

from autograder import mutants


@pytest.mark.parametrize("mutant", mutants.MUTANTS + mutants.DEMO_CLASS, ids=lambda m: m.name)
def test_every_mutant_differs_from_the_reference(mutant):
    """Does each mutant change at least one solution cell, and lose points it can lose?"""
    reference = mutants.make_submission(None)
    changed = mutants.make_submission(mutant)
    differs = [a.source != b.source for a, b in zip(reference.cells, changed.cells, strict=True)]
    assert any(differs) or mutant.name == "alice_perfect"
    for criterion, points in mutant.loses.items():
        assert 0 < points <= mutants.CRITERIA[criterion]


def test_an_edit_that_does_not_match_is_an_error():
    """Does an edit whose text is not in the reference raise instead of passing silently?"""
    bad = mutants.Mutant("bad", "", {"pose": 1}, (("pose_solution", "no such text", ""),))
    with pytest.raises(ValueError, match="matches 0 times"):
        mutants.make_submission(bad)


def test_at_least_eight_mutants_cover_every_criterion():
    """Are there at least 8 mutants, and does each autograded criterion have one?"""
    assert len(mutants.MUTANTS) >= 8
    assert {c for m in mutants.MUTANTS for c in m.loses} == set(mutants.CRITERIA)


def test_demo_submissions_are_up_to_date():
    """Are the committed demo notebooks what build-demo makes from the current reference?"""
    from autograder.demo import SUBMISSIONS

    names = sorted(p.stem for p in SUBMISSIONS.glob("*.ipynb"))
    assert names == sorted(m.name for m in mutants.DEMO_CLASS)
    for m in mutants.DEMO_CLASS:
        committed = nbformat.read(SUBMISSIONS / f"{m.name}.ipynb", as_version=4)
        assert [c.source for c in committed.cells] == [c.source for c in mutants.make_submission(m).cells]
