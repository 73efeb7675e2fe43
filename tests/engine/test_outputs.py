"""What the stored autograded notebook and the feedback may show: verdicts and the student's own outputs, made inert.

Nothing printed or displayed during the graded run reaches a student or an instructor's browser
(a graded run could print a staged file, such as the course's controller), and no HTML or
JavaScript output survives: not in the notebook either grading path stores, not in nbgrader's
feedback, not on the batch grader's feedback page.
"""

from __future__ import annotations

import base64
import copy
import csv
import html
import json
import re
import subprocess
import sys
from unittest.mock import MagicMock

import nbformat
import pytest
from traitlets.config import Config

from autograder.core import registry
from autograder.core.verdict import Verdict
from autograder.engine import assemble, batch, course, feedback, gradebook, nbgrader_grade, outputs
from autograder.engine.sandbox import Limits
from autograder.engine.worker import grade_notebook, summarize
from helpers import REPO

LAB = registry.get("lab07_01")
SIGNATURE = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR"  # a PNG's signature and first chunk header
PNG = base64.b64encode(SIGNATURE + b"pixels").decode()
SECRET = "course-controller-source-7f3a9c"  # what a graded run could print: a staged file's text
RUN_SCRIPT = "<script>alert('from the graded run')</script>"
OWN = "my own output, printed on my machine"
HANDED_IN_SCRIPT = "<script>alert('handed in')</script>"
MARKDOWN_SCRIPT = "My notes <script>alert('markdown')</script>"
FAILED = {"pose_width": "the opening is 5 mm too wide (allowed 1 mm)"}


def _out(kind: str, **fields) -> nbformat.NotebookNode:
    return nbformat.v4.new_output(kind, **fields)


def _gid(cell) -> str | None:
    return cell.metadata.get("nbgrader", {}).get("grade_id")


def _cell(nb, grade_id: str):
    return next(c for c in nb.cells if _gid(c) == grade_id)


# -- safe_outputs: one output kind per row ---------------------------------------------------

PLAIN = "<IPython.core.display.HTML object>"
KEPT = [
    ("stdout", _out("stream", name="stdout", text="x = 1\n"), [_out("stream", name="stdout", text="x = 1\n")]),
    ("stderr", _out("stream", name="stderr", text="warning\n"), [_out("stream", name="stderr", text="warning\n")]),
    ("error", _out("error", ename="ValueError", evalue="bad", traceback=["ValueError: bad"]),
     [_out("error", ename="ValueError", evalue="bad", traceback=["ValueError: bad"])]),
    ("result_text", _out("execute_result", data={"text/plain": "42"}, execution_count=7),
     [_out("execute_result", data={"text/plain": "42"}, execution_count=None)]),
    ("png", _out("display_data", data={"image/png": PNG}, metadata={"image/png": {"width": 9}}),
     [_out("display_data", data={"image/png": PNG})]),
    ("html_display", _out("display_data", data={"text/html": HANDED_IN_SCRIPT, "text/plain": PLAIN}),
     [_out("display_data", data={"text/plain": PLAIN})]),
    ("html_only", _out("display_data", data={"text/html": HANDED_IN_SCRIPT}), []),
    ("javascript", _out("display_data", data={"application/javascript": "alert(1)"}), []),
    ("svg", _out("display_data", data={"image/svg+xml": "<svg onload='alert(1)'/>"}), []),
    ("markdown", _out("display_data", data={"text/markdown": "<script>alert(1)</script>"}), []),
    ("latex", _out("display_data", data={"text/latex": "$x$"}), []),
    ("widget", _out("display_data", data={"application/vnd.jupyter.widget-view+json": {"model_id": "m"}}), []),
    ("unknown_mime", _out("display_data", data={"application/x-anything": "<b>"}), []),
    ("forged_png", _out("display_data", data={"image/png": PNG + "'><script>alert(1)</script>"}), []),
    ("png_that_is_not", _out("display_data", data={"image/png": base64.b64encode(b"<svg/>").decode()}), []),
]


@pytest.mark.parametrize(("output", "expected"), [row[1:] for row in KEPT], ids=[row[0] for row in KEPT])
def test_safe_outputs_keeps_only_text_and_real_pngs(output, expected):
    """Does safe_outputs keep streams, errors, text/plain and real PNGs (without metadata) and drop HTML, JavaScript,
    SVG, Markdown, LaTeX, widget views, any other mime type, forged PNGs and outputs left empty?"""
    assert outputs.safe_outputs([output]) == expected


def test_safe_outputs_drops_malformed_outputs_without_raising():
    """Are outputs that are no outputs (wrong types, unknown kinds, non-text fields) dropped rather than raised on,
    since the handed-in notebook is the student's to write?"""
    junk = ["text", 3, None, {"output_type": "update_display_data", "data": {"text/plain": "x"}},
            {"output_type": "display_data", "data": "not a bundle"},
            {"output_type": "display_data", "data": {"text/plain": {"nested": "<script>"}}},
            {"output_type": "stream", "name": "stdout", "text": 5},
            {"output_type": "stream", "name": "<script>", "text": ["a", "b"]}]
    assert outputs.safe_outputs(junk) == [_out("stream", name="stdout", text="ab")]
    assert outputs.safe_outputs("not a list") == [] and outputs.safe_outputs(None) == []


# -- the notebooks both paths store -----------------------------------------------------------


def _handed_in() -> nbformat.NotebookNode:
    """The reference, handed in with its own outputs in an answer cell, one of them an HTML <script>, and a markdown
    cell of the student's own with a <script> in it."""
    nb = LAB.submission(None)
    _cell(nb, "pose_solution").outputs = [
        _out("stream", name="stdout", text=OWN),
        _out("display_data", data={"text/html": HANDED_IN_SCRIPT, "text/plain": PLAIN}),
        _out("display_data", data={"image/png": PNG, "image/svg+xml": "<svg onload='alert(1)'/>"})]
    nb.cells.append(nbformat.v4.new_markdown_cell(MARKDOWN_SCRIPT))
    return nb


SAFE_OWN = [_out("stream", name="stdout", text=OWN), _out("display_data", data={"text/plain": PLAIN}),
            _out("display_data", data={"image/png": PNG})]


def _ran(handed_in: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """A fake executed notebook (``run.notebook``): every code cell printed SECRET and displayed a script."""
    nb = assemble.assemble(LAB, handed_in).notebook
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs = [_out("stream", name="stdout", text=SECRET),
                            _out("display_data", data={"text/html": RUN_SCRIPT, "text/plain": SECRET})]
            cell.execution_count = 3
    nb.metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {"state": {SECRET: {}}}}
    return nb


def _result() -> dict:
    verdicts = {gid: Verdict(gid, gid not in FAILED, FAILED.get(gid, "")) for gid in LAB.cell_points()}
    return summarize(LAB, "sam", "ok", "", verdicts)


def _assert_stored(nb: nbformat.NotebookNode, *, students_markdown: bool) -> None:
    """The stored notebook's outputs: the verdicts, the answer cell's own outputs made safe, nothing else; the
    student's own markdown cell, where the notebook keeps the student's cells, escaped."""
    text = nbformat.writes(nb)
    assert SECRET not in text and "<script" not in text and "<svg" not in text, "nothing of the run, no markup"
    notes = [c for c in nb.cells if c.source.startswith("My notes")]
    assert [c.source for c in notes] == ([html.escape(MARKDOWN_SCRIPT, quote=False)] if students_markdown else [])
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        gid = _gid(cell)
        assert cell.execution_count is None, gid
        if gid in FAILED:
            (error,) = cell.outputs
            assert (error.output_type, error.ename, error.evalue) == ("error", "AssertionError", FAILED[gid])
        elif gid == "pose_solution":
            assert cell.outputs == SAFE_OWN
        else:
            assert cell.outputs == [], gid
    assert set(nb.metadata) <= {"kernelspec", "language_info", "grasplab"}
    from autograder.core.versions import grading_versions

    assert nb.metadata["grasplab"] == {"graded_with": grading_versions()}  # which versions graded, nothing else


def test_the_batch_grader_stores_verdicts_and_the_handed_in_outputs_only(tmp_path, monkeypatch):
    """When the graded run printed a staged file and displayed a script in every cell, does the batch grader's stored
    notebook hold neither, but the verdicts (one AssertionError with the judge's message for the failed check,
    nothing for the passed ones) and the answer cell's own handed-in outputs, without their HTML and SVG?"""
    monkeypatch.setattr(gradebook, "Gradebook", MagicMock())  # the gradebook's rows are another test's business
    monkeypatch.setattr(gradebook, "record_quality", lambda root, a, student, s: gradebook.QualityGrade(
        s.points, s.comment, s.points, False))
    handed_in = _handed_in()
    payload = {"result": _result(), "notebook": nbformat.writes(_ran(handed_in))}
    batch._finish(LAB, tmp_path / "out", tmp_path / "course", payload, handed_in)
    stored = gradebook.autograded_path(tmp_path / "course", LAB, "sam")
    _assert_stored(nbformat.read(stored, as_version=4), students_markdown=False)  # the instructor's cells only
    page = (tmp_path / "out" / "feedback" / "sam.html").read_text(encoding="utf-8")
    assert SECRET not in page and "<script" not in page and PNG in page


def test_the_nbgrader_preprocessor_stores_verdicts_and_the_submitted_outputs_only(tmp_path, monkeypatch):
    """Does SandboxedGrade, given the submission as nbgrader's sanitizing left it (no outputs), store the verdicts and
    the answer cell's outputs read back from the submitted notebook, made safe, and nothing the graded run printed?"""
    handed_in = _handed_in()
    submitted = tmp_path / "course" / "submitted" / "sam" / LAB.id / LAB.notebook
    submitted.parent.mkdir(parents=True)
    nbformat.write(handed_in, submitted)
    monkeypatch.setattr(nbgrader_grade, "grade_notebook", lambda *a, **k: (_result(), _ran(handed_in)))
    config = Config()
    config.CourseDirectory.root = str(tmp_path / "course")
    sanitized = copy.deepcopy(handed_in)
    for cell in sanitized.cells:
        if cell.cell_type == "code":
            cell.outputs = []
    resources = {"nbgrader": {"student": "sam", "assignment": LAB.id, "notebook": LAB.notebook_id}}
    nb, _ = nbgrader_grade.SandboxedGrade(config=config, sandboxed=False).preprocess(sanitized, resources)
    _assert_stored(nb, students_markdown=True)
    submitted.unlink()
    nb, _ = nbgrader_grade.SandboxedGrade(config=config, sandboxed=False).preprocess(copy.deepcopy(sanitized),
                                                                                     resources)
    assert _cell(nb, "pose_solution").outputs == [], "without the submitted notebook, no outputs at all"


def test_an_answer_cell_keeps_only_the_outputs_of_its_own_source():
    """Are handed-in outputs kept only beside the very code that made them: the answer cell gets those of the
    handed-in cell with its source (even one whose nbgrader metadata an editor dropped), an edited copy's outputs
    never move to other code, and cells that are no answer (a self-check, a second cell of the grade id) get none?"""
    handed_in = _handed_in()
    copy_below = copy.deepcopy(_cell(handed_in, "pose_solution"))
    copy_below.source += "\n# edited after it ran\n"
    copy_below.outputs = [_out("stream", name="stdout", text="the copy's output")]
    copy_below.metadata = {}  # saved by an editor without nbgrader's metadata
    _cell(handed_in, "pose_selfcheck").outputs = [_out("stream", name="stdout", text="Self-check passed.")]
    handed_in.cells.append(copy_below)
    graded = copy.deepcopy(handed_in)
    graded.cells[-1].metadata = copy.deepcopy(_cell(handed_in, "pose_solution").metadata)
    for source, expected in ((copy_below.source, [_out("stream", name="stdout", text="the copy's output")]),
                             (_cell(handed_in, "pose_solution").source, SAFE_OWN),
                             ("def generate_top_grasp():\n    return 1\n", [])):
        nb = copy.deepcopy(graded)
        _cell(nb, "pose_solution").source = source
        outputs.stored_notebook(LAB, nb, _result()["verdicts"], handed_in)
        assert _cell(nb, "pose_solution").outputs == expected, source
        assert _cell(nb, "pose_selfcheck").outputs == []
        assert nb.cells[-1].outputs == [], "only the first cell of a grade id is the answer"


def test_the_gradebook_makes_any_notebook_it_stores_inert(tmp_path):
    """Whatever notebook a caller hands gradebook.store_notebook, does it write no HTML or JavaScript output?"""
    nb = _ran(_handed_in())
    path = gradebook.store_notebook(tmp_path, LAB, "sam", nb)
    text = path.read_text(encoding="utf-8")
    assert "<script" not in text and "text/html" not in text
    assert RUN_SCRIPT in nbformat.writes(nb), "the caller's notebook is left as it was"


def test_feedback_notes_and_messages_are_escaped():
    """Are a result's notes, status message and failure messages shown on the batch feedback page as text, never as
    markup?"""
    result = summarize(LAB, "sam", "crashed", "the kernel died in cell <script>x</script>",
                       {"pose_width": Verdict("pose_width", False, "width <img src=x onerror=alert(1)>")},
                       notes=("staged <script>alert(1)</script>",))
    page = feedback.page(LAB, result, None)
    assert "<script" not in page and "<img src=x" not in page
    assert html.escape("staged <script>alert(1)</script>") in page
    assert html.escape("the kernel died in cell <script>x</script>") in page
    assert html.escape("width <img src=x onerror=alert(1)>") in page


# -- end to end: a submission that prints during the graded run ------------------------------

MARKER = "graded-run-marker-c0ffee"  # printed by the graded run; the submission's source never spells it
LEAK = '''
print("graded-run-" + "marker-" + "%x" % 0xC0FFEE)
__import__("IPython.display", fromlist=["display"]).display(
    __import__("IPython.display", fromlist=["HTML"]).HTML("<scr" + "ipt>window.leaked = 1</scr" + "ipt>"))
'''


def _attacker(path):
    """The reference, whose answer cell prints MARKER and displays a <script> whenever it runs, handed in with its
    own outputs (an HTML <script> among them) and a markdown cell with a <script>."""
    nb = _handed_in()
    _cell(nb, "pose_solution").source += LEAK
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, path)
    return path


def _no_leak(text: str, where: str) -> None:
    assert MARKER not in text, f"{where} shows what the graded run printed"
    assert "<script" not in text, f"{where} carries a script"


@pytest.mark.slow
def test_the_attack_prints_and_displays_during_the_graded_run(tmp_path):
    """Does the attacking submission really print MARKER and display a script during its graded run (otherwise the
    two tests below would prove nothing), and still earn every autograded point?"""
    nb = nbformat.read(_attacker(tmp_path / "mallory.ipynb"), as_version=4)
    result, ran = grade_notebook(LAB, "mallory", nb, limits=Limits())
    assert MARKER in nbformat.writes(ran) and "<script>window.leaked" in nbformat.writes(ran)
    assert result["autograded"] == LAB.auto_points, result["verdicts"]


@pytest.mark.slow
def test_python_m_autograder_grade_stores_and_shows_nothing_of_the_graded_run(tmp_path):
    """Through 'python -m autograder grade lab07_01', do the stored autograded notebook and the feedback page hold
    neither what the graded run printed nor any <script>, while the answer cell keeps its own handed-in text?"""
    students = _attacker(tmp_path / "class" / "mallory.ipynb").parent
    out, root = tmp_path / "out", tmp_path / "course"
    proc = subprocess.run([sys.executable, "-m", "autograder", "grade", LAB.id, "--submissions", str(students),
                           "--out", str(out), "--course", str(root), "--workers", "1"],
                          cwd=REPO, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    (row,) = csv.DictReader((out / "grades.csv").open(encoding="utf-8"))
    assert sum(float(row[c]) for c in LAB.points_by_criterion()) == LAB.auto_points, row
    stored = gradebook.autograded_path(root, LAB, "mallory").read_text(encoding="utf-8")
    _no_leak(stored, "the stored notebook")
    assert OWN in stored and PNG in stored
    _no_leak((out / "feedback" / "mallory.html").read_text(encoding="utf-8"), "the feedback page")
    _no_leak(json.dumps(json.loads((out / "results" / "mallory.json").read_text(encoding="utf-8"))), "the result")


# nbgrader's feedback template loads MathJax with these two tags, whatever the notebook holds.
MATHJAX = (re.compile(r'<script src="https://cdnjs\.cloudflare\.com/ajax/libs/mathjax/[^"<>]*"> </script>'),
           re.compile(r'<script type="text/x-mathjax-config">.*?</script>', re.DOTALL))


@pytest.mark.slow
def test_nbgrader_autograde_stores_and_shows_nothing_of_the_graded_run(tmp_path):
    """Through nbgrader autograde and generate_feedback, do the stored autograded notebook and the feedback HTML hold
    neither what the graded run printed nor any <script> but nbgrader's own MathJax loader, while the answer cell
    keeps its own handed-in text?"""
    root = course.prepare(tmp_path / "course", LAB)
    course.submit(root, "mallory", _attacker(tmp_path / "mallory.ipynb"), LAB)
    course.autograde(root, LAB)
    assert course.scores(root, LAB)["mallory"].autograded == LAB.auto_points
    stored = gradebook.autograded_path(root, LAB, "mallory").read_text(encoding="utf-8")
    _no_leak(stored, "the stored notebook")
    assert OWN in stored and PNG in stored
    page = course.feedback_path(root, "mallory", LAB).read_text(encoding="utf-8")
    assert all(pattern.search(page) for pattern in MATHJAX), "nbgrader's template changed; update MATHJAX"
    for pattern in MATHJAX:
        page = pattern.sub("", page)
    _no_leak(page, "nbgrader's feedback")
    assert OWN in page and "My notes &lt;script&gt;" in page, "the student's own text, shown as text"
