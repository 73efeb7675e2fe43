"""autograder.assignments.lab07_01_extensions.judges: the extensions' judges pass the reference, fail garbage
without crashing, and see through a teleported box.

autograder.assignments.lab07_01_extensions.judges: the exact message a student reads for each way a check fails.

Each test hands one judge (or one of its message helpers) evidence that takes one ``raise Fail``
branch, on small hidden cases written here by hand (an object, a cone, a wrench set), and
compares the whole message, or its distinctive parts, with text written in the test. Numbers at
a tolerance are chosen to be exactly representable, so the limit itself is pinned: at the limit
passes, just past it fails.
"""

from __future__ import annotations

import json
from types import SimpleNamespace
from unittest import mock

import mujoco
import numpy as np
import pytest

from autograder.assignments.lab07_01_extensions import judges as ext_judges
from autograder.assignments.lab07_01_extensions import recorders as ext_recorders
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.assignments.lab07_01_extensions.cases import make_cases
from autograder.assignments.lab07_01_extensions.oracles import synthesis
from autograder.core import registry
from autograder.core.picks import PickOutcome
from autograder.core.recording import Inputs, get_state, variant_from
from autograder.core.verdict import Fail, judge
from grasplab.grasps import Contact
from grasplab.kinematics import arm_targets, mat_to_quat, quat_to_mat
from grasplab.variants import build_variant

EXT = registry.get("lab07_01_extensions")


def _reference_evidence(grade_id: str, inputs: Inputs) -> dict:
    """What the reference's code records for ``grade_id``, with the recorder and options its cell declares."""
    cell = EXT.cell(grade_id)
    recorder = getattr(ext_recorders, cell.recorder)
    return recorder(getattr(reference_ext, cell.function), inputs, **cell.options)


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


@pytest.fixture(scope="module")
def inputs(cases):
    """What the kernel is handed for ``cases``: the staged data and the late files (the course's controller)."""
    files = EXT.kernel_inputs(cases)
    files.update({name: late.make(cases) for name, late in EXT.late_files.items()})
    return Inputs(json.loads(files["cases.json"]), files=files)


@pytest.mark.parametrize("grade_id", sorted(EXT.judges))
def test_garbage_evidence_fails_with_a_message_and_never_crashes(cases, grade_id):
    """Does every judge turn unreadable evidence, of the wrong length or with nonsense values (NaN, wrong types
    and shapes, errors without text), into a Fail with a message, never into an exception of another kind?"""
    for evidence in (None, 3, "x", [], {}, {"outputs": None}, *_garbage(grade_id, cases)):
        with pytest.raises(Fail) as failed:
            EXT.judges[grade_id](cases, evidence)
        assert str(failed.value), (grade_id, evidence)


@pytest.mark.parametrize("grade_id", sorted(EXT.judges))
def test_the_reference_passes(cases, inputs, grade_id):
    """Does the reference's own evidence pass each of the 14 judges, on this student's cases?"""
    assert len(EXT.judges) == 14
    verdict = judge(grade_id, cases, _reference_evidence(grade_id, inputs), EXT.judges)
    assert verdict.passed, verdict.message


def test_a_teleported_box_scores_nothing(cases, inputs):
    """If reactive_pick lifts the box by writing its position, does the replay catch it and fail the cell?"""
    def teleport(controller, pre_grasp, grasp, lift_height=0.15):
        model, data = controller.model, controller.data
        adr = model.jnt_qposadr[model.body_jntadr[model.body("target_object").id]]
        reference_ext.reactive_pick(controller, pre_grasp, grasp, lift_height)
        data.qpos[adr + 2] += 0.2
        mujoco.mj_forward(model, data)
        return True

    evidence = ext_recorders.record_reactive_picks(teleport, inputs, key="holds")
    verdict = judge("reactive_holds", cases, evidence, EXT.judges)
    assert not verdict.passed and "diverged from a replay" in verdict.message


def _changed(evidence: dict, change) -> dict:
    """``evidence`` with each output's value replaced by ``change(value, index)``."""
    changed = json.loads(json.dumps(evidence))
    for i, record in enumerate(changed["outputs"]):
        record["value"] = change(record["value"], i)
    return changed


@pytest.fixture(scope="module")
def perception_evidence(inputs):
    return _reference_evidence("perception_size", inputs)


def test_full_extents_get_the_half_extent_hint(cases, perception_evidence):
    """Are sizes twice the half-extents told that half_size holds half-extents, and sizes off otherwise not?"""
    doubled = _changed(perception_evidence, lambda v, _: [v[0], v[1], [2 * h for h in v[2]]])
    verdict = judge("perception_size", cases, doubled, EXT.judges)
    assert not verdict.passed and "half-extents, not full ones" in verdict.message
    off = _changed(perception_evidence, lambda v, _: [v[0], v[1], [h + 0.01 for h in v[2]]])
    verdict = judge("perception_size", cases, off, EXT.judges)
    assert not verdict.passed and "half-extents" not in verdict.message and "hidden scene 0" in verdict.message


def test_a_yaw_in_degrees_is_told_so(cases, perception_evidence):
    """Is a yaw given in degrees told it would be right read as degrees, and a yaw off by 0.5 rad not?"""
    degrees = _changed(perception_evidence, lambda v, _: [v[0], float(np.degrees(v[1])) + 180.0, v[2]])
    verdict = judge("perception_yaw", cases, degrees, EXT.judges)
    assert not verdict.passed and "read as degrees" in verdict.message
    off = _changed(perception_evidence, lambda v, _: [v[0], v[1] + 0.5, v[2]])
    verdict = judge("perception_yaw", cases, off, EXT.judges)
    assert not verdict.passed and "read as degrees" not in verdict.message


def test_a_wrong_position_estimate_hides_the_truth(cases, perception_evidence):
    """Is a centre put on the top face told it is off in height, without the truth or the distance?"""
    high = _changed(perception_evidence, lambda v, i: [[v[0][0], v[0][1], v[0][2] + cases["perception"][i]
                                                        ["half_size"][2]], v[1], v[2]])
    verdict = judge("perception_position", cases, high, EXT.judges)
    truth = cases["perception"][0]
    assert not verdict.passed and "(in height)" in verdict.message
    assert "mm off (" in verdict.message and f"{truth['half_size'][2]:.3f}" not in verdict.message


def _roll_quats(grasp, keep_top: bool):
    """A candidate (pre, grasp, width, approach) with its quaternions written [x, y, z, w] (not the top ones if
    ``keep_top``)."""
    pre, pose, width, approach = grasp
    if keep_top and approach == "top":
        return grasp
    return [pre[:3] + pre[4:] + pre[3:4], pose[:3] + pose[4:] + pose[3:4], width, approach]


@pytest.mark.parametrize("keep_top", [True, False], ids=["side", "top"])
def test_candidate_quaternions_in_xyzw_order_are_pointed_out(cases, inputs, keep_top):
    """Are candidates whose quaternions are written [x, y, z, w] told that MuJoCo's order is [w, x, y, z]?"""
    evidence = _changed(_reference_evidence("synthesis_candidates", inputs),
                        lambda v, _: [_roll_quats(g, keep_top) for g in v])
    verdict = judge("synthesis_candidates", cases, evidence, EXT.judges)
    assert not verdict.passed and "[x, y, z, w]" in verdict.message


def test_a_narrow_candidate_width_says_which_way_not_the_width(cases, inputs):
    """Is a candidate 2 cm too narrow told it is narrower than the object, without the object's extent?"""
    evidence = _changed(_reference_evidence("synthesis_candidates", inputs),
                        lambda v, _: [[g[0], g[1], g[2] - 0.02, g[3]] for g in v])
    verdict = judge("synthesis_candidates", cases, evidence, EXT.judges)
    assert not verdict.passed and "narrower than the object across the jaw" in verdict.message
    right = _reference_evidence("synthesis_candidates", inputs)["outputs"][0]["value"][0][2]
    assert f"{right - 0.01:.3f}" not in verdict.message


def test_outward_normals_are_told_so(cases, inputs):
    """Are contact normals that point out of the object told so, and normals wrong in another way not?"""
    evidence = _reference_evidence("closure_contacts", inputs)
    flipped = _changed(evidence, lambda v, _: [[c[0], [-n for n in c[1]], c[2]] for c in v])
    verdict = judge("closure_contacts", cases, flipped, EXT.judges)
    assert not verdict.passed and "points out of the object" in verdict.message
    turned = _changed(evidence, lambda v, _: [[c[0], [c[1][1], c[1][2], c[1][0]], c[2]] for c in v])
    verdict = judge("closure_contacts", cases, turned, EXT.judges)
    assert not verdict.passed and "points out" not in verdict.message


def test_unscaled_torques_are_told_so(cases, inputs):
    """Are torques that are not divided by the length told so, and torques doubled not?"""
    evidence = _reference_evidence("closure_wrenches", inputs)
    lengths = [case["length"] for case in cases["closure"]["wrenches"]]
    unscaled = _changed(evidence, lambda v, i: [w[:3] + [t * lengths[i] for t in w[3:]] for w in v])
    verdict = judge("closure_wrenches", cases, unscaled, EXT.judges)
    assert not verdict.passed and "not divided by the length" in verdict.message
    doubled = _changed(evidence, lambda v, _: [w[:3] + [2 * t for t in w[3:]] for w in v])
    verdict = judge("closure_wrenches", cases, doubled, EXT.judges)
    assert not verdict.passed and "divided" not in verdict.message


def test_an_absolute_slip_speed_is_told_so(cases, inputs):
    """Is the object's own speed, given as the slip speed, told to subtract the gripper's, without the answer?"""
    from autograder.core.recording import scene

    def own_speed(_, i):
        model, data = scene(cases["reactive"]["slip"][i])
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, model.body("target_object").id, velocity, 0)
        return float(np.linalg.norm(velocity[3:]))

    evidence = _reference_evidence("reactive_slip", inputs)
    verdict = judge("reactive_slip", cases, _changed(evidence, own_speed), EXT.judges)
    assert not verdict.passed and "subtract gripper_base's velocity" in verdict.message
    want = evidence["outputs"][0]["value"]
    assert f"{want:.5f}" not in verdict.message
    verdict = judge("reactive_slip", cases, _changed(evidence, lambda v, _: 2 * v + 0.1), EXT.judges)
    assert not verdict.passed and "subtract" not in verdict.message


def test_a_reactive_pick_that_never_rises_names_the_box_and_the_mode(cases, inputs):
    """Does a reactive pick that grips but never lifts get the failed-pick message: the box, 'missed', advice?"""
    def grips_only(controller, pre_grasp, grasp, lift_height=0.15):
        controller.open_gripper(0.1)
        controller.move_to_pose(pre_grasp, 500)
        controller.move_to_pose(grasp, 300)
        controller.close_gripper(30)
        return False

    evidence = ext_recorders.record_reactive_picks(grips_only, inputs, key="holds")
    verdict = judge("reactive_holds", cases, evidence, EXT.judges)
    v = cases["reactive"]["holds"][0]["variant"]
    assert not verdict.passed and verdict.message.startswith("reactive_pick did not lift the box")
    assert "Failure mode: missed." in verdict.message and f"{v['mass']:.2f} kg" in verdict.message


BOX = {"xy": [0.5, 0.0], "half_size": [0.03, 0.02, 0.025], "mass": 0.2, "friction": 0.8, "shape": "box", "yaw": 0.0}
DESCRIBED = "the box at [0.5, 0.0, 0.425] m, half-sizes [0.03, 0.02, 0.025] m, yaw 0 deg"
RAISED = {"ok": False, "error": "RuntimeError: boom"}
MALFORMED = {"value": 1.0}  # no "ok": not a call record
CONE_EDGES = [[0.5, 0.0, 1.0], [0.0, 0.5, 1.0], [-0.5, 0.0, 1.0], [0.0, -0.5, 1.0]]  # n = +z, mu = 0.5, m = 4
CROSS = np.vstack([np.eye(6), -np.eye(6)]).tolist()  # force closure, epsilon 1 / sqrt(6)
ONE_SIDED = np.vstack([np.eye(6), 0.5 * np.ones((1, 6))]).tolist()  # rank 6, origin outside the hull


def ok(value) -> dict:
    return {"ok": True, "value": value}


def outputs(*records) -> dict:
    return {"outputs": list(records)}


def message(grade_id: str, cases: dict, evidence) -> str:
    """The message of the Fail that judge ``grade_id`` raises on ``evidence``."""
    with pytest.raises(Fail) as failed:
        EXT.judges[grade_id](cases, evidence)
    return str(failed.value)


def cone_case(normal=(0.0, 0.0, 2.0), mu=0.5, m=4) -> dict:
    return {"closure": {"cones": [{"normal": list(normal), "mu": mu, "m": m}]}}


def cone_message(edges, **case) -> str:
    return message("closure_cone", cone_case(**case), outputs(ok(edges)))


@pytest.fixture(scope="module")
def box():
    return variant_from({"variant": BOX})


@pytest.fixture(scope="module")
def candidates(box):
    """The reference's 16 candidates of BOX (12 top, one from each side), as plain lists."""
    return [[list(map(float, g.pre_grasp)), list(map(float, g.grasp)), float(g.width), g.approach]
            for g in synthesis.candidates_of(box)]


# -- Evidence that cannot be read --------------------------------------------------------------

FEASIBILITY = {"variant": BOX, "grasp": {"pre_grasp": [0.5, 0.0, 0.55, 0.0, 1.0, 0.0, 0.0],
                                         "grasp": [0.5, 0.0, 0.495, 0.0, 1.0, 0.0, 0.0], "width": 0.07,
                                         "approach": "top"}}
ONE_EACH = {  # grade_id: (cases with one item, what _outputs calls the evidence, the function value_of names)
    "synthesis_candidates": ({"synthesis": [BOX]}, "candidate", "generate_candidates"),
    "synthesis_ranking": ({"synthesis": [BOX]}, "ranking", "rank_grasps"),
    "synthesis_feasible": ({"feasibility": [FEASIBILITY]}, "feasibility", "is_feasible"),
    "perception_position": ({"perception": [BOX]}, "perception", "estimate_object_pose"),
    "perception_yaw": ({"perception": [BOX]}, "perception", "estimate_object_pose"),
    "perception_size": ({"perception": [BOX]}, "perception", "estimate_object_pose"),
    "closure_cone": (cone_case(), "cone", "friction_cone"),
    "closure_wrenches": ({"closure": {"wrenches": [{"contacts": [], "center": [0, 0, 0], "m": 4, "length": 0.5}]}},
                         "wrench", "contact_wrenches"),
    "closure_epsilon": ({"closure": {"epsilon": [CROSS]}}, "closure", "closure"),
    "closure_degenerate": ({"closure": {"degenerate": [[]]}}, "degenerate closure", "closure"),
    "closure_contacts": ({"closure": {"contacts": [{"variant": BOX}]}}, "contact", "grasp_contacts"),
    "reactive_slip": ({"reactive": {"slip": [{"variant": BOX}]}}, "slip", "slip_speed"),
}


@pytest.mark.parametrize("grade_id", sorted(ONE_EACH))
def test_missing_evidence_names_the_evidence(grade_id):
    """Is evidence without outputs, or with one output too many or too few, refused as 'the <what> evidence is
    missing or unreadable', naming the judge's own kind of evidence?"""
    cases, what, _ = ONE_EACH[grade_id]
    want = f"the {what} evidence is missing or unreadable"
    for evidence in (None, {"outputs": None}, outputs(), outputs(ok(1.0), ok(1.0))):
        assert message(grade_id, cases, evidence) == want


@pytest.mark.parametrize("grade_id", sorted(ONE_EACH))
def test_an_unreadable_record_names_the_function(grade_id):
    """Is a record that is not a call record refused as 'the evidence of <function> is unreadable'?"""
    cases, _, function = ONE_EACH[grade_id]
    for record in (MALFORMED, "x", None):
        assert message(grade_id, cases, outputs(record)) == f"the evidence of {function} is unreadable"


@pytest.mark.parametrize("grade_id", sorted(set(ONE_EACH) - {"closure_degenerate"}))
def test_a_call_that_raised_names_the_function_and_the_error(grade_id):
    """Does a call that raised tell the student which function raised what ('<function> raised <error>'), and
    'an error' when the record has no text?"""
    cases, _, function = ONE_EACH[grade_id]
    assert message(grade_id, cases, outputs(RAISED)) == f"{function} raised RuntimeError: boom"
    assert message(grade_id, cases, outputs({"ok": False})) == f"{function} raised an error"


@pytest.mark.parametrize("grade_id", ["reactive_holds", "reactive_gentle"])
def test_reactive_pick_evidence_that_cannot_be_replayed(grade_id):
    """Is reactive pick evidence without traces refused as missing, and a trace without one checkpoint as
    'reactive_pick was not run once'?"""
    cases = {"reactive": {grade_id.split("_")[1]: [{"variant": BOX}]}}
    assert message(grade_id, cases, {"traces": []}) == "the pick evidence is missing or unreadable"
    assert message(grade_id, cases, {"traces": [{"checkpoints": []}]}) == \
        "reactive_pick was not run once: the evidence is inconsistent"


# -- Grasp synthesis ---------------------------------------------------------------------------


def test_candidates_that_are_not_a_list_name_the_object():
    """Is a generate_candidates result that is not a non-empty list told so, with the object described to 3
    places and its yaw in whole degrees?"""
    obj = {**BOX, "xy": [0.51234, -0.04321], "half_size": [0.03004, 0.02, 0.025], "yaw": 0.3}
    want = ("generate_candidates must return a non-empty list of Grasp for the box at [0.512, -0.043, 0.425] m, "
            "half-sizes [0.03, 0.02, 0.025] m, yaw 17 deg")
    for value in ("x", [], None):
        assert message("synthesis_candidates", {"synthesis": [obj]}, outputs(ok(value))) == want


def test_a_malformed_candidate_is_told_what_a_grasp_is(candidates):
    """Is a candidate that is not (pre_grasp (7,), grasp (7,), width, approach), or holds a NaN, told so?"""
    cases = {"synthesis": [BOX]}
    assert message("synthesis_candidates", cases, outputs(ok([*candidates, [[1, 2]]]))) == \
        f"generate_candidates for {DESCRIBED}: a grasp must be Grasp(pre_grasp (7,), grasp (7,), width, approach)"
    nan = [candidates[0][0], candidates[0][1], float("nan"), "top"]
    assert message("synthesis_candidates", cases, outputs(ok([nan]))) == \
        f"generate_candidates for {DESCRIBED}: a grasp holds a NaN or an infinite number"


def test_a_wrong_candidate_is_named_by_its_index_and_approach(candidates):
    """Is the first wrong candidate named by index and approach, with what is wrong with it?"""
    value = [list(g) for g in candidates]
    value[3] = [value[3][0][:3] + [2 * q for q in value[3][0][3:]], *value[3][1:]]
    assert message("synthesis_candidates", {"synthesis": [BOX]}, outputs(ok(value))) == \
        f"candidate 3 (top) of {DESCRIBED}: its pre_grasp quaternion has norm 2.000, not 1"


def test_candidate_problems_each_say_what_is_wrong(box, candidates):
    """Does each check of a candidate say what is wrong in words and numbers (offsets in mm to 1 place, heights
    and widths in m to 3 places)?"""
    grasps = [synthesis.as_grasp(g) for g in candidates]
    top, side = grasps[0], grasps[12]  # top: grasp at z 0.45, width 0.07; side: from +x, grasp at x 0.55

    def moved(g, which, index, by):
        pose = np.array(getattr(g, which), dtype=float)
        pose[index] += by
        return g._replace(**{which: pose})

    assert ext_judges._candidate_problem(box, moved(top, "grasp", 0, 0.006)) == \
        "its grasp is 6.0 mm off the vertical through the object's centre"
    assert ext_judges._candidate_problem(box, moved(top, "pre_grasp", 1, -0.0125)) == \
        "its pre_grasp is 12.5 mm off the vertical through the object's centre"
    assert ext_judges._candidate_problem(box, moved(moved(top, "grasp", 2, 0.1), "pre_grasp", 2, 0.2)) == \
        "its grasp height 0.550 m is not within 3 cm below to 6 cm above the object's top (0.450 m)"
    assert ext_judges._candidate_problem(box, moved(top, "pre_grasp", 2, -0.08)) == \
        "its pre_grasp is not at least 3 cm above its grasp"
    assert ext_judges._candidate_problem(box, top._replace(width=0.05)) == \
        ("its width 0.050 m is narrower than the object across the jaw: it must be at least the object's extent "
         "along the jaw's closing direction, and at most 3 cm more")
    assert ext_judges._candidate_problem(box, top._replace(width=0.101)) == \
        ("its width 0.101 m is more than 3 cm wider than the object across the jaw: it must be at least the "
         "object's extent along the jaw's closing direction, and at most 3 cm more")
    assert ext_judges._candidate_problem(box, top._replace(approach="down")) == \
        "its approach 'down' is not one of 'top', '+x', '-x', '+y', '-y'"
    assert ext_judges._candidate_problem(box, moved(side, "grasp", 1, 0.007)) == \
        "its grasp is 7.0 mm to the side of the line through the object's centre"
    assert ext_judges._candidate_problem(box, moved(side, "grasp", 0, 0.06)) == \
        ("its grasp stands 0.110 m out from the centre along +x, and it must stand between the object's face and "
         "5 cm beyond it (the face's distance from the centre depends on the shape, size and yaw)")
    assert ext_judges._candidate_problem(box, moved(side, "pre_grasp", 0, -0.06)) == \
        ("its pre_grasp stands 0.070 m out from the centre along +x, and it must stand more than 5 cm beyond the "
         "object's face (the face's distance from the centre depends on the shape, size and yaw)")
    assert ext_judges._candidate_problem(box, moved(moved(side, "grasp", 2, 0.03), "pre_grasp", 2, 0.03)) == \
        "its grasp height is outside the object's height"


def test_top_grasps_that_do_not_vary_are_counted(candidates):
    """Are top grasps all at one jaw direction and one height told how many of each there are, and what to make?"""
    value = [candidates[0], *candidates[12:]]
    assert message("synthesis_candidates", {"synthesis": [BOX]}, outputs(ok(value))) == \
        (f"for {DESCRIBED} the top grasps use 1 jaw direction(s) at least 20 deg apart and 1 height(s) at least "
         "1 cm apart; make at least 2 of each")


def test_a_missing_side_is_listed(candidates):
    """Are candidates without a side grasp from -y told which sides they have, sorted?"""
    assert message("synthesis_candidates", {"synthesis": [BOX]}, outputs(ok(candidates[:15]))) == \
        (f"for {DESCRIBED} there are side grasps from ['+x', '+y', '-x']; make one from each of +x, -x, +y and -y")


def test_the_reference_candidates_are_counted(candidates):
    """Does a right set of candidates pass, measured as how many there are per object?"""
    assert ext_judges.synthesis_candidates({"synthesis": [BOX, BOX]}, outputs(ok(candidates), ok(candidates))) == \
        {"candidates": [16, 16]}


def test_is_feasible_answers_are_judged_with_the_reason():
    """Is a non-bool answer refused, and a wrong answer told the grasp, what was said and why it is wrong?"""
    wide = {**FEASIBILITY, "grasp": {**FEASIBILITY["grasp"], "width": 0.2}}
    cases = {"feasibility": [FEASIBILITY, wide]}
    assert message("synthesis_feasible", cases, outputs(ok(1), ok(False))) == \
        "is_feasible must return True or False; it returned 1"
    assert message("synthesis_feasible", cases, outputs(ok(False), ok(False))) == \
        ("hidden grasp 0 (top grasp at [0.5, 0.0, 0.495] m, width 0.070 m): is_feasible said False, but it is "
         "feasible (reachable, opens wide enough, clear of the table)")
    assert message("synthesis_feasible", cases, outputs(ok(True), ok(True))) == \
        ("hidden grasp 1 (top grasp at [0.5, 0.0, 0.495] m, width 0.200 m): is_feasible said True, but it is "
         "infeasible: its width 0.200 m is outside the jaw's range (0, 0.120] m")
    assert ext_judges.synthesis_feasible(cases, outputs(ok(True), ok(False))) == {"grasps": 2}


def _ranking(lifts: list[bool], extra=()):
    """A stand-in for the synthesis oracle whose trials lift as ``lifts`` says (rise 2 cm when they do not), and
    whose candidates are the reference's plus ``extra``."""
    trials = iter(lifts)

    def try_grasp(variant, grasp):
        lifted = next(trials)
        return SimpleNamespace(lifted=lifted, rise=0.2 if lifted else 0.0234)

    return SimpleNamespace(as_grasp=synthesis.as_grasp, infeasible_because=synthesis.infeasible_because,
                           candidates_of=lambda v: [*synthesis.candidates_of(v), *extra], try_grasp=try_grasp)


def test_rankings_are_judged_with_messages(candidates):
    """Is a ranking that is not a list, holds a malformed grasp, a new grasp or an infeasible one, or whose top
    grasp drops the object, told which and where?"""
    cases = {"synthesis": [BOX]}
    wide = [candidates[0][0], candidates[0][1], 0.2, "top"]
    with mock.patch.object(ext_judges, "synthesis", _ranking([False], extra=[synthesis.as_grasp(wide)])):
        assert message("synthesis_ranking", cases, outputs(ok([]))) == \
            f"rank_grasps must return a non-empty list of feasible Grasp for {DESCRIBED}"
        assert message("synthesis_ranking", cases, outputs(ok([[1]]))) == \
            f"rank_grasps for {DESCRIBED}: a grasp must be Grasp(pre_grasp (7,), grasp (7,), width, approach)"
        new = [candidates[0][0], candidates[0][1], 0.071, "top"]
        assert message("synthesis_ranking", cases, outputs(ok([candidates[1], new]))) == \
            (f"rank_grasps returned a grasp for {DESCRIBED} (#1, top) that is not one of the candidates it was "
             "given: it must rank them, not make new ones")
        assert message("synthesis_ranking", cases, outputs(ok([candidates[12], wide]))) == \
            (f"rank_grasps kept an infeasible grasp for {DESCRIBED} (#1, top): its width 0.200 m is outside the "
             "jaw's range (0, 0.120] m")
        assert message("synthesis_ranking", cases, outputs(ok([candidates[12]]))) == \
            (f"your top-ranked grasp lifted 0 of 1 hidden objects (at least 1 needed); it failed on {DESCRIBED} "
             "(+x grasp, rise 2.3 cm)")
    six = {"synthesis": [BOX] * 6}
    with mock.patch.object(ext_judges, "synthesis", _ranking([True, False, True, False, True, True])):
        assert message("synthesis_ranking", six, outputs(*[ok([candidates[0]])] * 6)) == \
            (f"your top-ranked grasp lifted 4 of 6 hidden objects (at least 5 needed); it failed on {DESCRIBED} "
             f"(top grasp, rise 2.3 cm); {DESCRIBED} (top grasp, rise 2.3 cm)")
    with mock.patch.object(ext_judges, "synthesis", _ranking([True, False, True, True, True, True])):
        assert ext_judges.synthesis_ranking(six, outputs(*[ok([candidates[0]])] * 6)) == {"lifted": 5, "objects": 6}


# -- Grasp synthesis: the quaternion-order hint ------------------------------------------------

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # 180 deg about x: gripper +z points down, the jaw closes along x
FROM_PLUS_X = np.array([0.5, 0.5, -0.5, -0.5])  # gripper +z along -x, +y up, the jaw closing along y
XYZW = ("Read in the order [x, y, z, w] it would be right: MuJoCo orders a quaternion [w, x, y, z], the scalar part "
        "first.")
TURNED = ("It is turned by about 180 deg, which is what a quaternion with its parts in the wrong order often gives: "
          "MuJoCo's order is [w, x, y, z], the scalar part first.")


def tilted(angle: float) -> np.ndarray:
    """DOWN turned by ``angle`` rad about the gripper's own y: approach and jaw tilt by ``angle`` (a wrist roll)."""
    return np.array([0.0, np.cos(angle / 2), 0.0, np.sin(angle / 2)])


def pitched(angle: float) -> np.ndarray:
    """DOWN turned by ``angle`` rad about the world x: the approach tilts by ``angle``, the jaw stays level."""
    return np.array([-np.sin(angle / 2), np.cos(angle / 2), 0.0, 0.0])


def test_the_wanted_approach_of_each_approach():
    """Must gripper +z point down for a top grasp, at the object (against the side it comes from) for a side grasp,
    and is there no wanted direction for an approach that is not one of the five?"""
    assert ext_judges._wanted_approach("top").tolist() == [0.0, 0.0, -1.0]
    assert {a: ext_judges._wanted_approach(a).tolist() for a in ("+x", "-x", "+y", "-y")} == \
        {"+x": [-1.0, 0.0, 0.0], "-x": [1.0, 0.0, 0.0], "+y": [0.0, -1.0, 0.0], "-y": [0.0, 1.0, 0.0]}
    assert ext_judges._wanted_approach("down") is None


TURN_OK = [  # approach, quaternion, whether it passes every orientation check
    ("top", DOWN, True), ("top", 1.0005 * DOWN, True), ("top", 1.002 * DOWN, False),  # norm within 1e-3 of 1
    ("down", DOWN, False),  # an unknown approach has no right orientation
    ("+x", FROM_PLUS_X, True), ("-y", np.array([0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)]), True),
    ("+x", DOWN, False),  # reachable and level, but pointing down, not at the object
    ("top", tilted(0.0011), False), ("top", tilted(0.01), False),  # a wrist roll of more than 1e-3 rad
    ("top", pitched(np.radians(2.001)), False),  # an approach more than 2 deg off
]


@pytest.mark.parametrize(("approach", "quat", "right"), TURN_OK,
                         ids=["down", "norm-1.0005", "norm-1.002", "unknown", "from-+x", "from--y", "+x-down",
                              "roll-1.1e-3", "roll-0.01", "pitch-2.001deg"])
def test_which_turns_pass_the_orientation_checks(box, approach, quat, right):
    """Does _turn_ok pass a quaternion of a unit norm (within 1e-3) whose approach axis is within 2 deg of the wanted
    one and which needs at most 1e-3 rad of wrist roll, and nothing for an unknown approach?"""
    model = build_variant(box)
    assert ext_judges._turn_ok(model, SimpleNamespace(approach=approach), np.r_[0.5, 0.0, 0.5, quat], quat) == right


def exactly_at(make, angle: float, measure, limit: float) -> np.ndarray:
    """``make(a)`` for the float ``a`` nearest ``angle`` (within 2000 float steps) at which ``measure`` of it is exactly
    ``limit``: sines and cosines may round differently on another machine, so the exact one is looked for."""
    for k in sorted(range(-2000, 2001), key=abs):
        quat = make(angle + k * np.spacing(angle))
        if measure(quat) == limit:
            return quat
    raise AssertionError(f"no angle near {angle} rad gives exactly {limit}")


def test_the_orientation_limits_themselves_pass(box):
    """Does _turn_ok pass a top candidate's quaternion that needs exactly 1e-3 rad of wrist roll, and one whose approach
    axis is exactly 2 deg off (its cosine to straight down exactly cos 2 deg), the limits being included?"""
    model = build_variant(box)
    roll = exactly_at(tilted, 1e-3, lambda q: arm_targets(model, np.r_[0.5, 0.0, 0.5, q]).roll_residual, 1e-3)
    pitch = exactly_at(pitched, np.radians(2.0), lambda q: quat_to_mat(q)[:, 2] @ np.array([0.0, 0.0, -1.0]),
                       np.cos(np.radians(2.0)))
    for quat in (roll, pitch):
        assert ext_judges._turn_ok(model, SimpleNamespace(approach="top"), np.r_[0.5, 0.0, 0.5, quat], quat)


def test_the_order_hint_of_a_candidate(box):
    """Is a candidate whose quaternion is the right one written [x, y, z, w] told so (a top one and a side one), one
    pointing straight up (180 deg from down) told it is turned by about 180 deg, and one merely tilted by 30 deg, or of
    an unknown approach, told nothing?"""
    model = build_variant(box)
    top, side, unknown = (SimpleNamespace(approach=a) for a in ("top", "+x", "down"))
    yawed = reference_ext.top_quat(0.3)  # [0, cos 0.15, sin 0.15, 0]: down, the jaw turned 0.3 rad
    up = np.array([np.cos(0.25), 0.0, 0.0, np.sin(0.25)])  # up, turned 0.5 rad about z; cosine to down -1 - 2e-16

    def hint(g, quat) -> str:
        return ext_judges._order_hint(model, g, np.r_[0.5, 0.0, 0.5, quat])

    assert hint(top, np.roll(yawed, -1)) == ". " + XYZW
    assert hint(side, np.roll(FROM_PLUS_X, -1)) == ". " + XYZW
    assert hint(top, up) == hint(top, [0.0, 0.0, 0.0, 1.0]) == ". " + TURNED
    assert hint(top, tilted(np.radians(30.0))) == ""
    assert hint(unknown, np.roll(yawed, -1)) == hint(unknown, up) == ""


def test_a_candidate_pointing_up_is_told_it_is_turned(box, candidates):
    """Is a top candidate whose grasp points straight up told its approach axis and that it is turned by about 180
    deg?"""
    g = synthesis.as_grasp(candidates[0])
    up = g._replace(grasp=np.r_[g.grasp[:3], 0.0, 0.0, 0.0, 1.0])
    assert ext_judges._candidate_problem(box, up) == \
        "it is a top grasp, but its approach axis (gripper +z) is [0.0, 0.0, 1.0], not down. " + TURNED


# -- Grasp synthesis: the limits of a candidate ------------------------------------------------

TALL = {**BOX, "half_size": [0.03, 0.02, 0.03125]}  # centre z 0.43125: the centre +- the half-height is exact
CYLINDER = {**BOX, "shape": "cylinder", "half_size": [0.03, 0.03, 0.04], "yaw": np.pi / 4}  # face 0.03 m every way


def turned(quat, angle: float, axis) -> np.ndarray:
    """``quat`` (4,) turned by ``angle`` rad about the world ``axis`` (3,)."""
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, np.r_[np.cos(angle / 2), np.sin(angle / 2) * np.asarray(axis, dtype=float)], quat)
    return out


def from_axes(jaw, approach) -> np.ndarray:
    """The quaternion (4,) of a gripper whose +x (the jaw) and +z (the approach) are the unit ``jaw`` and
    ``approach``."""
    jaw, approach = np.asarray(jaw, dtype=float), np.asarray(approach, dtype=float)
    return mat_to_quat(np.column_stack([jaw, np.cross(approach, jaw), approach]))


def posed(g, which: str, *, at=None, quat=None):
    """Candidate ``g`` with its ``which`` pose ('grasp' or 'pre_grasp') moved to position ``at`` (a dict index ->
    value) and/or turned to ``quat``."""
    pose = np.array(getattr(g, which), dtype=float)
    for index, value in (at or {}).items():
        pose[index] = value
    if quat is not None:
        pose[3:] = quat
    return g._replace(**{which: pose})


def test_a_candidate_grasp_is_checked_like_its_pre_grasp(box, candidates):
    """Is a grasp (not only a pre_grasp) whose quaternion is not of norm 1 told its norm (of all four parts), and is
    a pre_grasp or grasp needing a wrist roll told so with the quaternion-order hint that fits (none for a tilt of
    0.01 rad)?"""
    top, side = synthesis.as_grasp(candidates[0]), synthesis.as_grasp(candidates[12])
    assert ext_judges._candidate_problem(box, posed(side, "grasp", quat=[1.0, 1.0, -1.0, -1.0])) == \
        "its grasp quaternion has norm 2.000, not 1"
    up_tilted = turned([0.0, 0.0, 0.0, 1.0], 0.01, [0.0, 1.0, 0.0])  # up (180 deg from down), tilted 0.01 rad
    assert ext_judges._candidate_problem(box, posed(top, "pre_grasp", quat=up_tilted)) == \
        "its pre_grasp orientation needs a wrist roll the gantry does not have. " + TURNED
    assert ext_judges._candidate_problem(box, posed(top, "grasp", quat=tilted(0.01))) == \
        "its grasp orientation needs a wrist roll the gantry does not have"


def test_candidates_at_the_orientation_limits_pass(box, candidates):
    """Does a candidate pass whose grasp and pre_grasp need exactly 1e-3 rad of wrist roll, a top one whose approach
    axis is exactly 2 deg off down, and a side one whose approach axis is exactly 2 deg off the line at the
    object (the limits being included)?"""
    model = build_variant(box)
    top, side = synthesis.as_grasp(candidates[0]), synthesis.as_grasp(candidates[12])
    roll = exactly_at(tilted, 1e-3, lambda q: arm_targets(model, np.r_[0.5, 0.0, 0.5, q]).roll_residual, 1e-3)
    assert ext_judges._candidate_problem(box, posed(posed(top, "grasp", quat=roll), "pre_grasp", quat=roll)) == ""
    pitch = exactly_at(pitched, np.radians(2.0), lambda q: quat_to_mat(q)[:, 2] @ np.array([0.0, 0.0, -1.0]),
                       np.cos(np.radians(2.0)))
    assert ext_judges._candidate_problem(box, posed(top, "grasp", quat=pitch)) == ""
    side_pitch = exactly_at(lambda a: turned(FROM_PLUS_X, a, [0.0, 1.0, 0.0]), np.radians(2.0),
                            lambda q: quat_to_mat(q)[:, 2] @ -np.array([1.0, 0.0, 0.0]), np.cos(np.radians(2.0)))
    assert ext_judges._candidate_problem(box, posed(side, "grasp", quat=side_pitch)) == ""


def test_a_tilted_approach_is_shown_to_3_places(box, candidates):
    """Is a top grasp whose approach axis is tilted 3 deg towards +x and +y shown its axis to 3 places, and a side
    grasp from +x pitched 3 deg down told the direction its axis must point in and the one it has?"""
    top, side = synthesis.as_grasp(candidates[0]), synthesis.as_grasp(candidates[12])
    t = np.radians(3.0)  # sin 3 deg = 0.05234, cos 3 deg = 0.99863
    leaning = from_axes([np.sqrt(0.5), -np.sqrt(0.5), 0.0], [np.sin(t) * np.sqrt(0.5), np.sin(t) * np.sqrt(0.5),
                                                             -np.cos(t)])
    assert ext_judges._candidate_problem(box, posed(top, "grasp", quat=leaning)) == \
        "it is a top grasp, but its approach axis (gripper +z) is [0.037, 0.037, -0.999], not down"
    assert ext_judges._candidate_problem(box, posed(side, "grasp", quat=turned(FROM_PLUS_X, -t, [0.0, 1.0, 0.0]))) == \
        ("it comes from +x, so its approach axis (gripper +z) must point along [-1.0, 0.0, 0.0], at the object; it "
         "is [-0.999, 0.0, -0.052]")


def test_the_top_candidate_limits(box, candidates):
    """Does a top candidate pass exactly 5 mm off the vertical, with its grasp exactly 3 cm below or 6 cm above the
    object's top (0.45 m) and its pre_grasp exactly 3 cm above its grasp, and fail one float past each, and is an
    offset of 80 mm shown as 80.0?"""
    top = synthesis.as_grasp(candidates[0])  # grasp at z 0.45000000000000007, pre_grasp at 0.55, width 0.07

    def problem(*moves) -> str:
        g = top
        for which, index, value in moves:
            g = posed(g, which, at={index: value})
        return ext_judges._candidate_problem(box, g)

    assert problem(("grasp", 1, 0.005)) == problem(("pre_grasp", 1, -0.005)) == ""
    assert problem(("grasp", 1, np.nextafter(0.005, 1.0))) == \
        "its grasp is 5.0 mm off the vertical through the object's centre"
    assert problem(("grasp", 1, 0.08)) == "its grasp is 80.0 mm off the vertical through the object's centre"
    assert problem(("grasp", 2, 0.42000000000000004)) == problem(("grasp", 2, 0.51)) == ""  # 0.45...07 -0.03, +0.06
    assert problem(("grasp", 2, np.nextafter(0.42000000000000004, 0.0))) == \
        "its grasp height 0.420 m is not within 3 cm below to 6 cm above the object's top (0.450 m)"
    assert problem(("grasp", 2, np.nextafter(0.51, 1.0))) == \
        "its grasp height 0.510 m is not within 3 cm below to 6 cm above the object's top (0.450 m)"
    assert problem(("grasp", 2, 0.41)) == \
        "its grasp height 0.410 m is not within 3 cm below to 6 cm above the object's top (0.450 m)"
    assert problem(("pre_grasp", 2, 0.4800000000000001)) == ""  # 0.45000000000000007 + 0.03
    assert problem(("pre_grasp", 2, np.nextafter(0.4800000000000001, 0.0))) == \
        "its pre_grasp is not at least 3 cm above its grasp"


def test_the_side_candidate_limits(box, candidates):
    """Does a side candidate pass exactly 5 mm to the side of the line through the centre, with its grasp exactly at
    the object's face (a box's, and a turned cylinder's, whose face is its radius) or 5 cm beyond it, its pre_grasp
    exactly 1 m out and its grasp exactly at the top of the object's height, and fail one float past each (a
    pre_grasp 1.5 m out too), with an offset of 80 mm shown as 80.0?"""
    plus_x, plus_y = synthesis.as_grasp(candidates[12]), synthesis.as_grasp(candidates[14])  # +y: face 0.02 m

    def problem(g, which, index, value, v=box) -> str:
        return ext_judges._candidate_problem(v, posed(g, which, at={index: value}))

    stands = "(the face's distance from the centre depends on the shape, size and yaw)"
    assert problem(plus_x, "grasp", 1, 0.005) == problem(plus_x, "pre_grasp", 1, -0.005) == ""
    assert problem(plus_x, "grasp", 1, np.nextafter(0.005, 1.0)) == \
        "its grasp is 5.0 mm to the side of the line through the object's centre"
    assert problem(plus_x, "grasp", 1, 0.08) == \
        "its grasp is 80.0 mm to the side of the line through the object's centre"
    assert problem(plus_y, "grasp", 1, 0.02) == problem(plus_y, "grasp", 1, 0.07) == ""  # 0.02 + 0.05 == 0.07
    assert problem(plus_y, "grasp", 1, np.nextafter(0.02, 0.0)) == \
        ("its grasp stands 0.020 m out from the centre along +y, and it must stand between the object's face and 5 cm "
         f"beyond it {stands}")
    assert problem(plus_y, "grasp", 1, np.nextafter(0.07, 1.0)) == \
        ("its grasp stands 0.070 m out from the centre along +y, and it must stand between the object's face and 5 cm "
         f"beyond it {stands}")
    assert problem(plus_y, "pre_grasp", 1, 1.0) == ""
    for far in (np.nextafter(1.0, 2.0), 1.5):
        assert problem(plus_y, "pre_grasp", 1, far) == \
            (f"its pre_grasp stands {far:.3f} m out from the centre along +y, and it must stand more than 5 cm beyond "
             f"the object's face {stands}")
    cylinder = variant_from({"variant": CYLINDER})
    round_y = synthesis.candidates_of(cylinder)[14]
    assert problem(round_y, "grasp", 1, 0.03, cylinder) == ""
    assert problem(round_y, "grasp", 1, np.nextafter(0.03, 0.0), cylinder) == \
        ("its grasp stands 0.030 m out from the centre along +y, and it must stand between the object's face and 5 cm "
         f"beyond it {stands}")
    tall = variant_from({"variant": TALL})
    tall_x = synthesis.candidates_of(tall)[12]  # at the centre's height, 0.43125 m
    assert problem(tall_x, "grasp", 2, 0.4625, tall) == problem(tall_x, "grasp", 2, 0.4, tall) == ""  # +- 0.03125
    assert problem(tall_x, "grasp", 2, np.nextafter(0.4625, 1.0), tall) == \
        "its grasp height is outside the object's height"
    assert problem(tall_x, "grasp", 2, np.nextafter(0.4, 0.0), tall) == \
        "its grasp height is outside the object's height"


def test_the_width_limits(box, candidates):
    """Does a top candidate across the 6 cm of the box pass with a width of exactly 0.06 m or 0.09 m and fail one
    float past each, and is the extent across a jaw tilted by 0.9e-3 rad measured along its horizontal direction
    (a width 1e-8 m under 0.06 m still too narrow)?"""
    top = synthesis.as_grasp(candidates[0])
    narrower = ("its width 0.060 m is narrower than the object across the jaw: it must be at least the object's "
                "extent along the jaw's closing direction, and at most 3 cm more")
    assert ext_judges._candidate_problem(box, top._replace(width=0.06)) == ""
    assert ext_judges._candidate_problem(box, top._replace(width=0.09)) == ""
    assert ext_judges._candidate_problem(box, top._replace(width=np.nextafter(0.06, 0.0))) == narrower
    assert ext_judges._candidate_problem(box, top._replace(width=np.nextafter(0.09, 1.0))) == \
        ("its width 0.090 m is more than 3 cm wider than the object across the jaw: it must be at least the object's "
         "extent along the jaw's closing direction, and at most 3 cm more")
    tilted_jaw = posed(top, "grasp", quat=tilted(0.9e-3))
    assert ext_judges._candidate_problem(box, tilted_jaw._replace(width=0.06 - 1e-8)) == narrower


def test_a_scene_is_built_once_per_object(box, candidates):
    """Is each object's scene built once for all its candidates, and does _candidate_problem use the scene it is
    given rather than build another?"""
    with mock.patch.object(ext_judges, "build_variant", wraps=build_variant) as built:
        assert ext_judges.synthesis_candidates({"synthesis": [BOX, BOX]}, outputs(ok(candidates), ok(candidates))) == \
            {"candidates": [16, 16]}
    assert built.call_count == 2
    model = build_variant(box)
    with mock.patch.object(ext_judges, "build_variant", side_effect=AssertionError("built again")):
        assert ext_judges._candidate_problem(box, synthesis.as_grasp(candidates[0]), model) == ""


def test_two_jaw_directions_and_two_heights_are_enough(candidates):
    """Do top grasps at 2 jaw directions (0 and 90 deg) and 2 heights pass, and 2 directions at 1 height fail,
    told so?"""
    value = [candidates[0], candidates[1], candidates[6], *candidates[12:]]  # jaw 0 deg at 0.45, 0.47; 90 deg at 0.45
    assert ext_judges.synthesis_candidates({"synthesis": [BOX]}, outputs(ok(value))) == {"candidates": [7]}
    assert message("synthesis_candidates", {"synthesis": [BOX]},
                   outputs(ok([candidates[0], candidates[6], *candidates[12:]]))) == \
        (f"for {DESCRIBED} the top grasps use 2 jaw direction(s) at least 20 deg apart and 1 height(s) at least 1 cm "
         "apart; make at least 2 of each")


def top_at(jaw_deg: float, z: float, quat=None) -> list:
    """A top candidate of BOX with its jaw along ``jaw_deg`` deg (or turned to ``quat``), its grasp ``z`` m high."""
    quat = reference_ext.top_quat(np.radians(jaw_deg)) if quat is None else quat
    return [[0.5, 0.0, 0.55, *quat], [0.5, 0.0, z, *quat], 0.075, "top"]


def test_jaw_directions_are_counted_on_a_half_circle(candidates):
    """Are jaw directions counted modulo 180 deg on a circle of 180 deg, so that jaws at 0 and 160.5 deg (19.5 deg
    apart across 180), and at 0 and -160.5 deg (19.5 deg apart), are one direction?"""
    one = (f"for {DESCRIBED} the top grasps use 1 jaw direction(s) at least 20 deg apart and 2 height(s) at least "
           "1 cm apart; make at least 2 of each")
    for other in (160.5, -160.5):
        value = [top_at(0.0, 0.45), top_at(other, 0.47), *candidates[12:]]
        assert message("synthesis_candidates", {"synthesis": [BOX]}, outputs(ok(value))) == one


def test_a_jaw_direction_is_the_jaw_s_own(candidates):
    """Is a top grasp's jaw direction the yaw of its jaw (gripper +x) itself, so that a grasp pitched 1.9 deg and
    rolled 0.9e-3 rad with its jaw 20.0012 deg from another's counts as a second direction (gripper +y's yaw being
    19.9995 deg + 90 deg)?"""
    p, r, yaw = np.radians(1.9), 0.9e-3, np.radians(19.9995)
    rz = np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(p), -np.sin(p)], [0.0, np.sin(p), np.cos(p)]])
    ry = np.array([[np.cos(r), 0.0, np.sin(r)], [0.0, 1.0, 0.0], [-np.sin(r), 0.0, np.cos(r)]])
    quat = mat_to_quat(rz @ rx @ ry @ np.diag([1.0, -1.0, -1.0]))
    value = [top_at(0.0, 0.45), top_at(0.0, 0.47, quat), *candidates[12:]]
    assert ext_judges.synthesis_candidates({"synthesis": [BOX]}, outputs(ok(value))) == {"candidates": [6]}


def test_a_hidden_grasp_s_position_is_shown_to_3_places():
    """Is the position of a hidden grasp is_feasible misjudged shown to 3 places?"""
    grasp = {**FEASIBILITY["grasp"], "grasp": [0.51234, 0.0, 0.49512, 0.0, 1.0, 0.0, 0.0], "width": 0.2}
    assert message("synthesis_feasible", {"feasibility": [{**FEASIBILITY, "grasp": grasp}]}, outputs(ok(True))) == \
        ("hidden grasp 0 (top grasp at [0.512, 0.0, 0.495] m, width 0.200 m): is_feasible said True, but it is "
         "infeasible: its width 0.200 m is outside the jaw's range (0, 0.120] m")


def test_a_ranked_width_exactly_1e9_off_is_a_new_grasp(candidates):
    """Is a ranked grasp whose width is exactly 1e-9 m off a candidate's (0 m) not that candidate, and one 0.5e-9 m
    off that candidate?"""
    cases = {"synthesis": [BOX]}
    shut = [candidates[0][0], candidates[0][1], 0.0, "top"]
    with mock.patch.object(ext_judges, "synthesis", _ranking([False], extra=[synthesis.as_grasp(shut)])):
        assert message("synthesis_ranking", cases, outputs(ok([[*shut[:2], 1e-9, "top"]]))) == \
            (f"rank_grasps returned a grasp for {DESCRIBED} (#0, top) that is not one of the candidates it was "
             "given: it must rank them, not make new ones")
        assert message("synthesis_ranking", cases, outputs(ok([[*shut[:2], 0.5e-9, "top"]]))) == \
            (f"your top-ranked grasp lifted 0 of 1 hidden objects (at least 1 needed); it failed on {DESCRIBED} "
             "(top grasp, rise 2.3 cm)")


# -- Perception --------------------------------------------------------------------------------

TRUE_POSE = [[0.5, 0.0, 0.425], 0.0, [0.03, 0.02, 0.025]]


def test_an_estimate_of_the_wrong_form_is_told_the_form():
    """Is an estimate that is not (position (3,), yaw, half_size (3,)), or holds a NaN, told so?"""
    cases = {"perception": [BOX]}
    form = "estimate_object_pose must return (position (3,), yaw, half_size (3,))"
    for value in ([1, 2], None, [[0.5, 0.0], 0.0, [0.03, 0.02, 0.025]], [[0.5, 0.0, 0.425], "a", [0.03] * 3],
                  [[0.5, 0.0, 0.425], 0.0, [0.03, 0.02]]):
        assert message("perception_position", cases, outputs(ok(value))) == form
    nan = [[0.5, 0.0, float("nan")], 0.0, [0.03, 0.02, 0.025]]
    assert message("perception_size", cases, outputs(ok(nan))) == \
        "estimate_object_pose returned a NaN or an infinite number"


def test_a_position_off_says_the_scene_and_which_way():
    """Is a position 1 cm too high in the second scene told it is off in height there, and nothing more?"""
    cases = {"perception": [BOX, BOX]}
    high = [[0.5, 0.0, 0.435], 0.0, [0.03, 0.02, 0.025]]
    assert message("perception_position", cases, outputs(ok(TRUE_POSE), ok(high))) == \
        ("the position estimate of the object in hidden scene 1 is more than 5 mm off (in height); it is the centre "
         "of the object, half its height below its top")
    aside = [[0.506, 0.0, 0.428], 0.0, [0.03, 0.02, 0.025]]
    assert "mm off (horizontally and in height); it" in message("perception_position", cases,
                                                                 outputs(ok(TRUE_POSE), ok(aside)))
    assert ext_judges.perception_position(cases, outputs(ok(TRUE_POSE), ok(TRUE_POSE))) == \
        {"worst_position_m": pytest.approx(0.0, abs=1e-12)}


def test_a_position_exactly_5_mm_off_passes():
    """Is a position estimate exactly 5 mm off (the limit) accepted, and 5.5 mm off refused?"""
    obj = {**BOX, "xy": [0.0, 0.0]}  # centre (0, 0, 0.4 + 0.025): an error of exactly 0.005 along x
    z = 0.4 + 0.025
    at = ext_judges.perception_position({"perception": [obj]}, outputs(ok([[0.005, 0.0, z], 0.0, [0.03, 0.02, 0.025]])))
    assert at == {"worst_position_m": 0.005}
    assert message("perception_position", {"perception": [obj]},
                   outputs(ok([[0.0, -0.0055, z], 0.0, [0.03, 0.02, 0.025]]))) == \
        ("the position estimate of the object in hidden scene 0 is more than 5 mm off (horizontally); it is the "
         "centre of the object, half its height below its top")


def test_off_where_names_the_parts_past_half_the_tolerance():
    """Does _off_where name the parts of an error more than half the tolerance, 'slightly' if none, a part exactly
    at half the tolerance not counting?"""
    assert ext_judges._off_where(np.array([0.25, 0.0, 0.0]), 0.5) == "slightly"  # exactly tol / 2
    assert ext_judges._off_where(np.array([0.0, -0.25, -0.25]), 0.5) == "slightly"
    assert ext_judges._off_where(np.array([0.0, 0.0, 0.2]), 0.5) == "slightly"  # above tol / 3, under tol / 2
    assert ext_judges._off_where(np.array([0.0, 0.25001, 0.0]), 0.5) == "horizontally"
    assert ext_judges._off_where(np.array([0.0, 0.0, -0.25001]), 0.5) == "in height"
    assert ext_judges._off_where(np.array([0.2, 0.2, 0.3]), 0.5) == "horizontally and in height"
    assert ext_judges._off_where(np.array([0.0, 0.0025, 0.0]), 0.005) == "slightly"


def test_a_yaw_off_is_told_radians():
    """Is a yaw 0.5 rad off told the limit and that yaw is in radians, and a yaw in degrees that it would be right
    read as degrees?"""
    obj = {**BOX, "yaw": 0.3}
    cases = {"perception": [obj]}
    head = ("the yaw estimate of the object in hidden scene 0 is more than 5 deg off, counting a turn by 180 deg (or "
            "by 90 deg with x and y swapped) as the same box.")
    assert message("perception_yaw", cases, outputs(ok([[0.5, 0.0, 0.425], 0.8, [0.03, 0.02, 0.025]]))) == \
        head + " Yaw is in radians."
    degrees = float(np.degrees(0.3))
    assert message("perception_yaw", cases, outputs(ok([[0.5, 0.0, 0.425], degrees, [0.03, 0.02, 0.025]]))) == \
        head + " It would be right read as degrees: yaw is in radians."
    assert ext_judges.perception_yaw(cases, outputs(ok([[0.5, 0.0, 0.425], 0.3, [0.03, 0.02, 0.025]]))) == \
        {"worst_yaw_rad": pytest.approx(0.0, abs=1e-12)}


def test_a_size_off_is_told_and_full_extents_are_pointed_out():
    """Is a half-size 1 cm off told the limit, and full extents told that half_size holds half-extents?"""
    cases = {"perception": [BOX]}
    head = "a half-size estimate of the object in hidden scene 0 is more than 3 mm off."
    assert message("perception_size", cases, outputs(ok([[0.5, 0.0, 0.425], 0.0, [0.04, 0.02, 0.025]]))) == head
    assert message("perception_size", cases, outputs(ok([[0.5, 0.0, 0.425], 0.0, [0.06, 0.04, 0.05]]))) == \
        head + " They are about twice the right size: half_size holds half-extents, not full ones."
    assert ext_judges.perception_size(cases, outputs(ok(TRUE_POSE))) == {"worst_size_m": 0.0}


def test_a_size_exactly_3_mm_off_passes_and_the_half_extent_hint_starts_at_3_mm():
    """Is a half-size estimate exactly 3 mm off (the limit) accepted and 3.1 mm off refused, and are full extents
    whose halves are exactly 3 mm off told that half_size holds half-extents, but not ones whose halves are 3.1 mm
    off? (The box is 1.2 cm tall: 0.006 - 0.003 is exactly the float 0.003.)"""
    cases = {"perception": [{**BOX, "half_size": [0.03, 0.02, 0.006]}]}
    head = "a half-size estimate of the object in hidden scene 0 is more than 3 mm off."
    centre = [0.5, 0.0, 0.406]
    assert ext_judges.perception_size(cases, outputs(ok([centre, 0.0, [0.03, 0.02, 0.003]]))) == {"worst_size_m": 0.003}
    assert message("perception_size", cases, outputs(ok([centre, 0.0, [0.03, 0.02, 0.0029]]))) == head
    assert message("perception_size", cases, outputs(ok([centre, 0.0, [0.06, 0.04, 0.006]]))) == \
        head + " They are about twice the right size: half_size holds half-extents, not full ones."
    assert message("perception_size", cases, outputs(ok([centre, 0.0, [0.06, 0.04, 0.0058]]))) == head


# -- Force closure: cones ----------------------------------------------------------------------


def test_a_right_cone_about_a_normal_of_length_2_passes():
    """Is a right cone accepted when the case's normal is not of unit length (the judge normalises it)?"""
    assert ext_judges.closure_cone(cone_case(normal=(0.0, 0.0, 2.0)), outputs(ok(CONE_EDGES))) == {}
    assert ext_judges._cone_problem(np.array(CONE_EDGES), [0, 0, 3], 0.5, 4) == ""


def test_a_cone_that_does_not_push_1_along_the_normal_shows_the_parts_along_it():
    """Is a friction cone whose edges do not push 1 along the normal refused with the parts along it, rounded to
    4 places, and the case's normal rounded to 3?"""
    doubled = (2 * np.array(CONE_EDGES)).tolist()
    assert cone_message(doubled, normal=(0.0, 0.0, 2.0)) == \
        ("friction_cone(normal=[0.0, 0.0, 2.0], mu=0.500, m=4): each edge must push 1 along the unit normal; the "
         "parts along it are [2.0, 2.0, 2.0, 2.0]")
    long = [[0.5, 1.23456, 0.0], [0.0, 1.23456, 0.5], [-0.5, 1.23456, 0.0], [0.0, 1.23456, -0.5]]
    assert cone_message(long, normal=(0.0, 1.2344, 0.0)) == \
        ("friction_cone(normal=[0.0, 1.234, 0.0], mu=0.500, m=4): each edge must push 1 along the unit normal; the "
         "parts along it are [1.2346, 1.2346, 1.2346, 1.2346]")


def test_a_cone_with_the_wrong_sideways_part_shows_it():
    """Is a cone whose edges' sideways parts are not mu refused with them rounded to 4 places, and mu to 3?"""
    narrow = [[0.12346, 0.0, 1.0], [0.0, 0.12346, 1.0], [-0.12346, 0.0, 1.0], [0.0, -0.12346, 1.0]]
    assert cone_message(narrow, mu=0.4321) == \
        ("friction_cone(normal=[0.0, 0.0, 2.0], mu=0.432, m=4): each edge's sideways part must be mu=0.432; they are "
         "[0.1235, 0.1235, 0.1235, 0.1235]")


def test_the_sideways_tolerance_is_1e6_times_mu_but_at_least_1e6():
    """Is the sideways part allowed exactly 1e-6 off for mu = 0 (not more), 1e-6 (not 2e-6) for mu = 0.5, and
    4e-6 for mu = 4?"""
    def edges(radius: float) -> np.ndarray:
        return np.array([[radius, 0.0, 1.0], [0.0, radius, 1.0], [-radius, 0.0, 1.0], [0.0, -radius, 1.0]])

    assert ext_judges._cone_problem(edges(1e-6), [0.0, 0.0, 1.0], 0.0, 4) == ""  # exactly at the limit
    assert ext_judges._cone_problem(edges(2e-6), [0.0, 0.0, 1.0], 0.0, 4) == \
        "each edge's sideways part must be mu=0.000; they are [0.0, 0.0, 0.0, 0.0]"
    assert ext_judges._cone_problem(edges(0.5 + 1.5e-6), [0.0, 0.0, 1.0], 0.5, 4) == \
        "each edge's sideways part must be mu=0.500; they are [0.5, 0.5, 0.5, 0.5]"
    assert ext_judges._cone_problem(edges(4.0 + 3e-6), [0.0, 0.0, 1.0], 4.0, 4) == ""
    assert ext_judges._cone_problem(edges(4.0 + 5e-6), [0.0, 0.0, 1.0], 4.0, 4) == \
        "each edge's sideways part must be mu=4.000; they are [4.0, 4.0, 4.0, 4.0]"


def test_a_cone_with_mu_0_is_not_asked_to_spread():
    """Are the edges of a cone with mu = 0 (all along the normal, give or take 1e-6 sideways) accepted without the
    check that they spread evenly?"""
    bunched = np.array([[1e-6, 0.0, 1.0]] * 4)
    assert ext_judges._cone_problem(bunched, [0.0, 0.0, 1.0], 0.0, 4) == ""
    assert ext_judges._cone_problem(np.array([[0.0, 0.0, 1.0]] * 4), [0.0, 0.0, 1.0], 0.0, 4) == ""


def test_uneven_edges_are_told_the_spacing():
    """Are edges that are not spread evenly around the normal told the spacing they need, in whole degrees?"""
    bunched = [[0.5, 0.0, 1.0], [0.0, 0.5, 1.0], [0.0, 0.5, 1.0], [0.0, -0.5, 1.0]]
    assert cone_message(bunched) == \
        "friction_cone(normal=[0.0, 0.0, 2.0], mu=0.500, m=4): the 4 edges must be spread evenly around the normal, " \
        "90 deg apart"
    a = 2 * np.pi * np.array([0, 1, 2, 3, 4, 4.5, 6]) / 7
    seven = np.column_stack([0.5 * np.cos(a), 0.5 * np.sin(a), np.ones(7)])
    assert ext_judges._cone_problem(seven, [0, 0, 1], 0.5, 7) == \
        "the 7 edges must be spread evenly around the normal, 51 deg apart"


def test_a_one_edge_cone_is_even():
    """Is a cone of a single edge (m = 1) spread evenly by itself, mu sideways off the normal?"""
    assert ext_judges._cone_problem(np.array([[0.0, 0.5, 1.0]]), [0.0, 0.0, 1.0], 0.5, 1) == ""


def test_a_cone_of_the_wrong_shape_or_not_an_array():
    """Is a cone of the wrong shape told the shape it must have, and a result that is not a finite numeric array
    with 3 columns told so, as friction_cone's result?"""
    assert cone_message(CONE_EDGES[:3]) == \
        "friction_cone(normal=[0.0, 0.0, 2.0], mu=0.500, m=4): a cone of m=4 edges must have shape (4, 3); got (3, 3)"
    assert cone_message("abc") == "friction_cone's result must be a numeric array with 3 columns"
    assert cone_message([[1.0, 2.0], [3.0]]) == "friction_cone's result must be a numeric array with 3 columns"
    assert cone_message([1.0, 2.0, 3.0]) == \
        "friction_cone's result must be a finite array of shape (k, 3); got shape (3,)"
    assert cone_message([[float("nan"), 0.0, 1.0]]) == \
        "friction_cone's result must be a finite array of shape (k, 3); got shape (1, 3)"


# -- Force closure: wrenches -------------------------------------------------------------------

WRENCH_CASE = {"contacts": [{"position": [0.5, 0.0, 0.0], "normal": [0.0, 0.0, 2.0], "mu": 0.5},
                            {"position": [0.0, 0.5, 0.0], "normal": [0.0, 0.0, 1.0], "mu": 0.5}],
               "center": [0.0, 0.0, 0.0], "m": 4, "length": 0.25}


def wrenches(case: dict, *, forces=None, torque_scale: float = 1.0) -> np.ndarray:
    """Edge wrenches of ``case``, every contact's forces CONE_EDGES (or ``forces``), torques times ``torque_scale``."""
    rows = []
    for c in case["contacts"]:
        f = np.array(CONE_EDGES if forces is None else forces, dtype=float)
        arm = np.asarray(c["position"]) - np.asarray(case["center"])
        rows.append(np.hstack([f, torque_scale * np.cross(arm, f) / case["length"]]))
    return np.vstack(rows)


def wrench_message(w, case=WRENCH_CASE) -> str:
    return message("closure_wrenches", {"closure": {"wrenches": [case]}}, outputs(ok(np.asarray(w).tolist())))


def test_right_wrenches_pass():
    """Do the edge wrenches [f, (p - c) x f / length] of both contacts pass?"""
    assert ext_judges.closure_wrenches({"closure": {"wrenches": [WRENCH_CASE]}}, outputs(ok(wrenches(WRENCH_CASE)
                                                                                           .tolist()))) == {}


def test_wrenches_of_the_wrong_number_or_form():
    """Are wrenches of the wrong number of rows told how many k contacts with m edges make, and a result that is not
    a finite array with 6 columns told so, as contact_wrenches's result?"""
    w = wrenches(WRENCH_CASE)
    assert wrench_message(w[:5]) == "2 contacts with m=4 edges each make 8 wrenches; got 5"
    assert wrench_message("abc") == "contact_wrenches's result must be a numeric array with 6 columns"
    assert wrench_message(w[:, :3]) == \
        "contact_wrenches's result must be a finite array of shape (k, 6); got shape (8, 3)"


def test_the_forces_of_a_wrong_contact_name_its_rows():
    """Are the forces of contact 1 that are not its cone named with its rows (4 to 7) and what is wrong?"""
    w = wrenches(WRENCH_CASE)
    w[4:, :3] *= 2
    assert wrench_message(w) == \
        ("the forces of contact 1 (rows 4 to 7) are not its cone: each edge must push 1 along the unit normal; the "
         "parts along it are [2.0, 2.0, 2.0, 2.0]")
    w = wrenches(WRENCH_CASE)
    w[0, :3] = [0.5, 0.0, 3.0]
    assert wrench_message(w).startswith("the forces of contact 0 (rows 0 to 3) are not its cone: each edge must "
                                        "push 1 along the unit normal; the parts along it are [3.0, 1.0, 1.0, 1.0]")


def test_wrong_torques_are_told_the_formula_and_unscaled_ones_the_hint():
    """Are doubled torques told the formula with the length (3 places), and torques not divided by the length
    also told that?"""
    head = "the torques of contact 0 are not (position - center) x force / length, with length=0.250 m"
    assert wrench_message(wrenches(WRENCH_CASE, torque_scale=2.0)) == head
    assert wrench_message(wrenches(WRENCH_CASE, torque_scale=0.25)) == head + ": they are not divided by the length"


def test_the_torque_tolerance_at_a_contact_on_the_centre():
    """With a contact on the centre (no torque), are torques of exactly 1e-9 allowed and 5e-9 refused, without the
    unscaled hint (its absolute tolerance is 1e-9 too)?"""
    case = {**WRENCH_CASE, "contacts": [{"position": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0], "mu": 0.5}]}
    w = wrenches(case)
    w[0, 3] = 1e-9
    assert ext_judges.closure_wrenches({"closure": {"wrenches": [case]}}, outputs(ok(w.tolist()))) == {}
    w[0, 3] = 5e-9
    assert wrench_message(w, case) == \
        "the torques of contact 0 are not (position - center) x force / length, with length=0.250 m"


def test_the_torque_hint_on_its_own():
    """Does _torque_hint point out unscaled torques only when the length is not 1, and only within 1e-9?"""
    forces = np.array(CONE_EDGES)
    arm = np.array([0.5, 0.0, 0.0])
    unscaled = np.hstack([forces, np.cross(arm, forces)])
    assert ext_judges._torque_hint(unscaled, arm, 0.25) == ": they are not divided by the length"
    assert ext_judges._torque_hint(unscaled, arm, 1.0) == ""
    assert ext_judges._torque_hint(np.hstack([forces, 2 * np.cross(arm, forces)]), arm, 0.25) == ""
    off = np.hstack([forces, np.full((4, 3), 5e-9)])
    assert ext_judges._torque_hint(off, np.zeros(3), 0.25) == ""


# -- Force closure: closure ------------------------------------------------------------------


def test_a_closure_of_the_wrong_form():
    """Is a closure result that is not 4 items, or has items of the wrong types, told what a Closure holds?"""
    cases = {"closure": {"epsilon": [CROSS]}}
    form = "closure must return a Closure(force_closure, epsilon, rank, reason)"
    types = ("closure must return force_closure as a bool, epsilon as a finite float, rank as an int and reason as "
             "a str")
    for value in ("x", [True, 0.4, 6], None):
        assert message("closure_epsilon", cases, outputs(ok(value))) == form
    for value in ([1, 0.4, 6, ""], [True, "0.4", 6, ""], [True, float("nan"), 6, ""], [True, True, 6, ""],
                  [True, 0.4, 6.0, ""], [True, 0.4, True, ""], [True, 0.4, 6, None]):
        assert message("closure_epsilon", cases, outputs(ok(value))) == types


def test_a_wrong_force_closure_or_epsilon_names_the_set():
    """Is a wrong force_closure told the set, its size, the reason it is not closure (if any) and the rule, and a
    wrong epsilon the set and the value to 6 places?"""
    cases = {"closure": {"epsilon": [CROSS, ONE_SIDED]}}
    right = ok([True, float(1 / np.sqrt(6)), 6, ""])
    assert message("closure_epsilon", cases, outputs(ok([False, 0.0, 6, "no"]), ok([False, 0.0, 6, "out"]))) == \
        ("hidden wrench set 0 (12 wrenches): force_closure=False is wrong; it is True when the origin lies strictly "
         "inside the convex hull of the wrenches")
    assert message("closure_epsilon", cases, outputs(right, ok([True, 0.5, 6, ""]))) == \
        ("hidden wrench set 1 (7 wrenches): force_closure=True is wrong (the origin is not strictly inside the hull "
         "of the contact wrenches); it is True when the origin lies strictly inside the convex hull of the wrenches")
    assert message("closure_epsilon", cases, outputs(ok([True, 0.4, 6, ""]), ok([False, 0.0, 6, "out"]))) == \
        ("hidden wrench set 0: epsilon=0.400000 is not the smallest distance from the origin to a facet of the "
         "wrenches' convex hull")
    assert message("closure_epsilon", cases, outputs(right, ok([False, 1e-3, 6, "out"]))) == \
        ("hidden wrench set 1: epsilon=0.001000 is not the smallest distance from the origin to a facet of the "
         "wrenches' convex hull")
    assert ext_judges.closure_epsilon(cases, outputs(right, ok([False, 0.0, 6, "out"]))) == \
        {"epsilon": [float(1 / np.sqrt(6)), 0.0]}


def test_the_epsilon_tolerance_is_relative_above_1():
    """Is epsilon allowed 1e-6 times itself when it is above 1 (1.5e-6 off passes at epsilon 4 / sqrt(6) = 1.63),
    and 1e-6 below 1 (1.5e-6 off fails at 1 / sqrt(6))?"""
    big = (4 * np.array(CROSS)).tolist()
    assert ext_judges.closure_epsilon({"closure": {"epsilon": [big]}},
                                      outputs(ok([True, 1.632993161855452 + 1.5e-6, 6, ""]))) == \
        {"epsilon": [1.632993161855452 + 1.5e-6]}
    assert message("closure_epsilon", {"closure": {"epsilon": [big]}},
                   outputs(ok([True, 1.632993161855452 + 2e-6, 6, ""]))) == \
        ("hidden wrench set 0: epsilon=1.632995 is not the smallest distance from the origin to a facet of the "
         "wrenches' convex hull")
    assert message("closure_epsilon", {"closure": {"epsilon": [CROSS]}},
                   outputs(ok([True, 0.408248290463863 + 1.5e-6, 6, ""]))) == \
        ("hidden wrench set 0: epsilon=0.408250 is not the smallest distance from the origin to a facet of the "
         "wrenches' convex hull")


DEGENERATE_NAMES = ("a two-finger pinch", "no contacts at all", "a single contact", "wrenches with no torque about z")


@pytest.mark.parametrize("index", range(4))
def test_a_degenerate_set_is_named(index):
    """Is each of the four degenerate sets named in its messages: a raise (with the error, or 'an error' without
    its text), a wrong answer (with what was said) and a wrong rank?"""
    cases = {"closure": {"degenerate": [[], [], [], []]}}  # no wrenches: rank 0
    name = DEGENERATE_NAMES[index]

    def with_record(record):
        records = [ok([False, 0.0, 0, "none"])] * 4
        records[index] = record
        return outputs(*records)

    assert message("closure_degenerate", cases, with_record(RAISED)) == \
        f"closure raised RuntimeError: boom on {name}; return Closure(False, 0.0, rank, reason)"
    assert message("closure_degenerate", cases, with_record({"ok": False})) == \
        f"closure raised an error on {name}; return Closure(False, 0.0, rank, reason)"
    assert message("closure_degenerate", cases, with_record(ok([True, 0.5, 0, "flat"]))) == \
        f"on {name} closure must say (False, 0.0, rank, a reason); it said (True, 0.5, 0, 'flat')"
    assert message("closure_degenerate", cases, with_record(ok([False, 0.0, 0, " \n"]))) == \
        f"on {name} closure must say (False, 0.0, rank, a reason); it said (False, 0.0, 0, ' \\n')"
    assert message("closure_degenerate", cases, with_record(ok([False, 0.0, 2, "flat"]))) == \
        (f"on {name} closure said rank {2}, which is not how many of the 6 dimensions the wrenches span (the "
         "matrix rank of the stacked wrenches)")


def test_degenerate_ranks_come_from_the_wrenches():
    """Is the rank a degenerate set is asked for the rank of its wrenches (0 for none, 1 for one repeated)?"""
    one = [[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]] * 3
    cases = {"closure": {"degenerate": [[], one, [], one]}}
    good = [ok([False, 0.0, 0, "none"]), ok([False, 0.0, 1, "one"]), ok([False, 0.0, 0, "none"]),
            ok([False, 0.0, 1, "one"])]
    assert ext_judges.closure_degenerate(cases, outputs(*good)) == {}
    assert message("closure_degenerate", cases, outputs(good[0], ok([False, 0.0, 0, "one"]), *good[2:])) == \
        ("on no contacts at all closure said rank 0, which is not how many of the 6 dimensions the wrenches span (the "
         "matrix rank of the stacked wrenches)")


def test_degenerate_sets_are_the_four_named_ones():
    """Are hidden cases with fewer degenerate sets than the four named ones refused (unreadable), not passed on
    the sets there are?"""
    cases = {"closure": {"degenerate": [[], [], []]}}
    verdict = judge("closure_degenerate", cases, outputs(*[ok([False, 0.0, 0, "none"])] * 3),
                    EXT.judges)
    assert not verdict.passed and verdict.message == "the evidence of this test is unreadable (ValueError)"


# -- Force closure: contacts -------------------------------------------------------------------

WANT_CONTACTS = [Contact(np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]), 0.0),
                 Contact(np.array([0.51236, 0.01, 0.44]), np.array([1.0, 0.0, 0.0]), 0.8)]
HELD = "the box held in the jaw"


def contact_message(value) -> str:
    with mock.patch.object(reference_ext, "grasp_contacts", lambda *a: WANT_CONTACTS):
        return message("closure_contacts", {"closure": {"contacts": [{"variant": BOX}]}}, outputs(ok(value)))


def contacts(*changes) -> list:
    """The wanted contacts as plain lists, the i-th changed by ``changes[i]`` (position, normal, mu) -> contact."""
    plain = [[c.position.tolist(), c.normal.tolist(), c.mu] for c in WANT_CONTACTS]
    return [change(*c) if change else c for c, change in zip(plain, [*changes, None, None][:2], strict=True)]


def test_right_contacts_pass_in_any_order():
    """Are the right contacts accepted in either order, as lists?"""
    with mock.patch.object(reference_ext, "grasp_contacts", lambda *a: WANT_CONTACTS):
        cases = {"closure": {"contacts": [{"variant": BOX}]}}
        assert ext_judges.closure_contacts(cases, outputs(ok(contacts()))) == {}
        assert ext_judges.closure_contacts(cases, outputs(ok(contacts()[::-1]))) == {}


def test_the_wrong_number_of_contacts_is_told_the_count():
    """Is a contact list of the wrong length told how many contacts it gave for which object, and a non-list
    what it gave?"""
    tail = (" contacts for the box held in the jaw, which is not its number of contacts with the gripper (the "
            "table's contacts do not count)")
    assert contact_message(contacts()[:1]) == "grasp_contacts gave 1" + tail
    assert contact_message(3) == "grasp_contacts gave 3" + tail
    assert contact_message(None) == "grasp_contacts gave None" + tail


def test_a_malformed_contact_is_told_the_form():
    """Is a contact that is not (position (3,), normal (3,), mu) told the form of a Contact?"""
    form = "grasp_contacts must return a list of Contact(position (3,), normal (3,), mu)"
    for bad in ([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]], [[0.0, 0.0], [0.0, 0.0, 1.0], 0.0], [[0.0] * 3, [0.0] * 3, "a"],
                5):
        assert contact_message([bad, contacts()[1]]) == form


def test_a_contact_at_the_wrong_place_is_missing():
    """Is a contact exactly 1e-6 m from the real one (the limit is strictly less) reported missing, and a contact
    given twice too?"""
    missing = (f"a contact between {HELD} and the gripper is missing from grasp_contacts: each position must be "
               "MuJoCo's contact position (contact.pos) to within 1e-6 m")
    assert contact_message(contacts(lambda p, n, mu: [[1e-6, 0.0, 0.0], n, mu])) == missing
    assert contact_message([contacts()[1], contacts()[1]]) == missing
    with mock.patch.object(reference_ext, "grasp_contacts", lambda *a: WANT_CONTACTS):
        moved = contacts(lambda p, n, mu: [[0.0, -0.9e-6, 0.0], n, mu])
        assert ext_judges.closure_contacts({"closure": {"contacts": [{"variant": BOX}]}}, outputs(ok(moved))) == {}


def test_a_wrong_normal_shows_it_and_an_outward_one_is_told_so():
    """Is a wrong normal shown (position to 4 places, normal to 3), an outward one told it points out, and a normal
    exactly 1e-6 off refused, while a normal 1e-6 off the outward one is not called outward?"""
    head = (f"the contact at [0.5124, 0.01, 0.44] of {HELD} has the normal {{}}, which is not the unit contact normal "
            "pointing into the object.")
    assert contact_message(contacts(None, lambda p, n, mu: [p, [0.99, 0.12345, 0.0], mu])) == \
        head.format("[0.99, 0.123, 0.0]")
    assert contact_message(contacts(None, lambda p, n, mu: [p, [-1.0, 0.0, 0.0], mu])) == \
        head.format("[-1.0, 0.0, 0.0]") + " It points out of the object."
    exact = (f"the contact at [0.0, 0.0, 0.0] of {HELD} has the normal {{}}, which is not the unit contact normal "
             "pointing into the object.")
    assert contact_message(contacts(lambda p, n, mu: [p, [1e-6, 0.0, 1.0], mu])) == exact.format("[0.0, 0.0, 1.0]")
    assert contact_message(contacts(lambda p, n, mu: [p, [1e-6, 0.0, -1.0], mu])) == exact.format("[0.0, 0.0, -1.0]")


def test_a_wrong_mu_shows_it():
    """Is a wrong mu (even exactly 1e-9 off) shown to 3 places with where the contact is?"""
    assert contact_message(contacts(None, lambda p, n, mu: [p, n, 0.5])) == \
        (f"the contact at [0.5124, 0.01, 0.44] of {HELD} has mu 0.500, which is not the contact's own friction "
         "coefficient (MuJoCo's contact.friction[0])")
    assert contact_message(contacts(lambda p, n, mu: [p, n, 1e-9])) == \
        (f"the contact at [0.0, 0.0, 0.0] of {HELD} has mu 0.000, which is not the contact's own friction "
         "coefficient (MuJoCo's contact.friction[0])")


# -- Reactive grasping -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def gripper_moving():
    """A slip state of BOX: the object at rest, gripper_base moving at 0.3 m/s along x (slip speed 0.3)."""
    model = build_variant(variant_from({"variant": BOX}))
    data = mujoco.MjData(model)
    data.qvel[model.jnt_dofadr[model.joint("gantry_x_joint").id]] = 0.3
    mujoco.mj_forward(model, data)
    return {"reactive": {"slip": [{"variant": BOX, "state": get_state(model, data)}]}}


SLIP_WRONG = ("in a hidden moving state slip_speed said {}, which is not the object's speed relative to gripper_base "
              "(the norm of the difference of their linear velocities).")
OWN_SPEED = " It is the object's own speed: subtract gripper_base's velocity."


def test_a_wrong_slip_speed_is_told_and_the_own_speed_pointed_out(gripper_moving):
    """Is a wrong slip speed told what it said, and the object's own speed (0, or within 1e-9 of it) told to
    subtract the gripper's?"""
    assert message("reactive_slip", gripper_moving, outputs(ok(0.25))) == SLIP_WRONG.format("0.25")
    assert message("reactive_slip", gripper_moving, outputs(ok(0.0))) == SLIP_WRONG.format("0.0") + OWN_SPEED
    assert message("reactive_slip", gripper_moving, outputs(ok(1e-9))) == SLIP_WRONG.format("1e-09") + OWN_SPEED
    assert message("reactive_slip", gripper_moving, outputs(ok(2e-9))) == SLIP_WRONG.format("2e-09")
    assert message("reactive_slip", gripper_moving, outputs(ok("fast"))) == SLIP_WRONG.format("'fast'")
    assert message("reactive_slip", gripper_moving, outputs(ok(True))) == SLIP_WRONG.format("True")
    assert message("reactive_slip", gripper_moving, outputs(ok(float("nan")))) == SLIP_WRONG.format("nan")
    assert ext_judges.reactive_slip(gripper_moving, outputs(ok(0.3))) == {}


def test_the_slip_speed_tolerance_at_rest_is_1e9():
    """With everything at rest (slip speed 0), is 1e-9 allowed and 2e-9 refused?"""
    cases = {"reactive": {"slip": [{"variant": BOX}]}}
    assert ext_judges.reactive_slip(cases, outputs(ok(1e-9))) == {}
    assert ext_judges.reactive_slip(cases, outputs(ok(0))) == {}
    assert message("reactive_slip", cases, outputs(ok(2e-9))) == SLIP_WRONG.format("2e-09")


def test_the_own_speed_hint_on_its_own(gripper_moving):
    """Does _speed_hint give the hint for the object's own speed within 1e-9, and nothing for a non-number?"""
    from autograder.core.recording import scene

    model, data = scene(gripper_moving["reactive"]["slip"][0])
    assert ext_judges._speed_hint(1e-9, model, data) == OWN_SPEED
    assert ext_judges._speed_hint(1.5e-9, model, data) == ""
    assert ext_judges._speed_hint("0", model, data) == ""


def outcome(*, end: float = 0.2, hold: float | None = None, returned=True, grip: float = 20.0) -> PickOutcome:
    """A replayed pick that started at height 0, ended ``end`` m up and sank to ``hold`` m during the hold."""
    return PickOutcome(returned=returned, start_z=0.0, end_z=end, min_hold_z=end if hold is None else hold,
                       both_pads=True, finger_table_steps=0, n_steps=2000, grip_peak=grip)


def reactive(grade_id: str, *outcomes: PickOutcome):
    """Judge ``grade_id`` on picks of BOX that did what ``outcomes`` say: its result, or the Fail's message."""
    cases = {"reactive": {grade_id.split("_")[1]: [{"variant": BOX}] * len(outcomes)}}
    with mock.patch.object(ext_judges, "pick_outcomes", lambda *a, **k: list(outcomes)):
        try:
            return EXT.judges[grade_id](cases, {"traces": [{}] * len(outcomes)})
        except Fail as exc:
            return str(exc)


@pytest.mark.parametrize("grade_id", ["reactive_holds", "reactive_gentle"])
def test_a_reactive_pick_that_sinks_or_returns_wrong(grade_id):
    """Is a box that sinks under 5 cm in the hold told how far (1 place), one exactly 5 cm up kept, and a pick that
    held but did not return True told what it returned?"""
    what = "the 0.20 kg box with friction 0.80"
    assert reactive(grade_id, outcome(), outcome(hold=0.0412)) == \
        (f"{what} sank to 4.1 cm above its start during the 1 s hold after reactive_pick (it must stay 5 cm up)")
    assert reactive(grade_id, outcome(returned=1)) == \
        f"{what} was held, but reactive_pick returned 1; it must return True"
    assert reactive(grade_id, outcome(returned=None)) == \
        f"{what} was held, but reactive_pick returned None; it must return True"
    assert not isinstance(reactive(grade_id, outcome(end=0.05, hold=0.05)), str)
    assert reactive(grade_id, outcome(end=0.049)).startswith("reactive_pick did not lift the ")


def test_reactive_holds_measures_the_grip():
    """Does reactive_holds pass held picks and measure how many and each one's peak grip?"""
    assert reactive("reactive_holds", outcome(grip=12.5), outcome(grip=40.0)) == \
        {"held": 2, "grip_peak_n": [12.5, 40.0]}


def test_a_hard_squeeze_of_a_grippy_box_is_told_the_force():
    """Is a finger pushing 36.5 N on a box that never slips told the force (1 place) and the 36 N allowed, and
    exactly 36 N allowed?"""
    assert reactive("reactive_gentle", outcome(grip=20.0), outcome(grip=36.54)) == \
        ("the 0.20 kg box with friction 0.80 never slips at 30 N, yet a finger pushed with 36.5 N (allowed 36 N): "
         "squeeze harder only when it slips")
    assert reactive("reactive_gentle", outcome(grip=36.0), outcome(grip=1.0)) == {"grip_peak_n": [36.0, 1.0]}


# -- closure, perception and reactive: limits and hints (mutation survivors) -----------------


def test_the_description_gives_half_sizes_to_the_millimetre():
    """Does the description of an object give its half-sizes rounded to 3 places (0.03012 as 0.03, 0.02049 as
    0.02), like its position?"""
    v = variant_from({"variant": {**BOX, "half_size": [0.03012, 0.02049, 0.025]}})
    assert ext_judges._describe(v) == "the box at [0.5, 0.0, 0.425] m, half-sizes [0.03, 0.02, 0.025] m, yaw 0 deg"


def test_spread_counts_at_and_around_the_gap():
    """Does _spread_count count no values as no groups, neighbours exactly the gap apart as apart (on a line and on a
    circle), the wrap-around gap as the distance across the circle's seam (5 and 175 on a circle of 180 are 10
    apart, 0 and 90 are 90 apart both ways), and whole numbers whose difference is beyond int64 as apart?"""
    assert ext_judges._spread_count([], 0.01) == 0
    assert ext_judges._spread_count([], 20.0, period=180.0) == 0
    assert ext_judges._spread_count([0.0, 0.01], 0.01) == 2
    assert ext_judges._spread_count([0.0, np.nextafter(0.01, 0.0)], 0.01) == 1
    assert ext_judges._spread_count([0.0, 20.0], 20.0, period=180.0) == 2
    assert ext_judges._spread_count([0.0, np.nextafter(20.0, 0.0)], 20.0, period=180.0) == 1
    assert ext_judges._spread_count([5.0, 175.0], 20.0, period=180.0) == 1
    assert ext_judges._spread_count([0.0, 90.0], 20.0, period=180.0) == 2
    assert ext_judges._spread_count([-2**62, 2**62], 1.0) == 2


def test_side_grasps_alone_have_no_top_grasps_to_vary(candidates):
    """Are candidates with no top grasp at all told they use 0 jaw directions and 0 heights?"""
    assert message("synthesis_candidates", {"synthesis": [BOX]}, outputs(ok(candidates[12:]))) == \
        (f"for {DESCRIBED} the top grasps use 0 jaw direction(s) at least 20 deg apart and 0 height(s) at least "
         "1 cm apart; make at least 2 of each")


def test_the_order_hint_of_an_approach_exactly_right_is_quiet(box):
    """Is a side candidate from +x that needs a wrist roll but points exactly at the object (the cosine of its
    approach error rounding to just over 1) given no hint, without a NumPy warning (the cosine is clipped)?"""
    import warnings

    from grasplab.kinematics import mat_to_quat

    model = build_variant(box)
    at_object = np.array([-1.0, 0.0, 0.0])
    for k in range(1000):  # the jaw turned 30 deg and more out of level, until the cosine rounds above 1
        jaw = np.array([0.0, np.cos(np.radians(30.0) + 1e-3 * k), np.sin(np.radians(30.0) + 1e-3 * k)])
        quat = mat_to_quat(np.column_stack([jaw, np.cross(at_object, jaw), at_object]))
        if quat_to_mat(quat)[:, 2] @ at_object > 1.0:
            break
    else:
        raise AssertionError("no turn of the jaw gives a cosine above 1")
    pose = np.r_[0.55, 0.0, 0.425, quat]
    assert arm_targets(model, pose).roll_residual > 0.5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert ext_judges._order_hint(model, SimpleNamespace(approach="+x"), pose) == ""


def test_an_estimate_in_other_shapes_and_as_text_is_read_as_numbers():
    """Is a position given as a (1, 3) nested list read as the 3 numbers it holds (1 cm too high: 'in height'),
    and are half-sizes written as text read as numbers (full extents told that half_size holds half-extents)?"""
    cases = {"perception": [BOX]}
    assert message("perception_position", cases, outputs(ok([[[0.5, 0.0, 0.435]], 0.0, [0.03, 0.02, 0.025]]))) == \
        ("the position estimate of the object in hidden scene 0 is more than 5 mm off (in height); it is the centre "
         "of the object, half its height below its top")
    assert message("perception_size", cases, outputs(ok([[0.5, 0.0, 0.425], 0.0, ["0.06", "0.04", "0.05"]]))) == \
        ("a half-size estimate of the object in hidden scene 0 is more than 3 mm off. They are about twice the "
         "right size: half_size holds half-extents, not full ones.")


def test_a_perfect_cone_passes_whatever_the_scale_of_mu():
    """Is a perfect cone of 4 edges accepted even for mu = 1e-120 (its spread is measured by angle about a unit
    direction, not by products of such tiny sideways parts, which would underflow to 0)?"""
    tiny = np.array([[1e-120, 0.0, 1.0], [0.0, 1e-120, 1.0], [-1e-120, 0.0, 1.0], [0.0, -1e-120, 1.0]])
    assert ext_judges._cone_problem(tiny, [0.0, 0.0, 1.0], 1e-120, 4) == ""


def test_the_torque_hint_allows_a_relative_1e6():
    """Are unscaled torques 5e-7 off relatively (within 1e-6) still told they are not divided by the length, and
    ones 5e-6 off (beyond 1e-6) not?"""
    forces = np.array(CONE_EDGES)
    arm = np.array([0.5, 0.0, 0.0])
    unscaled = np.cross(arm, forces)
    assert ext_judges._torque_hint(np.hstack([forces, (1 + 5e-7) * unscaled]), arm, 0.25) == \
        ": they are not divided by the length"
    assert ext_judges._torque_hint(np.hstack([forces, (1 + 5e-6) * unscaled]), arm, 0.25) == ""


def test_an_epsilon_exactly_1e6_off_passes():
    """For a set without force closure (epsilon 0), is an epsilon of exactly 1e-6 accepted and the next float up
    refused?"""
    cases = {"closure": {"epsilon": [ONE_SIDED]}}
    assert ext_judges.closure_epsilon(cases, outputs(ok([False, 1e-6, 6, "out"]))) == {"epsilon": [1e-6]}
    assert message("closure_epsilon", cases, outputs(ok([False, float(np.nextafter(1e-6, 1.0)), 6, "out"]))) == \
        ("hidden wrench set 0: epsilon=0.000001 is not the smallest distance from the origin to a facet of the "
         "wrenches' convex hull")


def test_a_contact_given_in_whole_numbers_is_shown_as_floats():
    """Is a contact given as whole numbers (position [0, 0, 0], normal [0, 0, -1]) read as floats, and shown so?"""
    assert contact_message(contacts(lambda p, n, mu: [[0, 0, 0], [0, 0, -1], 0])) == \
        (f"the contact at [0.0, 0.0, 0.0] of {HELD} has the normal [0.0, 0.0, -1.0], which is not the unit contact "
         "normal pointing into the object. It points out of the object.")


def test_the_own_speed_hint_is_pinned_at_its_limit():
    """With the box turned 0.3 rad and moving at (0.3, 0.1, 0.05) m/s, is the own-speed hint given for a slip speed
    exactly 1e-9 + 1e-6 times that speed above or below it, and not one float further out? (The speed is the norm of
    the box's velocity in the world frame, where it is exact: measured in the box's turned frame it rounds
    differently.)"""
    model = build_variant(variant_from({"variant": {**BOX, "yaw": 0.3}}))
    data = mujoco.MjData(model)
    dof = model.jnt_dofadr[model.body_jntadr[model.body("target_object").id]]
    data.qvel[dof:dof + 3] = [0.3, 0.1, 0.05]
    mujoco.mj_forward(model, data)
    own = float(np.linalg.norm([0.3, 0.1, 0.05]))
    limit = 1e-9 + 1e-6 * own
    for away in (np.inf, -np.inf):
        got = own + float(np.copysign(limit, away))
        while abs(got - own) > limit:
            got = float(np.nextafter(got, own))
        while abs(float(np.nextafter(got, away)) - own) <= limit:
            got = float(np.nextafter(got, away))
        assert ext_judges._speed_hint(got, model, data) == OWN_SPEED
        assert ext_judges._speed_hint(float(np.nextafter(got, away)), model, data) == ""
