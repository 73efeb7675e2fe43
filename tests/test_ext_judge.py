"""autograder.ext_judge: the extensions' judges pass the reference, fail garbage without crashing, and see through
a teleported box."""

from __future__ import annotations

import mujoco
import pytest

from autograder import ext_checks, ext_harness, ext_judge, reference, reference_ext
from autograder.ext_cases import make_cases
from autograder.judge import Fail

FUNCTIONS = {"synthesis": {"candidates": reference_ext.generate_candidates, "feasible": reference_ext.is_feasible,
                           "ranking": reference_ext.rank_grasps},
             "closure": {"contacts": reference_ext.grasp_contacts, "cone": reference_ext.friction_cone,
                         "wrenches": reference_ext.contact_wrenches}}


def _reference_evidence(grade_id: str, cases: dict) -> dict:
    """What the reference's code records for ``grade_id`` on ``cases``."""
    part, what = grade_id.split("_", 1)
    if part == "perception":
        return ext_harness.record_perception(reference_ext.estimate_object_pose, cases)
    if grade_id in ("closure_epsilon", "closure_degenerate"):
        return ext_harness.record_closure(reference_ext.closure, cases, what)
    if grade_id == "reactive_slip":
        return ext_harness.record_reactive_slip(reference_ext.slip_speed, cases)
    if part == "reactive":
        return ext_harness.record_reactive_picks(reference_ext.reactive_pick, reference.GripperController, cases, what)
    return getattr(ext_harness, f"record_{grade_id}")(FUNCTIONS[part][what], cases)


def _garbage(grade_id: str, cases: dict) -> list:
    """Evidence of the right length whose every entry is nonsense of one kind."""
    part, what = grade_id.split("_", 1)
    key = {"candidates": "synthesis", "ranking": "synthesis", "feasible": "feasibility"}.get(what, part)
    if part == "reactive" and what != "slip":
        n = len(cases["reactive"][what])
        return [{"traces": [{"initial": [], "ctrl": [[1.0]], "checkpoints": [{"steps": 5}]}] * n},
                {"traces": [None] * n}]
    n = len(cases[key][{"contacts": "contacts", "cone": "cones", "wrenches": "wrenches", "epsilon": "epsilon",
                        "degenerate": "degenerate", "slip": "slip"}[what]] if key in ("closure", "reactive")
                  else cases[key])
    values = ("nonsense", [1, 2], [[float("nan")] * 7] * 3, {"a": 1}, None, float("nan"), [None, None, None, None])
    return [{"outputs": [{"ok": True, "value": v}] * n} for v in values] + [{"outputs": [{"ok": False}] * n}]


@pytest.fixture(scope="module")
def cases():
    return make_cases("judge-tests")


@pytest.mark.parametrize("grade_id", sorted(ext_judge.JUDGES))
def test_garbage_evidence_fails_with_a_message_and_never_crashes(cases, grade_id):
    """Does every judge turn unreadable evidence, of the wrong length or with nonsense values (NaN, wrong types
    and shapes, errors without text), into a Fail with a message, never into an exception of another kind?"""
    for evidence in (None, 3, "x", [], {}, {"outputs": None}, *_garbage(grade_id, cases)):
        with pytest.raises(Fail) as failed:
            ext_judge.JUDGES[grade_id](cases, evidence)
        assert str(failed.value), (grade_id, evidence)


@pytest.mark.parametrize("grade_id", sorted(ext_judge.JUDGES))
def test_the_reference_passes(cases, grade_id):
    """Does the reference's own evidence pass each of the 14 judges, on this student's cases?"""
    verdict = ext_judge.judge(grade_id, cases, _reference_evidence(grade_id, cases))
    assert verdict.passed, verdict.message


def test_a_teleported_box_scores_nothing(cases):
    """If reactive_pick lifts the box by writing its position, does the replay catch it and fail the cell?"""
    def teleport(controller, pre_grasp, grasp, lift_height=0.15):
        model, data = controller.model, controller.data
        adr = model.jnt_qposadr[model.body_jntadr[model.body("target_object").id]]
        reference_ext.reactive_pick(controller, pre_grasp, grasp, lift_height)
        data.qpos[adr + 2] += 0.2
        mujoco.mj_forward(model, data)
        return True

    evidence = ext_harness.record_reactive_picks(teleport, reference.GripperController, cases, "holds")
    verdict = ext_judge.judge("reactive_holds", cases, evidence)
    assert not verdict.passed and "diverged from a replay" in verdict.message


def test_a_failing_check_raises_the_judges_message():
    """Does a check raise AssertionError carrying the judge's explanation, for nbgrader to show?"""
    with pytest.raises(AssertionError, match="must be a numeric array with 3 columns"):
        ext_checks.check_closure_cone(lambda normal, mu, m=8: "not an array")
