"""Feedback pages: what passed and failed, with the measured values, and the student's own frames.

The page is built from verdicts and the images in the notebook the student handed in (graded
runs draw nothing; frames are the student's own, from their last run). Only real PNG images are
taken. The page contains no test code, hidden or not.
"""

from __future__ import annotations

import html
import re
from pathlib import Path

import nbformat

from autograder.mutants import CRITERIA

TITLES = {"pose": "Grasp Pose Generation", "control": "Gripper Control", "pick": "Pick Execution",
          "metrics": "Quality Evaluation", "quality": "Code Quality"}
QUESTIONS = {
    "pose_position": "pre-grasp and grasp positions", "pose_orientation": "both poses point straight down",
    "pose_width": "opening = x-extent + 1 cm", "control_reach": "move_to_pose reaches poses and reports truthfully",
    "control_width": "set_gripper_width and get_width", "control_force": "grip force within 10 % of the command",
    "pick_lift": "lifts the object 5 cm and says so", "pick_hold": "still held 1 s later",
    "pick_contacts": "held between both fingers", "pick_table": "fingers never touch the table",
    "metrics_contacts": "counts and locates only grasp contacts", "metrics_force": "total_force",
    "metrics_span": "contact_span", "metrics_score": "quality_score",
}


BASE64 = re.compile(r"[A-Za-z0-9+/]+={0,2}")
PNG_MAGIC = "iVBORw0KGgo"  # base64 of the PNG signature


def _images(nb: nbformat.NotebookNode | None, limit: int = 6) -> list[str]:
    """Up to ``limit`` PNG frames from the notebook's outputs, base64; anything that is not a PNG is left out."""
    if nb is None:
        return []
    found = []
    for cell in nb.cells:
        for output in cell.get("outputs", []):
            data = output.get("data", {}) if isinstance(output, dict) else {}
            png = str(data.get("image/png", "")).replace("\n", "")
            if png.startswith(PNG_MAGIC) and BASE64.fullmatch(png):
                found.append(png)
    return found[:limit]


def page(result: dict, notebook: nbformat.NotebookNode | None) -> str:
    """The feedback HTML of one graded student (``result`` as the batch grader stores it)."""
    esc = html.escape
    rows = []
    for criterion, maximum in CRITERIA.items():
        cells = [v for gid, v in result["verdicts"].items() if gid.startswith(criterion + "_")]
        rows.append(f"<h2>{esc(TITLES[criterion])}: {result['criteria'][criterion]:g} / {maximum}</h2><ul>")
        for gid, verdict in result["verdicts"].items():
            if not gid.startswith(criterion + "_"):
                continue
            mark = "passed" if verdict["passed"] else "failed"
            detail = "" if verdict["passed"] else f"<br><span class='why'>{esc(verdict['message'])}</span>"
            rows.append(f"<li class='{mark}'><b>{esc(QUESTIONS.get(gid, gid))}</b> "
                        f"({verdict['points']:g} of {verdict['max_points']:g} points): {mark}{detail}</li>")
        if not cells:
            rows.append("<li>no tests</li>")
        rows.append("</ul>")
    notes = "".join(f"<li>{esc(n)}</li>" for n in result.get("notes", []))
    frames = "".join(f"<img alt='your frame' src='data:image/png;base64,{png}'>" for png in _images(notebook))
    status = "" if result["status"] == "ok" else f"<p class='status'>{esc(result['message'])}</p>"
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>Lab 07-01 feedback: {esc(result['student_id'])}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}} .passed{{color:#185c18}}
.failed{{color:#8a1c1c}} .why{{color:#333}} img{{max-width:100%;margin:.5em 0}} .status{{background:#fde;padding:.5em}}
</style></head><body>
<h1>Lab 07-01 feedback for {esc(result['student_id'])}</h1>
<p>Autograded: <b>{result['autograded']:g} / 90</b>. Code Quality (10 points) is graded by your instructor.</p>
{status}{f'<h2>Notes</h2><ul>{notes}</ul>' if notes else ''}
{''.join(rows)}
<h2>Your frames</h2><p>From the notebook you handed in.</p>
{frames or '<p>Your notebook was handed in without rendered frames; run all cells before you hand it in.</p>'}
</body></html>
"""


def write(result: dict, notebook: nbformat.NotebookNode | None, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page(result, notebook), encoding="utf-8")
    return path
