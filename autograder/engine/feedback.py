"""Feedback pages: what passed and failed, with the measured values, and the student's own figures.

The page is built from the verdicts, the Code Quality grade and the images in the notebook the
student handed in (graded runs draw nothing; the grasp frames and the grip-force plot are the
student's own, from their last run). Each failed check shows its judge's message, which says
what was measured against what is allowed. Only real PNG images are taken, and every text on
the page (messages, notes, the Code Quality comment) is HTML-escaped: nothing on it can run. The
page contains no test code, hidden or not, and nothing the graded run printed.
"""

from __future__ import annotations

import html
from pathlib import Path

import nbformat

from autograder.core.assignment import Assignment, Criterion
from autograder.core.cells import grade_id
from autograder.core.versions import describe
from autograder.engine import outputs

FIGURE_LIMITS = {"frames": 6, "force": 2, "other": 4}
STUB_HINT = "This function is still the release's stub: replace raise NotImplementedError() with your code."


def _cell_pngs(cell) -> list[str]:
    """The PNG outputs of one cell, base64 (:func:`autograder.engine.outputs.is_png`); nothing else is taken."""
    found = []
    for output in cell.get("outputs", []):
        data = output.get("data", {}) if isinstance(output, dict) else {}
        png = data.get("image/png") if isinstance(data, dict) else None
        if outputs.is_png(png):
            found.append("".join(png).replace("\n", ""))
    return found


def figures(assignment: Assignment, nb: nbformat.NotebookNode | None) -> dict[str, list[str]]:
    """The notebook's PNG figures, base64, sorted into ``frames``, ``force`` and ``other``.

    Frames come from the cells that draw the student's grasp (the assignment's ``frame_cells``),
    the force plot from its ``force_cells``, and every other PNG output is ``other``; each kind is
    capped at ``FIGURE_LIMITS``.
    """
    found: dict[str, list[str]] = {kind: [] for kind in FIGURE_LIMITS}
    for cell in nb.cells if nb is not None else []:
        gid = grade_id(cell)
        kind = "frames" if gid in assignment.frame_cells else "force" if gid in assignment.force_cells else "other"
        found[kind] += _cell_pngs(cell)
    return {kind: pngs[:FIGURE_LIMITS[kind]] for kind, pngs in found.items()}


def _section(cells: tuple[str, ...], heading: str, images: str, what: str) -> str:
    """A figure section of the page, when the assignment has cells that draw it."""
    if not cells:
        return ""
    missing = f"<p>Your notebook was handed in without {what}; run all cells before you hand it in.</p>"
    return f"<h2>{heading}</h2><p>From the notebook you handed in.</p>\n{images or missing}"


def _img(png: str, alt: str) -> str:
    return f"<img alt='{alt}' src='data:image/png;base64,{png}'>"


def _criterion(assignment: Assignment, criterion: Criterion, result: dict) -> list[str]:
    """The heading and one line per check of ``criterion``; each failed check says what was measured."""
    esc = html.escape
    rows = [f"<h2>{esc(criterion.title)}: {result['criteria'][criterion.name]:g} / {criterion.points:g}</h2><ul>"]
    questions = {c.grade_id: c.question for c in assignment.cells}
    cells = [(gid, v) for gid, v in result["verdicts"].items() if gid.startswith(criterion.prefix)]
    for gid, verdict in cells:
        mark = "passed" if verdict["passed"] else "failed"
        why = verdict.get("message") or "this check failed without recording why"
        hint = f"<br><span class='hint'>{esc(STUB_HINT)}</span>" if "NotImplementedError" in why else ""
        detail = "" if verdict["passed"] else f"<br><span class='why'>{esc(why)}</span>{hint}"
        rows.append(f"<li class='{mark}'><b>{esc(questions.get(gid, gid))}</b> "
                    f"({verdict['points']:g} of {verdict['max_points']:g} points): {mark}{detail}</li>")
    if not cells:
        rows.append("<li>no tests</li>")
    rows.append("</ul>")
    return rows


def _quality(result: dict, points: float) -> str:
    """The Code Quality section: the score in the gradebook and its comment (nothing if the rubric has none)."""
    grade = result.get("quality")
    if not points:
        return ""
    if not grade:
        return "<h2>Code Quality: graded by your instructor</h2>"
    note = ("Your instructor's grade" if grade.get("kept")
            else "A suggestion measured on your answer cells; your instructor reviews it and may change it")
    return (f"<h2>Code Quality: {grade['points']:g} / {points:g}</h2><p>{html.escape(note)}.</p>"
            f"<pre class='quality'>{html.escape(grade.get('comment') or '')}</pre>")


def _graded_with(result: dict) -> str:
    """The page's last line: the versions that computed these grades (they are physics), if the result has them."""
    versions = result.get("graded_with")
    return f"<p class='versions'>Graded with {html.escape(describe(versions))}.</p>" if versions else ""


def page(assignment: Assignment, result: dict, notebook: nbformat.NotebookNode | None) -> str:
    """The feedback HTML of one graded student of ``assignment`` (``result`` as the batch grader stores it)."""
    esc = html.escape
    rows = [row for criterion in assignment.auto_criteria for row in _criterion(assignment, criterion, result)]
    manual = sum(c.points for c in assignment.manual_criteria)
    notes = "".join(f"<li>{esc(n)}</li>" for n in result.get("notes", []))
    figs = figures(assignment, notebook)
    frames = "".join(_img(png, "your grasp frames") for png in figs["frames"])
    force = "".join(_img(png, "your grip force against time") for png in figs["force"])
    other = "".join(_img(png, "a figure from your notebook") for png in figs["other"])
    status = "" if result["status"] == "ok" else f"<p class='status'>{esc(result['message'])}</p>"
    quality_line = ("" if not manual
                    else f" Code Quality: <b>{result['quality']['points']:g} / {manual:g}</b> (see below)."
                    if result.get("quality") else f" Code Quality ({manual:g} points) is graded by your instructor.")
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>{esc(assignment.title)} feedback: {esc(result['student_id'])}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}} .passed{{color:#185c18}}
.failed{{color:#8a1c1c}} .why{{color:#333}} img{{max-width:100%;margin:.5em 0}} .status{{background:#fde;padding:.5em}}
pre.quality{{white-space:pre-wrap;background:#f4f4f4;padding:.5em}}
</style></head><body>
<h1>{esc(assignment.title)} feedback for {esc(result['student_id'])}</h1>
<p>Autograded: <b>{result['autograded']:g} / {assignment.auto_points:g}</b>.{quality_line}</p>
{status}{f'<h2>Notes</h2><ul>{notes}</ul>' if notes else ''}
{''.join(rows)}
{_quality(result, manual)}
{_section(assignment.frame_cells, "Your grasp frames", frames, "rendered frames")}
{_section(assignment.force_cells, "Your grip force", force, "a grip-force plot")}
{f'<h2>Other figures from your notebook</h2>{other}' if other else ''}
{_graded_with(result)}
</body></html>
"""


def write(assignment: Assignment, result: dict, notebook: nbformat.NotebookNode | None, path: Path) -> Path:
    """Write the feedback page of ``result`` to ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page(assignment, result, notebook), encoding="utf-8")
    return path
