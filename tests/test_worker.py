"""autograder.engine.worker: the pipeline's own rules on verdicts."""

from __future__ import annotations

from autograder.core.verdict import Verdict
from autograder.engine.worker import WITHHELD, withhold_quotes

STAGED = b"class GripperController:\n    def move_to_pose(self, target_pose, n_steps=500):\n"


def test_a_message_quoting_a_staged_line_is_withheld():
    """Is a verdict whose message quotes a line of a staged file replaced, and its measurements dropped?"""
    verdicts = {"pick_lift": Verdict("pick_lift", False, "execute_pick raised RuntimeError: def move_to_pose(self, "
                                     "target_pose, n_steps=500):", {"x": 1})}
    (kept,) = withhold_quotes(verdicts, [STAGED]).values()
    assert kept.message == WITHHELD and kept.measured == {} and not kept.passed


def test_other_messages_and_short_lines_are_kept():
    """Are messages that quote nothing staged, or only a short common line, left as they are?"""
    verdicts = {"pick_hold": Verdict("pick_hold", False, "the object sank to 1.0 cm above its start"),
                "pick_table": Verdict("pick_table", True, "")}
    assert withhold_quotes(verdicts, [STAGED, b"import numpy\n"]) == verdicts
    assert withhold_quotes(verdicts, []) == verdicts
