"""autograder.assignments.lab07_01.judges: replays decide, and evidence that does not replay scores zero.

What a student reads when a judge of the main lab fails them, pinned word for word, branch by branch.

Every ``raise Fail`` of :mod:`autograder.assignments.lab07_01.judges` and every helper that writes part
of a message (``_field``, ``_describe``, ``_which_way``, ``_first_error``, ``_count_hint``, ``_close``) is
fed evidence that takes exactly that branch, and the message is compared with the text written here.
Limits are met exactly and one float past them, and each side of every ``and``/``or`` is met alone.

Pose cases are written by hand so their messages are literal; the replaying judges get synthetic
replays and pick outcomes in place of the judge module's ``replay``, ``pick_outcomes``, ``jaw_width`` and
``pad_normal_forces`` (as in ``test_boundaries.py``); the metric judges run on the hidden scenes of
``make_cases``, and where a limit must be met exactly the reference's answer is replaced by a round one.
"""

from __future__ import annotations

import contextlib
import copy
import json
from collections.abc import Callable
from types import SimpleNamespace
from unittest import mock

import mujoco
import numpy as np
import pytest

from autograder.assignments.lab07_01 import judges, reference
from autograder.assignments.lab07_01.cases import make_cases
from autograder.assignments.lab07_01.recorders import record_pick, record_pose
from autograder.core import picks, registry
from autograder.core.picks import PickOutcome
from autograder.core.recording import Inputs, get_state, scene
from autograder.core.replay import Replay
from autograder.core.verdict import Fail, judge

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


GARBAGE = [None, 1, "x", [], {"traces": 3}, {"traces": [None, None]},
           {"traces": [{"initial": "a", "ctrl": [], "checkpoints": []}] * 2},
           {"outputs": [{"ok": True, "value": {"__eq__": 1}}] * 6}]
def _garbage_cases():
    for gid in sorted(LAB.judges):
        for g in GARBAGE:
            yield pytest.param(g, gid, id=f"{gid}-{g!r}"[:60])


@pytest.mark.parametrize(("garbage", "grade_id"), list(_garbage_cases()))
def test_garbage_evidence_scores_zero_without_crashing(cases, garbage, grade_id):
    """Does the judge itself turn unreadable evidence of any shape into a Fail with a message, never into an
    exception of another kind (which judge() would only hide behind a generic message)?"""
    with pytest.raises(Fail) as failed:
        LAB.judges[grade_id](cases, garbage)
    assert str(failed.value)
    assert not verdict_of(grade_id, cases, garbage).passed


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


def _never_closes(controller, pre, grasp, lift_height=0.15):
    controller.open_gripper(0.1)
    controller.move_to_pose(pre, 500)
    controller.move_to_pose(grasp, 300)
    controller.move_to_pose(np.asarray(grasp) + [0, 0, lift_height, 0, 0, 0, 0], 500)
    return False


def _opens_when_up(controller, pre, grasp, lift_height=0.15):
    controller.open_gripper(0.1)
    controller.move_to_pose(pre, 500)
    controller.move_to_pose(grasp, 300)
    controller.close_gripper(30)
    controller.move_to_pose(np.asarray(grasp) + [0, 0, lift_height, 0, 0, 0, 0], 500)
    controller.open_gripper(0.1)
    return False


def _closes_early(controller, pre, grasp, lift_height=0.15):
    controller.open_gripper(0.1)
    controller.move_to_pose(pre, 500)
    controller.close_gripper(30)
    return controller.move_to_pose(grasp, 300)


def _dives(controller, pre, grasp, lift_height=0.15):
    controller.open_gripper(0.1)
    controller.move_to_pose(pre, 500)
    return controller.move_to_pose(np.asarray(grasp) - [0, 0, 0.1, 0, 0, 0, 0], 300)


@pytest.mark.parametrize(("pick", "mode", "advice"), [
    (_never_closes, "missed", "close_gripper after reaching the grasp pose"),
    (_opens_when_up, "slipped", "m g / (2 mu)"),
    (_closes_early, "did not converge", "returned False"),
    (_dives, "collided", "last arm command"),
], ids=["missed", "slipped", "did-not-converge", "collided"])
def test_a_failed_pick_names_the_box_and_how_it_failed(cases, pick, mode, advice):
    """Does a pick that does not lift the box get a message naming the box (size, mass, friction), the sweep's
    failure mode and what to check next?"""
    verdict = verdict_of("pick_lift", cases, record_pick(pick, _inputs(cases), reference.GripperController))
    v = cases["pick"][0]["variant"]
    assert not verdict.passed and f"Failure mode: {mode}." in verdict.message and advice in verdict.message
    assert f"{v['mass']:.2f} kg" in verdict.message and f"friction {v['friction']:.2f}" in verdict.message
    assert f"{200 * v['half_size'][2]:.1f} cm" in verdict.message


def test_a_lifting_pick_gets_no_failure_mode(cases, honest_pick):
    """Is a pick that lifts the box classified as no failure at all (nothing to advise)?"""
    assert all(outcome.mode == "" for outcome in picks.pick_outcomes(cases["pick"], honest_pick))


def _pose_evidence(cases, quat=None, width_offset=0.0):
    """The reference's pose outputs, with every quaternion replaced by ``quat`` and the width moved."""
    evidence = record_pose(reference.generate_top_grasp, _inputs(cases))
    for record in evidence["outputs"]:
        pre, grasp, _ = record["value"]
        if quat is not None:
            pre[3:], grasp[3:] = list(quat), list(quat)
        record["value"][2] += width_offset
    return evidence


@pytest.mark.parametrize(("quat", "hint"), [
    ([1.0, 0.0, 0.0, 0.0], "[x, y, z, w]"),  # down, [0, 1, 0, 0], written x, y, z, w
    ([0.0, 0.0, 0.0, 1.0], "turned by about 180 deg"),
    ([0.0, 0.7071, 0.7071, 0.0], ""),  # 90 deg off: no order hint
], ids=["xyzw", "turned", "other"])
def test_an_orientation_in_the_wrong_order_is_pointed_out(cases, quat, hint):
    """Does a quaternion that is right when read as [x, y, z, w], or is 180 deg off, get a hint on MuJoCo's
    [w, x, y, z] order, and one wrong in another way get none?"""
    verdict = verdict_of("pose_orientation", cases, _pose_evidence(cases, quat))
    assert not verdict.passed
    assert (hint in verdict.message) if hint else "[w, x, y, z]" not in verdict.message


def test_a_right_orientation_gets_no_order_hint(cases):
    """Do both right quaternions of the symmetric jaw pass, so no order hint can reach a right answer?"""
    for quat in ([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0]):
        assert verdict_of("pose_orientation", cases, _pose_evidence(cases, quat)).passed


def test_a_wrong_width_is_told_without_the_answer(cases):
    """Does a wrong gripper_width get the rule (5 mm of clearance on each side) but neither the right width nor
    the offset from it?"""
    verdict = verdict_of("pose_width", cases, _pose_evidence(cases, width_offset=-0.02))
    case = cases["pose"][0]
    want = reference.generate_top_grasp(np.array(case["position"]), np.array(case["half_size"]))[2]
    assert not verdict.passed and "5 mm on each side" in verdict.message
    assert f"{want * 1000:.1f}" not in verdict.message and "20.0" not in verdict.message
    assert verdict_of("pose_width", cases, _pose_evidence(cases)).passed


def test_a_wrong_position_says_which_way_not_how_far(cases):
    """Is a pre-grasp moved sideways told it is off to the side, without the distance?"""
    evidence = _pose_evidence(cases)
    evidence["outputs"][0]["value"][0][0] += 0.05
    verdict = verdict_of("pose_position", cases, evidence)
    assert not verdict.passed and "(off to the side)" in verdict.message and "50.0" not in verdict.message


def _metrics_evidence(cases, key: str, change) -> dict:
    """The reference's metrics on the hidden states, with ``key`` of each changed by ``change(value, case)``."""
    from autograder.core.recording import scene

    outputs = []
    for case in cases["metrics"]:
        model, data = scene(case)
        value = reference.evaluate_grasp_quality(model, data, model.body("target_object").id)
        value[key] = change(value[key], case)
        outputs.append({"ok": True, "value": json.loads(json.dumps(value, default=lambda a: a.tolist()))})
    return {"outputs": outputs}


@pytest.mark.parametrize("grade_id", ["metrics_force", "metrics_span", "metrics_score"])
def test_a_wrong_metric_is_told_without_its_value(cases, grade_id):
    """Does a metric 10 % off get its rule and tolerance, but neither the right value nor the offset?"""
    key = grade_id.removeprefix("metrics_").replace("force", "total_force").replace("span", "contact_span") \
        .replace("score", "quality_score")
    right = _metrics_evidence(cases, key, lambda v, _: v)
    assert verdict_of(grade_id, cases, right).passed
    verdict = verdict_of(grade_id, cases, _metrics_evidence(cases, key, lambda v, _: 1.1 * v + 0.01))
    want = right["outputs"][0]["value"][key]
    assert not verdict.passed and " % off; it is " in verdict.message
    assert f"{0.1 * want + 0.01:+.3g}" not in verdict.message and "±" not in verdict.message
    assert len(f"{want:.6g}") < 4 or f"{want:.6g}" not in verdict.message


def test_a_contact_count_with_the_table_says_so(cases):
    """Is an n_contacts that counts the object's table contacts too told so, without the right count?"""
    from autograder.core.recording import scene

    def with_table(n, case):
        model, data = scene(case)
        bodies = model.geom_bodyid[data.contact.geom[:data.ncon]]
        return int((bodies == model.body("target_object").id).any(axis=1).sum())

    verdict = verdict_of("metrics_contacts", cases, _metrics_evidence(cases, "n_contacts", with_table))
    assert not verdict.passed and "contacts with the table too" in verdict.message
    right = _metrics_evidence(cases, "n_contacts", lambda n, _: n)
    assert verdict_of("metrics_contacts", cases, right).passed


UP = np.inf


def after(x: float) -> float:
    """The next float above ``x``: just past a limit."""
    return float(np.nextafter(x, UP))


def before(x: float) -> float:
    """The next float below ``x``."""
    return float(np.nextafter(x, -UP))


def _plain(value):
    return json.loads(json.dumps(value, default=lambda a: a.tolist()))


def ok(value) -> dict:
    return {"ok": True, "value": value}


RAISED = {"ok": False, "error": "ValueError: the student's own error"}
MALFORMED = {"value": 1.0}  # no "ok": not a call record


def message(name: str, cases: dict, evidence, **patches) -> str:
    """The message judge ``name`` fails ``evidence`` with, the judge module's ``patches`` in place."""
    with contextlib.ExitStack() as stack:
        for attr, value in patches.items():
            stack.enter_context(mock.patch.object(judges, attr, value))
        with pytest.raises(Fail) as failed:
            LAB.judges[name](cases, evidence)
    return str(failed.value)


def measured(name: str, cases: dict, evidence, **patches):
    """What judge ``name`` returns for ``evidence`` it passes."""
    with contextlib.ExitStack() as stack:
        for attr, value in patches.items():
            stack.enter_context(mock.patch.object(judges, attr, value))
        return LAB.judges[name](cases, evidence)


@pytest.fixture(scope="module")
def lab():
    """The hidden cases of the student of test_judge.py (their metric scenes and scene variants are used)."""
    return make_cases("judge-test")


# -- The table of judges and the small helpers ----------------------------------------------


def test_the_table_holds_every_judge_under_its_own_name():
    """Do the assignment's judges hold exactly the fourteen graded cells of the lab, in the notebook's order, each
    under the name of its judge?"""
    assert list(LAB.judges) == [
        "pose_position", "pose_orientation", "pose_width", "control_reach", "control_width", "control_force",
        "pick_lift", "pick_hold", "pick_contacts", "pick_table", "metrics_contacts", "metrics_force",
        "metrics_span", "metrics_score"]
    assert all(fn.__name__ == name for name, fn in LAB.judges.items())


def test_field_reads_a_dict_and_nothing_else():
    """Does _field give a dict's entry, None for a missing one, and None (not a crash) for evidence that is not
    a dict?"""
    assert judges._field({"trace": [1, 2], "other": 3}, "trace") == [1, 2]
    assert judges._field({"other": 3}, "trace") is None
    assert judges._field([("trace", [1, 2])], "trace") is None
    assert judges._field(None, "trace") is None


def test_describe_names_the_box_rounded():
    """Does _describe give the box's position and half-sizes to 0.1 mm and gripper_height to the mm?"""
    case = {"position": [0.123456, -0.2, 0.43216], "half_size": [0.017518, 0.030566, 0.038405],
            "gripper_height": 0.07032}
    assert judges._describe(case) == ("box at [0.1235, -0.2, 0.4322] m with half-sizes [0.0175, 0.0306, 0.0384] m, "
                                      "gripper_height 0.070 m")


@pytest.mark.parametrize(("off", "words"), [
    ([0.003, 0.0, 0.0], "off to the side"),
    ([0.0, -0.003, 0.0], "off to the side"),
    ([0.0004, 0.0004, 0.0], "off to the side"),  # each part under half a mm, together over it
    ([0.0, 0.0, 0.003], "off in height"),
    ([0.0, 0.0, -0.003], "off in height"),
    ([0.002, 0.0, -0.002], "off to the side and in height"),
    ([0.0004, 0.0, 0.0004], "off slightly"),
    ([0.0005, 0.0, 0.0], "off slightly"),  # exactly POS_TOL / 2 to the side
    ([after(0.0005), 0.0, 0.0], "off to the side"),
    ([0.0, 0.0, 0.0005], "off slightly"),  # exactly POS_TOL / 2 in height
    ([0.0, 0.0, -after(0.0005)], "off in height"),
], ids=["x", "y", "xy", "up", "down", "both", "slightly", "side-at", "side-past", "height-at", "height-past"])
def test_which_way_names_the_wrong_parts(off, words):
    """Does _which_way name the side and the height when each is more than half a mm off (and not at exactly
    half a mm), 'slightly' when neither is, and never how far?"""
    assert judges._which_way(np.array(off)) == words


# -- Grasp Pose Generation -------------------------------------------------------------------

SMALL = {"position": [0.5, 0.1, 0.43], "half_size": [0.02, 0.02, 0.03], "gripper_height": 0.1}
SMALL_TEXT = "box at [0.5, 0.1, 0.43] m with half-sizes [0.02, 0.02, 0.03] m, gripper_height 0.100 m"
BOX = {"position": [0.123456, -0.2, 0.43216], "half_size": [0.017518, 0.030566, 0.038405],
       "gripper_height": 0.07032}
BOX_TEXT = "box at [0.1235, -0.2, 0.4322] m with half-sizes [0.0175, 0.0306, 0.0384] m, gripper_height 0.070 m"
POSES = {"pose": [SMALL, BOX]}  # the second box is the one made wrong, so the judge must reach it
POSITION_RULE = ("The grasp puts gripper_base 2 cm above the box top; the pre-grasp is gripper_height above the box "
                 "top, straight above the grasp.")
WIDTH_RULE = "the open jaw must clear the box across its closing direction (x) by 5 mm on each side"
SHAPE_RULE = "generate_top_grasp must return (pre_grasp_pose, grasp_pose, gripper_width)"
DOWN = [0.0, 1.0, 0.0, 0.0]


def right_poses(cases=POSES) -> list:
    """The reference's answers [pre, grasp, width] to ``cases``, as the kernel records them."""
    return [_plain(list(reference.generate_top_grasp(np.array(c["position"]), np.array(c["half_size"]),
                                                      c["gripper_height"]))) for c in cases["pose"]]


def pose_outputs(change=None) -> dict:
    """The reference's pose outputs with the last box's answer changed by ``change(pre, grasp, width)``."""
    values = right_poses()
    if change is not None:
        values[-1] = change(*values[-1])
    return {"outputs": [ok(v) for v in values]}


def moved(which: int, shift) -> Callable:
    def change(pre, grasp, width):
        poses = [pre, grasp]
        poses[which] = [a + b for a, b in zip(poses[which], [*shift, 0, 0, 0, 0], strict=True)]
        return [*poses, width]
    return change


def quats(pre_quat=None, grasp_quat=None) -> Callable:
    def change(pre, grasp, width):
        return [pre[:3] + (pre_quat or pre[3:]), grasp[:3] + (grasp_quat or grasp[3:]), width]
    return change


ZERO_POSE = [0.0, 0.0, 0.0, *DOWN]
ROUND_ANSWER = SimpleNamespace(generate_top_grasp=lambda pos, size, height: (
    np.array(ZERO_POSE), np.array(ZERO_POSE), 0.0))  # the reference's answers made round, to meet limits exactly


def round_outputs(pre=ZERO_POSE, grasp=ZERO_POSE, width=0.0) -> dict:
    return {"outputs": [ok([list(pre), list(grasp), width])]}


def test_right_poses_pass_every_pose_judge():
    """Do the reference's answers, with each box's own gripper_height, pass position, orientation and width?"""
    for name in ("pose_position", "pose_orientation", "pose_width"):
        assert measured(name, POSES, pose_outputs()) == {}


@pytest.mark.parametrize("name", ["pose_position", "pose_orientation", "pose_width"])
@pytest.mark.parametrize("evidence", [
    None, [ok(1)], {}, {"outputs": None}, {"outputs": {"0": ok(1), "1": ok(2)}},
    {"outputs": "ab"},  # the right length but not a list
    {"outputs": [ok(1)]}, {"outputs": [ok(1)] * 3},  # a list of the wrong length
], ids=["none", "list", "empty", "no-outputs", "dict-outputs", "str-outputs", "one-short", "one-over"])
def test_unreadable_pose_evidence(name, evidence):
    """Is pose evidence that is not a dict, lacks outputs, or holds something other than one list entry per box
    told it is missing or unreadable?"""
    assert message(name, POSES, evidence) == "the pose evidence is missing or unreadable"


@pytest.mark.parametrize(("record", "words"), [
    (MALFORMED, "the evidence of generate_top_grasp is unreadable"),
    ("ok", "the evidence of generate_top_grasp is unreadable"),
    (RAISED, "generate_top_grasp raised ValueError: the student's own error"),
    ({"ok": False}, "generate_top_grasp raised an error"),
    (ok(None), SHAPE_RULE),
    (ok("abc"), SHAPE_RULE),  # three long, not a list
    (ok({"a": 1, "b": 2, "c": 3}), SHAPE_RULE),
    (ok([ZERO_POSE, ZERO_POSE]), SHAPE_RULE),  # a list, not three long
    (ok([ZERO_POSE, ZERO_POSE, 0.05, 0.0]), SHAPE_RULE),
    (ok([ZERO_POSE[:6], ZERO_POSE, 0.05]), "pre_grasp_pose must be 7 finite numbers; got shape (6,)"),
    (ok([ZERO_POSE, [*ZERO_POSE, 1.0], 0.05]), "grasp_pose must be 7 finite numbers; got shape (8,)"),
    (ok([ZERO_POSE, "down", 0.05]), "grasp_pose must be 7 numbers; got str"),
    (ok([ZERO_POSE, ZERO_POSE, "wide"]), "gripper_width must be a number; got str"),
    (ok([ZERO_POSE, ZERO_POSE, [0.05, 0.05]]), "gripper_width must be a number; got list"),
    (ok([ZERO_POSE, ZERO_POSE, float("nan")]), "gripper_width must be finite; got nan"),
], ids=["malformed", "not-a-record", "raised", "raised-silently", "none", "str3", "dict3", "two", "four",
        "pre-short", "grasp-long", "grasp-str", "width-str", "width-list", "width-nan"])
@pytest.mark.parametrize("name", ["pose_position", "pose_orientation", "pose_width"])
def test_a_bad_pose_record_is_told_what_is_wrong(name, record, words):
    """Is a pose record that is not a record, whose call raised, or whose value has the wrong shape told so, in the
    same words by each pose judge, even when it is the second box's?"""
    evidence = pose_outputs()
    evidence["outputs"][1] = record
    assert message(name, POSES, evidence) == words


@pytest.mark.parametrize(("which", "shift", "name", "way"), [
    (1, (0.0, 0.0, 0.004), "grasp", "off in height"),
    (1, (0.003, 0.0, 0.0), "grasp", "off to the side"),
    (0, (0.0, -0.003, 0.0), "pre-grasp", "off to the side"),
    (0, (0.002, 0.0, -0.003), "pre-grasp", "off to the side and in height"),
], ids=["grasp-height", "grasp-side", "pre-side", "pre-both"])
def test_a_wrong_position_says_which_pose_and_which_way(which, shift, name, way):
    """Is a grasp pose off only in height told that it is off in height (and not to the side), which pose it is,
    for which box, and the rule, without the distance?"""
    assert message("pose_position", POSES, pose_outputs(moved(which, shift))) == (
        f"{name} position is more than 1 mm from where it should be ({way}) for a {BOX_TEXT}. {POSITION_RULE}")


def test_the_grasp_is_named_before_the_pre_grasp():
    """When both poses are off, is the grasp named (it is checked first)?"""
    def both(pre, grasp, width):
        return moved(1, (0.0, 0.0, 0.004))(*moved(0, (0.004, 0.0, 0.0))(pre, grasp, width))

    assert message("pose_position", POSES, pose_outputs(both)).startswith("grasp position is more than 1 mm")


@pytest.mark.parametrize("which", [0, 1], ids=["pre-grasp", "grasp"])
def test_a_position_exactly_1_mm_off_passes_and_one_float_more_fails(which):
    """Does a pose exactly 1 mm from the answer pass, and one a float further fail, telling it in height?"""
    name = ("pre-grasp", "grasp")[which]
    poses = [list(ZERO_POSE), list(ZERO_POSE)]
    poses[which][2] = 1e-3
    assert measured("pose_position", {"pose": [SMALL]}, round_outputs(*poses), reference=ROUND_ANSWER) == {}
    poses[which][2] = -after(1e-3)
    assert message("pose_position", {"pose": [SMALL]}, round_outputs(*poses), reference=ROUND_ANSWER) == (
        f"{name} position is more than 1 mm from where it should be (off in height) for a {SMALL_TEXT}. "
        f"{POSITION_RULE}")


def test_either_pointing_down_orientation_passes():
    """Do both quaternions of the symmetric jaw (and their negatives) pass, as pre-grasp and grasp alike?"""
    for quat in ([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0]):
        assert measured("pose_orientation", POSES, pose_outputs(quats(quat, quat))) == {}


S = 2 ** -0.5
ORIENTATION = ("orientation is {deg} deg from pointing straight down with the jaw closing along x (allowed 0.6 deg), "
               f"for a {BOX_TEXT}")
XYZW = ("Read in the order [x, y, z, w] it would be right: MuJoCo orders a quaternion [w, x, y, z], the scalar part "
        "first.")
TURNED = ("It is turned by about 180 deg, which is what a quaternion with its parts in the wrong order often gives: "
          "MuJoCo's order is [w, x, y, z], the scalar part first.")


@pytest.mark.parametrize(("pre", "grasp", "words"), [
    (None, [1.0, 0.0, 0.0, 0.0], "grasp_pose " + ORIENTATION.format(deg="180.0") + ". " + XYZW),
    (None, [0.0, 0.0, 0.0, 1.0], "grasp_pose " + ORIENTATION.format(deg="180.0") + ". " + TURNED),
    (None, [0.0, S, S, 0.0], "grasp_pose " + ORIENTATION.format(deg="90.0")),
    ([1.0, 0.0, 0.0, 0.0], [0.0, S, S, 0.0], "pre_grasp_pose " + ORIENTATION.format(deg="180.0") + ". " + XYZW),
    (None, [0.0, 1.002, 0.0, 0.0], "grasp_pose quaternion has norm 1.0020; it must be a unit quaternion"),
    ([0.0, 0.0, 0.998, 0.0], None, "pre_grasp_pose quaternion has norm 0.9980; it must be a unit quaternion"),
    ([0.0, 0.0, 0.5, 0.0], [0.0, 2.0, 0.0, 0.0], "pre_grasp_pose quaternion has norm 0.5000; it must be a unit "
     "quaternion"),
], ids=["xyzw", "turned", "sideways", "pre-first", "long", "short", "both-off"])
def test_a_wrong_orientation_is_told_how_far_and_why(pre, grasp, words):
    """Is a wrong quaternion told which pose, how many degrees from pointing down, the allowance, the box, and a
    hint on MuJoCo's [w, x, y, z] order only when the order explains it; and a quaternion that is not unit its
    norm, the pre-grasp first?"""
    assert message("pose_orientation", POSES, pose_outputs(quats(pre, grasp))) == words


@pytest.mark.parametrize("scale", [1 + 0.999e-3, 1 - 0.999e-3])
def test_a_quaternion_norm_just_inside_1e_3_passes(scale):
    """Does a pointing-down quaternion whose norm is within 1e-3 of 1 pass?"""
    quat = [0.0, scale, 0.0, 0.0]
    assert measured("pose_orientation", POSES, pose_outputs(quats(quat, quat))) == {}


@pytest.mark.parametrize("scale", [1 + 1.001e-3, 1 - 1.001e-3])
def test_a_quaternion_norm_just_past_1e_3_fails(scale):
    """Does a pointing-down quaternion whose norm is just over 1e-3 from 1 fail on its norm?"""
    assert message("pose_orientation", POSES, pose_outputs(quats(None, [0.0, scale, 0.0, 0.0]))) == (
        f"grasp_pose quaternion has norm {scale:.4f}; it must be a unit quaternion")


def test_an_orientation_exactly_0_01_rad_off_passes_and_one_float_more_fails():
    """With the angle from pointing down measured as exactly 0.01 rad the poses pass; one float more, is the
    pre-grasp (checked first) told its angle and the allowance, with no order hint?"""
    cases = {"pose": [SMALL]}
    assert measured("pose_orientation", cases, round_outputs(), quat_angle=lambda q1, q2: 0.01) == {}
    assert message("pose_orientation", cases, round_outputs(), quat_angle=lambda q1, q2: after(0.01)) == (
        "pre_grasp_pose orientation is 0.6 deg from pointing straight down with the jaw closing along x "
        f"(allowed 0.6 deg), for a {SMALL_TEXT}")


def test_the_order_hint_counts_a_reordered_quaternion_exactly_0_01_rad_off_as_right():
    """With a quaternion measured 1 rad from pointing down, but exactly 0.01 rad once read as [x, y, z, w], is it
    told the [x, y, z, w] hint (a reordered quaternion at the limit would pass)?"""
    def angle(q1, q2):
        return 0.01 if list(q1) == DOWN else 1.0

    cases = {"pose": [SMALL]}
    assert message("pose_orientation", cases, round_outputs(grasp=[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
                   quat_angle=angle) == (
        "grasp_pose orientation is 57.3 deg from pointing straight down with the jaw closing along x "
        f"(allowed 0.6 deg), for a {SMALL_TEXT}. {XYZW}")


def test_a_wrong_width_is_told_its_value_and_the_rule():
    """Is a gripper_width 20 mm short (25.0 mm for a box 35.0 mm across x) told its own value in mm, the box, the
    1 mm allowance and the rule, but not the right width?"""
    evidence = pose_outputs(lambda pre, grasp, width: [pre, grasp, width - 0.02])
    assert message("pose_width", POSES, evidence) == (
        f"gripper_width is 25.0 mm for a {BOX_TEXT}, more than 1 mm from the opening this box needs: {WIDTH_RULE}")


def test_a_width_exactly_1_mm_off_passes_and_one_float_more_fails():
    """Does a width exactly 1 mm from the answer pass either way, and one a float further fail?"""
    cases = {"pose": [SMALL]}
    for width in (1e-3, -1e-3):
        assert measured("pose_width", cases, round_outputs(width=width), reference=ROUND_ANSWER) == {}
    for width, text in ((after(1e-3), "1.0"), (-after(1e-3), "-1.0")):
        assert message("pose_width", cases, round_outputs(width=width), reference=ROUND_ANSWER) == (
            f"gripper_width is {text} mm for a {SMALL_TEXT}, more than 1 mm from the opening this box needs: "
            f"{WIDTH_RULE}")


def test_the_verdict_carries_the_judges_message():
    """Does judge() hand the student exactly the judge's message as a failed verdict?"""
    evidence = pose_outputs(moved(1, (0.0, 0.0, 0.004)))
    verdict = judge("pose_position", POSES, evidence, LAB.judges)
    assert not verdict.passed and verdict.message == (
        f"grasp position is more than 1 mm from where it should be (off in height) for a {BOX_TEXT}. {POSITION_RULE}")


# -- Gripper Control -------------------------------------------------------------------------

CONSTRUCTOR = "GripperController(model, data)"


@pytest.mark.parametrize(("calls", "raises"), [
    ([{"ok": False, "error": "RuntimeError: no arm"}], True),
    ([], False),
    (["not a record"], False),
    ([{"ok": True, "value": None}], False),
    ([{"error": "RuntimeError: no arm"}], False),  # no "ok": not a failed call
    ([{"ok": False, "error": "RuntimeError: no arm"}, {"ok": True, "value": None}], False),
    ([{"ok": False, "error": "RuntimeError: no arm"}, {"ok": False, "error": "RuntimeError: no arm"}], False),
], ids=["raised-alone", "none", "not-a-dict", "ran", "no-ok", "raised-then-ran", "raised-twice"])
def test_first_error_is_only_a_lone_failed_first_call(calls, raises):
    """Does _first_error tell the student's error only when the one and only call record is a failed call, and
    keep quiet when there are no calls, more than one, or the one is not a failed record?"""
    rep = SimpleNamespace(calls=calls)
    if raises:
        with pytest.raises(Fail) as failed:
            judges._first_error(rep, CONSTRUCTOR)
        assert str(failed.value) == "GripperController(model, data) raised RuntimeError: no arm"
    else:
        assert judges._first_error(rep, CONSTRUCTOR) is None


def test_a_failed_call_without_its_error_says_an_error():
    """Is a lone failed call record without its error text told as 'raised an error', not 'raised None'?"""
    with pytest.raises(Fail) as failed:
        judges._first_error(SimpleNamespace(calls=[{"ok": False}]), CONSTRUCTOR)
    assert str(failed.value) == "GripperController(model, data) raised an error"


@pytest.fixture(scope="module")
def model(lab):
    """The model of the reach test's scene (only its bodies are read)."""
    return scene(lab["control_reach"])[0]


TARGETS = [[0.51234, -0.1, 0.70049, 0.0, 1.0, 0.0, 0.0],
           [0.3, 0.2, 0.8, 0.0, float(np.cos(0.3)), float(np.sin(0.3)), 0.0],
           [0.5, 0.15, 0.7, S, S, 0.0, 0.0]]
FIRST = "[0.512, -0.1, 0.7, 0.0, 1.0, 0.0, 0.0]"  # TARGETS[0] to the mm
TRACE = {"initial": "the kernel's trace"}


def reach_cases(lab, targets=TARGETS) -> dict:
    return {"control_reach": {"variant": lab["control_reach"]["variant"], "targets": targets,
                              "far": [1.6, 0.0, 0.7, 0.0, 1.0, 0.0, 0.0], "n_steps": 800}}


def snap(model, xyz, quat) -> SimpleNamespace:
    xpos, xquat = np.zeros((model.nbody, 3)), np.tile([1.0, 0, 0, 0], (model.nbody, 1))
    body = model.body("gripper_base").id
    xpos[body], xquat[body] = xyz, quat
    return SimpleNamespace(xpos=xpos, xquat=xquat)


def fake_replay(rep, seen=None):
    """A stand-in for the judge module's replay that gives ``rep`` and notes what it was asked to replay."""
    def fake(case, trace, waits=None):
        if seen is not None:
            seen.append((case, trace, waits))
        return rep
    return fake


def reach(model, targets=TARGETS, *, off=(0.0, 0.0, 0.0), quat=None, returned=(True, True, True), last=False,
          calls=None, snapshots=None):
    """A synthetic replay of control_reach: gripper_base ``off`` from every target (turned to ``quat``)."""
    snaps = [snap(model, np.array(t[:3]) + off, t[3:] if quat is None else quat) for t in targets]
    snaps.append(snap(model, np.zeros(3), DOWN))
    calls = [ok(r) for r in returned] + [ok(last)] if calls is None else calls
    return Replay(model, snaps if snapshots is None else snapshots, calls, np.zeros(0), 0)


def reach_message(lab, rep, targets=TARGETS, **patches) -> str:
    return message("control_reach", reach_cases(lab, targets), {"trace": TRACE}, replay=fake_replay(rep), **patches)


def test_a_reached_target_passes_and_the_kernels_trace_is_replayed(lab, model):
    """Does move_to_pose reaching every target, True each time and False out of reach, pass, with the evidence's
    trace handed to the replay?"""
    seen, cases = [], reach_cases(lab)
    assert measured("control_reach", cases, {"trace": TRACE}, replay=fake_replay(reach(model), seen)) == {}
    assert seen == [(cases["control_reach"], TRACE, None)]


def test_unreadable_reach_evidence_is_replayed_as_nothing(lab, model):
    """Is evidence that is not a dict handed to the replay as no trace at all (which the replay fails)?"""
    seen = []
    measured("control_reach", reach_cases(lab), [TRACE], replay=fake_replay(reach(model), seen))
    assert seen[0][1] is None


@pytest.mark.parametrize(("off", "quat", "words"), [
    ((0.0, 0.006, 0.0), None, "6.0 mm and 0.00 deg"),
    ((0.0, 0.0, 0.0), [0.0, float(np.cos(0.015)), 0.0, float(np.sin(0.015))], "0.0 mm and 1.72 deg"),
    ((0.0, 0.0, -0.012), [0.0, float(np.cos(0.015)), 0.0, float(np.sin(0.015))], "12.0 mm and 1.72 deg"),
    ((0.1, 0.0, 0.0), None, "100.0 mm and 0.00 deg"),  # far off: 1000 mm a metre, to the tenth of a mm
], ids=["position-only", "angle-only", "both", "far"])
def test_a_target_not_reached_is_told_how_far(lab, model, off, quat, words):
    """Is gripper_base off a target in position only, or in angle only, told the move, how far in mm and deg, and
    the allowances, without the order hint?"""
    assert reach_message(lab, reach(model, off=off, quat=quat)) == (
        f"after move_to_pose({FIRST}, n_steps=800) gripper_base is {words} from the target "
        "(allowed 5 mm and 1.1 deg)")


def test_a_gripper_turned_half_round_gets_the_order_hint(lab, model):
    """Is gripper_base turned 180 deg from the target told so, with the hint on MuJoCo's quaternion order?"""
    assert reach_message(lab, reach(model, quat=[1.0, 0.0, 0.0, 0.0])) == (
        f"after move_to_pose({FIRST}, n_steps=800) gripper_base is 0.0 mm and 180.00 deg from the target "
        f"(allowed 5 mm and 1.1 deg) {TURNED}")


ORIGIN = [[0.0, 0.0, 0.0, *DOWN]] * 3
AT_ORIGIN = "after move_to_pose([0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0], n_steps=800) gripper_base is "


def test_a_reach_exactly_5_mm_off_passes_and_one_float_more_fails(lab, model):
    """Does gripper_base exactly 5 mm from the target pass, and a float further fail?"""
    cases = reach_cases(lab, ORIGIN)
    rep = reach(model, ORIGIN, off=(0.005, 0.0, 0.0))
    assert measured("control_reach", cases, {"trace": TRACE}, replay=fake_replay(rep)) == {}
    rep = reach(model, ORIGIN, off=(0.0, -after(0.005), 0.0))
    assert reach_message(lab, rep, ORIGIN) == (
        AT_ORIGIN + "5.0 mm and 0.00 deg from the target (allowed 5 mm and 1.1 deg)")


def test_a_reach_exactly_0_02_rad_off_passes_and_one_float_more_fails(lab, model):
    """With gripper_base measured exactly 0.02 rad from the target it passes; one float more, does it fail?"""
    cases, rep = reach_cases(lab, ORIGIN), reach(model, ORIGIN)
    assert measured("control_reach", cases, {"trace": TRACE}, replay=fake_replay(rep),
                    quat_angle=lambda q1, q2: 0.02) == {}
    assert reach_message(lab, rep, ORIGIN, quat_angle=lambda q1, q2: after(0.02)) == (
        AT_ORIGIN + "0.0 mm and 1.15 deg from the target (allowed 5 mm and 1.1 deg)")


def test_the_order_hint_starts_just_past_170_deg(lab, model):
    """Does a gripper_base exactly 170 deg from the target get no order hint, and one a float more get it?"""
    rep, at = reach(model, ORIGIN), float(np.radians(170.0))
    assert np.degrees(at) == 170.0  # the angle the judge sees is exactly 170 deg
    assert reach_message(lab, rep, ORIGIN, quat_angle=lambda q1, q2: at) == (
        AT_ORIGIN + "0.0 mm and 170.00 deg from the target (allowed 5 mm and 1.1 deg)")
    assert reach_message(lab, rep, ORIGIN, quat_angle=lambda q1, q2: after(at)) == (
        AT_ORIGIN + f"0.0 mm and 170.00 deg from the target (allowed 5 mm and 1.1 deg) {TURNED}")


@pytest.mark.parametrize(("returned", "text"), [(1, "1"), (None, "None"), ("yes", "'yes'")])
def test_a_reached_target_must_return_true(lab, model, returned, text):
    """Is move_to_pose that reached a target but returned something other than True told what it returned?"""
    rep = reach(model, returned=(True, returned, True))
    assert reach_message(lab, rep) == (
        f"move_to_pose reached [0.3, 0.2, 0.8] but returned {text}; it must return True once converged")


def test_a_reached_target_that_returned_false_is_told_it_to_the_mm(lab, model):
    """Is the first target, reached but answered False, named to the mm ([0.512, -0.1, 0.7] for
    [0.51234, -0.1, 0.70049]), as the move is?"""
    assert reach_message(lab, reach(model, returned=(False, True, True))) == (
        "move_to_pose reached [0.512, -0.1, 0.7] but returned False; it must return True once converged")


@pytest.mark.parametrize(("last", "text"), [(True, "True"), (0, "0"), (None, "None")])
def test_an_unreachable_target_must_return_false(lab, model, last, text):
    """Is move_to_pose that returned something other than False for the target out of reach told so?"""
    assert reach_message(lab, reach(model, last=last)) == (
        f"move_to_pose returned {text} for x = 1.6 m, which the gantry cannot reach (its x range is 0.15 m to "
        "0.85 m); it must return False when it does not converge")


@pytest.mark.parametrize(("index", "record", "words"), [
    (0, MALFORMED, "the evidence of move_to_pose is unreadable"),
    (1, RAISED, "move_to_pose raised ValueError: the student's own error"),
    (3, "not a record", "the evidence of move_to_pose is unreadable"),
    (3, RAISED, "move_to_pose raised ValueError: the student's own error"),
], ids=["malformed", "raised", "last-malformed", "last-raised"])
def test_a_bad_reach_record_is_told(lab, model, index, record, words):
    """Is a move_to_pose record that is not a record, or whose call raised, told so (the out-of-reach one too)?"""
    calls = [ok(True), ok(True), ok(True), ok(False)]
    calls[index] = record
    assert reach_message(lab, reach(model, calls=calls)) == words


def test_a_controller_that_raised_is_told_its_error(lab, model):
    """Is a GripperController whose construction raised (the only call recorded) told its error?"""
    rep = reach(model, calls=[{"ok": False, "error": "RuntimeError: no arm"}], snapshots=[snap(model, [0, 0, 0], DOWN)])
    assert reach_message(lab, rep) == "GripperController(model, data) raised RuntimeError: no arm"


@pytest.mark.parametrize("count", [0, 3, 5])
def test_a_reach_not_run_on_every_target_is_told(lab, model, count):
    """Is a replay with other than one snapshot per target and one for the far target told that move_to_pose was
    not run on every hidden target?"""
    rep = reach(model, snapshots=[snap(model, [0, 0, 0], DOWN)] * count)
    assert reach_message(lab, rep) == "move_to_pose was not run on every hidden target"


COMMANDS = [["set_gripper_width", 0.0], ["open_gripper", 0.05], ["set_gripper_width", 0.03],
            ["set_gripper_width", 0.08]]
WIDTH_CASES = {"control_width": {"variant": "unused: the replay is synthetic", "commands": COMMANDS}}


def width_rep(off=(0.0, 0.0, 0.0, 0.0), reported=(0.0, 0.0, 0.0, 0.0), *, calls=None, snapshots=None) -> Replay:
    """A synthetic replay of control_width: the jaw off[k] from command k, get_width reported[k] off the jaw."""
    waited, records = {}, []
    for k, (_, width) in enumerate(COMMANDS):
        waited[2 * k] = SimpleNamespace(width=width + off[k])
        records += [ok(None), ok(width + off[k] + reported[k])]
    return Replay(None, [None] * 8 if snapshots is None else snapshots, records if calls is None else calls,
                  np.zeros(0), 0, waited=waited)


def width_message(rep) -> str:
    return message("control_width", WIDTH_CASES, {"trace": TRACE}, replay=fake_replay(rep),
                   jaw_width=lambda model, snap: snap.width)


def test_a_jaw_that_follows_every_command_passes_after_settling(lab):
    """Does a jaw that opens as commanded, reported by get_width, pass, with the trace replayed and the grader's
    250 settling steps after each command (not after get_width)?"""
    seen = []
    assert measured("control_width", WIDTH_CASES, {"trace": TRACE}, replay=fake_replay(width_rep(), seen),
                    jaw_width=lambda model, snap: snap.width) == {}
    assert seen == [(WIDTH_CASES["control_width"], TRACE, {0: 250, 2: 250, 4: 250, 6: 250})]


@pytest.mark.parametrize(("off", "words"), [
    ((0.0, 0.0, 0.0031, 0.0), "after set_gripper_width(0.0300) and 0.5 s the jaw is 0.0331 m open (allowed ±2 mm)"),
    ((0.0, -0.0021, 0.0, 0.0), "after open_gripper(0.0500) and 0.5 s the jaw is 0.0479 m open (allowed ±2 mm)"),
    ((after(0.002), 0.0, 0.0, 0.0), "after set_gripper_width(0.0000) and 0.5 s the jaw is 0.0020 m open "
     "(allowed ±2 mm)"),
], ids=["wide", "narrow", "just-past"])
def test_a_jaw_off_its_command_is_told_the_command_and_the_opening(off, words):
    """Is a jaw more than 2 mm off a command (a float past it too) told the command, its width and the opening?"""
    assert width_message(width_rep(off)) == words


def test_a_jaw_exactly_2_mm_off_passes():
    """Does a jaw exactly 2 mm wider than commanded pass?"""
    assert measured("control_width", WIDTH_CASES, {"trace": TRACE}, replay=fake_replay(width_rep((0.002, 0, 0, 0))),
                    jaw_width=lambda model, snap: snap.width) == {}


@pytest.mark.parametrize(("reported", "words"), [
    ((0.0, 0.0011, 0.0, 0.0), "get_width() says 0.0511 m, more than 1 mm from the jaw's opening after "
     "open_gripper(0.0500) and 0.5 s; the opening is the sum of the two finger joints"),
    ((after(1e-3), 0.0, 0.0, 0.0), "get_width() says 0.0010 m, more than 1 mm from the jaw's opening after "
     "set_gripper_width(0.0000) and 0.5 s; the opening is the sum of the two finger joints"),
    ((-after(1e-3), 0.0, 0.0, 0.0), "get_width() says -0.0010 m, more than 1 mm from the jaw's opening after "
     "set_gripper_width(0.0000) and 0.5 s; the opening is the sum of the two finger joints"),
], ids=["over", "just-past", "just-past-below"])
def test_a_wrong_get_width_is_told_what_it_said(reported, words):
    """Is get_width more than 1 mm off the jaw's opening (a float past it either way) told what it said?"""
    assert width_message(width_rep(reported=reported)) == words


def test_get_width_exactly_1_mm_off_passes():
    """Does a get_width exactly 1 mm off the jaw, either way, pass?"""
    for reported in (1e-3, -1e-3):
        rep = width_rep(reported=(reported, 0.0, 0.0, 0.0))
        assert measured("control_width", WIDTH_CASES, {"trace": TRACE}, replay=fake_replay(rep),
                        jaw_width=lambda model, snap: snap.width) == {}


@pytest.mark.parametrize(("index", "record", "words"), [
    (2, RAISED, "open_gripper raised ValueError: the student's own error"),
    (4, MALFORMED, "the evidence of set_gripper_width is unreadable"),
    (3, RAISED, "get_width() raised ValueError: the student's own error"),
    (1, "not a record", "the evidence of get_width() is unreadable"),
    (5, ok(None), "get_width() must be finite; got nan"),  # None reads as NaN
    (7, ok("wide"), "get_width() must be a number; got str"),
], ids=["command-raised", "command-malformed", "get-width-raised", "get-width-malformed", "get-width-none",
        "get-width-str"])
def test_a_bad_width_record_is_told(index, record, words):
    """Is a jaw command or get_width record that is not a record, raised, or is not a number told so, naming the
    call?"""
    rep = width_rep()
    rep.calls[index] = record
    assert width_message(rep) == words


def test_a_width_test_whose_controller_raised_is_told_its_error():
    """Is a GripperController whose construction raised (the only call recorded) told its error?"""
    rep = width_rep(calls=[{"ok": False, "error": "RuntimeError: no jaw"}], snapshots=[None])
    assert width_message(rep) == "GripperController(model, data) raised RuntimeError: no jaw"


@pytest.mark.parametrize("count", [0, 7, 9])
def test_jaw_commands_not_all_run_are_told(count):
    """Is a replay with other than two snapshots per jaw command told the commands were not all run?"""
    assert width_message(width_rep(snapshots=[None] * count)) == "the jaw commands were not all run"


FORCE_CASES = {"control_force": [{"force": 10.0}, {"force": 30.0}]}
FORCE_WAIT = {0: 300}


def force_replays(forces, *, calls=None, snapshots=None):
    """Stand-ins for replay and pad_normal_forces: the pads of case k press ``forces[k]``."""
    seen = []

    def fake(case, trace, waits=None):
        seen.append((case, trace, waits))
        k = len(seen) - 1
        return Replay(None, [None] if snapshots is None else snapshots, [ok(None)] if calls is None else calls,
                      np.zeros(0), 0, waited={0: SimpleNamespace(forces=np.array(forces[k]))})

    return seen, {"replay": fake, "pad_normal_forces": lambda model, snap: snap.forces}


TRACES = {"traces": [{"initial": "first"}, {"initial": "second"}]}


def test_pads_pressing_the_command_pass_and_report_their_forces():
    """Do pads pressing exactly 10 % off the command on either side pass, each trace replayed with its case and
    the grader's 300 steps, and the pad forces reported?"""
    seen, patches = force_replays([[11.0, 9.0], [33.0, 27.0]])
    assert measured("control_force", FORCE_CASES, TRACES, **patches) == {"pad_forces": [[11.0, 9.0], [33.0, 27.0]]}
    assert seen == [(FORCE_CASES["control_force"][0], TRACES["traces"][0], FORCE_WAIT),
                    (FORCE_CASES["control_force"][1], TRACES["traces"][1], FORCE_WAIT)]


@pytest.mark.parametrize(("forces", "words"), [
    ([[after(11.0), 10.0], [30.0, 30.0]], "close_gripper(force=10.0) gives pad normal forces [11.0, 10.0] N after "
     "0.6 s; each must be within 10% of 10.0 N"),
    ([[10.0, before(9.0)], [30.0, 30.0]], "close_gripper(force=10.0) gives pad normal forces [10.0, 9.0] N after "
     "0.6 s; each must be within 10% of 10.0 N"),
    ([[10.0, 10.0], [30.0, 26.54321]], "close_gripper(force=30.0) gives pad normal forces [30.0, 26.54] N after "
     "0.6 s; each must be within 10% of 30.0 N"),
    ([[9.5, 8.0], [30.0, 30.0]], "close_gripper(force=10.0) gives pad normal forces [9.5, 8.0] N after 0.6 s; each "
     "must be within 10% of 10.0 N"),
], ids=["just-past-above", "just-past-below", "second-case", "both-weak"])
def test_a_grip_force_off_is_told_the_pad_forces(forces, words):
    """Is a pad just over 10 % off the commanded force (either way, or in the second case only, or both pads
    weak) told the command, both pads' forces and the allowance?"""
    _, patches = force_replays(forces)
    assert message("control_force", FORCE_CASES, TRACES, **patches) == words


@pytest.mark.parametrize("evidence", [
    None, {}, {"traces": None}, {"traces": ({}, {})}, {"traces": "ab"}, {"traces": [{}]}, {"traces": [{}] * 3},
], ids=["none", "empty", "no-traces", "tuple", "str", "one-short", "one-over"])
def test_unreadable_force_evidence(evidence):
    """Is grip-force evidence that is not a dict, lacks traces, or is not one trace per case told so?"""
    _, patches = force_replays([[10.0, 10.0]] * 3)
    assert message("control_force", FORCE_CASES, evidence, **patches) == (
        "the grip-force evidence is missing or unreadable")


@pytest.mark.parametrize(("calls", "snapshots", "words"), [
    ([ok(None)], [], "close_gripper was not run once"),
    ([ok(None), ok(None)], [None, None], "close_gripper was not run once"),
    ([RAISED], [None], "GripperController(model, data) or close_gripper raised ValueError: the student's own error"),
    ([MALFORMED], [None], "the evidence of GripperController(model, data) or close_gripper is unreadable"),
], ids=["not-run", "run-twice", "raised", "malformed"])
def test_a_grip_not_run_once_is_told(calls, snapshots, words):
    """Is a grip test whose close_gripper did not run exactly once, or whose call raised, told so?"""
    _, patches = force_replays([[10.0, 10.0]] * 2, calls=calls, snapshots=snapshots)
    assert message("control_force", FORCE_CASES, TRACES, **patches) == words


# -- Pick Execution --------------------------------------------------------------------------


def outcome(*, end=0.2, hold=0.2, returned=True, both_pads=True, table=0) -> PickOutcome:
    """A synthetic replayed pick that starts at height 0 and ends ``end`` m up, ``hold`` m at its lowest."""
    return PickOutcome(returned=returned, start_z=0.0, end_z=end, min_hold_z=hold, both_pads=both_pads,
                       finger_table_steps=table, n_steps=2000)


PICK_CASES = {"pick": [{"name": "first"}, {"name": "second"}]}
PICKS = {"traces": ["first", "second"]}
NOT_LIFTED = "the pick did not lift the object: it ended 1.0 cm above its start, and a pick must lift it at least 5 cm."


def pick_message(name: str, outcomes) -> str:
    return message(name, PICK_CASES, PICKS, pick_outcomes=lambda cases, evidence: list(outcomes))


@pytest.mark.parametrize("name", ["pick_lift", "pick_hold", "pick_contacts", "pick_table"])
def test_a_good_pick_passes_every_pick_judge_on_the_picks_of_the_evidence(name):
    """Does a pick that lifts, holds, touches with both pads and never touches the table pass, and is each judge
    given the pick cases and the evidence?"""
    seen = []

    def fake(cases, evidence):
        seen.append((cases, evidence))
        return [outcome(), outcome()]

    assert measured(name, PICK_CASES, PICKS, pick_outcomes=fake) == {}
    assert seen == [(PICK_CASES["pick"], PICKS)]


@pytest.mark.parametrize("name", ["pick_lift", "pick_hold", "pick_contacts", "pick_table"])
def test_a_pick_that_did_not_lift_is_told_so_first(name):
    """Is a second pick that did not lift told so by every pick judge, before its other faults?"""
    bad = outcome(end=0.01, hold=0.0, returned=False, both_pads=False, table=5)
    assert pick_message(name, [outcome(), bad]).startswith(NOT_LIFTED)


@pytest.mark.parametrize(("returned", "text"), [(1, "1"), (False, "False"), (None, "None")])
def test_a_lifted_pick_must_return_true(returned, text):
    """Is execute_pick that lifted the object but returned something other than True told what it returned?"""
    assert pick_message("pick_lift", [outcome(), outcome(returned=returned)]) == (
        f"the object was lifted but execute_pick returned {text}; it must return True")


def test_a_hold_exactly_5_cm_up_passes_and_a_float_lower_fails():
    """Does an object that sinks to exactly 5 cm above its start during the hold pass, and one a float lower fail,
    told how far up it sank to?"""
    assert measured("pick_hold", PICK_CASES, PICKS, pick_outcomes=lambda c, e: [outcome(hold=0.05)] * 2) == {}
    assert pick_message("pick_hold", [outcome(), outcome(hold=before(0.05))]) == (
        "during the 1 s hold the object sank to 5.0 cm above its start (it must stay at least 5 cm up)")
    assert pick_message("pick_hold", [outcome(hold=-0.012)]) == (
        "during the 1 s hold the object sank to -1.2 cm above its start (it must stay at least 5 cm up)")
    assert pick_message("pick_hold", [outcome(hold=-0.3)]) == (
        "during the 1 s hold the object sank to -30.0 cm above its start (it must stay at least 5 cm up)")


def test_a_lifted_object_not_held_by_both_pads_is_told():
    """Is a lifted object that is not touched by both pads at the end of the hold told so?"""
    assert pick_message("pick_contacts", [outcome(), outcome(both_pads=False)]) == (
        "the lifted object is not touched by both finger pads at the end of the hold")


@pytest.mark.parametrize(("steps", "words"), [(1, "1 of 2000 steps (2 ms"), (37, "37 of 2000 steps (74 ms")])
def test_a_pad_on_the_table_is_told_for_how_long(steps, words):
    """Is a pick whose pad touched the table told in how many steps, and how long that is?"""
    assert pick_message("pick_table", [outcome(), outcome(table=steps)]) == (
        f"a finger pad touched the table in {words} of simulated time); it must never touch it")


# -- Quality Evaluation ----------------------------------------------------------------------

FORCE_RULE = "the sum, over the object-gripper contacts, of the magnitude of each contact's force (mj_contactForce)"
SPAN_RULE = ("the diagonal of the smallest axis-aligned box around the object-gripper contact points "
             "(0 for fewer than 2)")
SCORE_RULE = ("0 unless at least 2 object-gripper contacts push with more than 5 N in all, else the force term times "
              "the contact term, each rising in proportion up to 1 at 50 N and at 4 contacts")
METRIC_JUDGES = ["metrics_contacts", "metrics_force", "metrics_span", "metrics_score"]
COUNT = ("n_contacts is {n} for the box {name}, which is not the number of its contacts between the object and the "
         "gripper (gripper_base and the bodies below it; only those count).")
TABLE_HINT = " It counts the object's contacts with the table too."
EVERY_HINT = " It counts every contact in the scene."


@pytest.fixture(scope="module")
def metrics(lab):
    """The reference's metrics of each hidden metric scene, as the kernel records them, by the scene's name."""
    out = {}
    for case in lab["metrics"]:
        model, data = scene(case)
        out[case["name"]] = _plain(reference.evaluate_grasp_quality(model, data, model.body("target_object").id))
    return out


def metric_outputs(lab, metrics, change=None, name=None) -> dict:
    """The reference's metrics, with scene ``name``'s (every scene's if None) changed by ``change(got)``."""
    values = []
    for case in lab["metrics"]:
        got = dict(metrics[case["name"]])
        if change is not None and name in (None, case["name"]):
            got = change(got)
        values.append(ok(got))
    return {"outputs": values}


def counts(case) -> tuple[int, int, bool]:
    """The scene's contacts: all of them, those touching the object, and whether one of those is the table's."""
    model, data = scene(case)
    obj, table = model.body("target_object").id, model.geom_bodyid[model.geom("table_top").id]
    pairs = [tuple(model.geom_bodyid[g] for g in data.contact[i].geom) for i in range(data.ncon)]
    on_object = [p for p in pairs if obj in p]
    return len(pairs), len(on_object), any(table in p for p in on_object)


def by_name(lab, name: str) -> dict:
    return next(c for c in lab["metrics"] if c["name"] == name)


def test_the_metric_scenes_meet_every_count_hint(lab):
    """Do the hidden scenes include one held clear of the table (all its contacts on the gripper) and two with
    object-table contacts, so that both count hints and their absence are met below?"""
    ncon, on_object, table = counts(by_name(lab, "held in the air"))
    assert ncon == on_object > 0 and not table
    for name in ("squeezed on the table", "resting on the table"):
        ncon, on_object, table = counts(by_name(lab, name))
        assert ncon == on_object > 0 and table


def test_right_metrics_pass_every_metric_judge(lab, metrics):
    """Do the reference's metrics pass all four metric judges, contact points in any order, none when there are
    none?"""
    assert metrics["resting on the table"]["contact_points"] == []
    for name in METRIC_JUDGES:
        assert measured(name, lab, metric_outputs(lab, metrics)) == {}
    flipped = metric_outputs(lab, metrics, lambda got: dict(got, contact_points=got["contact_points"][::-1]))
    assert measured("metrics_contacts", lab, flipped) == {}


@pytest.mark.parametrize("name", METRIC_JUDGES)
@pytest.mark.parametrize("evidence", [
    None, {}, {"outputs": None}, {"outputs": "abc"}, {"outputs": ({}, {}, {})}, {"outputs": [{}, {}]},
    {"outputs": [{}, {}, {}, {}]},
], ids=["none", "empty", "no-outputs", "str", "tuple", "one-short", "one-over"])
def test_unreadable_metric_evidence(lab, name, evidence):
    """Is metric evidence that is not a dict, lacks outputs, or is not a list of one record per scene told so?"""
    assert message(name, lab, evidence) == "the metrics evidence is missing or unreadable"


@pytest.mark.parametrize("name", METRIC_JUDGES)
@pytest.mark.parametrize(("record", "words"), [
    (MALFORMED, "the evidence of evaluate_grasp_quality is unreadable"),
    (RAISED, "evaluate_grasp_quality raised ValueError: the student's own error"),
    (ok([1, 2]), "evaluate_grasp_quality must return a dict; got list"),
    (ok(None), "evaluate_grasp_quality must return a dict; got NoneType"),
    (ok({"n_contacts": 0, "total_force": 0.0, "contact_points": []}),
     "evaluate_grasp_quality's dict lacks the keys ['contact_span', 'quality_score']"),
], ids=["malformed", "raised", "list", "none", "missing-keys"])
def test_a_bad_metric_record_is_told(lab, metrics, name, record, words):
    """Is a metrics record (of the last scene) that is not a record, raised, is not a dict or lacks keys told so?"""
    evidence = metric_outputs(lab, metrics)
    evidence["outputs"][2] = record
    assert message(name, lab, evidence) == words


@pytest.mark.parametrize(("name", "key", "value", "words"), [
    ("metrics_contacts", "n_contacts", "eight", "n_contacts must be a number; got str"),
    ("metrics_force", "total_force", None, "total_force must be finite; got nan"),  # None reads as NaN
    ("metrics_span", "contact_span", [0.1, 0.2], "contact_span must be a number; got list"),
    ("metrics_score", "quality_score", float("inf"), "quality_score must be finite; got inf"),
])
def test_a_metric_that_is_not_a_number_is_named(lab, metrics, name, key, value, words):
    """Is a metric that is not a finite number told which metric it is?"""
    assert message(name, lab, metric_outputs(lab, metrics, lambda got: dict(got, **{key: value}))) == words


def test_a_count_of_the_table_contacts_too_says_so(lab, metrics):
    """Is an n_contacts that counts every contact of the object, the table's too, told so (given as a float, it
    is still read as a whole number)?"""
    name = "squeezed on the table"
    _, on_object, _ = counts(by_name(lab, name))
    assert on_object != metrics[name]["n_contacts"]
    evidence = metric_outputs(lab, metrics, lambda got: dict(got, n_contacts=float(on_object)), name)
    assert message("metrics_contacts", lab, evidence) == COUNT.format(n=on_object, name=name) + TABLE_HINT


def test_a_count_off_another_way_gets_no_hint(lab, metrics):
    """Is an n_contacts one too many on the scene held in the air told it is wrong, with no hint?"""
    name = "held in the air"
    n = metrics[name]["n_contacts"] + 1
    evidence = metric_outputs(lab, metrics, lambda got: dict(got, n_contacts=n), name)
    assert message("metrics_contacts", lab, evidence) == COUNT.format(n=n, name=name)


def test_a_count_of_every_contact_says_so(lab, metrics):
    """With the right count taken to be 3, is an n_contacts of every contact in the scene held in the air told it
    counts every contact in the scene?"""
    name = "held in the air"
    ncon, _, _ = counts(by_name(lab, name))
    answer = SimpleNamespace(evaluate_grasp_quality=lambda model, data, body: dict(metrics[name], n_contacts=3))
    evidence = metric_outputs(lab, metrics, lambda got: dict(got, n_contacts=ncon))
    assert message("metrics_contacts", lab, evidence, reference=answer) == COUNT.format(n=ncon, name=name) + EVERY_HINT


@pytest.mark.parametrize(("name", "n", "hint"), [
    ("held in the air", "all", EVERY_HINT),  # as many as all contacts and as the object's, none with the table
    ("held in the air", "all+1", ""),
    ("squeezed on the table", "all", TABLE_HINT),  # the object's contacts with the table among them
    ("squeezed on the table", "all-1", ""),  # table contacts there, but not this count
    ("resting on the table", "all", TABLE_HINT),
    ("resting on the table", "all-1", ""),
])
def test_count_hint_sides(lab, name, n, hint):
    """Does _count_hint say 'with the table too' only when the count is the object's contacts and one of them is
    the table's, 'every contact' only when it is the count of all contacts (and not the first), else nothing?"""
    case = by_name(lab, name)
    ncon, _, _ = counts(case)
    count = {"all": ncon, "all+1": ncon + 1, "all-1": ncon - 1}[n]
    assert judges._count_hint(count, case) == hint


def test_count_hint_of_a_scene_without_contacts(lab):
    """In a scene with no contact at all (the box of the scene held in the air, at its start above the table), does
    _count_hint say 'every contact' for a count of 0 and nothing for a count of 1?"""
    case = {"name": "before the pick", "variant": by_name(lab, "held in the air")["variant"]}
    assert counts(case) == (0, 0, False)
    assert judges._count_hint(0, case) == EVERY_HINT
    assert judges._count_hint(1, case) == ""


@pytest.fixture(scope="module")
def fingers_on_the_table(lab):
    """The scene resting on the table with the gantry lowered 0.36 m: both fingers stand on the table beside the box."""
    case = by_name(lab, "resting on the table")
    model, data = scene(case)
    data.qpos[model.jnt_qposadr[model.joint("gantry_z_joint").id]] = -0.36
    mujoco.mj_forward(model, data)
    return dict(case, name="with the fingers on the table", state=get_state(model, data))


def test_count_hint_counts_only_the_objects_contacts_as_its_own(fingers_on_the_table):
    """With 12 contacts, 4 of them the box's with the table and 8 the fingers' with the table, is a count of the box's
    4 told it counts the table too, a count of all 12 told it counts every contact, and a count of the fingers' 8
    given no hint?"""
    case = fingers_on_the_table
    assert counts(case) == (12, 4, True)
    assert judges._count_hint(4, case) == TABLE_HINT
    assert judges._count_hint(12, case) == EVERY_HINT
    assert judges._count_hint(8, case) == ""


@pytest.mark.parametrize(("points", "words"), [
    ([["x", "y", "z"]] * 8, "contact_points must be a list of (3,) positions"),
    ([[{}, {}, {}]] * 8, "contact_points must be a list of (3,) positions"),
    ([[0.1, 0.2], [0.3]], "contact_points must be a list of (3,) positions"),
    ([0.1] * 7, "contact_points must be a list of (3,) positions"),
    ("points", "contact_points must be a list of (3,) positions"),
    ([[0.0, 0.0, 0.0]] * 7, "contact_points holds 7 points for the box held in the air; it must hold one position per "
     "contact between the object and the gripper"),
], ids=["letters", "dicts", "ragged", "seven-numbers", "str", "seven-points"])
def test_bad_contact_points_are_told(lab, metrics, points, words):
    """Are contact points that are not (3,) positions, or not one per object-gripper contact, told so?"""
    name = "held in the air"
    assert metrics[name]["n_contacts"] == 8
    evidence = metric_outputs(lab, metrics, lambda got: dict(got, contact_points=points), name)
    assert message("metrics_contacts", lab, evidence) == words


def round_metrics(**want) -> SimpleNamespace:
    """The reference's metrics replaced by round ones, for every scene, to meet a limit exactly."""
    base = {"n_contacts": 1, "total_force": 0.0, "contact_points": [[0.0, 0.0, 0.0]], "contact_span": 0.0,
            "quality_score": 0.0}
    return SimpleNamespace(evaluate_grasp_quality=lambda model, data, body: dict(base, **want))


def given(lab, **got) -> dict:
    base = {"n_contacts": 1, "total_force": 0.0, "contact_points": [[0.0, 0.0, 0.0]], "contact_span": 0.0,
            "quality_score": 0.0}
    return {"outputs": [ok(dict(base, **got)) for _ in lab["metrics"]]}


def test_contact_points_exactly_1e_6_off_pass_and_a_float_more_fail(lab):
    """Does a contact point exactly 1e-6 m off pass, either way, and one a float further fail?"""
    for point in ([1e-6, 0.0, 0.0], [0.0, -1e-6, 0.0]):
        assert measured("metrics_contacts", lab, given(lab, contact_points=[point]), reference=round_metrics()) == {}
    for point in ([after(1e-6), 0.0, 0.0], [0.0, 0.0, -after(1e-6)]):
        assert message("metrics_contacts", lab, given(lab, contact_points=[point]), reference=round_metrics()) == (
            "contact_points of the box held in the air are not the positions MuJoCo gives those contacts "
            "(data.contact[i].pos) to within 1e-6 m")


def test_contact_points_are_matched_as_sets():
    """Are contact points compared after sorting both, so any order passes but each point must be there?"""
    want = {"n_contacts": 3, "contact_points": [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]}
    case = {"name": "x"}
    answer = SimpleNamespace(evaluate_grasp_quality=lambda model, data, body: want)
    outputs = {"outputs": [ok(dict(want, contact_points=want["contact_points"][::-1], total_force=0.0,
                                   contact_span=0.0, quality_score=0.0))]}
    fake_scene = mock.MagicMock(return_value=(mock.MagicMock(), None))
    assert measured("metrics_contacts", {"metrics": [case]}, outputs, reference=answer, scene=fake_scene) == {}
    outputs["outputs"][0]["value"]["contact_points"] = [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]
    assert message("metrics_contacts", {"metrics": [case]}, outputs, reference=answer, scene=fake_scene) == (
        "contact_points of the box x are not the positions MuJoCo gives those contacts (data.contact[i].pos) to "
        "within 1e-6 m")


@pytest.mark.parametrize(("name", "key", "want", "at", "past", "words"), [
    ("metrics_force", "total_force", 100.0, 101.0, after(101.0), f"total_force (N) is 101 for the box held in the "
     f"air, more than 1 % off; it is {FORCE_RULE}"),
    ("metrics_force", "total_force", 100.0, 99.0, before(99.0), f"total_force (N) is 99 for the box held in the "
     f"air, more than 1 % off; it is {FORCE_RULE}"),
    ("metrics_force", "total_force", 0.0, 1e-6, after(1e-6), f"total_force (N) is 1e-06 for the box held in the "
     f"air, more than 1 % off; it is {FORCE_RULE}"),
    ("metrics_span", "contact_span", 10000.0, 10001.0, after(10001.0), f"contact_span (m) is 10001 for the box held "
     f"in the air, more than 0.01 % off; it is {SPAN_RULE}"),
    ("metrics_span", "contact_span", 0.0, 1e-6, after(1e-6), f"contact_span (m) is 1e-06 for the box held in the "
     f"air, more than 0.01 % off; it is {SPAN_RULE}"),
    ("metrics_score", "quality_score", 10000.0, 9999.0, before(9999.0), f"quality_score is 9999 for the box held "
     f"in the air, more than 0.01 % off; it is {SCORE_RULE}"),
    ("metrics_score", "quality_score", 0.0, -1e-6, -after(1e-6), f"quality_score is -1e-06 for the box held in the "
     f"air, more than 0.01 % off; it is {SCORE_RULE}"),
], ids=["force-above", "force-below", "force-floor", "span-rel", "span-floor", "score-rel", "score-floor"])
def test_a_metric_at_its_tolerance_passes_and_a_float_past_fails(lab, name, key, want, at, past, words):
    """Does a metric exactly at its tolerance (1 % of the answer for the force, 0.01 % for span and score, never
    under 1e-6) pass, and one a float past it fail, told the rule but not the answer?"""
    answer = round_metrics(**{key: want})
    assert measured(name, lab, given(lab, **{key: at}), reference=answer) == {}
    assert message(name, lab, given(lab, **{key: past}), reference=answer) == words


@pytest.mark.parametrize(("got", "want", "rel", "passes"), [
    (101.0, 100.0, 0.01, True), (after(101.0), 100.0, 0.01, False),
    (-101.0, -100.0, 0.01, True), (before(-101.0), -100.0, 0.01, False),  # relative to the size of the answer
    (1e-6, 0.0, 0.01, True), (after(1e-6), 0.0, 0.01, False),  # the floor
    (2e-5 + 9e-7, 2e-5, 0.01, True), (2e-5 + 1.1e-6, 2e-5, 0.01, False),  # 1 % of it is under the floor
    (10001.0, 10000.0, 1e-4, True), (after(10001.0), 10000.0, 1e-4, False),
], ids=["above", "above-past", "negative", "negative-past", "floor", "floor-past", "small", "small-past",
        "rel", "rel-past"])
def test_close_is_relative_with_a_floor(got, want, rel, passes):
    """Does _close allow rel times the answer's size, never less than 1e-6, and tell only the value, the box, the
    percentage and the rule?"""
    case = {"name": "in a test"}
    if passes:
        assert judges._close(got, want, rel, "a metric", case, "the rule") is None
    else:
        with pytest.raises(Fail) as failed:
            judges._close(got, want, rel, "a metric", case, "the rule")
        assert str(failed.value) == f"a metric is {got:.6g} for the box in a test, more than {100 * rel:g} % off; " \
                                    "it is the rule"


@pytest.mark.parametrize("bad", [None, float("nan"), float("inf")], ids=["null", "nan", "inf"])
def test_contact_points_that_are_not_numbers_fail(lab, metrics, bad):
    """Are contact points with null (None), NaN or infinite coordinates, one per contact and the count right, failed
    with what they must be, rather than passed (NaN > 1e-6 is False)?"""
    name = "held in the air"
    evidence = metric_outputs(lab, metrics, lambda got: dict(got, contact_points=[[bad] * 3] * 8), name)
    assert message("metrics_contacts", lab, evidence) == (
        f"contact_points of the box {name} hold entries that are not finite numbers (None, NaN or inf); each must be "
        "the (3,) position MuJoCo gives its contact, in metres")


@pytest.mark.parametrize("count", [8.7, 8.000001])
def test_a_contact_count_that_is_not_whole_fails(lab, metrics, count):
    """Is n_contacts that is not a whole number (8.7 where 8 is right) failed instead of being cut down to 8?"""
    name = "held in the air"
    evidence = metric_outputs(lab, metrics, lambda got: dict(got, n_contacts=count), name)
    assert message("metrics_contacts", lab, evidence) == f"n_contacts must be a whole number of contacts; got {count}"
