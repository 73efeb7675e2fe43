"""The worker side of batch grading: one student, from notebook text to verdicts.

It runs in a process of its own (see :mod:`autograder.batch`) and imports only what grading
needs: never nbgrader, whose gradebook only the parent writes.
"""

from __future__ import annotations

import traceback
from functools import lru_cache

import nbformat

from autograder import assemble, judge, runner
from autograder.casegen import make_cases
from autograder.mutants import CRITERIA, SOURCE
from autograder.sandbox import Limits


@lru_cache(maxsize=1)
def _cell_points() -> tuple[tuple[str, float], ...]:
    nb = nbformat.read(SOURCE, as_version=4)
    return tuple((c.metadata["nbgrader"]["grade_id"], float(c.metadata["nbgrader"]["points"]))
                 for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade"))


def cell_points() -> dict[str, float]:
    """grade_id -> points of every autograded cell, from the instructor notebook."""
    return dict(_cell_points())


def summarize(student: str, status: str, message: str, verdicts: dict[str, judge.Verdict],
              notes: tuple[str, ...] = ()) -> dict:
    """The stored result of one student: per cell, per criterion, total."""
    points = cell_points()
    cells = {}
    for gid, maximum in points.items():
        verdict = verdicts.get(gid) or judge.Verdict(gid, False, message or "this test did not run")
        cells[gid] = {"passed": verdict.passed, "message": verdict.message, "measured": verdict.measured,
                      "points": maximum if verdict.passed else 0.0, "max_points": maximum}
    criteria = {c: sum(v["points"] for g, v in cells.items() if g.startswith(c + "_")) for c in CRITERIA}
    return {"student_id": student, "status": status, "message": message, "notes": list(notes),
            "verdicts": cells, "criteria": criteria, "autograded": sum(criteria.values())}


def grade_one(student: str, notebook_json: str | None, invalid: str, limits: Limits, sandboxed: bool) -> dict:
    """Grade one student (runs in a worker process). Returns the result and the executed notebook."""
    try:
        if notebook_json is None:
            return {"result": summarize(student, "invalid", invalid, {}), "notebook": None}
        built = assemble.assemble(nbformat.reads(notebook_json, as_version=4))
        cases = make_cases(student)
        run = runner.run_notebook(built.notebook, cases, built.graded, limits=limits, sandboxed=sandboxed)
        with judge.session():
            verdicts = {gid: judge.judge(gid, cases, run.evidence[gid]) if gid in run.evidence
                        else judge.Verdict(gid, False, "this cell recorded no evidence"
                                           + (f" ({run.message})" if run.message else ""))
                        for gid in built.graded}
        result = summarize(student, run.status, run.message, verdicts, built.notes)
        return {"result": result, "notebook": nbformat.writes(run.notebook) if run.notebook else None}
    except Exception as exc:  # noqa: BLE001 - one student's failure must not stop the class
        detail = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        return {"result": summarize(student, "error", f"the grader failed on this submission: {detail}", {}),
                "notebook": None}
