"""One student, from notebook text to verdicts: the grading pipeline that every front end shares.

``python -m autograder grade`` runs it in worker processes (:mod:`autograder.engine.batch`),
and ``nbgrader autograde`` runs it from its preprocessor (:mod:`autograder.engine.nbgrader_grade`).
It imports only what grading needs: never nbgrader, whose gradebook only the front ends write.
"""

from __future__ import annotations

import traceback

import nbformat

from autograder.core import picks, registry
from autograder.core.assignment import Assignment
from autograder.core.verdict import Verdict, judge
from autograder.engine import assemble, runner
from autograder.engine.sandbox import Limits

WITHHELD = ("this check failed; its message quoted a file the grader staged for the test, so it is withheld "
            "(a test's own files never reach feedback)")
QUOTE_MIN = 16  # characters of a staged file's line that count as quoting it


def withhold_quotes(verdicts: dict[str, Verdict], staged: list[bytes]) -> dict[str, Verdict]:
    """``verdicts`` with every message that quotes a line of a ``staged`` file replaced by :data:`WITHHELD`.

    A student's error message is part of a verdict's message; this keeps a staged file (such as the
    course's controller) from reaching feedback through a raised exception.
    """
    lines = {line.strip() for content in staged for line in content.decode("utf-8", "replace").splitlines()}
    lines = {line for line in lines if len(line) >= QUOTE_MIN}
    if not lines:
        return verdicts
    return {gid: Verdict(gid, v.passed, WITHHELD, {}) if any(line in v.message for line in lines) else v
            for gid, v in verdicts.items()}


def summarize(assignment: Assignment, student: str, status: str, message: str, verdicts: dict[str, Verdict],
              notes: tuple[str, ...] = ()) -> dict:
    """The stored result of one student: per cell, per criterion, total."""
    cells = {}
    for gid, maximum in assignment.cell_points().items():
        verdict = verdicts.get(gid) or Verdict(gid, False, message or "this test did not run")
        cells[gid] = {"passed": verdict.passed, "message": verdict.message, "measured": verdict.measured,
                      "points": maximum if verdict.passed else 0.0, "max_points": maximum}
    criteria = {c.name: sum(v["points"] for g, v in cells.items() if assignment.criterion_of(g) == c)
                for c in assignment.auto_criteria}
    return {"assignment": assignment.id, "student_id": student, "status": status, "message": message,
            "notes": list(notes), "verdicts": cells, "criteria": criteria, "autograded": sum(criteria.values())}


def grade_notebook(assignment: Assignment, student: str, submission: nbformat.NotebookNode, *, limits: Limits,
                   sandboxed: bool = True) -> tuple[dict, nbformat.NotebookNode | None]:
    """The result of ``student``'s ``submission`` and the notebook that ran: assemble, run, judge outside."""
    built = assemble.assemble(assignment, submission)
    cases = assignment.make_cases(student)
    run = runner.run_notebook(assignment, built.notebook, cases, built.graded, limits=limits, sandboxed=sandboxed)
    missing = "this cell recorded no evidence" + (f" ({run.message})" if run.message else "")
    with picks.session():
        verdicts = {gid: run.judged.get(gid) or judge(gid, cases, run.evidence[gid], assignment.judges)
                    if gid in run.evidence else Verdict(gid, False, missing) for gid in built.graded}
    verdicts = withhold_quotes(verdicts, list(run.staged.values()))
    notes = (*built.notes, *run.notes)
    return summarize(assignment, student, run.status, run.message, verdicts, notes), run.notebook


def grade_one(assignment_id: str, student: str, notebook_json: str | None, invalid: str, limits: Limits,
              sandboxed: bool) -> dict:
    """Grade one student (in a worker process): ``{"result": ..., "notebook": executed notebook JSON or None}``."""
    assignment = registry.get(assignment_id)
    try:
        if notebook_json is None:
            return {"result": summarize(assignment, student, "invalid", invalid, {}), "notebook": None}
        result, ran = grade_notebook(assignment, student, nbformat.reads(notebook_json, as_version=4),
                                     limits=limits, sandboxed=sandboxed)
        return {"result": result, "notebook": nbformat.writes(ran) if ran else None}
    except Exception as exc:  # noqa: BLE001 - one student's failure must not stop the class
        detail = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        return {"result": summarize(assignment, student, "error", f"the grader failed on this submission: {detail}",
                                    {}), "notebook": None}
