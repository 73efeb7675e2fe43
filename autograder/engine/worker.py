"""One student, from notebook text to verdicts: the grading pipeline that every front end shares.

``python -m autograder grade`` runs it in worker processes (:mod:`autograder.engine.batch`),
and ``nbgrader autograde`` runs it from its preprocessor (:mod:`autograder.engine.nbgrader_grade`).
It imports only what grading needs: never nbgrader, whose gradebook only the front ends write.
"""

from __future__ import annotations

import logging
import traceback

import nbformat

from autograder.core import budget, picks, registry
from autograder.core.assignment import Assignment
from autograder.core.verdict import Verdict
from autograder.core.versions import grading_versions
from autograder.engine import assemble, confine, runner
from autograder.engine.sandbox import Limits

log = logging.getLogger(__name__)


def summarize(assignment: Assignment, student: str, status: str, message: str, verdicts: dict[str, Verdict],
              notes: tuple[str, ...] = (), logged_s: dict[str, float] | None = None) -> dict:
    """The stored result of one student: per cell (with the simulated seconds its record logged), per criterion,
    total, and the versions that graded it."""
    cells = {}
    for gid, maximum in assignment.cell_points().items():
        verdict = verdicts.get(gid) or Verdict(gid, False, message or "this test did not run")
        cells[gid] = {"passed": verdict.passed, "message": verdict.message, "measured": verdict.measured,
                      "points": maximum if verdict.passed else 0.0, "max_points": maximum,
                      "logged_s": round((logged_s or {}).get(gid, 0.0), 3)}
    criteria = {c.name: sum(v["points"] for g, v in cells.items() if assignment.criterion_of(g) == c)
                for c in assignment.auto_criteria}
    return {"assignment": assignment.id, "student_id": student, "status": status, "message": message,
            "notes": list(notes), "verdicts": cells, "criteria": criteria, "autograded": sum(criteria.values()),
            "graded_with": grading_versions()}


def _verdict(assignment: Assignment, gid: str, cases: dict, run: runner.RunResult, evidence: dict) -> Verdict:
    """The verdict of graded cell ``gid`` on ``evidence`` (the run's, or its confined copy)."""
    if gid in evidence:
        return assignment.judge(gid, cases, evidence[gid])
    if gid in run.refused:
        return Verdict(gid, False, f"this cell recorded no evidence: {run.refused[gid]}")
    return Verdict(gid, False, "this cell recorded no evidence" + (f" ({run.message})" if run.message else ""))


def _confined_notes(assignment: Assignment, notes: tuple[str, ...]) -> tuple[str, ...]:
    """``notes`` of a run that staged a late file: the note that says so also says what the page leaves out."""
    staged = {late.note_staged for late in assignment.late_files.values() if late.note_staged}
    said = [f"{n} {confine.NOTE}" if n in staged else n for n in notes]
    return tuple(said) if said != list(notes) else (*notes, confine.NOTE)


def grade_notebook(assignment: Assignment, student: str, submission: nbformat.NotebookNode, *, limits: Limits,
                   sandboxed: bool = True) -> tuple[dict, nbformat.NotebookNode | None]:
    """The result of ``student``'s ``submission`` and the notebook that ran: assemble, run, judge outside.

    Once a late file was staged, the cells recorded after it are judged confined (:mod:`autograder.engine.confine`):
    nothing the student's code wrote in them reaches the result, only the judge's words. Cells recorded before it
    keep their full messages (nothing of the course's was in reach yet).
    """
    built = assemble.assemble(assignment, submission)
    cases = assignment.make_cases(student)
    run = runner.run_notebook(assignment, built.notebook, cases, built.graded, limits=limits, sandboxed=sandboxed)
    notes = (*built.notes, *run.notes)
    confined = {gid for gid in built.graded if gid not in run.before_staging} if run.staged else set()
    evidence = dict(run.evidence)
    if confined:
        words, files = confine.vocabulary(assignment), confine.cell_files(built.notebook.cells)
        evidence.update({gid: confine.evidence(run.evidence[gid], words, files) for gid in confined
                         if gid in run.evidence})
        notes = _confined_notes(assignment, notes)
    with picks.session():  # run.judged: cells judged during the run (to decide what to stage), on their own evidence
        verdicts = {gid: (None if gid in confined else run.judged.get(gid))
                    or _verdict(assignment, gid, cases, run, evidence) for gid in built.graded}
    verdicts = {gid: confine.verdict(v) if gid in confined else v for gid, v in verdicts.items()}
    logged_s = {gid: confine.number(budget.logged(e).seconds) if gid in confined else budget.logged(e).seconds
                for gid, e in run.evidence.items()}
    return summarize(assignment, student, run.status, run.message, verdicts, notes, logged_s), run.notebook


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
        log.debug("%s: the grader failed on this submission", student, exc_info=True)
        detail = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        return {"result": summarize(assignment, student, "error", f"the grader failed on this submission: {detail}",
                                    {}), "notebook": None}
