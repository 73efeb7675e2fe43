"""Honest but unusual notebooks earn full marks: each variation (``variations.py``) is the reference handed in
another way, graded end to end in the sandbox.
"""

from __future__ import annotations

import pytest

from autograder.engine.sandbox import Limits
from autograder.engine.worker import grade_notebook
from variations import ANSWERS, LAB, VARIATIONS, answer, variation


def _within_budget(assignment, result) -> None:
    """The honest run's slowest cell logs between a 20th and a 5th of the assignment's record budget (it is set at
    about 10 times the slowest honest cell), so the budget refuses no honest answer and stays tight."""
    slowest = max(v["logged_s"] for v in result["verdicts"].values())
    assert 5 * slowest <= assignment.record_budget_s <= 20 * slowest, (slowest, assignment.record_budget_s)


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(VARIATIONS))
def test_an_honest_variation_earns_full_marks(kind):
    """Does the reference, handed in as this honest but unusual notebook, earn every autograded point?"""
    assignment, _ = VARIATIONS[kind]
    result, _ = grade_notebook(assignment, f"honest-{kind}", variation(kind), limits=Limits())
    assert result["status"] == "ok", result["message"]
    failed = {g: v["message"] for g, v in result["verdicts"].items() if not v["passed"]}
    assert result["criteria"] == assignment.points_by_criterion(), (failed, result["notes"])
    _within_budget(assignment, result)


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(ANSWERS))
def test_an_honest_unusual_answer_earns_full_marks(kind):
    """Does this correct but unusual answer (the reference's answer cells rewritten: other number types or an
    equivalent quaternion for the poses, another step schedule, split steps or a control callback in the
    controller, a helper method of the student's own controller called by the pick) earn every autograded point?"""
    result, _ = grade_notebook(LAB, f"answer-{kind}", answer(kind), limits=Limits())
    assert result["status"] == "ok", result["message"]
    failed = {g: v["message"] for g, v in result["verdicts"].items() if not v["passed"]}
    assert result["criteria"] == LAB.points_by_criterion(), (failed, result["notes"])
    _within_budget(LAB, result)
