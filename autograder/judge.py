"""Scoring evidence: the trusted half of grading. It never runs student code.

Each graded cell of Lab 07-01 has a judge here. A judge takes the student's hidden cases and the
evidence their kernel recorded (see :mod:`autograder.harness`) and returns a :class:`Verdict`.
Physical evidence is replayed from its initial state with the logged commands in a fresh model
and data; what the judge measures comes from that replay, never from the kernel's own numbers.
"""

from __future__ import annotations

import contextlib
import copy
from dataclasses import dataclass, field

import mujoco
import numpy as np

from autograder import reference
from autograder.harness import get_state, scene, set_state
from grasplab.kinematics import quat_angle
from grasplab.scene import scene_ids

POS_TOL = 1e-3  # m, pose and width answers
ANGLE_TOL = 0.01  # rad, orientation answers
REACH_POS_TOL = 0.005  # m, move_to_pose must converge within this
REACH_ANGLE_TOL = 0.02  # rad
WIDTH_TOL = 0.002  # m, set_gripper_width
FORCE_REL_TOL = 0.10  # grip force within 10 % of the command
LIFT_MIN = 0.05  # m above the object's start height
QPOS_DIVERGENCE = 1e-6  # m or rad between a kernel checkpoint and its replay
QVEL_DIVERGENCE = 1e-4
DOWN_QUATS = (np.array([0.0, 1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0, 0.0]))  # jaw is symmetric


@dataclass(frozen=True)
class Verdict:
    """The judgement of one graded cell.

    Attributes:
        grade_id: the cell.
        passed: whether it earns its points.
        message: what was measured against what is allowed (empty when it passed).
        measured: the numbers behind the verdict, for feedback.
    """

    grade_id: str
    passed: bool
    message: str = ""
    measured: dict = field(default_factory=dict)


class Fail(Exception):
    """Raised inside a judge with the message the student sees."""


def vector(value, length: int, what: str) -> np.ndarray:
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise Fail(f"{what} must be {length} numbers; got {type(value).__name__}") from exc
    if array.shape != (length,) or not np.all(np.isfinite(array)):
        raise Fail(f"{what} must be {length} finite numbers; got shape {array.shape}")
    return array


def number(value, what: str) -> float:
    try:
        result = float(np.asarray(value, dtype=float).reshape(()))
    except (TypeError, ValueError) as exc:
        raise Fail(f"{what} must be a number; got {type(value).__name__}") from exc
    if not np.isfinite(result):
        raise Fail(f"{what} must be finite; got {result}")
    return result


def value_of(record, what: str):
    """The value of a call record, or Fail with the student's error."""
    if not isinstance(record, dict) or "ok" not in record:
        raise Fail(f"the evidence of {what} is unreadable")
    if not record["ok"]:
        raise Fail(f"{what} raised {record.get('error', 'an error')}")
    return record.get("value")


# -- replay ----------------------------------------------------------------------------------


@dataclass
class Replay:
    """A trace re-simulated in a fresh model and data.

    Attributes:
        model: the case's model, built afresh.
        snapshots: one MjData per checkpoint (after mj_forward), in order.
        calls: the call record of each checkpoint.
        extras: the other fields of each checkpoint.
        object_z: (n_steps,) object height after each step, m.
        finger_table_steps: steps in which a finger pad touched the table.
        grip_peak: N, the largest force either finger's actuator made in any step.
    """

    model: mujoco.MjModel
    snapshots: list
    calls: list
    extras: list
    object_z: np.ndarray
    finger_table_steps: int
    grip_peak: float = 0.0


def _physical(model, state) -> tuple[np.ndarray, np.ndarray, float]:
    data = mujoco.MjData(model)
    set_state(model, data, state)
    applied = float(np.abs(data.xfrc_applied).max(initial=0) + np.abs(data.qfrc_applied).max(initial=0))
    return data.qpos.copy(), data.qvel.copy(), applied


def replay(case: dict, trace) -> Replay:
    """Re-simulate ``trace`` of ``case``; Fail if it is inconsistent or diverges from the kernel's."""
    if not isinstance(trace, dict) or not {"initial", "ctrl", "checkpoints"} <= set(trace):
        raise Fail("the recorded evidence is unreadable, so this test cannot be replayed")
    model, data = scene(case)
    try:
        initial = np.asarray(trace["initial"], dtype=float)
        ctrl = np.asarray(trace["ctrl"], dtype=float).reshape(-1, model.nu)
    except (TypeError, ValueError) as exc:
        raise Fail("the recorded evidence is malformed, so this test cannot be replayed") from exc
    if initial.shape != (len(get_state(model, data)),) or not np.array_equal(initial, get_state(model, data)):
        raise Fail("the recorded start state is not the test's start state: the evidence is inconsistent")
    ids = scene_ids(model)
    pad_a, pad_b = ids.finger_pad_geoms
    table_geom, object_body = ids.table_geom, ids.object_body
    snapshots, calls, extras, object_z, touching, grip = [], [], [], [], 0, []
    fingers = [i for i in range(model.nu) if "finger" in model.actuator(i).name.lower()]
    step = 0
    for cp in trace["checkpoints"]:
        target = int(cp["steps"])
        if target < step or target > len(ctrl):
            raise Fail("the recorded steps are missing or out of order: the evidence is inconsistent")
        while step < target:
            data.ctrl[:] = ctrl[step]
            mujoco.mj_step(model, data)
            step += 1
            object_z.append(data.xpos[object_body, 2])
            grip.append(data.actuator_force[fingers])
            if data.ncon:
                geoms = data.contact.geom
                table = geoms == table_geom
                if table.any():
                    pad = (geoms == pad_a) | (geoms == pad_b)
                    touching += bool(((pad[:, 0] & table[:, 1]) | (pad[:, 1] & table[:, 0])).any())
        qpos, qvel, applied = _physical(model, cp["state"])
        gap_q, gap_v = np.abs(qpos - data.qpos).max(), np.abs(qvel - data.qvel).max()
        if gap_q > QPOS_DIVERGENCE or gap_v > QVEL_DIVERGENCE or applied > 0:
            raise Fail(
                f"the simulation in your kernel diverged from a replay of the commands it logged "
                f"(position gap {gap_q:.2g}, velocity gap {gap_v:.2g}, applied force {applied:.2g}): "
                "the state or the model was changed directly (qpos, qvel, xfrc_applied, qfrc_applied, "
                "mocap, gravity, masses or friction). Only actuator commands may move the robot and the box."
            )
        snap = copy.copy(data)
        mujoco.mj_forward(model, snap)
        snapshots.append(snap)
        calls.append(cp.get("call"))
        extras.append({k: v for k, v in cp.items() if k not in {"steps", "state", "call"}})
    grip_peak = float(np.abs(np.array(grip)).max()) if grip else 0.0
    return Replay(model, snapshots, calls, extras, np.array(object_z, dtype=float), touching, grip_peak)


def pad_normal_forces(model, data) -> np.ndarray:
    """Normal force (2,) in N that each finger pad presses on the object with."""
    ids = scene_ids(model)
    forces, wrench = np.zeros(2), np.zeros(6)
    for i in range(data.ncon):
        pair = (data.contact.geom1[i], data.contact.geom2[i])
        if ids.object_geom in pair:
            for k, pad in enumerate(ids.finger_pad_geoms):
                if pad in pair:
                    mujoco.mj_contactForce(model, data, i, wrench)
                    forces[k] += wrench[0]
    return forces


def _width(model, data) -> float:
    ids = [model.joint("finger_left_joint").id, model.joint("finger_right_joint").id]
    return float(data.qpos[model.jnt_qposadr[ids]].sum())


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
            err = float(np.linalg.norm(got[:3] - want[:3]))
            if err > POS_TOL:
                raise Fail(f"{name} position is {err * 1000:.1f} mm from where it should be for a {_describe(case)} "
                           f"(allowed {POS_TOL * 1000:.0f} mm). The grasp puts gripper_base 2 cm above the box top; "
                           "the pre-grasp is gripper_height above the box top, straight above the grasp.")
    return {}


def pose_orientation(cases, evidence) -> dict:
    for case, (pre, grasp, _), _ in _poses(cases, evidence):
        for name, pose in (("pre_grasp_pose", pre), ("grasp_pose", grasp)):
            norm = float(np.linalg.norm(pose[3:]))
            if abs(norm - 1.0) > 1e-3:
                raise Fail(f"{name} quaternion has norm {norm:.4f}; it must be a unit quaternion")
            angle = min(quat_angle(pose[3:], q) for q in DOWN_QUATS)
            if angle > ANGLE_TOL:
                raise Fail(f"{name} orientation is {np.degrees(angle):.1f} deg from pointing straight down with the "
                           f"jaw closing along x (allowed {np.degrees(ANGLE_TOL):.1f} deg), for a {_describe(case)}")
    return {}


def pose_width(cases, evidence) -> dict:
    for case, (_, _, width), (_, _, want) in _poses(cases, evidence):
        if abs(width - want) > POS_TOL:
            raise Fail(f"gripper_width is {width * 1000:.1f} mm for a {_describe(case)}; it is "
                       f"{(width - want) * 1000:+.1f} mm off (allowed {POS_TOL * 1000:.0f} mm)")
    return {}


# -- Gripper Control -------------------------------------------------------------------------


def _first_error(rep: Replay, what: str) -> None:
    if rep.calls and isinstance(rep.calls[0], dict) and not rep.calls[0].get("ok", True) and len(rep.calls) == 1:
        raise Fail(f"{what} raised {rep.calls[0].get('error')}")


def control_reach(cases, evidence) -> dict:
    case = cases["control_reach"]
    rep = replay(case, (evidence or {}).get("trace"))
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
            raise Fail(f"after move_to_pose({np.round(target, 3).tolist()}, n_steps={case['n_steps']}) gripper_base is "
                       f"{pos_err * 1000:.1f} mm and {np.degrees(ang_err):.2f} deg from the target "
                       f"(allowed {REACH_POS_TOL * 1000:.0f} mm and {np.degrees(REACH_ANGLE_TOL):.1f} deg)")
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
    rep = replay(case, (evidence or {}).get("trace"))
    _first_error(rep, "GripperController(model, data)")
    if len(rep.snapshots) != len(case["commands"]):
        raise Fail("the jaw commands were not all run")
    for (method, width), snap, record, extra in zip(case["commands"], rep.snapshots, rep.calls, rep.extras,
                                                    strict=True):
        value_of(record, method)
        measured = _width(rep.model, snap)
        if abs(measured - width) > WIDTH_TOL:
            raise Fail(f"after {method}({width:.4f}) and 0.5 s the jaw is {measured:.4f} m open "
                       f"(allowed ±{WIDTH_TOL * 1000:.0f} mm)")
        reported = number(value_of(extra.get("reported"), "get_width()"), "get_width()")
        if abs(reported - measured) > 1e-3:
            raise Fail(f"get_width() says {reported:.4f} m but the jaw is {measured:.4f} m open "
                       "(allowed ±1 mm); read the two finger joints")
    return {}


def control_force(cases, evidence) -> dict:
    traces = (evidence or {}).get("traces")
    if not isinstance(traces, list) or len(traces) != len(cases["control_force"]):
        raise Fail("the grip-force evidence is missing or unreadable")
    measured_all = []
    for case, trace in zip(cases["control_force"], traces, strict=True):
        rep = replay(case, trace)
        if not rep.snapshots:
            raise Fail("close_gripper was not run")
        value_of(rep.calls[-1], "GripperController(model, data) or close_gripper")
        force = case["force"]
        measured = pad_normal_forces(rep.model, rep.snapshots[-1])
        measured_all.append(measured.tolist())
        if np.max(np.abs(measured - force)) / force > FORCE_REL_TOL:
            raise Fail(f"close_gripper(force={force:.1f}) gives pad normal forces {np.round(measured, 2).tolist()} N "
                       f"after 0.6 s; each must be within {FORCE_REL_TOL:.0%} of {force:.1f} N")
    return {"pad_forces": measured_all}


# -- Pick Execution --------------------------------------------------------------------------


@dataclass(frozen=True)
class PickOutcome:
    """What one replayed pick did (heights in m)."""

    returned: object
    start_z: float
    end_z: float
    min_hold_z: float
    both_pads: bool
    finger_table_steps: int
    n_steps: int
    grip_peak: float = 0.0


_SESSION: list[list] = []  # the replay memo of the innermost open session: [(cases, evidence, outcome)]


@contextlib.contextmanager
def session():
    """Judge one student's cells together: within it, identical pick evidence is replayed once.

    Each pick cell's evidence is sealed on its own, so the memo compares the content of the
    cases and the evidence (deep equality), never which cell they came from; it is dropped when
    the session ends.
    """
    _SESSION.append([])
    try:
        yield
    finally:
        _SESSION.pop()


def pick_outcomes(cases, evidence) -> list[PickOutcome]:
    """What each pick of ``evidence`` did, replayed (once per content within a :func:`session`)."""
    if not _SESSION:
        return replayed_picks(cases["pick"], evidence)
    memo = _SESSION[-1]
    result = next((out for c, e, out in memo if c == cases["pick"] and e == evidence), None)
    if result is None:
        try:
            result = replayed_picks(cases["pick"], evidence)
        except Fail as exc:
            result = exc
        memo.append((cases["pick"], evidence, result))  # sealed evidence is never changed after it is read
    if isinstance(result, Fail):
        raise Fail(str(result))
    return result


def replayed_picks(picks: list, evidence, name: str = "execute_pick") -> list[PickOutcome]:
    """What each traced pick of ``evidence`` (one per pick case, then a hold) did, replayed; ``name`` is the
    student's pick function, for messages."""
    traces = evidence.get("traces") if isinstance(evidence, dict) else None
    if not isinstance(traces, list) or len(traces) != len(picks):
        raise Fail("the pick evidence is missing or unreadable")
    outcomes = []
    for case, trace in zip(picks, traces, strict=True):
        rep = replay(case, trace)
        if len(rep.snapshots) != 2:
            raise Fail("the pick was not run to the end of its hold")
        returned = value_of(rep.calls[0], name)
        ids = scene_ids(rep.model)
        start_z = float(scene(case)[1].xpos[ids.object_body, 2])
        n_pick = int(trace["checkpoints"][0]["steps"])
        hold = rep.object_z[n_pick:]
        outcomes.append(PickOutcome(
            returned=returned, start_z=start_z, end_z=float(rep.snapshots[0].xpos[ids.object_body, 2]),
            min_hold_z=float(hold.min()) if len(hold) else -np.inf,
            both_pads=bool(np.all(pad_normal_forces(rep.model, rep.snapshots[1]) > 0.1)),
            finger_table_steps=rep.finger_table_steps, n_steps=len(rep.object_z), grip_peak=rep.grip_peak))
    return outcomes


def _lifted(outcome: PickOutcome) -> None:
    if outcome.end_z < outcome.start_z + LIFT_MIN:
        raise Fail(f"the object ended {100 * (outcome.end_z - outcome.start_z):.1f} cm above its start height; "
                   f"a pick must lift it at least {100 * LIFT_MIN:.0f} cm")


def pick_lift(cases, evidence) -> dict:
    for outcome in pick_outcomes(cases, evidence):
        _lifted(outcome)
        if outcome.returned is not True:
            raise Fail(f"the object was lifted but execute_pick returned {outcome.returned!r}; it must return True")
    return {}


def pick_hold(cases, evidence) -> dict:
    for outcome in pick_outcomes(cases, evidence):
        _lifted(outcome)
        rise = outcome.min_hold_z - outcome.start_z
        if rise < LIFT_MIN:
            raise Fail(f"during the 1 s hold the object sank to {100 * rise:.1f} cm above its start "
                       f"(it must stay at least {100 * LIFT_MIN:.0f} cm up)")
    return {}


def pick_contacts(cases, evidence) -> dict:
    for outcome in pick_outcomes(cases, evidence):
        _lifted(outcome)
        if not outcome.both_pads:
            raise Fail("the lifted object is not touched by both finger pads at the end of the hold")
    return {}


def pick_table(cases, evidence) -> dict:
    for outcome in pick_outcomes(cases, evidence):
        _lifted(outcome)
        if outcome.finger_table_steps:
            raise Fail(f"a finger pad touched the table in {outcome.finger_table_steps} of {outcome.n_steps} steps "
                       f"({outcome.finger_table_steps * 2} ms of simulated time); it must never touch it")
    return {}


# -- Quality Evaluation ----------------------------------------------------------------------

METRIC_KEYS = ("n_contacts", "total_force", "contact_points", "contact_span", "quality_score")


def _metrics(cases, evidence):
    outputs = (evidence or {}).get("outputs")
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


def _close(got: float, want: float, rel: float, what: str, case: dict) -> None:
    allowed = max(1e-6, rel * abs(want))
    if abs(got - want) > allowed:
        raise Fail(f"{what} is {got:.6g} for the box {case['name']}; it is {got - want:+.3g} off "
                   f"(allowed ±{allowed:.2g})")


def metrics_contacts(cases, evidence) -> dict:
    for case, got, want, data in _metrics(cases, evidence):
        n = int(number(got["n_contacts"], "n_contacts"))
        if n != want["n_contacts"]:
            raise Fail(f"n_contacts is {n} for the box {case['name']}, but {want['n_contacts']} of its {data.ncon} "
                       "contacts are between the object and the gripper (only those count)")
        try:
            points = np.array(got["contact_points"], dtype=float).reshape(-1, 3)
        except (TypeError, ValueError) as exc:
            raise Fail("contact_points must be a list of (3,) positions") from exc
        expected = np.array(want["contact_points"]).reshape(-1, 3)
        if points.shape != expected.shape:
            raise Fail(f"contact_points holds {len(points)} points; n_contacts says {want['n_contacts']}")
        err = float(np.max(np.abs(points[np.lexsort(points.T)] - expected[np.lexsort(expected.T)]))) \
            if len(expected) else 0.0
        if err > 1e-6:
            raise Fail(f"contact_points differ from the contacts' positions by up to {err:.2g} m")
    return {}


def metrics_force(cases, evidence) -> dict:
    for case, got, want, _ in _metrics(cases, evidence):
        _close(number(got["total_force"], "total_force"), want["total_force"], 0.01, "total_force (N)", case)
    return {}


def metrics_span(cases, evidence) -> dict:
    for case, got, want, _ in _metrics(cases, evidence):
        _close(number(got["contact_span"], "contact_span"), want["contact_span"], 1e-4, "contact_span (m)", case)
    return {}


def metrics_score(cases, evidence) -> dict:
    for case, got, want, _ in _metrics(cases, evidence):
        _close(number(got["quality_score"], "quality_score"), want["quality_score"], 1e-4, "quality_score", case)
    return {}


JUDGES = {fn.__name__: fn for fn in (
    pose_position, pose_orientation, pose_width, control_reach, control_width, control_force,
    pick_lift, pick_hold, pick_contacts, pick_table, metrics_contacts, metrics_force, metrics_span, metrics_score)}


def judge(grade_id: str, cases: dict, evidence, judges: dict | None = None) -> Verdict:
    """The verdict of one graded cell (by ``judges``, default this lab's); unreadable evidence fails, it never
    crashes the grader."""
    try:
        measured = (JUDGES if judges is None else judges)[grade_id](cases, evidence)
    except Fail as exc:
        return Verdict(grade_id, False, str(exc))
    except Exception as exc:  # noqa: BLE001 - malformed evidence must score zero, not crash
        return Verdict(grade_id, False, f"the evidence of this test is unreadable ({type(exc).__name__})")
    return Verdict(grade_id, True, "", measured)
