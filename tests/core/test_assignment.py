"""autograder.core.assignment: an assignment declared as data, and what the engine reads from the declaration (paths,
rubric, cells, plan, budget, verdicts, points and submissions made from the reference)."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import nbformat
import pytest

from autograder.core import budget, registry
from autograder.core.assignment import (
    Assignment,
    Criterion,
    GradedCell,
    LateFile,
    UnknownCell,
    cases_only,
    judged_cell,
)
from autograder.core.mutation import Mutant
from autograder.core.verdict import Fail, Verdict


def _declare(**changes) -> Assignment:
    base = registry.get("lab07_01")
    fields = {f: getattr(base, f) for f in ("id", "notebook", "title", "criteria", "cells", "package", "make_cases",
                                            "late_files")}
    return Assignment(**{**fields, **changes})


def test_a_cell_outside_the_rubric_is_refused():
    """Is a graded cell whose grade id matches no criterion's prefix refused when declared, with the prefixes named?"""
    stray = GradedCell("bonus_points", "?", "f", "record_pose", lambda cases, evidence: {})
    with pytest.raises(UnknownCell, match="pose_"):
        _declare(cells=(stray,))


def test_a_stage_without_its_file_is_refused():
    """Is a cell that stages a late file the assignment does not provide refused when declared?"""
    cell = GradedCell("pose_x", "?", "f", "record_pose", lambda cases, evidence: {}, stage=("missing.py",))
    with pytest.raises(ValueError, match="missing.py"):
        _declare(cells=(cell,))


def test_criterion_prefix_rule():
    """Does a grade id belong to the criterion whose name and underscore it starts with?"""
    lab = registry.get("lab07_01")
    assert lab.criterion_of("pick_table").name == "pick"
    assert lab.criterion_of("quality_code").manual
    assert Criterion("pose", "Pose", 20).prefix == "pose_"


# --- a toy assignment: two criteria graded automatically, one by hand ------------------------------------------


def _seen(cases, evidence):
    return {"cases": cases, "evidence": evidence}


def _too_low(cases, evidence):
    raise Fail("the box stayed 2 cm too low")


def _never(cases, evidence):
    raise AssertionError("a record over the budget must not reach its judge")


JUDGES = SimpleNamespace(pose_a=_seen, pose_b=_too_low, pick_c=_never)
CRITERIA = (Criterion("pose", "Pose", 20), Criterion("pick", "Pick", 5), Criterion("quality", "Code Quality", 10,
                                                                                   manual=True))


def _toy(root: Path = Path("/course"), **changes) -> Assignment:
    cells = (judged_cell(JUDGES, "pose_a", "where the grasp is", "plan", "record_pose"),
             judged_cell(JUDGES, "pose_b", "how wide it opens", "plan", "record_pose", run="pose_a",
                         options={"n": 3}),
             judged_cell(JUDGES, "pick_c", "whether the box rises", "pick", "record_picks", stage=("late.py",),
                         extra=("Controller",)))
    fields = {"id": "toy", "notebook": "toy_lab.ipynb", "title": "Toy", "criteria": CRITERIA, "cells": cells,
              "package": "autograder.assignments.toy", "make_cases": lambda student: {"student": student},
              "late_files": {"late.py": LateFile(lambda cases: b"")}, "root": root}
    return Assignment(**{**fields, **changes})


def _trace(steps: int) -> dict:
    return {"initial": [0.0], "ctrl": [[0.0] * budget.actuators()] * steps, "checkpoints": []}


def test_judged_cell_takes_the_judge_named_by_its_grade_id():
    """Does judged_cell make a GradedCell whose judge is the judges module's function of that grade id, with the
    run and options passed on?"""
    cell = judged_cell(JUDGES, "pose_b", "how wide", "plan", "record_pose", run="pose_a", stage=("late.py",))
    assert cell == GradedCell("pose_b", "how wide", "plan", "record_pose", _too_low, "pose_a", stage=("late.py",))


def test_cases_only_hands_the_kernel_the_cases_as_json():
    """Are the default kernel inputs one file, cases.json, holding the cases as JSON bytes?"""
    assert cases_only({"pose": [0.5, 1]}) == {"cases.json": b'{"pose": [0.5, 1]}'}


def test_the_notebook_paths_are_under_the_root():
    """Are the instructor notebook notebooks/<id>/<notebook> and the release release/<id>/<notebook> under the
    course root, and the notebook's gradebook id its name without .ipynb?"""
    toy = _toy(Path("/course"))
    assert toy.source == Path("/course/notebooks/toy/toy_lab.ipynb")
    assert toy.release == Path("/course/release/toy/toy_lab.ipynb")
    assert toy.notebook_id == "toy_lab"


def test_the_rubric_splits_into_automatic_and_manual_points():
    """Of criteria worth 20 and 5 automatically and 10 by hand, are the autograded points 25, all points 35, and the
    points by criterion the autograded ones alone?"""
    toy = _toy()
    assert [c.name for c in toy.auto_criteria] == ["pose", "pick"]
    assert [c.name for c in toy.manual_criteria] == ["quality"]
    assert (toy.auto_points, toy.total_points) == (25, 35)
    assert toy.points_by_criterion() == {"pose": 20, "pick": 5}


def test_the_main_labs_rubric():
    """Does the main lab declare the handout's rubric: 20, 25, 25 and 20 autograded points, and 10 for Code Quality
    by hand (90 and 100 in all)?"""
    lab = registry.get("lab07_01")
    assert lab.points_by_criterion() == {"pose": 20, "control": 25, "pick": 25, "metrics": 20}
    assert [(c.name, c.points) for c in lab.manual_criteria] == [("quality", 10)]
    assert (lab.auto_points, lab.total_points) == (90, 100)


def test_criterion_of_an_unclaimed_grade_id_names_every_prefix():
    """Is a grade id that no criterion claims an UnknownCell naming the assignment, the id and every prefix?"""
    with pytest.raises(UnknownCell) as info:
        _toy().criterion_of("posepick")
    assert info.value.args[0] == ("toy: grade id 'posepick' starts with none of the rubric's prefixes "
                                  "['pose_', 'pick_', 'quality_']; rename the cell or add its criterion")


def test_cell_finds_a_declared_cell_and_names_a_missing_one():
    """Does cell() return the declared cell of a grade id, and raise KeyError naming the assignment otherwise?"""
    toy = _toy()
    assert toy.cell("pick_c") is toy.cells[2]
    with pytest.raises(KeyError, match="toy has no graded cell 'pose_z'"):
        toy.cell("pose_z")


def test_the_judges_recorders_and_plan_come_from_the_cells():
    """Are the judges each cell's own, the recorders module the package's, and the plan each cell's recorder, run
    (its own grade id by default), options, function and extra names?"""
    toy = _toy()
    assert toy.judges == {"pose_a": _seen, "pose_b": _too_low, "pick_c": _never}
    assert toy.recorders == "autograder.assignments.toy.recorders"
    assert toy.plan() == {"recorders": "autograder.assignments.toy.recorders", "cells": {
        "pose_a": {"recorder": "record_pose", "run": "pose_a", "options": {}, "function": "plan", "extra": []},
        "pose_b": {"recorder": "record_pose", "run": "pose_a", "options": {"n": 3}, "function": "plan", "extra": []},
        "pick_c": {"recorder": "record_picks", "run": "pick_c", "options": {}, "function": "pick",
                   "extra": ["Controller"]}}}
    json.dumps(toy.plan())  # plan.json is written as JSON


def test_the_record_budget_in_bytes_follows_the_budget_in_seconds():
    """Is the byte cap of a 2 s budget 1000 rows (2 ms steps) of 7 commands at 26 bytes each plus 4 bytes, and 4 MiB
    of slack: 4 380 304 bytes?"""
    assert budget.timestep() == 0.002 and budget.actuators() == 7
    assert _toy(record_budget_s=2.0).record_budget_bytes == 1000 * (7 * 26 + 4) + 4 * 2**20 == 4_380_304


def test_judge_gives_its_judges_verdict():
    """Does judge() give a passing verdict with what the judge measured, and a failing one with its Fail message?"""
    toy = _toy()
    evidence = {"traces": [_trace(5)]}
    assert toy.judge("pose_a", {"k": 1}, evidence) == Verdict("pose_a", True, "", {"cases": {"k": 1},
                                                                                   "evidence": evidence})
    assert toy.judge("pose_b", {}, evidence) == Verdict("pose_b", False, "the box stayed 2 cm too low")


def test_judge_refuses_a_record_over_the_budget_before_its_judge_sees_it():
    """With a budget of 0.01 s (5 steps), is a record of 6 steps failed with the budget's message, its judge never
    called, and one of 5 steps handed to the judge?"""
    toy = _toy(record_budget_s=0.01)
    over = {"traces": [_trace(6)]}
    verdict = toy.judge("pick_c", {}, over)
    assert verdict == Verdict("pick_c", False, budget.over_budget(over, 0.01))
    assert verdict.message.startswith("this cell's record logs 0.0 s of simulated time (6 steps in 1 traces), over "
                                      "the 0.01 s that one graded cell may log")
    within = toy.judge("pick_c", {}, {"traces": [_trace(5)]})
    assert within == Verdict("pick_c", False, "the evidence of this test is unreadable (AssertionError)")


# --- the instructor notebook: points, and submissions made from it -----------------------------------------------


def _cell(source: str, kind: str = "code", **nbgrader) -> nbformat.NotebookNode:
    make = nbformat.v4.new_code_cell if kind == "code" else nbformat.v4.new_markdown_cell
    return make(source, metadata={"nbgrader": nbgrader} if nbgrader else {})


def _write_course(root: Path) -> Assignment:
    """A toy course under ``root``: an instructor notebook with its reference and tests, and its release."""
    source = nbformat.v4.new_notebook(cells=[
        _cell("intro", "markdown"),
        _cell("def plan():\n    return 1", grade_id="plan_solution", solution=True, grade=False),
        _cell("assert plan() == 1", grade_id="pose_a", grade=True, points=3),
        _cell("assert plan() > 0", grade_id="pose_b", grade=True, points=2.5),
        _cell("Explain.", "markdown", grade_id="pick_words", grade=True, points=4),
        _cell("def pick():\n    return True", grade_id="pick_solution", solution=True, grade=False),
        _cell("assert pick()", grade_id="pick_c", grade=True, points=5)])
    release = nbformat.v4.new_notebook(cells=[
        _cell("intro", "markdown"),
        _cell("def plan():\n    # YOUR CODE HERE\n    raise NotImplementedError()", grade_id="plan_solution",
              solution=True, grade=False),
        _cell("assert plan() == 1", grade_id="pose_a", grade=True, points=3),
        _cell("def pick():\n    # YOUR CODE HERE\n    raise NotImplementedError()", grade_id="pick_solution",
              solution=True, grade=False)])
    for folder, nb in (("notebooks", source), ("release", release)):
        (root / folder / "toy").mkdir(parents=True)
        nbformat.write(nb, root / folder / "toy" / "toy_lab.ipynb")
    return _toy(root)


def test_cell_points_are_the_code_grade_cells_of_the_instructor_notebook(tmp_path):
    """Are the cell points each graded code cell's points as floats (a markdown task and the solution cells left
    out), read once: a later edit of the notebook does not change them, nor does changing the dict returned?"""
    toy = _write_course(tmp_path)
    points = toy.cell_points()
    assert points == {"pose_a": 3.0, "pose_b": 2.5, "pick_c": 5.0} and all(type(p) is float for p in points.values())
    points["pose_a"] = 0.0
    toy.source.write_text("not a notebook any more")
    assert toy.cell_points() == {"pose_a": 3.0, "pose_b": 2.5, "pick_c": 5.0}


def test_a_submission_is_the_release_with_the_reference_filled_in(tmp_path):
    """Is submission(None) the release with each solution cell's source taken from the instructor notebook (other
    cells as released), and does write_submission write it, folders and all, and return its path?"""
    toy = _write_course(tmp_path)
    solved = toy.submission()
    assert [c.source for c in solved.cells] == ["intro", "def plan():\n    return 1", "assert plan() == 1",
                                                "def pick():\n    return True"]
    path = toy.write_submission(None, tmp_path / "class" / "ann" / "toy.ipynb")
    assert path == tmp_path / "class" / "ann" / "toy.ipynb"
    assert [c.source for c in nbformat.read(path, as_version=4).cells] == [c.source for c in solved.cells]


def test_a_mutant_submission_carries_its_edits_and_blanks(tmp_path):
    """Does a mutant's submission carry its edit of one solution cell and leave the cell it blanks as the stub?"""
    toy = _write_course(tmp_path)
    mutant = Mutant("off_by_one", "plans 2", {"pose": 5.5}, (("plan_solution", "return 1", "return 2"),),
                    blank=("pick_solution",))
    cells = toy.submission(mutant).cells
    assert cells[1].source == "def plan():\n    return 2"
    assert cells[3].source == "def pick():\n    # YOUR CODE HERE\n    raise NotImplementedError()"


def test_expected_scores_take_each_mutants_losses_off_the_autograded_points():
    """Does a mutant that loses 2 of Pick's 5 points expect 20 in Pose and 3 in Pick, and nothing for the
    criterion graded by hand?"""
    mutant = Mutant("weak_pick", "", {"pick": 2.0})
    assert _toy().expected_scores(mutant) == {"pose": 20.0, "pick": 3.0}
    assert _toy().expected_scores(Mutant("none", "", {})) == {"pose": 20, "pick": 5}
