"""autograder.ext_judge: the extensions' judges pass the reference, fail garbage without crashing, and see through
a teleported box."""

from __future__ import annotations

import mujoco
import pytest

from autograder import ext_checks, ext_harness, ext_judge, reference, reference_ext
from autograder.ext_cases import make_cases

REFERENCE = {"synthesis_candidates": reference_ext.generate_candidates, "synthesis_feasible": reference_ext.is_feasible,
             "synthesis_ranking": reference_ext.rank_grasps, "perception_position": reference_ext.estimate_object_pose,
             "closure_contacts": reference_ext.grasp_contacts, "closure_cone": reference_ext.friction_cone,
             "closure_wrenches": reference_ext.contact_wrenches, "closure_epsilon": reference_ext.closure,
             "reactive_slip": reference_ext.slip_speed, "reactive_holds": reference_ext.reactive_pick}
GARBAGE = (None, 3, "x", [], {}, {"outputs": None}, {"outputs": [{"ok": True, "value": "nonsense"}] * 40},
           {"traces": [{"initial": [], "ctrl": [], "checkpoints": []}] * 3})


@pytest.fixture(scope="module")
def cases():
    return make_cases("judge-tests")


@pytest.mark.parametrize("grade_id", sorted(ext_judge.JUDGES))
def test_garbage_evidence_fails_with_a_message_and_never_crashes(cases, grade_id):
    """Does every judge turn each kind of unreadable evidence into a failing verdict with a message?"""
    for evidence in GARBAGE:
        verdict = ext_judge.judge(grade_id, cases, evidence)
        assert not verdict.passed and verdict.message, (grade_id, evidence)


@pytest.mark.parametrize("grade_id", sorted(REFERENCE))
def test_the_reference_passes(cases, grade_id):
    """Does the reference's own evidence pass each judge, on this student's cases?"""
    kind = {"synthesis_candidates": "synthesis_candidates", "synthesis_feasible": "synthesis_feasible",
            "synthesis_ranking": "synthesis_ranking", "perception_position": "perception",
            "closure_contacts": "closure_contacts", "closure_cone": "closure_cone",
            "closure_wrenches": "closure_wrenches", "reactive_slip": "reactive_slip"}.get(grade_id)
    if grade_id == "closure_epsilon":
        evidence = ext_harness.record_closure(REFERENCE[grade_id], cases, "epsilon")
    elif grade_id == "reactive_holds":
        evidence = ext_harness.record_reactive_picks(REFERENCE[grade_id], reference.GripperController, cases, "holds")
    else:
        evidence = getattr(ext_harness, f"record_{kind}")(REFERENCE[grade_id], cases)
    verdict = ext_judge.judge(grade_id, cases, evidence)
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
