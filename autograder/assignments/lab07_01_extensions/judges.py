"""Judging the extensions' evidence: one function per graded cell, each returning measured numbers or raising Fail.

The oracles are the assignment's ``reference`` (wrench cones, closure, slip speed, feasibility),
the ground truth of each hidden scene (perception), and simulation with the main lab's reference
controller (synthesis, through :mod:`.oracles.synthesis`; reactive picks, by replaying the
student's logged commands with :func:`autograder.core.replay.replay`).
"""

from __future__ import annotations

import mujoco
import numpy as np

from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.assignments.lab07_01_extensions.oracles import perception, synthesis
from autograder.assignments.lab07_01_extensions.oracles.reactive import GRIP_GENTLE
from autograder.core.picks import LIFT_MIN, pick_outcomes, require_lift
from autograder.core.recording import scene, variant_from
from autograder.core.verdict import Fail, error_of, quaternion_order_hint, value_of
from grasplab.grasps import Contact
from grasplab.kinematics import arm_targets, quat_to_mat
from grasplab.variants import build_variant

POSITION_TOL = 0.005  # m, perception
YAW_TOL = np.radians(5.0)  # rad, perception
SIZE_TOL = 0.003  # m, perception
ALIGN_COS = np.cos(np.radians(2.0))  # approach axes within 2 degrees
OFFSET_TOL = 0.005  # m, a candidate's grasp point off the approach line through the object
RANKING_MIN = 5  # of the 6 hidden objects, the top-ranked grasp must lift
YAW_SPREAD_DEG = 20.0  # top grasps' jaw directions this far apart count as different
HEIGHT_SPREAD = 0.01  # m, top grasps' heights this far apart count as different
NUM_TOL = 1e-6  # relative tolerance of the closure and slip-speed numbers
SIDE_DIRECTIONS = {"+x": (1.0, 0.0), "-x": (-1.0, 0.0), "+y": (0.0, 1.0), "-y": (0.0, -1.0)}


def _outputs(evidence, n: int, what: str) -> list:
    outputs = evidence.get("outputs") if isinstance(evidence, dict) else None
    if not isinstance(outputs, list) or len(outputs) != n:
        raise Fail(f"the {what} evidence is missing or unreadable")
    return outputs


def _is_number(value) -> bool:
    """A finite int or float (bool, NaN and infinities are not numbers here)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and bool(np.isfinite(value))


def _describe(v) -> str:
    return (f"the {v.shape} at {np.round(v.position, 3).tolist()} m, half-sizes {np.round(v.half_size, 3).tolist()} m, "
            f"yaw {np.degrees(v.yaw):.0f} deg")


# -- Grasp synthesis -------------------------------------------------------------------------


def _wanted_approach(approach: str) -> np.ndarray | None:
    """The direction (3,) gripper +z must point in for a grasp of ``approach``, or None for an unknown approach."""
    if approach == "top":
        return np.array([0.0, 0.0, -1.0])
    if approach in SIDE_DIRECTIONS:
        return -np.array([*SIDE_DIRECTIONS[approach], 0.0])
    return None


def _turn_ok(model, g, pose: np.ndarray, quat: np.ndarray) -> bool:
    """Whether ``pose`` of candidate ``g`` with its orientation replaced by ``quat`` (4,) passes every orientation
    check: reachable without a wrist roll, approach axis towards the object, jaw horizontal."""
    want = _wanted_approach(g.approach)
    if want is None or abs(np.linalg.norm(quat) - 1.0) > 1e-3:
        return False
    rot = quat_to_mat(quat)
    return (arm_targets(model, np.concatenate([pose[:3], quat])).roll_residual <= 1e-3
            and rot[:, 2] @ want >= ALIGN_COS and abs(rot[2, 0]) <= 0.035)


def _order_hint(model, g, pose: np.ndarray) -> str:
    """The quaternion-order hint for a candidate whose ``pose`` failed an orientation check ('' if none fits)."""
    want = _wanted_approach(g.approach)
    angle = None if want is None else float(np.arccos(np.clip(quat_to_mat(pose[3:])[:, 2] @ want, -1.0, 1.0)))
    hint = quaternion_order_hint(pose[3:], lambda q: _turn_ok(model, g, pose, q), angle)
    return f". {hint}" if hint else ""


def _candidate_problem(v, g, model=None) -> str:
    """What is wrong with candidate ``g`` of object ``v`` (whose scene is ``model``), or '' if nothing."""
    model = build_variant(v) if model is None else model
    for name, pose in (("pre_grasp", g.pre_grasp), ("grasp", g.grasp)):
        if abs(np.linalg.norm(pose[3:]) - 1.0) > 1e-3:
            return f"its {name} quaternion has norm {np.linalg.norm(pose[3:]):.3f}, not 1"
        if arm_targets(model, pose).roll_residual > 1e-3:
            return f"its {name} orientation needs a wrist roll the gantry does not have" + _order_hint(model, g, pose)
    rot = quat_to_mat(g.grasp[3:])
    approach, jaw = rot[:, 2], rot[:, 0]
    centre, half = v.position, np.array(v.half_size)
    if g.approach == "top":
        if approach @ [0, 0, -1] < ALIGN_COS:
            axis = np.round(approach, 3).tolist()
            return (f"it is a top grasp, but its approach axis (gripper +z) is {axis}, not down"
                    + _order_hint(model, g, g.grasp))
        for name, pose in (("grasp", g.grasp), ("pre_grasp", g.pre_grasp)):
            off = np.linalg.norm(pose[:2] - centre[:2])
            if off > OFFSET_TOL:
                return f"its {name} is {1000 * off:.1f} mm off the vertical through the object's centre"
        top = centre[2] + half[2]
        if not top - 0.03 <= g.grasp[2] <= top + 0.06:
            return (f"its grasp height {g.grasp[2]:.3f} m is not within 3 cm below to 6 cm above the object's top "
                    f"({top:.3f} m)")
        if g.pre_grasp[2] < g.grasp[2] + 0.03:
            return "its pre_grasp is not at least 3 cm above its grasp"
    elif g.approach in SIDE_DIRECTIONS:
        u = np.array([*SIDE_DIRECTIONS[g.approach], 0.0])
        if approach @ -u < ALIGN_COS:
            toward = (0.0 - u).tolist()  # 0.0 - u, not -u: no "-0.0" in the message
            return (f"it comes from {g.approach}, so its approach axis (gripper +z) must point along {toward}, "
                    f"at the object; it is {np.round(approach, 3).tolist()}" + _order_hint(model, g, g.grasp))
        face = reference_ext.half_extent(u[:2], half, v.yaw, v.shape)
        stands = (("grasp", g.grasp, (face, face + 0.05)), ("pre_grasp", g.pre_grasp, (face + 0.05, 1.0)))
        for name, pose, reach in stands:
            rel = pose[:3] - centre
            lateral = np.linalg.norm(rel[:2] - (rel[:2] @ u[:2]) * u[:2])
            if lateral > OFFSET_TOL:
                return f"its {name} is {1000 * lateral:.1f} mm to the side of the line through the object's centre"
            if not reach[0] <= rel[:2] @ u[:2] <= reach[1]:
                where = ("between the object's face and 5 cm beyond it" if name == "grasp"
                         else "more than 5 cm beyond the object's face")
                return (f"its {name} stands {rel[:2] @ u[:2]:.3f} m out from the centre along {g.approach}, and it "
                        f"must stand {where} (the face's distance from the centre depends on the shape, size and yaw)")
            if abs(rel[2]) > half[2]:
                return f"its {name} height is outside the object's height"
    else:
        return f"its approach {g.approach!r} is not one of 'top', '+x', '-x', '+y', '-y'"
    # A jaw that is not horizontal was refused above: the wrist-roll residual is arcsin of the jaw's vertical part.
    need = 2 * reference_ext.half_extent(jaw[:2] / np.linalg.norm(jaw[:2]), half, v.yaw, v.shape)
    if not need <= g.width <= need + 0.03:
        how = ("narrower than the object across the jaw" if g.width < need
               else "more than 3 cm wider than the object across the jaw")
        return (f"its width {g.width:.3f} m is {how}: it must be at least the object's extent along the jaw's "
                "closing direction, and at most 3 cm more")
    return ""


def _spread_count(values: list[float], gap: float, period: float | None = None) -> int:
    """How many groups ``values`` form, neighbours closer than ``gap`` joining one (on a circle of ``period``)."""
    if not values:
        return 0
    v = np.sort(np.asarray(values, dtype=float))
    gaps = np.diff(v)
    if period is not None:
        gaps = np.append(gaps, v[0] + period - v[-1])
        return max(1, int(np.sum(gaps >= gap)))
    return 1 + int(np.sum(gaps >= gap))


def synthesis_candidates(cases, evidence) -> dict:
    counts = []
    for obj, record in zip(cases["synthesis"], _outputs(evidence, len(cases["synthesis"]), "candidate"), strict=True):
        v = variant_from({"variant": obj})
        value = value_of(record, "generate_candidates")
        if not isinstance(value, list) or not value:
            raise Fail(f"generate_candidates must return a non-empty list of Grasp for {_describe(v)}")
        try:
            grasps = [synthesis.as_grasp(g) for g in value]
        except ValueError as exc:
            raise Fail(f"generate_candidates for {_describe(v)}: {exc}") from exc
        model = build_variant(v)
        for i, g in enumerate(grasps):
            problem = _candidate_problem(v, g, model)
            if problem:
                raise Fail(f"candidate {i} ({g.approach}) of {_describe(v)}: {problem}")
        top = [g for g in grasps if g.approach == "top"]
        yaws = _spread_count([float(np.degrees(np.arctan2(*quat_to_mat(g.grasp[3:])[1::-1, 0]))) % 180 for g in top],
                             YAW_SPREAD_DEG, period=180.0)
        heights = _spread_count([float(g.grasp[2]) for g in top], HEIGHT_SPREAD)
        sides = {g.approach for g in grasps} - {"top"}
        if yaws < 2 or heights < 2:
            raise Fail(f"for {_describe(v)} the top grasps use {yaws} jaw direction(s) at least "
                       f"{YAW_SPREAD_DEG:.0f} deg apart and {heights} height(s) at least {100 * HEIGHT_SPREAD:.0f} cm "
                       "apart; make at least 2 of each")
        if sides != set(SIDE_DIRECTIONS):
            raise Fail(f"for {_describe(v)} there are side grasps from {sorted(sides)}; make one from each of "
                       "+x, -x, +y and -y")
        counts.append(len(grasps))
    return {"candidates": counts}


def synthesis_feasible(cases, evidence) -> dict:
    outputs = _outputs(evidence, len(cases["feasibility"]), "feasibility")
    for i, (case, record) in enumerate(zip(cases["feasibility"], outputs, strict=True)):
        got = value_of(record, "is_feasible")
        model = build_variant(variant_from(case))
        grasp = synthesis.as_grasp(case["grasp"].values())
        reason = synthesis.infeasible_because(model, grasp)
        if not isinstance(got, bool):
            raise Fail(f"is_feasible must return True or False; it returned {got!r}")
        if got != (reason == ""):
            why = (f"it is infeasible: {reason}" if reason
                   else "it is feasible (reachable, opens wide enough, clear of the table)")
            raise Fail(f"hidden grasp {i} ({grasp.approach} grasp at {np.round(grasp.grasp[:3], 3).tolist()} m, width "
                       f"{grasp.width:.3f} m): is_feasible said {got}, but {why}")
    return {"grasps": len(outputs)}


def synthesis_ranking(cases, evidence) -> dict:
    outputs = _outputs(evidence, len(cases["synthesis"]), "ranking")
    lifted, failures = 0, []
    for obj, record in zip(cases["synthesis"], outputs, strict=True):
        v = variant_from({"variant": obj})
        value = value_of(record, "rank_grasps")
        if not isinstance(value, list) or not value:
            raise Fail(f"rank_grasps must return a non-empty list of feasible Grasp for {_describe(v)}")
        try:
            ranked = [synthesis.as_grasp(g) for g in value]
        except ValueError as exc:
            raise Fail(f"rank_grasps for {_describe(v)}: {exc}") from exc
        model = build_variant(v)
        given = synthesis.candidates_of(v)
        for i, g in enumerate(ranked):
            if not any(np.allclose(g.grasp, c.grasp) and np.allclose(g.pre_grasp, c.pre_grasp)
                       and abs(g.width - c.width) < 1e-9 for c in given):
                raise Fail(f"rank_grasps returned a grasp for {_describe(v)} (#{i}, {g.approach}) that is not one of "
                           "the candidates it was given: it must rank them, not make new ones")
            reason = synthesis.infeasible_because(model, g)
            if reason:
                raise Fail(f"rank_grasps kept an infeasible grasp for {_describe(v)} (#{i}, {g.approach}): {reason}")
        trial = synthesis.try_grasp(v, ranked[0])
        lifted += trial.lifted
        if not trial.lifted:
            failures.append(f"{_describe(v)} ({ranked[0].approach} grasp, rise {100 * trial.rise:.1f} cm)")
    if lifted < min(RANKING_MIN, len(outputs)):
        raise Fail(f"your top-ranked grasp lifted {lifted} of {len(outputs)} hidden objects (at least "
                   f"{min(RANKING_MIN, len(outputs))} needed); it failed on " + "; ".join(failures))
    return {"lifted": lifted, "objects": len(outputs)}


# -- Perception ------------------------------------------------------------------------------


def _estimates(cases, evidence):
    outputs = _outputs(evidence, len(cases["perception"]), "perception")
    for obj, record in zip(cases["perception"], outputs, strict=True):
        v = variant_from({"variant": obj})
        value = value_of(record, "estimate_object_pose")
        try:
            position, yaw, half_size = value
            estimate = (np.asarray(position, dtype=float).reshape(3), float(yaw),
                        np.asarray(half_size, dtype=float).reshape(3))
            errors = perception.pose_errors(v, *estimate, yaw_tol=YAW_TOL)
        except (TypeError, ValueError) as exc:
            raise Fail("estimate_object_pose must return (position (3,), yaw, half_size (3,))") from exc
        if not np.all(np.isfinite(errors)):
            raise Fail("estimate_object_pose returned a NaN or an infinite number")
        yield v, errors, estimate


def _off_where(off: np.ndarray, tol: float) -> str:
    """Which parts of a position error ``off`` (3,) are wrong, without how much (the truth stays hidden)."""
    parts = [where for where, size in (("horizontally", np.linalg.norm(off[:2])), ("in height", abs(off[2])))
             if size > tol / 2]
    return " and ".join(parts or ["slightly"])


def perception_position(cases, evidence) -> dict:
    worst = 0.0
    for i, (v, errors, (position, _, _)) in enumerate(_estimates(cases, evidence)):
        if errors.position > POSITION_TOL:
            raise Fail(f"the position estimate of the object in hidden scene {i} is more than "
                       f"{1000 * POSITION_TOL:.0f} mm off ({_off_where(position - v.position, POSITION_TOL)}); it is "
                       "the centre of the object, half its height below its top")
        worst = max(worst, errors.position)
    return {"worst_position_m": worst}


def perception_yaw(cases, evidence) -> dict:
    worst = 0.0
    for i, (v, errors, (position, yaw, half_size)) in enumerate(_estimates(cases, evidence)):
        if errors.yaw > YAW_TOL:
            as_degrees = perception.pose_errors(v, position, float(np.radians(yaw)), half_size, yaw_tol=YAW_TOL)
            hint = (" It would be right read as degrees: yaw is in radians." if as_degrees.yaw <= YAW_TOL
                    else " Yaw is in radians.")
            raise Fail(f"the yaw estimate of the object in hidden scene {i} is more than {np.degrees(YAW_TOL):.0f} "
                       "deg off, counting a turn by 180 deg (or by 90 deg with x and y swapped) as the same box."
                       + hint)
        worst = max(worst, errors.yaw)
    return {"worst_yaw_rad": worst}


def perception_size(cases, evidence) -> dict:
    worst = 0.0
    for i, (v, errors, (position, yaw, half_size)) in enumerate(_estimates(cases, evidence)):
        if errors.size > SIZE_TOL:
            halved = perception.pose_errors(v, position, yaw, half_size / 2, yaw_tol=YAW_TOL)
            hint = (" They are about twice the right size: half_size holds half-extents, not full ones."
                    if halved.size <= SIZE_TOL else "")
            raise Fail(f"a half-size estimate of the object in hidden scene {i} is more than "
                       f"{1000 * SIZE_TOL:.0f} mm off." + hint)
        worst = max(worst, errors.size)
    return {"worst_size_m": worst}


# -- Force closure ---------------------------------------------------------------------------


def _array(value, what: str, cols: int) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise Fail(f"{what} must be a numeric array with {cols} columns") from exc
    if a.ndim != 2 or a.shape[1] != cols or not np.all(np.isfinite(a)):
        raise Fail(f"{what} must be a finite array of shape (k, {cols}); got shape {a.shape}")
    return a


def _cone_problem(edges: np.ndarray, normal, mu: float, m: int) -> str:
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    if edges.shape != (m, 3):
        return f"a cone of m={m} edges must have shape ({m}, 3); got {edges.shape}"
    along = edges @ n
    if np.abs(along - 1).max() > NUM_TOL:
        return f"each edge must push 1 along the unit normal; the parts along it are {np.round(along, 4).tolist()}"
    tangent = edges - np.outer(along, n)
    radius = np.linalg.norm(tangent, axis=1)
    if np.abs(radius - mu).max() > NUM_TOL * max(1, mu):
        return f"each edge's sideways part must be mu={mu:.3f}; they are {np.round(radius, 4).tolist()}"
    if mu > 0:
        t1 = tangent[0] / radius[0]
        t2 = np.cross(n, t1)
        angles = np.sort(np.arctan2(tangent @ t2, tangent @ t1) % (2 * np.pi))
        gaps = np.diff(np.append(angles, angles[0] + 2 * np.pi))
        if np.abs(gaps - 2 * np.pi / m).max() > 1e-6:
            return f"the {m} edges must be spread evenly around the normal, {360 / m:.0f} deg apart"
    return ""


def closure_cone(cases, evidence) -> dict:
    for case, record in zip(cases["closure"]["cones"], _outputs(evidence, len(cases["closure"]["cones"]), "cone"),
                            strict=True):
        edges = _array(value_of(record, "friction_cone"), "friction_cone's result", 3)
        problem = _cone_problem(edges, case["normal"], case["mu"], case["m"])
        if problem:
            raise Fail(f"friction_cone(normal={np.round(case['normal'], 3).tolist()}, mu={case['mu']:.3f}, "
                       f"m={case['m']}): {problem}")
    return {}


def closure_wrenches(cases, evidence) -> dict:
    sets = cases["closure"]["wrenches"]
    for case, record in zip(sets, _outputs(evidence, len(sets), "wrench"), strict=True):
        w = _array(value_of(record, "contact_wrenches"), "contact_wrenches's result", 6)
        m, k = case["m"], len(case["contacts"])
        if w.shape != (k * m, 6):
            raise Fail(f"{k} contacts with m={m} edges each make {k * m} wrenches; got {w.shape[0]}")
        for i, c in enumerate(case["contacts"]):
            block = w[i * m:(i + 1) * m]
            problem = _cone_problem(block[:, :3], c["normal"], c["mu"], m)
            if problem:
                raise Fail(f"the forces of contact {i} (rows {i * m} to {(i + 1) * m - 1}) are not its cone: {problem}")
            arm = np.asarray(c["position"]) - np.asarray(case["center"])
            torque = np.cross(arm, block[:, :3]) / case["length"]
            gap = np.abs(block[:, 3:] - torque).max()
            if gap > 1e-9 + NUM_TOL * np.abs(torque).max():
                raise Fail(f"the torques of contact {i} are not (position - center) x force / length, with "
                           f"length={case['length']:.3f} m" + _torque_hint(block, arm, case["length"]))
    return {}


def _torque_hint(block: np.ndarray, arm: np.ndarray, length: float) -> str:
    """A hint for wrong torques ``block[:, 3:]`` of forces ``block[:, :3]`` at lever ``arm``: '' unless they are
    the unscaled cross product."""
    if np.allclose(block[:, 3:], np.cross(arm, block[:, :3]), rtol=NUM_TOL, atol=1e-9) and length != 1.0:
        return ": they are not divided by the length"
    return ""


def _closure_value(record) -> tuple[bool, float, int, str]:
    value = value_of(record, "closure")
    if not isinstance(value, list) or len(value) != 4:
        raise Fail("closure must return a Closure(force_closure, epsilon, rank, reason)")
    force_closure, epsilon, rank, reason = value
    if not (isinstance(force_closure, bool) and _is_number(epsilon) and isinstance(rank, int)
            and not isinstance(rank, bool) and isinstance(reason, str)):
        raise Fail("closure must return force_closure as a bool, epsilon as a finite float, rank as an int and "
                   "reason as a str")
    return force_closure, float(epsilon), rank, reason


def closure_epsilon(cases, evidence) -> dict:
    sets = cases["closure"]["epsilon"]
    measured = []
    for i, (w, record) in enumerate(zip(sets, _outputs(evidence, len(sets), "closure"), strict=True)):
        force_closure, epsilon, _, _ = _closure_value(record)
        want = reference_ext.closure(np.array(w, dtype=float))
        if force_closure != want.force_closure:
            raise Fail(f"hidden wrench set {i} ({len(w)} wrenches): force_closure={force_closure} is wrong"
                       + (f" ({want.reason})" if want.reason else "")
                       + "; it is True when the origin lies strictly inside the convex hull of the wrenches")
        if not abs(epsilon - want.epsilon) <= NUM_TOL * max(1.0, want.epsilon):
            raise Fail(f"hidden wrench set {i}: epsilon={epsilon:.6f} is not the smallest distance from the origin to "
                       "a facet of the wrenches' convex hull")
        measured.append(epsilon)
    return {"epsilon": measured}


def closure_degenerate(cases, evidence) -> dict:
    sets = cases["closure"]["degenerate"]
    names = ("a two-finger pinch", "no contacts at all", "a single contact", "wrenches with no torque about z")
    for name, w, record in zip(names, sets, _outputs(evidence, len(sets), "degenerate closure"), strict=True):
        if isinstance(record, dict) and record.get("ok") is False:
            raise Fail(f"closure raised {error_of(record)} on {name}; "
                       "return Closure(False, 0.0, rank, reason)")
        force_closure, epsilon, rank, reason = _closure_value(record)
        want = reference_ext.closure(np.array(w, dtype=float).reshape(-1, 6)).rank
        if force_closure or epsilon != 0.0 or not reason.strip():
            raise Fail(f"on {name} closure must say (False, 0.0, rank, a reason); it said "
                       f"({force_closure}, {epsilon}, {rank}, {reason!r})")
        if rank != want:
            raise Fail(f"on {name} closure said rank {rank}, which is not how many of the 6 dimensions the wrenches "
                       "span (the matrix rank of the stacked wrenches)")
    return {}


def closure_contacts(cases, evidence) -> dict:
    held = cases["closure"]["contacts"]
    for case, record in zip(held, _outputs(evidence, len(held), "contact"), strict=True):
        model, data = scene(case)
        want = reference_ext.grasp_contacts(model, data, model.body("target_object").id)
        value = value_of(record, "grasp_contacts")
        what = f"the {case['variant']['shape']} held in the jaw"
        if not isinstance(value, list) or len(value) != len(want):
            n = len(value) if isinstance(value, list) else value
            raise Fail(f"grasp_contacts gave {n} contacts for {what}, which is not its number of contacts with the "
                       "gripper (the table's contacts do not count)")
        try:
            got = [Contact(*[np.asarray(x, dtype=float).reshape(3) for x in v[:2]], float(v[2])) for v in value]
        except (TypeError, ValueError, IndexError) as exc:
            raise Fail("grasp_contacts must return a list of Contact(position (3,), normal (3,), mu)") from exc
        left = list(range(len(got)))
        for c in want:
            match = next((j for j in left if np.abs(got[j].position - c.position).max() < 1e-6), None)
            if match is None:
                raise Fail(f"a contact between {what} and the gripper is missing from grasp_contacts: each position "
                           "must be MuJoCo's contact position (contact.pos) to within 1e-6 m")
            g = got[match]
            if not np.linalg.norm(g.normal - c.normal) < 1e-6:
                out = " It points out of the object." if np.linalg.norm(g.normal + c.normal) < 1e-6 else ""
                raise Fail(f"the contact at {np.round(g.position, 4).tolist()} of {what} has the normal "
                           f"{np.round(g.normal, 3).tolist()}, which is not the unit contact normal pointing into the "
                           "object." + out)
            if not abs(g.mu - c.mu) < 1e-9:
                raise Fail(f"the contact at {np.round(g.position, 4).tolist()} of {what} has mu {g.mu:.3f}, which is "
                           "not the contact's own friction coefficient (MuJoCo's contact.friction[0])")
            left.remove(match)
    return {}


# -- Reactive grasping -----------------------------------------------------------------------


def reactive_slip(cases, evidence) -> dict:
    states = cases["reactive"]["slip"]
    for case, record in zip(states, _outputs(evidence, len(states), "slip"), strict=True):
        model, data = scene(case)
        want = reference_ext.slip_speed(model, data, model.body("target_object").id)
        got = value_of(record, "slip_speed")
        if not _is_number(got) or not abs(got - want) <= 1e-9 + NUM_TOL * want:
            raise Fail(f"in a hidden moving state slip_speed said {got!r}, which is not the object's speed relative "
                       "to gripper_base (the norm of the difference of their linear velocities)."
                       + _speed_hint(got, model, data))
    return {}


def _speed_hint(got, model, data) -> str:
    """A hint for a wrong slip speed ``got``: '' unless it is the object's own speed, not relative to the gripper."""
    velocity = np.zeros(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, model.body("target_object").id, velocity, 0)
    own = float(np.linalg.norm(velocity[3:]))
    if _is_number(got) and abs(got - own) <= 1e-9 + NUM_TOL * own:
        return " It is the object's own speed: subtract gripper_base's velocity."
    return ""


def _reactive_outcomes(cases, evidence, key: str) -> list:
    """(variant, replayed PickOutcome) of each reactive pick of ``cases['reactive'][key]``."""
    picks = cases["reactive"][key]
    outcomes = pick_outcomes(picks, evidence, "reactive_pick")
    return [(variant_from(case), outcome) for case, outcome in zip(picks, outcomes, strict=True)]


def _held(v, outcome) -> None:
    require_lift(outcome, "reactive_pick")
    what = f"the {v.mass:.2f} kg box with friction {v.friction:.2f}"
    rise = outcome.min_hold_z - outcome.start_z
    if rise < LIFT_MIN:
        raise Fail(f"{what} sank to {100 * rise:.1f} cm above its start during the 1 s hold after reactive_pick "
                   f"(it must stay {100 * LIFT_MIN:.0f} cm up)")
    if outcome.returned is not True:
        raise Fail(f"{what} was held, but reactive_pick returned {outcome.returned!r}; it must return True")


def reactive_holds(cases, evidence) -> dict:
    outcomes = _reactive_outcomes(cases, evidence, "holds")
    for v, outcome in outcomes:
        _held(v, outcome)
    return {"held": len(outcomes), "grip_peak_n": [o.grip_peak for _, o in outcomes]}


def reactive_gentle(cases, evidence) -> dict:
    outcomes = _reactive_outcomes(cases, evidence, "gentle")
    for v, outcome in outcomes:
        _held(v, outcome)
        if outcome.grip_peak > GRIP_GENTLE:
            raise Fail(f"the {v.mass:.2f} kg box with friction {v.friction:.2f} never slips at 30 N, yet a finger "
                       f"pushed with {outcome.grip_peak:.1f} N (allowed {GRIP_GENTLE:.0f} N): squeeze harder only "
                       "when it slips")
    return {"grip_peak_n": [o.grip_peak for _, o in outcomes]}
