"""``nbgrader autograde`` (and formgrader's Autograde button) through the sandboxed, judged pipeline.

nbgrader's ``Autograde`` converter takes its preprocessors from configuration.
``nbgrader_config.py`` puts :class:`SandboxedGrade` where nbgrader's ``Execute`` stood: instead
of running the hidden tests in the student's kernel, it grades the sanitized submission with
:func:`autograder.engine.worker.grade_notebook` (recording in a sandbox, judging outside it)
and writes each graded cell's verdict as that cell's only output: nothing, when it passed, or
an ``AssertionError`` with the judge's message. nbgrader's ``SaveAutoGrades`` then scores the
cells from those outputs as it always does, so the gradebook, ``generate_feedback`` and
``export`` hold exactly the verdicts of ``python -m autograder grade``.

No output of the student's run is kept: the answer cells' outputs were cleared by nbgrader's
sanitizing, and nothing the kernel printed reaches the stored notebook.
"""

from __future__ import annotations

import nbformat
from nbgrader.preprocessors import NbGraderPreprocessor
from traitlets import Bool, Float

from autograder.core import registry
from autograder.engine.sandbox import Limits, SandboxUnavailable, require_bwrap
from autograder.engine.worker import grade_notebook


def verdict_outputs(verdict: dict) -> list:
    """The outputs a graded cell gets: none when it passed, an AssertionError with the judge's message when not."""
    if verdict["passed"]:
        return []
    message = verdict.get("message") or "this check failed without recording why"
    return [nbformat.v4.new_output("error", ename="AssertionError", evalue=message,
                                   traceback=[f"AssertionError: {message}"])]


def apply_verdicts(nb: nbformat.NotebookNode, result: dict) -> nbformat.NotebookNode:
    """``nb`` with every output cleared and each graded cell's verdict written as its output."""
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        gid = cell.metadata.get("nbgrader", {}).get("grade_id")
        verdict = result["verdicts"].get(gid) if cell.metadata.get("nbgrader", {}).get("grade") else None
        cell.outputs = verdict_outputs(verdict) if verdict is not None else []
        cell.execution_count = None
    return nb


class SandboxedGrade(NbGraderPreprocessor):
    """Grade the submission in the sandbox and judge it outside, in place of nbgrader's in-kernel ``Execute``."""

    timeout = Float(Limits.wall_s, help="wall-clock seconds for one whole notebook").tag(config=True)
    cell_timeout = Float(Limits.cell_timeout_s, help="wall-clock seconds for one cell").tag(config=True)
    sandboxed = Bool(True, help="run the kernel in bubblewrap (turn off only to debug the course itself)"
                     ).tag(config=True)

    def preprocess(self, nb, resources):
        meta = resources["nbgrader"]
        assignment = registry.get(meta["assignment"])
        if self.sandboxed:
            try:
                require_bwrap()
            except SandboxUnavailable as exc:
                raise RuntimeError(f"{exc} (nbgrader autograde grades in the same sandbox)") from exc
        else:
            self.log.warning("SandboxedGrade.sandboxed is off: student code runs with your permissions")
        limits = Limits(wall_s=self.timeout, cell_timeout_s=self.cell_timeout)
        result, _ = grade_notebook(assignment, meta["student"], nb, limits=limits, sandboxed=self.sandboxed)
        for note in result["notes"]:
            self.log.info("%s: %s", meta["student"], note)
        if result["status"] != "ok":
            self.log.warning("%s: %s", meta["student"], result["message"])
        return apply_verdicts(nb, result), resources
