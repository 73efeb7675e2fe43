"""The notebook that is run for a submission: the instructor's cells around the student's answers.

Only the student's solution cells (matched by nbgrader ``grade_id``) are taken from the
submission. Every other cell, and all metadata and points, come from the instructor notebook,
so deleted, reordered, duplicated or edited test cells, and changed points, have no effect.
Graded cells become one line that records evidence (see :mod:`autograder.core.kernel`); no hidden
test code ever enters the student's kernel.

Graded runs also leave out the instructor cells that only draw or self-check (the assignment's
``skipped`` cells):
they cannot change a score, and the student's own pick filmstrip still renders for the
feedback. A skipped cell is kept, though, whenever the student's code reads a global name
that cell assigns, so that no answer loses anything it relied on.
"""

from __future__ import annotations

import copy
import symtable
from dataclasses import dataclass

import nbformat

from autograder.core.assignment import Assignment

SKIP_NOTE = "# Not run when graded: this cell only draws or self-checks. Run it yourself in JupyterLab.\n"
KERNEL_MODULE = "autograder.core.kernel"  # staged into the sandbox with the assignment's recorders


@dataclass(frozen=True)
class Assembled:
    """The notebook to run, and notes on what was taken from the submission."""

    notebook: nbformat.NotebookNode
    notes: tuple[str, ...]
    graded: tuple[str, ...]


def _by_grade_id(nb) -> dict[str, list]:
    cells: dict[str, list] = {}
    for cell in nb.cells:
        meta = cell.get("metadata", {}).get("nbgrader", {})
        if isinstance(meta, dict) and isinstance(meta.get("grade_id"), str):
            cells.setdefault(meta["grade_id"], []).append(cell)
    return cells


def harness_line(grade_id: str, function: str, extra: tuple[str, ...] = ()) -> str:
    """The code a graded cell runs in the sandbox (``extra`` names are passed as they are, None if undefined)."""
    more = "".join(f", globals().get({name!r})" for name in extra)
    return f'__import__("{KERNEL_MODULE}", fromlist=["record"]).record("{grade_id}", {function}{more})'


def global_reads(source: str) -> set[str] | None:
    """Global names the code reads (at top level or inside its functions); None if it does not parse."""
    try:
        table = symtable.symtable(source, "<answer>", "exec")
    except (SyntaxError, ValueError):
        return None
    names = {s.get_name() for s in table.get_symbols() if s.is_referenced() and not s.is_assigned()
             and not s.is_imported()}
    stack = list(table.get_children())
    while stack:
        child = stack.pop()
        names |= {s.get_name() for s in child.get_symbols() if s.is_referenced() and s.is_global()}
        stack.extend(child.get_children())
    return names


def assigned_names(source: str) -> set[str] | None:
    """Top-level names the code assigns; None if it does not parse."""
    try:
        table = symtable.symtable(source, "<cell>", "exec")
    except (SyntaxError, ValueError):
        return None
    return {s.get_name() for s in table.get_symbols() if s.is_assigned() or s.is_imported()}


def assemble(assignment: Assignment, submission: nbformat.NotebookNode, *, skip_drawing: bool = True) -> Assembled:
    """The runnable notebook of ``assignment`` for ``submission``."""
    source = nbformat.read(assignment.source, as_version=4)
    stubs = _by_grade_id(nbformat.read(assignment.release, as_version=4))
    declared = {cell.grade_id: cell for cell in assignment.cells}
    answers = _by_grade_id(submission)
    notes, graded, cells = [], [], []
    for cell in source.cells:
        meta = cell.metadata.get("nbgrader", {})
        gid = meta.get("grade_id")
        new = copy.deepcopy(cell)
        if meta.get("solution"):
            theirs = [c for c in answers.get(gid, []) if c.get("cell_type") == "code"]
            if not theirs:
                notes.append(f"your answer cell {gid} is missing; it was graded as not attempted")
                new.source = stubs[gid][0].source
            else:
                if len(theirs) > 1:
                    notes.append(f"your answer cell {gid} appears {len(theirs)} times; the first one was graded")
                new.source = str(theirs[0].get("source", ""))
        elif meta.get("grade") and cell.cell_type == "code":
            if gid not in declared:
                raise KeyError(f"{assignment.id}: the notebook's graded cell {gid!r} is not declared; add it to "
                               f"the cells of autograder/assignments/{assignment.id}/__init__.py")
            new.source = f"# graded: {gid}\n{harness_line(gid, declared[gid].function, declared[gid].extra)}"
            graded.append(gid)
        new.outputs = [] if new.cell_type == "code" else new.get("outputs")
        if new.cell_type != "code":
            new.pop("outputs", None)
        cells.append(new)
    if skip_drawing:
        reads = [global_reads(c.source) for c in cells if c.metadata.get("nbgrader", {}).get("solution")]
        if all(r is not None for r in reads):  # an answer that does not parse keeps every cell
            answers_read = set().union(*reads)
            for cell in cells:
                if cell.metadata.get("nbgrader", {}).get("grade_id") in assignment.skipped:
                    assigned = assigned_names(cell.source)
                    if assigned is not None and not assigned & answers_read:
                        cell.source = SKIP_NOTE
    nb = copy.deepcopy(source)
    nb.cells = cells
    return Assembled(nb, tuple(notes), tuple(graded))
