"""``nbgrader autograde`` (and formgrader's Autograde button) through the sandboxed, judged pipeline.

nbgrader's ``Autograde`` converter takes its preprocessors from configuration.
``nbgrader_config.py`` puts :class:`SandboxedGrade` where nbgrader's ``Execute`` stood: instead
of running the hidden tests in the student's kernel, it grades the sanitized submission with
:func:`autograder.engine.worker.grade_notebook` (recording in a sandbox, judging outside it)
and writes each graded cell's verdict as that cell's only output: nothing, when it passed, or
an ``AssertionError`` with the judge's message. nbgrader's ``SaveAutoGrades`` then scores the
cells from those outputs as it always does, so the gradebook, ``generate_feedback`` and
``export`` hold exactly the verdicts of ``python -m autograder grade``.

Nothing the graded run printed or displayed reaches the stored notebook (or the feedback
nbgrader renders from it). nbgrader's sanitizing has cleared every output before this
preprocessor sees the notebook; the answer cells get back the outputs the student handed in,
read from the submitted notebook (``submitted/<student>/<assignment>/<notebook>.ipynb`` of the
configured :class:`~nbgrader.coursedir.CourseDirectory`) and made inert, as
:func:`autograder.engine.outputs.stored_notebook` says. If that notebook cannot be read, the
answer cells are stored without outputs (and the log says why).

While a notebook is graded, the grader's own diagnostics (the ``autograder`` loggers) go to
nbgrader's application log (:func:`autograder.engine.logs.to_logger`), so that ``nbgrader
autograde --log-level`` shows or hides them as it does nbgrader's own.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbgrader.coursedir import CourseDirectory
from nbgrader.preprocessors import NbGraderPreprocessor
from traitlets import Bool, Float

from autograder.core import registry
from autograder.core.assignment import Assignment
from autograder.engine import logs, outputs
from autograder.engine.outputs import verdict_outputs
from autograder.engine.sandbox import Limits, SandboxUnavailable, require_bwrap
from autograder.engine.worker import grade_notebook

__all__ = ["SandboxedGrade", "apply_verdicts", "submitted_notebook", "verdict_outputs"]


def apply_verdicts(assignment: Assignment, nb: nbformat.NotebookNode, result: dict,
                   handed_in: nbformat.NotebookNode | None = None) -> nbformat.NotebookNode:
    """``nb`` with each graded cell's verdict as its output, the answer cells' handed-in outputs made inert, and no
    other output (see :func:`autograder.engine.outputs.stored_notebook`)."""
    return outputs.stored_notebook(assignment, nb, result["verdicts"], handed_in, result.get("graded_with"))


def submitted_notebook(config, meta: dict) -> Path:
    """Where nbgrader keeps the notebook the student submitted (``meta``: the ``resources['nbgrader']`` it grades)."""
    coursedir = CourseDirectory(config=config)
    folder = coursedir.format_path(coursedir.submitted_directory, meta["student"], meta["assignment"])
    return Path(folder) / f"{meta['notebook']}.ipynb"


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
        with logs.to_logger(self.log):  # the grader's diagnostics, shown as nbgrader's --log-level says
            result, _ = grade_notebook(assignment, meta["student"], nb, limits=limits, sandboxed=self.sandboxed)
        for note in result["notes"]:
            self.log.info("%s: %s", meta["student"], note)
        if result["status"] != "ok":
            self.log.warning("%s: %s", meta["student"], result["message"])
        return apply_verdicts(assignment, nb, result, self._handed_in(meta)), resources

    def _handed_in(self, meta: dict) -> nbformat.NotebookNode | None:
        """The notebook as the student submitted it, outputs included; None (and a warning) if it cannot be read."""
        path = submitted_notebook(self.config, meta)
        try:
            return nbformat.read(path, as_version=4)
        except Exception as exc:  # noqa: BLE001 - the student's file; grading goes on without its outputs
            self.log.warning("%s: the answer cells are stored without outputs: %s is unreadable (%s)",
                             meta["student"], path, exc)
            return None
