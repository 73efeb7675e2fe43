"""The judges of Lab 07-01: one per graded cell, the trusted half of grading. They never run student code.

A judge takes the student's hidden cases and the evidence their kernel recorded (see
:mod:`autograder.assignments.lab07_01.recorders`) and returns what it measured, or raises
:class:`~autograder.core.verdict.Fail` with the message the student sees. Physical evidence is
replayed (:mod:`autograder.core.replay`); what a judge measures comes from that replay, never
from the kernel's own numbers.
"""

from __future__ import annotations

import numpy as np

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01.recorders import CONTROL_SETTLE_STEPS, FORCE_SETTLE_STEPS
from autograder.core.picks import LIFT_MIN, REACH_ANGLE_TOL, REACH_POS_TOL, pick_outcomes, require_lift
from autograder.core.recording import scene
from autograder.core.replay import Replay, jaw_width, pad_normal_forces, replay
from autograder.core.verdict import (
    TURNED_DEG,
    TURNED_HINT,
    Fail,
    error_of,
    number,
    quaternion_order_hint,
    value_of,
    vector,
)
from grasplab.kinematics import quat_angle

POS_TOL = 1e-3  # m, pose and width answers
ANGLE_TOL = 0.01  # rad, orientation answers
WIDTH_TOL = 0.002  # m, set_gripper_width
FORCE_REL_TOL = 0.10  # grip force within 10 % of the command
DOWN_QUATS = (np.array([0.0, 1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0, 0.0]))  # jaw is symmetric


def _field(evidence, name: str):
    """``evidence[name]`` when the evidence is a dict, else None (a judge then fails it as unreadable)."""
    return evidence.get(name) if isinstance(evidence, dict) else None


# -- Grasp Pose Generation -------------------------------------------------------------------


def _describe(case: dict) -> str:
    return (f"box at {np.round(case['position'], 4).tolist()} m with half-sizes "
            f"{np.round(case['half_size'], 4).tolist()} m, gripper_height {case['gripper_height']:.3f} m")


def _poses(cases, evidence):
    outputs = evidence.get("outputs") if isinstance(evidence, dict) else None
    if not isinstance(outputs, list) or len(outputs) != len(cases["pose"]):
        raise Fail("the pose evidence is missing or unreadable")
    for case, record in zip(cases["pose"], outputs, strict=True):
        result = value_of(record, "generate_top_grasp")
        if not isinstance(result, list) or len(result) != 3:
            raise Fail("generate_top_grasp must return (pre_grasp_pose, grasp_pose, gripper_width)")
        want = reference.generate_top_grasp(np.array(case["position"]), np.array(case["half_size"]),
                                            case["gripper_height"])
        yield case, (vector(result[0], 7, "pre_grasp_pose"), vector(result[1], 7, "grasp_pose"),
                     number(result[2], "gripper_width")), want


def pose_position(cases, evidence) -> dict:
    for case, (pre, grasp, _), (want_pre, want_grasp, _) in _poses(cases, evidence):
        for name, got, want in (("grasp", grasp, want_grasp), ("pre-grasp", pre, want_pre)):
            off = got[:3] - want[:3]
            if float(np.linalg.norm(off)) > POS_TOL:
                raise Fail(f"{name} position is more than {POS_TOL * 1000:.0f} mm from where it should be "
                           f"({_which_way(off)}) for a {_describe(case)}. The grasp puts gripper_base 2 cm above the "
                           "box top; the pre-grasp is gripper_height above the box top, straight above the grasp.")
    return {}


def _which_way(off: np.ndarray) -> str:
    """Which parts of a position error ``off`` (3,) are wrong, without how much: the answer stays hidden."""
    parts = [where for where, size in (("to the side", np.linalg.norm(off[:2])), ("in height", abs(off[2])))
             if size > POS_TOL / 2]
    return "off " + " and ".join(parts or ["slightly"])


def _down_angle(quat: np.ndarray) -> float:
    """rad between ``quat`` and the nearest pointing-down orientation with the jaw closing along x."""
    return min(quat_angle(quat, q) for q in DOWN_QUATS)


def pose_orientation(cases, evidence) -> dict:
    for case, (pre, grasp, _), _ in _poses(cases, evidence):
        for name, pose in (("pre_grasp_pose", pre), ("grasp_pose", grasp)):
            norm = float(np.linalg.norm(pose[3:]))
            if abs(norm - 1.0) > 1e-3:
                raise Fail(f"{name} quaternion has norm {norm:.4f}; it must be a unit quaternion")
            angle = _down_angle(pose[3:])
            if angle > ANGLE_TOL:
                hint = quaternion_order_hint(pose[3:], lambda q: _down_angle(q) <= ANGLE_TOL, angle)
                raise Fail(f"{name} orientation is {np.degrees(angle):.1f} deg from pointing straight down with the "
                           f"jaw closing along x (allowed {np.degrees(ANGLE_TOL):.1f} deg), for a {_describe(case)}"
                           + (f". {hint}" if hint else ""))
    return {}


def pose_width(cases, evidence) -> dict:
    for case, (_, _, width), (_, _, want) in _poses(cases, evidence):
        if abs(width - want) > POS_TOL:
            raise Fail(f"gripper_width is {width * 1000:.1f} mm for a {_describe(case)}, more than "
                       f"{POS_TOL * 1000:.0f} mm from the opening this box needs: the open jaw must clear the box "
                       "across its closing direction (x) by 5 mm on each side")
    return {}


# -- Gripper Control -------------------------------------------------------------------------


def _first_error(rep: Replay, what: str) -> None:
    if rep.calls and isinstance(rep.calls[0], dict) and not rep.calls[0].get("ok", True) and len(rep.calls) == 1:
        raise Fail(f"{what} raised {error_of(rep.calls[0])}")


def control_reach(cases, evidence) -> dict:
    case = cases["control_reach"]
    rep = replay(case, _field(evidence, "trace"))
    _first_error(rep, "GripperController(model, data)")
    if len(rep.snapshots) != len(case["targets"]) + 1:
        raise Fail("move_to_pose was not run on every hidden target")
    gripper = rep.model.body("gripper_base").id
    for target, snap, record in zip(case["targets"], rep.snapshots, rep.calls, strict=False):
        target = np.array(target)
        returned = value_of(record, "move_to_pose")
        pos_err = float(np.linalg.norm(snap.xpos[gripper] - target[:3]))
        ang_err = quat_angle(snap.xquat[gripper], target[3:])
        if pos_err > REACH_POS_TOL or ang_err > REACH_ANGLE_TOL:
            hint = f" {TURNED_HINT}" if np.degrees(ang_err) > TURNED_DEG else ""
            raise Fail(f"after move_to_pose({np.round(target, 3).tolist()}, n_steps={case['n_steps']}) gripper_base is "
                       f"{pos_err * 1000:.1f} mm and {np.degrees(ang_err):.2f} deg from the target "
                       f"(allowed {REACH_POS_TOL * 1000:.0f} mm and {np.degrees(REACH_ANGLE_TOL):.1f} deg){hint}")
        if returned is not True:
            raise Fail(f"move_to_pose reached {np.round(target[:3], 3).tolist()} but returned {returned!r}; "
                       "it must return True once converged")
    returned = value_of(rep.calls[-1], "move_to_pose")
    if returned is not False:
        raise Fail(f"move_to_pose returned {returned!r} for x = 1.6 m, which the gantry cannot reach "
                   "(its x range is 0.15 m to 0.85 m); it must return False when it does not converge")
    return {}


def control_width(cases, evidence) -> dict:
    case = cases["control_width"]
    commands = case["commands"]
    rep = replay(case, _field(evidence, "trace"), {2 * k: CONTROL_SETTLE_STEPS for k in range(len(commands))})
    _first_error(rep, "GripperController(model, data)")
    if len(rep.snapshots) != 2 * len(commands):
        raise Fail("the jaw commands were not all run")
    for k, (method, width) in enumerate(commands):
        value_of(rep.calls[2 * k], method)
        measured = jaw_width(rep.model, rep.waited[2 * k])
        if abs(measured - width) > WIDTH_TOL:
            raise Fail(f"after {method}({width:.4f}) and 0.5 s the jaw is {measured:.4f} m open "
                       f"(allowed ±{WIDTH_TOL * 1000:.0f} mm)")
        reported = number(value_of(rep.calls[2 * k + 1], "get_width()"), "get_width()")
        if abs(reported - measured) > 1e-3:
            raise Fail(f"get_width() says {reported:.4f} m, more than 1 mm from the jaw's opening after "
                       f"{method}({width:.4f}) and 0.5 s; the opening is the sum of the two finger joints")
    return {}


def control_force(cases, evidence) -> dict:
    traces = _field(evidence, "traces")
    if not isinstance(traces, list) or len(traces) != len(cases["control_force"]):
        raise Fail("the grip-force evidence is missing or unreadable")
    measured_all = []
    for case, trace in zip(cases["control_force"], traces, strict=True):
        rep = replay(case, trace, {0: FORCE_SETTLE_STEPS})
        if len(rep.snapshots) != 1:
            raise Fail("close_gripper was not run once")
        value_of(rep.calls[0], "GripperController(model, data) or close_gripper")
        force = case["force"]
        measured = pad_normal_forces(rep.model, rep.waited[0])
        measured_all.append(measured.tolist())
        if np.max(np.abs(measured - force)) / force > FORCE_REL_TOL:
            raise Fail(f"close_gripper(force={force:.1f}) gives pad normal forces {np.round(measured, 2).tolist()} N "
                       f"after 0.6 s; each must be within {FORCE_REL_TOL:.0%} of {force:.1f} N")
    return {"pad_forces": measured_all}


# -- Pick Execution --------------------------------------------------------------------------


def pick_lift(cases, evidence) -> dict:
    for outcome in pick_outcomes(cases["pick"], evidence):
        require_lift(outcome)
        if outcome.returned is not True:
            raise Fail(f"the object was lifted but execute_pick returned {outcome.returned!r}; it must return True")
    return {}


def pick_hold(cases, evidence) -> dict:
    for outcome in pick_outcomes(cases["pick"], evidence):
        require_lift(outcome)
        rise = outcome.min_hold_z - outcome.start_z
        if rise < LIFT_MIN:
            raise Fail(f"during the 1 s hold the object sank to {100 * rise:.1f} cm above its start "
                       f"(it must stay at least {100 * LIFT_MIN:.0f} cm up)")
    return {}


def pick_contacts(cases, evidence) -> dict:
    for outcome in pick_outcomes(cases["pick"], evidence):
        require_lift(outcome)
        if not outcome.both_pads:
            raise Fail("the lifted object is not touched by both finger pads at the end of the hold")
    return {}


def pick_table(cases, evidence) -> dict:
    for outcome in pick_outcomes(cases["pick"], evidence):
        require_lift(outcome)
        if outcome.finger_table_steps:
            raise Fail(f"a finger pad touched the table in {outcome.finger_table_steps} of {outcome.n_steps} steps "
                       f"({outcome.finger_table_steps * 2} ms of simulated time); it must never touch it")
    return {}


# -- Quality Evaluation ----------------------------------------------------------------------

METRIC_KEYS = ("n_contacts", "total_force", "contact_points", "contact_span", "quality_score")


def _metrics(cases, evidence):
    outputs = _field(evidence, "outputs")
    if not isinstance(outputs, list) or len(outputs) != len(cases["metrics"]):
        raise Fail("the metrics evidence is missing or unreadable")
    for case, record in zip(cases["metrics"], outputs, strict=True):
        got = value_of(record, "evaluate_grasp_quality")
        if not isinstance(got, dict):
            raise Fail(f"evaluate_grasp_quality must return a dict; got {type(got).__name__}")
        missing = set(METRIC_KEYS) - set(got)
        if missing:
            raise Fail(f"evaluate_grasp_quality's dict lacks the keys {sorted(missing)}")
        model, data = scene(case)
        want = reference.evaluate_grasp_quality(model, data, model.body("target_object").id)
        yield case, got, want, data


def _close(got: float, want: float, rel: float, what: str, case: dict, rule: str) -> None:
    """Fail unless ``got`` is within ``rel`` of ``want``; the message gives the rule, never ``want`` or the offset."""
    if abs(got - want) > max(1e-6, rel * abs(want)):
        raise Fail(f"{what} is {got:.6g} for the box {case['name']}, more than {100 * rel:g} % off; it is {rule}")


def metrics_contacts(cases, evidence) -> dict:
    for case, got, want, _ in _metrics(cases, evidence):
        count = number(got["n_contacts"], "n_contacts")
        if not count.is_integer():
            raise Fail(f"n_contacts must be a whole number of contacts; got {count}")
        n = int(count)
        if n != want["n_contacts"]:
            raise Fail(f"n_contacts is {n} for the box {case['name']}, which is not the number of its contacts "
                       f"between the object and the gripper (gripper_base and the bodies below it; only those count)."
                       + _count_hint(n, case))
        try:
            points = np.array(got["contact_points"], dtype=float).reshape(-1, 3)
        except (TypeError, ValueError) as exc:
            raise Fail("contact_points must be a list of (3,) positions") from exc
        if not np.isfinite(points).all():
            raise Fail(f"contact_points of the box {case['name']} hold entries that are not finite numbers (None, NaN "
                       "or inf); each must be the (3,) position MuJoCo gives its contact, in metres")
        expected = np.array(want["contact_points"]).reshape(-1, 3)
        if points.shape != expected.shape:
            raise Fail(f"contact_points holds {len(points)} points for the box {case['name']}; it must hold one "
                       "position per contact between the object and the gripper")
        err = float(np.max(np.abs(points[np.lexsort(points.T)] - expected[np.lexsort(expected.T)]))) \
            if len(expected) else 0.0
        if err > 1e-6:
            raise Fail(f"contact_points of the box {case['name']} are not the positions MuJoCo gives those contacts "
                       "(data.contact[i].pos) to within 1e-6 m")
    return {}


def _count_hint(n: int, case: dict) -> str:
    """Why a contact count ``n`` of ``case`` is wrong, when it is the count of a common mistake; else ''."""
    model, data = scene(case)
    bodies = model.geom_bodyid[data.contact.geom[:data.ncon]] if data.ncon else np.zeros((0, 2), dtype=int)
    table = model.geom_bodyid[model.geom("table_top").id]
    on_object = (bodies == model.body("target_object").id).any(axis=1)
    if n == int(on_object.sum()) and (bodies[on_object] == table).any():
        return " It counts the object's contacts with the table too."
    if n == data.ncon:
        return " It counts every contact in the scene."
    return ""


FORCE_RULE = "the sum, over the object-gripper contacts, of the magnitude of each contact's force (mj_contactForce)"
SPAN_RULE = ("the diagonal of the smallest axis-aligned box around the object-gripper contact points "
             "(0 for fewer than 2)")
SCORE_RULE = ("0 unless at least 2 object-gripper contacts push with more than 5 N in all, else the force term times "
              "the contact term, each rising in proportion up to 1 at 50 N and at 4 contacts")


def metrics_force(cases, evidence) -> dict:
    for case, got, want, _ in _metrics(cases, evidence):
        _close(number(got["total_force"], "total_force"), want["total_force"], 0.01, "total_force (N)", case,
               FORCE_RULE)
    return {}


def metrics_span(cases, evidence) -> dict:
    for case, got, want, _ in _metrics(cases, evidence):
        _close(number(got["contact_span"], "contact_span"), want["contact_span"], 1e-4, "contact_span (m)", case,
               SPAN_RULE)
    return {}


def metrics_score(cases, evidence) -> dict:
    for case, got, want, _ in _metrics(cases, evidence):
        _close(number(got["quality_score"], "quality_score"), want["quality_score"], 1e-4, "quality_score", case,
               SCORE_RULE)
    return {}
