"""What a stored notebook may show: the student's own outputs, made inert, and the judge's verdicts.

Both grading paths store an autograded notebook in the course (``autograded/<student>/<assignment>/
<notebook>``): the batch grader through :func:`autograder.engine.gradebook.record`, and
``nbgrader autograde`` through :class:`autograder.engine.nbgrader_grade.SandboxedGrade`.
Formgrader shows it to instructors and ``nbgrader generate_feedback`` renders it for the student,
so it holds only what :func:`stored_notebook` puts there:

- in each answer (solution) cell, the outputs the student handed in with it, through
  :func:`safe_outputs`;
- in each graded cell, its verdict (:func:`verdict_outputs`): nothing when it passed, one
  ``AssertionError`` with the judge's message when it failed;
- nothing else. Nothing the graded run printed or displayed is kept: the kernel ran the
  student's code next to staged files (e.g. the course's controller), and whatever it printed
  could be one of them.

Markdown and raw cells that are not the assignment's own (a student may add or edit them) have
their markup escaped, so that they show as text and can never run as HTML or JavaScript.
"""

from __future__ import annotations

import base64
import binascii
import copy
import html
import re
from collections.abc import Mapping

import nbformat

from autograder.core import cells
from autograder.core.assignment import Assignment

KEPT_DATA = ("text/plain", "image/png")  # every other mime type (HTML, JavaScript, SVG, widgets, ...) is dropped
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
BASE64 = re.compile(r"[A-Za-z0-9+/]+={0,2}")
STREAMS = ("stdout", "stderr")
KEPT_METADATA = ("kernelspec", "language_info")  # of the notebook; nothing else of it is kept


def is_png(value: object) -> bool:
    """Whether ``value`` is a real PNG as a notebook stores it: base64 text that decodes to the PNG signature."""
    text = _text(value).replace("\n", "")
    if not text or not BASE64.fullmatch(text):
        return False
    try:
        return base64.b64decode(text[:16], validate=True).startswith(PNG_SIGNATURE)
    except (binascii.Error, ValueError):
        return False


def _text(value: object) -> str:
    """A notebook text field (a string, or a list of strings as the JSON may split it); '' for anything else."""
    if isinstance(value, str):
        return value
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        return "".join(value)
    return ""


def safe_outputs(outputs: object) -> list[nbformat.NotebookNode]:
    """``outputs`` (one cell's, as handed in) with nothing left that could render as markup or run.

    Kept: ``stream`` outputs (stdout or stderr, their text), ``error`` outputs (name, value and
    traceback, as text), and of ``execute_result`` and ``display_data`` only the ``text/plain``
    text and real PNG images (:func:`is_png`). Dropped: every other mime type (``text/html``,
    ``application/javascript``, ``image/svg+xml``, ``text/markdown``, ``text/latex``, widget views,
    ...), output metadata, display ids, any other output type, and outputs left empty. Malformed
    outputs are dropped, never raised on: the notebook is the student's to write.
    """
    kept = []
    for output in outputs if isinstance(outputs, list) else []:
        if not isinstance(output, dict):
            continue
        kind = output.get("output_type")
        if kind == "stream":
            text = _text(output.get("text"))
            if text:
                name = output.get("name") if output.get("name") in STREAMS else "stdout"
                kept.append(nbformat.v4.new_output("stream", name=name, text=text))
        elif kind == "error":
            traceback = output.get("traceback")
            lines = [line for line in traceback if isinstance(line, str)] if isinstance(traceback, list) else []
            kept.append(nbformat.v4.new_output("error", ename=_text(output.get("ename")),
                                               evalue=_text(output.get("evalue")), traceback=lines))
        elif kind in ("execute_result", "display_data"):
            data = output.get("data") if isinstance(output.get("data"), dict) else {}
            safe = {}
            if _text(data.get("text/plain")):
                safe["text/plain"] = _text(data["text/plain"])
            if is_png(data.get("image/png")):
                safe["image/png"] = _text(data["image/png"]).replace("\n", "")
            if safe and kind == "execute_result":
                kept.append(nbformat.v4.new_output("execute_result", data=safe, execution_count=None))
            elif safe:
                kept.append(nbformat.v4.new_output("display_data", data=safe))
    return kept


def verdict_outputs(verdict: Mapping) -> list[nbformat.NotebookNode]:
    """The outputs a graded cell gets: none when it passed, an AssertionError with the judge's message when not."""
    if verdict["passed"]:
        return []
    message = verdict.get("message") or "this check failed without recording why"
    return [nbformat.v4.new_output("error", ename="AssertionError", evalue=message,
                                   traceback=[f"AssertionError: {message}"])]


def course_texts(assignment: Assignment) -> frozenset[str]:
    """The sources of the assignment's own markdown and raw cells (instructor notebook and release)."""
    texts = set()
    for path in (assignment.source, assignment.release):
        texts |= {str(c.source) for c in nbformat.read(path, as_version=4).cells if c.cell_type != "code"}
    return frozenset(texts)


def handed_in_outputs(handed_in: nbformat.NotebookNode | None, source: str) -> list:
    """The outputs handed in with the code cell whose source is ``source`` (the last such cell, as the last copy of
    an answer is the one graded); none when no handed-in cell has that source.

    Cells are matched by their text alone, not by nbgrader metadata, which an editor may have
    dropped: outputs are kept only beside the very code that made them.
    """
    theirs = handed_in.get("cells", []) if isinstance(handed_in, dict) else []
    for cell in reversed(theirs if isinstance(theirs, list) else []):
        if isinstance(cell, dict) and cell.get("cell_type") == "code" and _text(cell.get("source")) == source:
            return cell.get("outputs", [])
    return []


def stored_notebook(assignment: Assignment, nb: nbformat.NotebookNode, verdicts: Mapping[str, Mapping],
                    handed_in: nbformat.NotebookNode | None,
                    graded_with: Mapping[str, str] | None = None) -> nbformat.NotebookNode:
    """``nb``, changed in place, as an autograded notebook of ``assignment`` is stored (see the module docstring).

    Args:
        nb: the notebook's cells as graded: for the batch grader, the notebook assembled from the
            submission (never the executed one); for nbgrader, its sanitized submission.
        verdicts: grade id -> verdict (``passed`` and ``message``), as a result stores them.
        handed_in: the notebook the student handed in, whose answer cells' outputs are kept
            (None: the answer cells get no outputs).
        graded_with: the versions that graded (:func:`autograder.core.versions.grading_versions`), kept in
            the notebook's metadata, as ``graded_with`` under ``grasplab``.

    Each answer cell (by grade id, the first cell of each) gets the outputs of the handed-in code
    cell with its very source (:func:`handed_in_outputs`), so outputs never move to code that did
    not make them. The student's other code cells, kept in ``nb`` (helpers, earlier copies of an
    answer), get none. Every code cell's execution count is cleared, and of the notebook's
    metadata only its kernel and language are kept (and the versions that graded).
    """
    answers = set(cells.answer_ids(nbformat.read(assignment.release, as_version=4)))
    own = course_texts(assignment)
    seen: set[str] = set()
    for cell in nb.cells:
        gid = cells.grade_id(cell)
        if cell.cell_type == "code":
            if cells.is_graded(cell) and gid in verdicts:
                cell.outputs = verdict_outputs(verdicts[gid])
            elif gid in answers and gid not in seen:
                cell.outputs = safe_outputs(handed_in_outputs(handed_in, str(cell.source)))
            else:
                cell.outputs = []
            cell.execution_count = None
        elif str(cell.source) not in own:
            cell.source = html.escape(str(cell.source), quote=False)
            cell.pop("attachments", None)
        if gid is not None:
            seen.add(gid)
    nb.metadata = nbformat.NotebookNode({k: copy.deepcopy(v) for k, v in nb.metadata.items() if k in KEPT_METADATA})
    if graded_with:
        nb.metadata["grasplab"] = {"graded_with": dict(graded_with)}
    return nb
