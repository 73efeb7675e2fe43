"""autograder.engine.nbgrader_grade: nbgrader's Autograde converter grading through the sandboxed, judged pipeline."""

from __future__ import annotations

import io
import logging
import os
import subprocess
import sys

import nbformat
import pytest
from nbgrader.utils import determine_grade

from autograder.core import registry
from autograder.engine import course
from autograder.engine.nbgrader_grade import SandboxedGrade, apply_verdicts, verdict_outputs
from helpers import REPO

LAB = registry.get("lab07_01")


def _result(passed: dict[str, bool]) -> dict:
    return {"verdicts": {gid: {"passed": ok, "message": "" if ok else f"{gid} measured 3 mm, allowed 1 mm"}
                         for gid, ok in passed.items()}}


def test_a_passed_verdict_leaves_the_cell_silent_and_a_failed_one_raises_its_message():
    """Is a passed cell given no output, and a failed one exactly one AssertionError with the judge's message?"""
    assert verdict_outputs({"passed": True, "message": ""}) == []
    (error,) = verdict_outputs({"passed": False, "message": "width is 5 mm off (allowed 1 mm)"})
    assert error.output_type == "error" and error.ename == "AssertionError"
    assert error.evalue == "width is 5 mm off (allowed 1 mm)"


def test_nbgrader_scores_the_verdicts_as_the_judge_decided():
    """After apply_verdicts, does nbgrader's determine_grade give passed cells full points and failed ones 0?"""
    nb = nbformat.read(LAB.source, as_version=4)
    gids = [c.grade_id for c in LAB.cells]
    passed = {gid: i % 2 == 0 for i, gid in enumerate(gids)}
    for cell in nb.cells:  # outputs that must not survive
        if cell.cell_type == "code":
            cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text="printed while graded")]
    apply_verdicts(LAB, nb, _result(passed))
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if cell.cell_type == "code" and meta.get("grade"):
            score, maximum = determine_grade(cell)
            assert score == (maximum if passed[meta["grade_id"]] else 0.0), meta["grade_id"]
        elif cell.cell_type == "code":
            assert cell.outputs == []


def test_the_installed_configuration_replaces_nbgraders_execute():
    """Does nbgrader_config.py put SandboxedGrade in the Autograde pipeline, and nbgrader's Execute nowhere in it?"""
    from traitlets.config.loader import PyFileConfigLoader

    config = PyFileConfigLoader("nbgrader_config.py", path=str(REPO)).load_config()
    pipeline = config.Autograde.autograde_preprocessors
    assert pipeline[0] is SandboxedGrade
    assert all(p.__name__ != "Execute" for p in pipeline)
    assert "SaveAutoGrades" in [p.__name__ for p in pipeline]


def test_the_in_kernel_flag_brings_back_nbgraders_execute_and_says_so():
    """With GRASPLAB_IN_KERNEL_CHECKS=1, does the configuration leave nbgrader's own pipeline and warn on stderr?"""
    code = ("from traitlets.config.loader import PyFileConfigLoader; "
            "c = PyFileConfigLoader('nbgrader_config.py', path='.').load_config(); "
            "print('autograde_preprocessors' in c.Autograde)")
    env = dict(os.environ, GRASPLAB_IN_KERNEL_CHECKS="1")
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True)
    assert proc.stdout.strip() == "False", proc.stderr
    assert "unsandboxed" in proc.stderr and "never to grade a class" in proc.stderr


@pytest.mark.slow
def test_formgraders_autograde_button_grades_in_the_sandbox(tmp_path, monkeypatch):
    """Does the API behind formgrader's Autograde button grade through SandboxedGrade, verdicts only stored?"""
    from nbgrader.apps import NbGraderAPI
    from nbgrader.coursedir import CourseDirectory
    from traitlets.config.loader import PyFileConfigLoader

    root = course.prepare(tmp_path / "course", LAB)
    mutant = LAB.mutants[0]
    course.submit(root, mutant.name, LAB.write_submission(mutant, tmp_path / "m.ipynb"), LAB)
    monkeypatch.setenv("GRASPLAB_COURSE_ROOT", str(root))
    config = PyFileConfigLoader("nbgrader_config.py", path=str(REPO)).load_config()
    api = NbGraderAPI(coursedir=CourseDirectory(config=config), config=config)
    outcome = api.autograde(LAB.id, mutant.name)
    assert outcome["success"], outcome.get("error")
    scores = course.scores(root, LAB)[mutant.name]
    assert scores.criteria == LAB.expected_scores(mutant)
    nb = nbformat.read(root / "autograded" / mutant.name / LAB.id / LAB.notebook, as_version=4)
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert outputs and all(o.output_type == "error" for o in outputs)


def test_nbgraders_log_level_shows_or_hides_the_graders_diagnostics(monkeypatch):
    """While SandboxedGrade grades, does a diagnostic the grader logs at DEBUG reach nbgrader's log when its handler
    shows DEBUG (nbgrader autograde --log-level=DEBUG), and stay out of it at nbgrader's default, INFO?"""
    from autograder.engine import nbgrader_grade
    from autograder.engine.worker import summarize

    def graded(assignment, student, nb, **_):
        logging.getLogger("autograder.engine.runner").debug("a detail of %s's run", student)
        return summarize(assignment, student, "ok", "", {}), None

    monkeypatch.setattr(nbgrader_grade, "grade_notebook", graded)
    shown = {}
    for level in (logging.INFO, logging.DEBUG):
        app = logging.getLogger(f"tests.AutogradeApp{level}")  # as traitlets makes an application's logger
        app.propagate, app.level = False, logging.DEBUG
        stream = io.StringIO()
        handler = logging.StreamHandler(stream)
        handler.setLevel(level)  # what --log-level sets
        app.handlers[:] = [handler]
        meta = {"assignment": LAB.id, "student": "ann", "notebook": LAB.notebook_id}
        SandboxedGrade(sandboxed=False, log=app).preprocess(nbformat.read(LAB.source, as_version=4), {"nbgrader": meta})
        shown[level] = stream.getvalue()
    assert "a detail of ann's run" in shown[logging.DEBUG]
    assert "a detail" not in shown[logging.INFO] and "sandboxed is off" in shown[logging.INFO]
