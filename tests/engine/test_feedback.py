"""Feedback pages: points per criterion, why each check failed, the student's own figures, no test code."""

from __future__ import annotations

import base64
import csv
import html
import json
import re
import subprocess
import sys

import nbformat
import pytest

from autograder.core import registry
from autograder.core.assignment import Assignment
from autograder.engine import feedback, quality
from helpers import REPO

LAB = registry.get("lab07_01")
EXT = registry.get("lab07_01_extensions")
HIDDEN = ("BEGIN HIDDEN TESTS", "autograder.", "checks.check_", "inkernel")
SIGNATURE = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR"  # a PNG's signature and first chunk header
PNG = base64.b64encode(SIGNATURE + b"pixels").decode()
OTHER_PNG = base64.b64encode(SIGNATURE + b"another").decode()
FORCE_PNG = base64.b64encode(SIGNATURE + b"force").decode()


def _cell(grade_id: str, *pngs: str, extra: dict | None = None) -> nbformat.NotebookNode:
    cell = nbformat.v4.new_code_cell("pass", metadata={"nbgrader": {"grade_id": grade_id}})
    cell.outputs = [nbformat.v4.new_output("display_data", data={"image/png": png, **(extra or {})}) for png in pngs]
    return cell


def _result(failures: dict[str, str], assignment: Assignment = LAB) -> dict:
    """A stored result of ``assignment`` in which the checks named in ``failures`` failed with those messages."""
    verdicts = {gid: {"passed": gid not in failures, "message": failures.get(gid, ""), "measured": {},
                      "points": 0.0 if gid in failures else pts, "max_points": pts}
                for gid, pts in assignment.cell_points().items()}
    criteria = {c: sum(v["points"] for g, v in verdicts.items() if g.startswith(c + "_"))
                for c in assignment.points_by_criterion()}
    return {"student_id": "sam", "status": "ok", "message": "", "notes": [], "verdicts": verdicts,
            "criteria": criteria, "autograded": sum(criteria.values())}


def _sections(page: str) -> dict[str, str]:
    """h2 heading text -> the HTML up to the next h2."""
    parts = re.split(r"<h2>(.*?)</h2>", page)
    return {parts[i]: parts[i + 1] for i in range(1, len(parts) - 1, 2)}


def test_each_failed_check_shows_its_message_under_its_own_criterion():
    """Does every failed check's measured-vs-allowed message appear in its criterion's section, escaped?"""
    failures = {"control_force": "pad normal forces [12.0, 12.1] N; each must be within 10% of 20.0 N <b>",
                "pick_table": "a finger pad touched the table in 3 of 900 steps; it must never touch it",
                "metrics_span": "contact_span (m) is 0.1 for the box b; it is +0.02 off (allowed ±1e-05)"}
    sections = _sections(feedback.page(LAB, _result(failures), None))
    assert "Gripper Control: 18 / 25" in sections and "Pick Execution: 20 / 25" in sections
    assert html.escape(failures["control_force"]) in sections["Gripper Control: 18 / 25"]
    assert html.escape(failures["pick_table"]) in sections["Pick Execution: 20 / 25"]
    assert html.escape(failures["metrics_span"]) in sections["Quality Evaluation: 15 / 20"]
    assert "20.0 N &lt;b&gt;" in sections["Gripper Control: 18 / 25"], "a message is shown as text, never as HTML"


def test_a_stub_failure_says_what_to_do():
    """Does a check that failed on NotImplementedError tell the student the function is still the stub?"""
    page = feedback.page(LAB, _result({"pick_lift": "execute_pick raised NotImplementedError: "}), None)
    assert "execute_pick raised NotImplementedError" in _sections(page)["Pick Execution: 15 / 25"]
    assert "still the release&#x27;s stub" in _sections(page)["Pick Execution: 15 / 25"]


def test_frames_and_force_plot_come_from_their_own_cells():
    """Are the filmstrip's PNGs shown as frames and pick_forceplot's PNG as the force plot, each in its place?"""
    nb = nbformat.v4.new_notebook(cells=[_cell("scene_render", OTHER_PNG), _cell("pick_filmstrip", PNG),
                                         _cell("pick_forceplot", FORCE_PNG)])
    assert feedback.figures(LAB, nb) == {"frames": [PNG], "force": [FORCE_PNG], "other": [OTHER_PNG]}
    sections = _sections(feedback.page(LAB, _result({}), nb))
    assert PNG in sections["Your grasp frames"] and FORCE_PNG not in sections["Your grasp frames"]
    assert FORCE_PNG in sections["Your grip force"]
    assert OTHER_PNG in sections["Other figures from your notebook"]


def test_without_figures_the_page_says_how_to_get_them():
    """With nothing drawn, does the page say the notebook came without frames or force plot, and show no image?"""
    page = feedback.page(LAB, _result({}), nbformat.v4.new_notebook(cells=[_cell("pick_filmstrip")]))
    assert "handed in without rendered frames" in page and "handed in without a grip-force plot" in page
    assert "<img" not in page


def test_only_real_pngs_are_taken():
    """Is an output that only claims to be a PNG (markup after the signature, or an SVG) left out?"""
    forged = PNG + "'><script>alert(1)</script>"
    nb = nbformat.v4.new_notebook(cells=[_cell("pick_filmstrip", forged, extra={"image/svg+xml": "<svg/>"}),
                                         _cell("pick_forceplot", "not a png")])
    assert feedback.figures(LAB, nb) == {"frames": [], "force": [], "other": []}
    assert "<script>" not in feedback.page(LAB, _result({}), nb)


def test_code_quality_suggestion_is_shown_with_its_comment():
    """Does the page show the Code Quality points in the gradebook and the comment that explains them?"""
    suggestion = quality.suggest(None, LAB)
    result = dict(_result({}), quality={"points": 0.0, "suggested": 0.0, "comment": suggestion.comment, "kept": False})
    sections = _sections(feedback.page(LAB, result, None))
    assert "A suggestion measured on your answer cells" in sections["Code Quality: 0 / 10"]
    assert html.escape(suggestion.comment) in sections["Code Quality: 0 / 10"]
    kept = dict(result, quality={"points": 7.0, "suggested": 0.0, "comment": "Tidy; see me about names.", "kept": True})
    assert "Your instructor&#x27;s grade" in _sections(feedback.page(LAB, kept, None))["Code Quality: 7 / 10"]


# -- what the page takes from the assignment's declaration ------------------------------------


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_totals_titles_and_questions_come_from_the_declaration(assignment):
    """Does each assignment's page head each autograded criterion with its declared title and points, in the rubric's
    order, list each declared cell's question under it, and give the declared autograded total and title?"""
    page = feedback.page(assignment, _result({}, assignment), None)
    auto = f"{assignment.auto_points:g}"
    assert f"Autograded: <b>{auto} / {auto}</b>" in page
    assert f"<title>{html.escape(assignment.title)} feedback: sam</title>" in page
    assert f"<h1>{html.escape(assignment.title)} feedback for sam</h1>" in page
    headings = [f"{c.title}: {c.points:g} / {c.points:g}" for c in assignment.auto_criteria]
    sections = _sections(page)
    assert [h for h in sections if h in headings] == headings, list(sections)
    for cell in assignment.cells:
        criterion = assignment.criterion_of(cell.grade_id)
        section = sections[f"{criterion.title}: {criterion.points:g} / {criterion.points:g}"]
        assert f"<b>{html.escape(cell.question)}</b>" in section, cell.grade_id


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_a_failed_check_costs_its_own_criterion_its_points(assignment):
    """For each assignment, does failing the first check of each criterion lower that criterion's heading by the
    check's points, and show the message there and only there?"""
    points = assignment.cell_points()
    for criterion in assignment.auto_criteria:
        gid = next(g for g in points if g.startswith(criterion.prefix))
        message = f"{gid} measured 1.5, allowed 1.0 <i>"
        sections = _sections(feedback.page(assignment, _result({gid: message}, assignment), None))
        heading = f"{criterion.title}: {criterion.points - points[gid]:g} / {criterion.points:g}"
        assert heading in sections, list(sections)
        assert [h for h, body in sections.items() if html.escape(message) in body] == [heading]


def test_extensions_page_is_out_of_100_without_code_quality_or_force_plot():
    """Does the extensions' page (no hand-graded criterion, no force cells) total 100 and show no Code Quality and
    no grip-force section, while the lab's says its 10 Code Quality points are graded by the instructor?"""
    page = feedback.page(EXT, _result({}, EXT), nbformat.v4.new_notebook(cells=[_cell("pick_forceplot", FORCE_PNG)]))
    assert "Autograded: <b>100 / 100</b>" in page and "/ 100" in page
    assert "Code Quality" not in page and "Your grip force" not in page
    assert "Your grasp frames" in page and "handed in without rendered frames" in page
    assert FORCE_PNG in _sections(page)["Other figures from your notebook"], "not the extensions' force cell"
    lab = feedback.page(LAB, _result({}), None)
    assert "Autograded: <b>90 / 90</b>" in lab and "Code Quality (10 points) is graded by your instructor" in lab
    assert "Code Quality: graded by your instructor" in _sections(lab)


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_figures_are_sorted_by_the_declared_cells(assignment):
    """Are the PNGs of each assignment's declared frame cells its frames, of its force cells its force plot, and of
    any other cell (another assignment's frame cells included) other figures?"""
    others = sorted({g for a in registry.all_assignments() for g in (*a.frame_cells, *a.force_cells)}
                    - {*assignment.frame_cells, *assignment.force_cells})
    nb = nbformat.v4.new_notebook(cells=[*(_cell(g, PNG) for g in assignment.frame_cells[:1]),
                                         *(_cell(g, FORCE_PNG) for g in assignment.force_cells[:1]),
                                         *(_cell(g, OTHER_PNG) for g in others[:1])])
    assert assignment.frame_cells and others
    assert feedback.figures(assignment, nb) == {"frames": [PNG], "force": [FORCE_PNG] if assignment.force_cells else [],
                                                "other": [OTHER_PNG]}


# -- the demo class, graded end to end -------------------------------------------------------


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """The output folder of 'python -m autograder demo' (students run their notebooks, then the sandbox grades)."""
    out = tmp_path_factory.mktemp("feedback") / "demo"
    proc = subprocess.run([sys.executable, "-m", "autograder", "demo", "--out", str(out)], cwd=REPO,
                          capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out


@pytest.mark.slow
def test_top_grasp_only_feedback_shows_20_points_and_explains_the_rest(demo):
    """Does bob's page (only the top grasp right) show exactly 20 autograded points and every failed check's message?"""
    page = (demo / "feedback" / "bob_top_grasp_only.html").read_text(encoding="utf-8")
    result = json.loads((demo / "results" / "bob_top_grasp_only.json").read_text(encoding="utf-8"))
    assert "Autograded: <b>20 / 90</b>" in page
    sections = _sections(page)
    headings = {"pose": "Grasp Pose Generation: 20 / 20", "control": "Gripper Control: 0 / 25",
                "pick": "Pick Execution: 0 / 25", "metrics": "Quality Evaluation: 0 / 20"}
    assert set(headings.values()) <= set(sections), list(sections)
    failed = {gid: v for gid, v in result["verdicts"].items() if not v["passed"]}
    assert {gid.split("_")[0] for gid in failed} == {"control", "pick", "metrics"}
    for gid, verdict in failed.items():
        assert verdict["message"], gid
        assert html.escape(verdict["message"]) in sections[headings[gid.split("_")[0]]], gid


@pytest.mark.slow
def test_top_grasp_only_feedback_shows_images_and_code_quality(demo):
    """Does bob's page show the frames he handed in and his Code Quality suggestion with its comment?"""
    page = (demo / "feedback" / "bob_top_grasp_only.html").read_text(encoding="utf-8")
    handed_in = nbformat.read(demo / "handed-in" / "bob_top_grasp_only.ipynb", as_version=4)
    shown = re.findall(r"data:image/png;base64,([A-Za-z0-9+/=]+)", page)
    assert shown and shown == [p for pngs in feedback.figures(LAB, handed_in).values() for p in pngs]
    assert feedback.figures(LAB, handed_in)["frames"], "the top grasp's own frame (pose_render) is drawn"
    result = json.loads((demo / "results" / "bob_top_grasp_only.json").read_text(encoding="utf-8"))
    suggestion = quality.suggest(handed_in, LAB, earned=result["criteria"])
    assert suggestion.points <= 2, suggestion.comment
    assert f"Code Quality: {suggestion.points:g} / 10" in page and html.escape(suggestion.comment) in page


@pytest.mark.slow
def test_every_page_shows_its_force_plot_and_no_hidden_test_source(demo):
    """Does each page carry exactly its student's handed-in force plot, and none of the hidden tests' source?"""
    pages = sorted((demo / "feedback").glob("*.html"))
    assert len(pages) == 5
    for path in pages:
        page = path.read_text(encoding="utf-8")
        for secret in HIDDEN:
            assert secret not in page, (path.name, secret)
        handed_in = nbformat.read(demo / "handed-in" / f"{path.stem}.ipynb", as_version=4)
        force = feedback.figures(LAB, handed_in)["force"]
        section = _sections(page)["Your grip force"]
        assert re.findall(r"base64,([A-Za-z0-9+/=]+)", section) == force, path.name


@pytest.mark.slow
def test_grades_csv_holds_the_code_quality_in_the_gradebook(demo):
    """Does grades.csv carry each student's suggested Code Quality, counted in the total?"""
    rows = {r["student_id"]: r for r in csv.DictReader((demo / "grades.csv").open(encoding="utf-8"))}
    for student, row in rows.items():
        handed_in = nbformat.read(demo / "handed-in" / f"{student}.ipynb", as_version=4)
        earned = {c: float(row[c]) for c in LAB.points_by_criterion()}  # what this grading gave each criterion
        assert float(row["quality"]) == quality.suggest(handed_in, LAB, earned=earned).points, student
        auto = sum(float(row[c]) for c in LAB.points_by_criterion())
        assert float(row["total"]) == auto + float(row["quality"]), student
    assert rows["alice_perfect"]["quality"] == "10"
