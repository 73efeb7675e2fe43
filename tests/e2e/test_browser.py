"""The course in a real browser: a student runs the lab in JupyterLab, an instructor grades in formgrader.

Headless Debian Chromium drives JupyterLab 4 on localhost. Screenshots go to the session's
``browser-artifacts`` folder; with ``GRASPLAB_UPDATE_DOCS=1`` the student notebook's and one feedback
page's also replace the README's in ``docs/`` (a test run never changes a tracked file otherwise).
Run alone with ``python -m pytest -m browser``.
"""

from __future__ import annotations

import csv
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Iterator
from contextlib import ExitStack
from pathlib import Path
from typing import NamedTuple

import nbformat
import pytest

from autograder.core import registry
from autograder.engine import course, report
from autograder.engine.gradebook import db_url
from browser_support import (
    chromium,
    chromium_installed,  # noqa: F401  (fails every test here when Chromium is missing)
    jupyter_lab,
    save_png,
    wait_for,
)
from helpers import REPO

LAB = registry.get("lab07_01")
NOTEBOOK, RELEASE, SUBMISSIONS = LAB.notebook, LAB.release, LAB.demo_dir

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.timeout(3600)]

SELF_CHECKS = ("pose_selfcheck", "control_selfcheck", "pick_selfcheck", "metrics_selfcheck", "side_selfcheck",
               "slip_check")
# The function whose stub each self-check of the blank release reaches first.
STUB_REACHED = {"pose_selfcheck": "generate_top_grasp", "control_selfcheck": "GripperController.move_to_pose",
                "pick_selfcheck": "generate_top_grasp", "metrics_selfcheck": "evaluate_grasp_quality",
                "side_selfcheck": "generate_side_grasp", "slip_check": "required_grip_force"}
FRAME_CELLS = ("pose_render", "pick_filmstrip", "side_filmstrip")  # each draws the student's own grasp
QUALITY = "quality_code"
GRADED = ("alice_perfect", "bob_top_grasp_only")
RUN_TIMEOUT = 1200.0  # s for a whole notebook: OSMesa renders on a shared 2-core machine
PAGE_TIMEOUT = 300.0  # s for a page to load or answer one action: a bound for a hang, not a speed


def _update_docs(shot, name: str) -> None:
    """Replace the README's screenshot ``docs/<name>`` with ``shot``, when GRASPLAB_UPDATE_DOCS=1 asks for it."""
    if os.environ.get("GRASPLAB_UPDATE_DOCS") == "1":
        shutil.copyfile(shot, REPO / "docs" / name)


@pytest.fixture(scope="module")
def artifacts(tmp_path_factory) -> Path:
    """Where the browser tests leave their screenshots: ``$GRASPLAB_BROWSER_ARTIFACTS``, or the session's tmp."""
    chosen = os.environ.get("GRASPLAB_BROWSER_ARTIFACTS")
    path = Path(chosen) if chosen else tmp_path_factory.getbasetemp() / "browser-artifacts"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _grade_ids(path: Path) -> list[str]:
    nb = nbformat.read(path, as_version=4)
    return [c.metadata.get("nbgrader", {}).get("grade_id", "") for c in nb.cells]


def _student_folder(folder: Path, solved: bool) -> Path:
    """The release folder as a student unpacks it, with the notebook solved from the reference or untouched."""
    folder.mkdir(parents=True)
    for item in RELEASE.parent.iterdir():
        shutil.copy(item, folder / item.name)
    if solved:
        LAB.write_submission(None, folder / NOTEBOOK)
    return folder


@pytest.fixture
def student_lab(tmp_path) -> Iterator:
    """A factory: (JupyterLab, Chromium) serving a student folder; both are stopped after the test."""
    with ExitStack() as stack:
        def start(solved: bool):
            folder = _student_folder(tmp_path / "student", solved)
            # A student's kernel sees the installed grasplab, never the instructor's autograder or secret.
            lab = stack.enter_context(jupyter_lab(folder, tmp_path / "lab-state",
                                                  drop_env=("PYTHONPATH", "GRASPLAB_COURSE_SECRET")))
            driver = stack.enter_context(chromium(tmp_path / "chromium-profile", height=1300))
            return folder, lab, driver

        yield start


def test_solved_notebook_runs_in_jupyterlab_with_frames_and_passing_self_checks(student_lab, artifacts):
    """Run All in JupyterLab on a solved copy: do the grasp frames show as images and every self-check pass?"""
    from lab_page import hide_left_sidebar, open_notebook, run_and_wait, save, scroll_to

    folder, lab, driver = student_lab(solved=True)
    ids = _grade_ids(folder / NOTEBOOK)
    open_notebook(driver, lab.url(f"lab/tree/{NOTEBOOK}"), len(ids))
    try:
        state = run_and_wait(driver, "Run", "runmenu:run-all", timeout=RUN_TIMEOUT)
        save(driver)
    finally:
        save_png(driver.get_screenshot_as_png(), artifacts / "student-notebook-end.png")

    unrun = [ids[i] or f"cell {i}" for i, c in enumerate(state) if c.code and c.count is None]
    assert not unrun, f"Run All left these code cells unrun: {unrun}"
    assert sum(c.images for c in state) >= 4, "the scene, the grasp frames and both filmstrips should show as <img>"
    for name in FRAME_CELLS:
        assert state[ids.index(name)].images >= 1, f"{name} shows no image"
    for name in SELF_CHECKS:
        cell = state[ids.index(name)]
        assert cell.errors == () and "Self-check passed" in cell.text, f"{name} shows: {cell.text}"
    saved = nbformat.read(folder / NOTEBOOK, as_version=4)  # what the student hands in
    for name in SELF_CHECKS:
        outputs = saved.cells[ids.index(name)].outputs
        assert not [o for o in outputs if o.output_type == "error"], f"{name} saved with an error"
    assert sum("image/png" in o.get("data", {}) for c in saved.cells for o in c.get("outputs", [])) >= 4

    hide_left_sidebar(driver)
    scroll_to(driver, ids.index("pick_filmstrip"), outputs=True)
    png = driver.get_screenshot_as_png()
    shot = save_png(png, artifacts / "student-notebook.png")
    arrows = _force_colour_pixels(png)
    assert arrows > 200, f"the filmstrip on screen shows {arrows} pixels of the contact-force colour, no forces"
    _update_docs(shot, "student-notebook.png")


def _force_colour_pixels(png: bytes, tolerance: float = 60.0) -> int:
    """Pixels of a screenshot within ``tolerance`` (RGB distance, 0..255) of the scene's contact-force colour."""
    import io

    import numpy as np
    from PIL import Image

    from grasplab.scene import load_scene

    model, _ = load_scene()
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)
    target = 255.0 * np.asarray(model.vis.rgba.contactforce[:3], dtype=float)
    return int(np.count_nonzero(np.linalg.norm(image - target, axis=-1) < tolerance))


def _first_unrun(state, after: int) -> int | None:
    return next((i for i, c in enumerate(state) if i > after and c.code and c.count is None), None)


def test_blank_release_shows_each_self_check_failing_with_a_short_message(student_lab, artifacts):
    """Run past each error on the untouched release: does each self-check fail briefly, pointing at the stub?"""
    from lab_page import cells, open_notebook, run_and_wait, scroll_to, select_cell

    folder, lab, driver = student_lab(solved=False)
    ids = _grade_ids(folder / NOTEBOOK)
    open_notebook(driver, lab.url(f"lab/tree/{NOTEBOOK}"), len(ids))
    # Run All stops at the first error; like a student, carry on from the next cell until all have run.
    start = _first_unrun(cells(driver), -1)
    try:
        for _ in range(len(ids)):
            if start is None:
                break
            select_cell(driver, start)
            state = run_and_wait(driver, "Run", "notebook:run-all-below", timeout=RUN_TIMEOUT)
            start = _first_unrun(state, start)
    finally:
        save_png(driver.get_screenshot_as_png(), artifacts / "release-notebook-end.png")
    assert start is None, "some cells never ran"

    state = cells(driver)
    assert not state[ids.index("setup_imports")].errors and not state[ids.index("setup_scene")].errors
    for name in SELF_CHECKS:
        shown = "\n".join(state[ids.index(name)].errors)
        assert "NotImplementedError" in shown, f"{name} shows: {shown}"
        assert f"in {STUB_REACHED[name]}" in shown and "# YOUR CODE HERE" in shown, \
            f"{name}'s error should point at the stub to fill in: {shown}"
        frames = re.findall(r"^Cell In\[\d+\], line \d+", shown, flags=re.MULTILINE)
        assert 1 <= len(frames) <= 3 and len(shown.splitlines()) <= 40, f"{name} shows a traceback wall:\n{shown}"
        assert "site-packages" not in shown, f"{name}'s traceback descends into library code:\n{shown}"
    scroll_to(driver, ids.index("pose_selfcheck"))
    save_png(driver.get_screenshot_as_png(), artifacts / "release-self-check.png")


# ---------------------------------------------------------------- formgrader


class GradedClass(NamedTuple):
    """A class graded by ``python -m autograder grade``: its submissions, grade output and course."""

    submissions: Path
    out: Path
    root: Path

    def grade(self, *options: str) -> None:
        """Run the grade command on this class (again), e.g. with ``--force``."""
        proc = subprocess.run([sys.executable, "-m", "autograder", "grade", "lab07_01",
                               "--submissions", str(self.submissions), "--out", str(self.out),
                               "--course", str(self.root), "--workers", "2", *options],
                              cwd=REPO, capture_output=True, text=True, timeout=1200)
        assert proc.returncode == 0, proc.stdout + proc.stderr

    def grades_csv(self) -> dict[str, dict[str, str]]:
        """``OUT/grades.csv`` as student id -> row."""
        with (self.out / "grades.csv").open(newline="", encoding="utf-8") as f:
            return {row["student_id"]: row for row in csv.DictReader(f)}


@pytest.fixture(scope="module")
def graded_class(tmp_path_factory) -> GradedClass:
    """Two demo students graded by ``python -m autograder grade``, which also suggests their Code Quality.

    Like a real class, the students run their notebooks before handing them in, so that their
    feedback can show their own frames. The course sits below JupyterLab's root, as formgrader
    needs.
    """
    from autograder.__main__ import run_like_a_student

    base = tmp_path_factory.mktemp("formgrader")
    submissions = base / "submissions"
    submissions.mkdir()
    for student in GRADED:
        ran = run_like_a_student(LAB, nbformat.read(SUBMISSIONS / f"{student}.ipynb", as_version=4))
        nbformat.write(ran, submissions / f"{student}.ipynb")
    graded = GradedClass(submissions, base / "out", base / "site" / "course")
    graded.grade()
    return graded


def _quality_grade(root: Path, student: str) -> tuple[float | None, str | None, str]:
    """(manual score, manual comment, submission notebook id) of ``student``'s Code Quality cell."""
    from nbgrader.api import Gradebook

    notebook = LAB.notebook_id
    with Gradebook(db_url(root)) as gb:
        grade = gb.find_grade(QUALITY, notebook, "lab07_01", student)
        comment = gb.find_comment(QUALITY, notebook, "lab07_01", student)
        return grade.manual_score, comment.manual_comment, gb.find_submission_notebook(notebook, "lab07_01",
                                                                                      student).id


def _exported(root: Path, path: Path) -> dict[str, dict[str, str]]:
    """``nbgrader export`` of the course, as student id -> row."""
    course.nbgrader(root, "export", "--to", str(path))
    with path.open(newline="", encoding="utf-8") as f:
        return {row["student_id"]: row for row in csv.DictReader(f)}


def _offline_mathjax(message: str) -> bool:
    """Is this console error formgrader failing to load MathJax from its CDN (its page hard-codes the URL)?

    Offline, formgrader's page script stops after loading the grades and comments: the score
    boxes still save on change, but its keyboard shortcuts are not set up.
    """
    return "cdnjs.cloudflare.com/ajax/libs/mathjax" in message or "MathJax is not defined" in message


def test_formgrader_shows_code_quality_and_saves_a_manual_score(graded_class, tmp_path, artifacts):
    """In formgrader, does Code Quality show the suggested score, and does a typed score reach every export?"""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    root = graded_class.root
    student = "bob_top_grasp_only"
    before, comment, submission_id = _quality_grade(root, student)
    assert before is not None and comment, "the grade command should write a suggested Code Quality with a comment"
    assert float(graded_class.grades_csv()[student]["quality"]) == before
    new_score = 7.0 if before != 7.0 else 6.0
    with jupyter_lab(root.parent, tmp_path / "lab-state", cwd=REPO, env={"GRASPLAB_COURSE_ROOT": str(root)}) as lab, \
            chromium(tmp_path / "chromium-profile", height=1100) as driver:
        lab.log_in(driver)
        driver.get_log("browser")  # from here on, only formgrader's own messages
        driver.get(lab.address(f"formgrader/submissions/{submission_id}/"))
        wait_for(lambda: driver.execute_script(
            "return window.formgrader && formgrader.grades.loaded && formgrader.comments.loaded"),
            timeout=PAGE_TIMEOUT, what="formgrader to load the submission's grades and comments")
        page_errors = [e["message"] for e in driver.get_log("browser")
                       if e["level"] == "SEVERE" and not _offline_mathjax(e["message"])]
        assert page_errors == [], f"formgrader's page reported errors: {page_errors}"
        box = driver.find_element(By.ID, QUALITY)
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", box)
        shown = box.get_attribute("value")
        assert shown and float(shown) == before, f"formgrader shows {shown!r}, the gradebook holds {before}"
        assert driver.find_element(By.ID, f"{QUALITY}-comment").get_attribute("value") == comment
        save_png(driver.get_screenshot_as_png(), artifacts / "formgrader-before.png")

        box.click()
        box.send_keys(Keys.CONTROL, "a")
        box.send_keys(f"{new_score:g}", Keys.TAB)  # leaving the box saves it
        wait_for(lambda: _quality_grade(root, student)[0] == new_score, timeout=PAGE_TIMEOUT,
                 what=f"the gradebook to hold Code Quality {new_score:g}")
        assert float(box.get_attribute("value")) == new_score
        save_png(driver.get_screenshot_as_png(), artifacts / "formgrader.png")

    scores = course.scores(root, LAB)
    assert scores[student].quality == new_score and scores[student].autograded == 20
    with report.write_csv(LAB, scores.values(), tmp_path / "grades.csv").open(newline="", encoding="utf-8") as f:
        written = {row["student_id"]: row for row in csv.DictReader(f)}
    assert float(written[student]["quality"]) == new_score and float(written[student]["total"]) == 20 + new_score
    exported = _exported(root, tmp_path / "export.csv")
    assert float(exported[student]["score"]) == 20 + new_score
    assert float(exported["alice_perfect"]["score"]) == 90 + (_quality_grade(root, "alice_perfect")[0] or 0)
    # A regrade keeps the instructor's score and writes it to the grade command's grades.csv.
    graded_class.grade("--force")
    assert _quality_grade(root, student)[0] == new_score
    row = graded_class.grades_csv()[student]
    assert float(row["quality"]) == new_score and float(row["total"]) == 20 + new_score, row


def test_feedback_page_renders_in_chromium(graded_class, tmp_path, artifacts):
    """Opened in Chromium, does a student's feedback page show their points and their grasp frames?"""
    from selenium.webdriver.common.by import By

    page = graded_class.out / "feedback" / "bob_top_grasp_only.html"
    with chromium(tmp_path / "chromium-profile", width=1100, height=1000) as driver:
        driver.get(page.as_uri())
        body = wait_for(lambda: driver.find_element(By.TAG_NAME, "body").text, timeout=PAGE_TIMEOUT,
                        what="the feedback page")
        images = wait_for(lambda: [i for i in driver.find_elements(By.TAG_NAME, "img")
                                   if driver.execute_script("return arguments[0].complete && "
                                                            "arguments[0].naturalWidth > 0", i)],
                          timeout=PAGE_TIMEOUT, what="the feedback's frames to load")
        # The whole page in one picture, up to a height a README can show.
        height = driver.execute_script("return document.documentElement.scrollHeight")
        driver.set_window_size(1100, min(int(height) + 150, 4000))
        shot = save_png(driver.get_screenshot_as_png(), artifacts / "feedback.png")
    assert "feedback for bob_top_grasp_only" in body and "Autograded: 20 / 90" in body, body[:500]
    assert images, "the feedback should show the student's own frames"
    _update_docs(shot, "feedback.png")


def test_feedback_frames_are_close_ups_with_contact_forces(graded_class, tmp_path, artifacts):
    """On the feedback page of a student whose pick works, do the grasp frames show on screen as close-ups, with
    the contact-force arrows in their colour?"""
    from selenium.webdriver.common.by import By

    page = graded_class.out / "feedback" / "alice_perfect.html"
    with chromium(tmp_path / "chromium-profile", width=1100, height=1000) as driver:
        driver.get(page.as_uri())
        frames = wait_for(lambda: [i for i in driver.find_elements(By.CSS_SELECTOR, "img[alt='your grasp frames']")
                                   if driver.execute_script("return arguments[0].complete && "
                                                            "arguments[0].naturalWidth > 0", i)],
                          timeout=PAGE_TIMEOUT, what="the feedback's grasp frames to load")
        assert len(frames) >= 2, "the feedback should show the pick's and the side grasp's filmstrips"
        driver.execute_script("arguments[0].scrollIntoView({block: 'start'})", frames[1])
        png = driver.get_screenshot_as_png()
        shot = save_png(png, artifacts / "feedback-closeup.png")
    arrows = _force_colour_pixels(png)
    assert arrows > 200, f"the feedback's filmstrip on screen shows {arrows} pixels of the contact-force colour"
    _update_docs(shot, "feedback-closeup.png")
