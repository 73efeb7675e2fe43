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
