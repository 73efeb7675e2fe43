"""autograder.engine.worker: the pipeline's own rules on verdicts and notes."""

from __future__ import annotations

from autograder.assignments.lab07_01.recorders import CONTROLLER_FILE
from autograder.core import registry
from autograder.core.verdict import Verdict
from autograder.engine import confine
from autograder.engine.runner import RunResult
from autograder.engine.worker import _confined_notes, _verdict, summarize

LAB = registry.get("lab07_01")


def test_the_staging_note_says_what_a_confined_page_leaves_out():
    """In a run that staged the course's controller, does the note that says so also say that the page shows only the
    grader's words, with every other note kept as it was?"""
    staged = LAB.late_files[CONTROLLER_FILE].note_staged
    notes = _confined_notes(LAB, ("your answer cell pose_solution was found by the functions it defines", staged))
    assert notes[0] == "your answer cell pose_solution was found by the functions it defines"
    assert notes[1] == f"{staged} {confine.NOTE}"


def test_a_confined_run_without_its_note_still_says_so():
    """When no note of a staged file is among the notes, is the confinement note added on its own?"""
    assert _confined_notes(LAB, ("a note",)) == ("a note", confine.NOTE)


def test_a_record_refused_for_its_size_is_the_cells_message():
    """Does a cell whose record the channel refused for its size fail with the channel's reason, and one that recorded
    nothing fail with the run's message?"""
    run = RunResult("ok", "", refused={"pick_lift": "its record was 56.0 MiB, over the 10.0 MiB"})
    assert _verdict(LAB, "pick_lift", {}, run, {}) == Verdict(
        "pick_lift", False, "this cell recorded no evidence: its record was 56.0 MiB, over the 10.0 MiB")
    timed_out = RunResult("timeout", "a cell ran longer than 60 s and was stopped")
    assert _verdict(LAB, "pick_hold", {}, timed_out, {}).message == (
        "this cell recorded no evidence (a cell ran longer than 60 s and was stopped)")


def test_every_result_names_the_versions_and_the_logged_time():
    """Does a stored result say which Python, MuJoCo and NumPy graded it, and how much simulated time each cell's
    record logged?"""
    import mujoco
    import numpy

    result = summarize(LAB, "s", "ok", "", {}, (), {"pick_lift": 6.4999})
    assert result["graded_with"]["mujoco"] == mujoco.__version__
    assert result["graded_with"]["numpy"] == numpy.__version__
    assert result["verdicts"]["pick_lift"]["logged_s"] == 6.5 and result["verdicts"]["pose_position"]["logged_s"] == 0
