"""docs/messages.md: one line per check and failure message, each made by a mutant that exists, as grading says it."""

from __future__ import annotations

import importlib.util
import sys

import pytest

from autograder.core import registry
from helpers import REPO, open_folder


def _load_script():
    spec = importlib.util.spec_from_file_location("messages_script", REPO / "scripts" / "messages.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


messages = _load_script()
ASSIGNMENTS = registry.all_assignments()


@pytest.fixture(scope="module")
def lines():
    return messages.parse(messages.DOC.read_text(encoding="utf-8"))


@pytest.mark.parametrize("assignment", ASSIGNMENTS, ids=lambda a: a.id)
def test_every_graded_cell_has_a_line(lines, assignment):
    """Does every graded cell of the assignment have at least one line in docs/messages.md?"""
    listed = {line.cell for line in lines if line.assignment == assignment.id}
    assert {c.grade_id for c in assignment.cells} <= listed


@pytest.mark.parametrize("assignment", ASSIGNMENTS, ids=lambda a: a.id)
def test_every_listed_mutant_exists_and_still_applies(lines, assignment):
    """Is each mutant the doc names one of the assignment's, and do its edits still match the reference cells?"""
    mutants = {m.name: m for m in messages.all_mutants(assignment)}
    for line in lines:
        if line.assignment == assignment.id:
            assert line.mutant in mutants, line
    for mutant in mutants.values():
        assignment.submission(mutant)  # raises when an edit no longer matches exactly once


def test_every_failure_message_has_a_line_or_a_reason(lines):
    """Does every failure message the judges can make have a line, or a stated reason in NOT_LISTED why not?"""
    found = {(t.where, t.text): t for a in ASSIGNMENTS for t in messages.assignment_templates(a)}
    missing = [t.text for t in found.values()
               if t.text not in messages.NOT_LISTED and not any(t.matches(line.message) for line in lines)]
    assert not missing


def test_every_line_is_a_message_the_judges_make(lines):
    """Does each line's message still match a failure message of its assignment's judges (none went stale)?"""
    for assignment in ASSIGNMENTS:
        found = messages.assignment_templates(assignment)
        for line in lines:
            if line.assignment == assignment.id:
                assert messages.source_of(line.message, found) is not None, line


def test_not_listed_names_only_messages_that_exist():
    """Is each message set aside in NOT_LISTED one the judges can still make?"""
    texts = {t.text for a in ASSIGNMENTS for t in messages.assignment_templates(a)}
    assert set(messages.NOT_LISTED) <= texts


@pytest.mark.slow
def test_regenerated_lines_match_the_doc(lines):
    """Graded again through the real pipeline, do two mutants' students read exactly the messages the doc lists?"""
    assignment = registry.get("lab07_01")
    chosen = tuple(m for m in messages.all_mutants(assignment) if m.name in ("narrow_width", "opens_after_lift"))
    fresh = messages.lines_for(assignment, chosen, open_folder(), workers=2)
    documented = [line for line in lines if line.assignment == assignment.id and line.mutant in
                  {m.name for m in chosen}]
    assert documented and set(documented) <= set(fresh)
