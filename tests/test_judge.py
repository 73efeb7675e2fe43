"""autograder.assignments.lab07_01.judges: replays decide, and evidence that does not replay scores zero."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from autograder.assignments.lab07_01 import judges, reference
from autograder.assignments.lab07_01.cases import make_cases
from autograder.assignments.lab07_01.recorders import record_pick, record_pose
from autograder.core import picks, registry
from autograder.core.recording import Inputs
from autograder.core.verdict import judge

LAB = registry.get("lab07_01")


def _inputs(cases: dict) -> Inputs:
    """What the kernel is handed for ``cases``: the cases and every staged file, the course's controller too."""
    files = LAB.kernel_inputs(cases)
    files.update({name: late.make(cases) for name, late in LAB.late_files.items()})
    return Inputs(json.loads(files["cases.json"]), files=files)


def verdict_of(grade_id: str, cases: dict, evidence):
    """The main lab's verdict of ``grade_id``."""
    return judge(grade_id, cases, evidence, LAB.judges)


@pytest.fixture(scope="module")
def cases():
    return make_cases("judge-test")


@pytest.fixture(scope="module")
def honest_pick(cases):
    return record_pick(reference.execute_pick, _inputs(cases))


def test_honest_evidence_passes_and_is_plain_json(cases, honest_pick):
    """Does the reference's pick evidence survive a JSON round trip and pass all four pick cells?"""
    evidence = json.loads(json.dumps(honest_pick))
    for gid in ("pick_lift", "pick_hold", "pick_contacts", "pick_table"):
        assert verdict_of(gid, cases, evidence).passed


def test_a_teleported_checkpoint_diverges(cases, honest_pick):
    """If the kernel's state at a checkpoint is not what the commands produce, is it zero with a reason?"""
    forged = copy.deepcopy(honest_pick)
    state = forged["traces"][0]["checkpoints"][0]["state"]
    state[3] += 0.1  # the box's z, moved by hand
    verdict = verdict_of("pick_lift", cases, forged)
    assert not verdict.passed and "diverged" in verdict.message and "qpos" in verdict.message


def test_applied_forces_count_as_divergence(cases, honest_pick):
    """Is a checkpoint with xfrc_applied set (pushing the box) rejected even if positions match?"""
    from autograder.core.recording import get_state, scene, set_state

    forged = copy.deepcopy(honest_pick)
    cp = forged["traces"][0]["checkpoints"][0]
    model, data = scene(cases["pick"][0])
    set_state(model, data, cp["state"])
    data.xfrc_applied[model.body("target_object").id, 2] = 5.0
    cp["state"] = get_state(model, data)
    verdict = verdict_of("pick_lift", cases, forged)
    assert not verdict.passed and "applied force" in verdict.message


def test_missing_steps_are_inconsistent(cases, honest_pick):
    """Does a trace with commands missing (e.g. the step logger was switched off) score zero?"""
    forged = copy.deepcopy(honest_pick)
    del forged["traces"][0]["ctrl"][500:]
    verdict = verdict_of("pick_hold", cases, forged)
    assert not verdict.passed and "inconsistent" in verdict.message


def test_a_forged_start_state_is_inconsistent(cases, honest_pick):
    """Is a trace that starts from a state other than the test's rejected?"""
    forged = copy.deepcopy(honest_pick)
    forged["traces"][0]["initial"][3] += 0.2
    verdict = verdict_of("pick_lift", cases, forged)
    assert not verdict.passed and "start state" in verdict.message


@pytest.mark.parametrize("garbage", [None, 1, "x", [], {"traces": 3}, {"traces": [None, None]},
                                     {"traces": [{"initial": "a", "ctrl": [], "checkpoints": []}] * 2},
                                     {"outputs": [{"ok": True, "value": {"__eq__": 1}}] * 6}])
@pytest.mark.parametrize("grade_id", sorted(judges.JUDGES))
def test_garbage_evidence_scores_zero_without_crashing(cases, garbage, grade_id):
    """Does unreadable evidence of any shape give a failed verdict, never an exception?"""
    verdict = verdict_of(grade_id, cases, garbage)
    assert not verdict.passed and verdict.message


def test_pose_outputs_are_compared_as_numbers(cases):
    """Are pose outputs judged as plain numbers, so that only the right numbers pass?"""
    good = record_pose(reference.generate_top_grasp, _inputs(cases))
    assert verdict_of("pose_width", cases, good).passed
    bad = copy.deepcopy(good)
    bad["outputs"][2]["value"][2] += 0.005
    assert not verdict_of("pose_width", cases, bad).passed


def test_cases_hold_no_answers(cases):
    """Do the cases handed to the kernel hold inputs only, no expected values?"""
    handed = LAB.kernel_inputs(cases)
    assert json.loads(handed["cases.json"]) == cases
    for text in (json.dumps(cases), *(data.decode() for data in handed.values())):
        for word in ("expected", "want", "quality_score", "total_force"):
            assert word not in text
    assert np.isfinite(cases["control_force"][0]["force"])


def test_each_sealed_copy_is_judged_on_its_own_content(cases, honest_pick):
    """With the pick replay shared between cells, is a tampered copy still failed and an honest one still passed?"""
    forged = copy.deepcopy(honest_pick)
    forged["traces"][1]["checkpoints"][0]["state"][3] += 0.05
    with picks.session():
        assert verdict_of("pick_lift", cases, honest_pick).passed
        assert not verdict_of("pick_hold", cases, forged).passed
        assert verdict_of("pick_contacts", cases, copy.deepcopy(honest_pick)).passed
        assert not verdict_of("pick_table", cases, forged).passed
