"""Submissions made from an assignment's reference: solved copies, mutants and demo students.

A submission starts from the student release and fills its solution cells (matched by nbgrader
``grade_id``) with the reference solution, or with an edited copy of it. Each edit must match
the reference text exactly once, so a mutant cannot silently become the reference.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path

import nbformat


@dataclass(frozen=True)
class Mutant:
    """A submission that differs from the reference by a few text edits.

    Attributes:
        name: a short id, used as the student id.
        description: what the student got wrong.
        loses: criterion -> points this submission must lose there (all others are kept).
        edits: (solution grade_id, old text, new text) applied to the reference cells.
        blank: solution grade_ids left as the release's stub (not attempted).
    """

    name: str
    description: str
    loses: dict[str, float]
    edits: tuple[tuple[str, str, str], ...] = ()
    blank: tuple[str, ...] = field(default=())


def _cells_by_id(nb) -> dict[str, nbformat.NotebookNode]:
    return {c.metadata["nbgrader"]["grade_id"]: c for c in nb.cells if "nbgrader" in c.metadata}


def apply_edits(source: str, old: str, new: str, where: str) -> str:
    """``source`` with ``old`` replaced by ``new``; ``old`` must occur exactly once."""
    count = source.count(old)
    if count != 1:
        raise ValueError(f"edit for {where} matches {count} times (needs exactly 1): {old!r}")
    return source.replace(old, new)


def _check_targets(mutant: Mutant, release: nbformat.NotebookNode) -> None:
    """Raise ValueError if ``mutant`` edits or blanks a grade id that is no solution cell of ``release``: such an edit
    would be skipped, and the mutant would be graded as more of the reference than it declares."""
    solutions = {gid for gid, cell in _cells_by_id(release).items() if cell.metadata["nbgrader"].get("solution")}
    named = {target for target, _, _ in mutant.edits} | set(mutant.blank)
    unknown = sorted(named - solutions)
    if unknown:
        raise ValueError(f"mutant {mutant.name!r} names {unknown}, which are not solution cells of the release; "
                         f"use one of {sorted(solutions)}")


def make_submission(mutant: Mutant | None, *, source: Path, release: Path) -> nbformat.NotebookNode:
    """The ``release`` notebook with its solution cells filled in from ``source`` as ``mutant`` says."""
    release = nbformat.read(release, as_version=4)
    reference = _cells_by_id(nbformat.read(source, as_version=4))
    submission = copy.deepcopy(release)
    if mutant is not None:
        _check_targets(mutant, submission)
    for grade_id, cell in _cells_by_id(submission).items():
        if not cell.metadata["nbgrader"].get("solution"):
            continue
        if mutant is not None and grade_id in mutant.blank:
            continue
        source = reference[grade_id].source
        for target, old, new in (mutant.edits if mutant else ()):
            if target == grade_id:
                source = apply_edits(source, old, new, f"{mutant.name}/{grade_id}")
        cell.source = source
    return submission
