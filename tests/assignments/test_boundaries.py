"""Every tolerance and limit a judge applies, pinned from both sides: just inside passes, just outside fails.

Each assignment has one table. A row names a judge, the limit in words and two pieces of
evidence: a right answer just inside the limit and a wrong one just outside it. The limits are
written here as numbers (from the design and the messages students read), not read from the
judges, so a judge whose limit drifts fails its row. For the judges that replay physics (picks,
gripper control, reactive picks) the row builds the measured quantity itself: it replaces the
judge module's replay (or pick outcomes) with a synthetic result exactly at the limit plus or
minus a small step, so the decision rule is what is tested, not the simulation.

The rows run against a judges module given as an argument, so ``test_reapply.py`` can run them
against a copy of a judge with one limit changed.
"""

from __future__ import annotations

import contextlib
import functools
import json
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType, SimpleNamespace
from unittest import mock

import numpy as np
import pytest

from autograder.assignments.lab07_01 import judges as lab_judges
from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01.cases import make_cases as make_lab_cases
from autograder.assignments.lab07_01_extensions import judges as ext_judges
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.assignments.lab07_01_extensions.cases import make_cases as make_ext_cases
from autograder.assignments.lab07_01_extensions.oracles import synthesis
from autograder.core import registry
from autograder.core.picks import PickOutcome
from autograder.core.recording import scene, variant_from
from autograder.core.replay import Replay
from autograder.core.verdict import Fail
from grasplab.kinematics import quat_to_mat

IN, OUT = 0.99, 1.01  # a step of 1 % of the limit, inwards or outwards


@dataclass(frozen=True)
class Row:
    """One limit of one judge: evidence just inside it (must pass) and just outside it (must fail).

    Each side is ``side(ctx) -> (evidence, patches)``; ``patches`` maps names of the judge module to
    the synthetic stand-ins (replay, pick outcomes, measurements) the evidence needs.
    """

    judge: str
    limit: str
    inside: Callable
    outside: Callable


def passes(module: ModuleType, ctx: SimpleNamespace, row: Row, side: Callable) -> bool:
    """Whether ``module``'s judge of ``row`` passes the evidence of ``side``; any error but Fail propagates."""
    evidence, patches = side(ctx)
    with contextlib.ExitStack() as stack:
        for name, value in patches.items():
            stack.enter_context(mock.patch.object(module, name, value))
        try:
            getattr(module, row.judge)(ctx.cases, evidence)
        except Fail:
            return False
    return True


def wrong_rows(module: ModuleType, ctx: SimpleNamespace, rows) -> list[str]:
    """The rows (as 'judge: limit, side') whose verdict under ``module`` is not the one the limit asks for."""
    bad = []
    for row in rows:
        if not passes(module, ctx, row, row.inside):
            bad.append(f"{row.judge}: {row.limit}, inside failed")
        if passes(module, ctx, row, row.outside):
            bad.append(f"{row.judge}: {row.limit}, outside passed")
    return bad


def _plain(value):
    return json.loads(json.dumps(value, default=lambda a: a.tolist()))


def _outputs(values) -> dict:
    return {"outputs": [{"ok": True, "value": _plain(v)} for v in values]}


# -- Lab 07-01 -------------------------------------------------------------------------------


@functools.cache
def lab_context() -> SimpleNamespace:
    """The main lab's hidden cases of one student and the reference's answers to them."""
    cases = make_lab_cases("judge-test")  # the student of test_judge.py: drawn once per session
    poses = [reference.generate_top_grasp(np.array(c["position"]), np.array(c["half_size"]), c["gripper_height"])
             for c in cases["pose"]]
    metrics = []
    for case in cases["metrics"]:
        model, data = scene(case)
        metrics.append(_plain(reference.evaluate_grasp_quality(model, data, model.body("target_object").id)))
    return SimpleNamespace(cases=cases, poses=poses, metrics=metrics)


def _turn(quat, angle: float) -> np.ndarray:
    """``quat`` (w, x, y, z) turned by ``angle`` rad about its own x axis."""
    w, x, y, z = quat
    c, s = np.cos(angle / 2), np.sin(angle / 2)
    return np.array([w * c - x * s, w * s + x * c, y * c + z * s, z * c - y * s])


def pose_evidence(ctx, which: int, *, shift=(0.0, 0.0, 0.0), turn: float = 0.0, scale: float = 1.0,
                  width: float = 0.0):
    """The reference's poses with pose ``which`` (0 pre-grasp, 1 grasp) of every case moved ``shift`` m,
    turned ``turn`` rad, its quaternion scaled by ``scale``, and the width moved ``width`` m."""
    values = []
    for pre, grasp, w in ctx.poses:
        pose = [np.array(pre, dtype=float), np.array(grasp, dtype=float)]
        pose[which][:3] += shift
        pose[which][3:] = scale * _turn(pose[which][3:], turn)
        values.append([pose[0], pose[1], float(w) + width])
    return _outputs(values), {}


def _snap(model, gripper_xyz, gripper_quat) -> SimpleNamespace:
    xpos, xquat = np.zeros((model.nbody, 3)), np.tile([1.0, 0, 0, 0], (model.nbody, 1))
    body = model.body("gripper_base").id
    xpos[body], xquat[body] = gripper_xyz, gripper_quat
    return SimpleNamespace(xpos=xpos, xquat=xquat)


def reach_replay(ctx, *, off: float = 0.0, turn: float = 0.0, returned=True, last=False):
    """A synthetic replay of control_reach: gripper_base ``off`` m (along x) and ``turn`` rad from every target."""
    case = ctx.cases["control_reach"]
    model, _ = scene(case)
    snaps = [_snap(model, np.array(t[:3]) + [off, 0, 0], _turn(t[3:], turn)) for t in case["targets"]]
    snaps.append(_snap(model, np.zeros(3), np.array([0.0, 1, 0, 0])))
    calls = [{"ok": True, "value": returned} for _ in case["targets"]] + [{"ok": True, "value": last}]
    rep = Replay(model, snaps, calls, np.zeros(0), 0)
    return {"trace": {}}, {"replay": lambda *a, **k: rep}


def width_replay(ctx, *, off: float = 0.0, reported: float = 0.0):
    """A synthetic replay of control_width: the jaw ``off`` m from each command, get_width ``reported`` m off it."""
    case = ctx.cases["control_width"]
    model, _ = scene(case)
    calls, waited = [], {}
    for k, (_, width) in enumerate(case["commands"]):
        waited[2 * k] = SimpleNamespace(width=width + off)
        calls += [{"ok": True, "value": None}, {"ok": True, "value": width + off + reported}]
    rep = Replay(model, [None] * len(calls), calls, np.zeros(0), 0, waited=waited)
    return {"trace": {}}, {"replay": lambda *a, **k: rep, "jaw_width": lambda model, snap: snap.width}


def force_replay(ctx, *, rel: float):
    """Synthetic replays of control_force: the second pad presses (1 + rel) times the commanded force."""
    def fake(case, trace, waits=None):
        model, _ = scene(case)
        forces = np.array([case["force"], case["force"] * (1 + rel)])
        return Replay(model, [None], [{"ok": True, "value": None}], np.zeros(0), 0,
                      waited={0: SimpleNamespace(forces=forces)})

    n = len(ctx.cases["control_force"])
    return ({"traces": [{}] * n},
            {"replay": fake, "pad_normal_forces": lambda model, snap: snap.forces})


START_Z = 0.4  # m, the object's height before a synthetic pick


def outcome(*, rise: float = 0.2, hold: float | None = None, returned=True, both_pads=True, table: int = 0,
            grip: float = 20.0) -> PickOutcome:
    """A synthetic replayed pick: the object ends ``rise`` m up and sinks to ``hold`` m up during the hold."""
    return PickOutcome(returned=returned, start_z=START_Z, end_z=START_Z + rise,
                       min_hold_z=START_Z + (rise if hold is None else hold), both_pads=both_pads,
                       finger_table_steps=table, n_steps=2000, grip_peak=grip)


def picks(one: PickOutcome, key=None):
    """A side whose every pick (of ``cases['pick']``, or ``cases['reactive'][key]``) did what ``one`` says."""
    def side(ctx):
        group = ctx.cases["pick"] if key is None else ctx.cases["reactive"][key]
        return {"traces": [{}] * len(group)}, {"pick_outcomes": lambda *a, **k: [one] * len(group)}
    return side


def metrics_evidence(ctx, key: str, step: float, rel: float, *, zero: bool = False):
    """The reference's metrics with ``key`` moved by ``step`` times its tolerance max(1e-6, rel |want|), in the
    cases where the right value is not 0 (``zero``: only in those where it is, so the 1e-6 floor applies)."""
    values = []
    for want in ctx.metrics:
        got = dict(want)
        if (want[key] == 0) == zero:
            got[key] = want[key] + step * max(1e-6, rel * abs(want[key]))
        values.append(got)
    return _outputs(values), {}


def contact_evidence(ctx, *, extra: int = 0, lift: float = 0.0):
    """The reference's metrics with one contact too many counted (``extra``), or every point ``lift`` m higher."""
    values = []
    for want in ctx.metrics:
        got = dict(want)
        got["n_contacts"] = want["n_contacts"] + extra
        got["contact_points"] = [[x, y, z + lift] for x, y, z in want["contact_points"]]
        values.append(got)
    return _outputs(values), {}


POS_TOL, ANGLE_TOL = 1e-3, 0.01  # m and rad, pose answers
REACH_POS_TOL, REACH_ANGLE_TOL = 0.005, 0.02  # m and rad, move_to_pose
WIDTH_TOL, GET_WIDTH_TOL = 0.002, 0.001  # m, the jaw after a command and get_width against it
FORCE_REL_TOL = 0.10  # grip force within 10 % of the command
LIFT_MIN = 0.05  # m, lifted and held
STEP_LIFT = 1e-4  # m: 0.1 mm either side of the lift
CONTACT_POS_TOL = 1e-6  # m, contact points

LAB07_01_BOUNDARIES = (
    Row("pose_position", "grasp position within 1 mm",
        lambda c: pose_evidence(c, 1, shift=(IN * POS_TOL, 0, 0)),
        lambda c: pose_evidence(c, 1, shift=(OUT * POS_TOL, 0, 0))),
    Row("pose_position", "pre-grasp position within 1 mm",
        lambda c: pose_evidence(c, 0, shift=(0, 0, IN * POS_TOL)),
        lambda c: pose_evidence(c, 0, shift=(0, 0, OUT * POS_TOL))),
    Row("pose_orientation", "grasp orientation within 0.01 rad of pointing down",
        lambda c: pose_evidence(c, 1, turn=IN * ANGLE_TOL),
        lambda c: pose_evidence(c, 1, turn=OUT * ANGLE_TOL)),
    Row("pose_orientation", "pre-grasp orientation within 0.01 rad of pointing down",
        lambda c: pose_evidence(c, 0, turn=IN * ANGLE_TOL),
        lambda c: pose_evidence(c, 0, turn=OUT * ANGLE_TOL)),
    Row("pose_orientation", "quaternion norm within 1e-3 of 1",
        lambda c: pose_evidence(c, 1, scale=1 + IN * 1e-3),
        lambda c: pose_evidence(c, 1, scale=1 + OUT * 1e-3)),
    Row("pose_width", "gripper_width within 1 mm",
        lambda c: pose_evidence(c, 1, width=-IN * POS_TOL),
        lambda c: pose_evidence(c, 1, width=-OUT * POS_TOL)),
    Row("control_reach", "gripper_base within 5 mm of each target",
        lambda c: reach_replay(c, off=IN * REACH_POS_TOL),
        lambda c: reach_replay(c, off=OUT * REACH_POS_TOL)),
    Row("control_reach", "gripper_base within 0.02 rad of each target",
        lambda c: reach_replay(c, turn=IN * REACH_ANGLE_TOL),
        lambda c: reach_replay(c, turn=OUT * REACH_ANGLE_TOL)),
    Row("control_reach", "move_to_pose returns True once converged",
        lambda c: reach_replay(c, returned=True), lambda c: reach_replay(c, returned=1)),
    Row("control_reach", "move_to_pose returns False out of reach",
        lambda c: reach_replay(c, last=False), lambda c: reach_replay(c, last=0)),
    Row("control_width", "the jaw within 2 mm of each command after 0.5 s",
        lambda c: width_replay(c, off=-IN * WIDTH_TOL),
        lambda c: width_replay(c, off=-OUT * WIDTH_TOL)),
    Row("control_width", "get_width within 1 mm of the jaw",
        lambda c: width_replay(c, reported=IN * GET_WIDTH_TOL),
        lambda c: width_replay(c, reported=OUT * GET_WIDTH_TOL)),
    Row("control_force", "each pad's force within 10 % of the command (above)",
        lambda c: force_replay(c, rel=IN * FORCE_REL_TOL), lambda c: force_replay(c, rel=OUT * FORCE_REL_TOL)),
    Row("control_force", "each pad's force within 10 % of the command (below)",
        lambda c: force_replay(c, rel=-IN * FORCE_REL_TOL), lambda c: force_replay(c, rel=-OUT * FORCE_REL_TOL)),
    Row("pick_lift", "the object ends at least 5 cm above its start",
        picks(outcome(rise=LIFT_MIN + STEP_LIFT)), picks(outcome(rise=LIFT_MIN - STEP_LIFT))),
    Row("pick_lift", "execute_pick returns True",
        picks(outcome(returned=True)), picks(outcome(returned=1))),
    Row("pick_hold", "the object stays at least 5 cm up through the hold",
        picks(outcome(hold=LIFT_MIN + STEP_LIFT)), picks(outcome(hold=LIFT_MIN - STEP_LIFT))),
    Row("pick_hold", "the object ends at least 5 cm above its start",
        picks(outcome(rise=LIFT_MIN + STEP_LIFT)), picks(outcome(rise=LIFT_MIN - STEP_LIFT))),
    Row("pick_contacts", "both pads touch the object at the end of the hold",
        picks(outcome(both_pads=True)), picks(outcome(both_pads=False))),
    Row("pick_contacts", "the object ends at least 5 cm above its start",
        picks(outcome(rise=LIFT_MIN + STEP_LIFT)), picks(outcome(rise=LIFT_MIN - STEP_LIFT))),
    Row("pick_table", "no step of finger-table contact",
        picks(outcome(table=0)), picks(outcome(table=1))),
    Row("pick_table", "the object ends at least 5 cm above its start",
        picks(outcome(rise=LIFT_MIN + STEP_LIFT)), picks(outcome(rise=LIFT_MIN - STEP_LIFT))),
    Row("metrics_contacts", "n_contacts exactly the count",
        lambda c: contact_evidence(c), lambda c: contact_evidence(c, extra=1)),
    Row("metrics_contacts", "contact points within 1e-6 m",
        lambda c: contact_evidence(c, lift=0.9 * CONTACT_POS_TOL),
        lambda c: contact_evidence(c, lift=1.1 * CONTACT_POS_TOL)),
    Row("metrics_force", "total_force within 1 %",
        lambda c: metrics_evidence(c, "total_force", IN, 0.01),
        lambda c: metrics_evidence(c, "total_force", OUT, 0.01)),
    Row("metrics_force", "total_force within 1 % (below)",
        lambda c: metrics_evidence(c, "total_force", -IN, 0.01),
        lambda c: metrics_evidence(c, "total_force", -OUT, 0.01)),
    Row("metrics_force", "total_force within 1e-6 N where it is 0",
        lambda c: metrics_evidence(c, "total_force", IN, 0.01, zero=True),
        lambda c: metrics_evidence(c, "total_force", OUT, 0.01, zero=True)),
    Row("metrics_span", "contact_span within 0.01 %",
        lambda c: metrics_evidence(c, "contact_span", IN, 1e-4),
        lambda c: metrics_evidence(c, "contact_span", OUT, 1e-4)),
    Row("metrics_span", "contact_span within 1e-6 m where it is 0",
        lambda c: metrics_evidence(c, "contact_span", IN, 1e-4, zero=True),
        lambda c: metrics_evidence(c, "contact_span", OUT, 1e-4, zero=True)),
    Row("metrics_score", "quality_score within 0.01 %",
        lambda c: metrics_evidence(c, "quality_score", IN, 1e-4),
        lambda c: metrics_evidence(c, "quality_score", OUT, 1e-4)),
    Row("metrics_score", "quality_score within 1e-6 where it is 0",
        lambda c: metrics_evidence(c, "quality_score", IN, 1e-4, zero=True),
        lambda c: metrics_evidence(c, "quality_score", OUT, 1e-4, zero=True)),
)


# -- Lab 07-01 extensions --------------------------------------------------------------------


@functools.cache
def ext_context() -> SimpleNamespace:
    """The extensions' hidden cases of one student and the reference's answers the rows start from."""
    cases = make_ext_cases("judge-tests")  # the student of test_ext_judge.py: drawn once per session
    objects = [variant_from({"variant": obj}) for obj in cases["synthesis"]]
    candidates = [synthesis.candidates_of(v) for v in objects]
    held = []
    for case in cases["closure"]["contacts"]:
        model, data = scene(case)
        held.append(reference_ext.grasp_contacts(model, data, model.body("target_object").id))
    slips = []
    for case in cases["reactive"]["slip"]:
        model, data = scene(case)
        slips.append(reference_ext.slip_speed(model, data, model.body("target_object").id))
    return SimpleNamespace(cases=cases, objects=objects, candidates=candidates, held=held, slips=slips)


def _need(v, g) -> float:
    """The jaw opening candidate ``g`` of object ``v`` needs: the object's extent along the jaw."""
    jaw = quat_to_mat(g.grasp[3:])[:, 0]
    return 2 * reference_ext.half_extent(jaw[:2] / np.linalg.norm(jaw[:2]), v.half_size, v.yaw, v.shape)


def candidate_evidence(ctx, *, top_shift: float = 0.0, width=None):
    """The reference's candidates, top grasps moved ``top_shift`` m along x, widths set by ``width(need)``."""
    values = []
    for v, grasps in zip(ctx.objects, ctx.candidates, strict=True):
        out = []
        for g in grasps:
            pre, grasp = np.array(g.pre_grasp, dtype=float), np.array(g.grasp, dtype=float)
            if g.approach == "top":
                pre[0] += top_shift
                grasp[0] += top_shift
            w = g.width if width is None else width(_need(v, g))
            out.append([pre, grasp, float(w), g.approach])
        values.append(out)
    return _outputs(values), {}


def top_height_evidence(ctx, *, above_top: float | None = None, pre_gap: float | None = None):
    """The reference's candidates with the top grasps raised together until the highest stands ``above_top`` m over
    the object's top, or each pre-grasp ``pre_gap`` m above its grasp."""
    values = []
    for v, grasps in zip(ctx.objects, ctx.candidates, strict=True):
        top = v.position[2] + v.half_size[2]
        highest = max(g.grasp[2] for g in grasps if g.approach == "top")
        out = []
        for g in grasps:
            pre, grasp = np.array(g.pre_grasp, dtype=float), np.array(g.grasp, dtype=float)
            if g.approach == "top":
                if above_top is not None:
                    rise = top + above_top - highest
                    pre[2], grasp[2] = pre[2] + rise, grasp[2] + rise
                if pre_gap is not None:
                    pre[2] = grasp[2] + pre_gap
            out.append([pre, grasp, float(g.width), g.approach])
        values.append(out)
    return _outputs(values), {}


def feasible_evidence(ctx, *, flip: bool):
    """The oracle's feasibility answers, the first one flipped if ``flip``."""
    answers = []
    for case in ctx.cases["feasibility"]:
        model = synthesis.build_variant(variant_from(case))
        answers.append(synthesis.infeasible_because(model, synthesis.as_grasp(case["grasp"].values())) == "")
    if flip:
        answers[0] = not answers[0]
    return _outputs(answers), {}


def ranking_evidence(ctx, *, lifted: int):
    """Each object's first feasible candidate, ranked alone; a synthetic trial lifts the first ``lifted`` objects."""
    values = []
    for v, grasps in zip(ctx.objects, ctx.candidates, strict=True):
        model = synthesis.build_variant(v)
        g = next(g for g in grasps if synthesis.infeasible_because(model, g) == "")
        values.append([[g.pre_grasp, g.grasp, g.width, g.approach]])
    tried = []

    def try_grasp(variant, grasp):
        tried.append(variant)
        return SimpleNamespace(lifted=len(tried) <= lifted, rise=0.2 if len(tried) <= lifted else 0.0)

    fake = SimpleNamespace(as_grasp=synthesis.as_grasp, candidates_of=synthesis.candidates_of,
                           infeasible_because=synthesis.infeasible_because, try_grasp=try_grasp)
    return _outputs(values), {"synthesis": fake}


def perception_evidence(ctx, *, shift: float = 0.0, turn: float = 0.0, grow: float = 0.0):
    """The true pose of each perception object, moved ``shift`` m along x, turned ``turn`` rad and each half-size
    grown ``grow`` m."""
    values = []
    for obj in ctx.cases["perception"]:
        v = variant_from({"variant": obj})
        values.append([np.array(v.position) + [shift, 0, 0], v.yaw + turn, np.array(v.half_size) + grow])
    return _outputs(values), {}


def _cone(normal, mu: float, m: int, scale: float = 1.0) -> np.ndarray:
    """The ``m`` cone edges n + mu (cos a t1 + sin a t2), built here from the formula, all scaled by ``scale``."""
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    t1 = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    a = 2 * np.pi * np.arange(m) / m
    return scale * (n + mu * (np.outer(np.cos(a), t1) + np.outer(np.sin(a), t2)))


def cone_evidence(ctx, *, scale: float):
    return _outputs([_cone(c["normal"], c["mu"], c["m"], scale) for c in ctx.cases["closure"]["cones"]]), {}


def wrench_evidence(ctx, *, step: float):
    """Each set's edge wrenches, its first torque moved ``step`` times the judge's tolerance of it."""
    values = []
    for case in ctx.cases["closure"]["wrenches"]:
        rows = []
        for c in case["contacts"]:
            forces = _cone(c["normal"], c["mu"], case["m"])
            arm = np.asarray(c["position"]) - np.asarray(case["center"])
            rows.append(np.hstack([forces, np.cross(arm, forces) / case["length"]]))
        w = np.vstack(rows)
        w[0, 3] += step * (1e-9 + 1e-6 * np.abs(rows[0][:, 3:]).max())  # the tolerance of contact 0's block
        values.append(w)
    return _outputs(values), {}


def epsilon_evidence(ctx, *, step: float):
    values = []
    for w in ctx.cases["closure"]["epsilon"]:
        want = reference_ext.closure(np.array(w, dtype=float))
        values.append([want.force_closure, want.epsilon + step * 1e-6 * max(1.0, want.epsilon), want.rank,
                       want.reason])
    return _outputs(values), {}


def degenerate_evidence(ctx, *, epsilon: float):
    values = []
    for w in ctx.cases["closure"]["degenerate"]:
        want = reference_ext.closure(np.array(w, dtype=float).reshape(-1, 6))
        values.append([False, epsilon, want.rank, want.reason or "degenerate"])
    return _outputs(values), {}


def held_evidence(ctx, *, at: float = 0.0, normal: float = 0.0, mu: float = 0.0):
    """The reference's contacts of each held object, the first moved ``at`` m, its normal ``normal`` and mu ``mu``."""
    values = []
    for contacts in ctx.held:
        out = [[np.array(c.position, dtype=float), np.array(c.normal, dtype=float), float(c.mu)] for c in contacts]
        out[0][0][2] += at
        out[0][1][2] += normal
        out[0][2] += mu
        values.append(out)
    return _outputs(values), {}


def slip_evidence(ctx, *, step: float):
    return _outputs([want + step * (1e-9 + 1e-6 * want) for want in ctx.slips]), {}


POSITION_TOL, YAW_TOL, SIZE_TOL = 0.005, np.radians(5.0), 0.003  # perception, m, rad, m
OFFSET_TOL = 0.005  # m, a top grasp off the vertical through the object
WIDTH_EXTRA = 0.03  # m, a candidate may open at most this much wider than the object
NUM_TOL = 1e-6  # closure and slip-speed numbers
GRIP_GENTLE = 36.0  # N

EXTENSIONS_BOUNDARIES = (
    Row("synthesis_candidates", "a top grasp within 5 mm of the vertical through the object",
        lambda c: candidate_evidence(c, top_shift=IN * OFFSET_TOL),
        lambda c: candidate_evidence(c, top_shift=OUT * OFFSET_TOL)),
    Row("synthesis_candidates", "width at most 3 cm more than the object across the jaw",
        lambda c: candidate_evidence(c, width=lambda need: need + IN * WIDTH_EXTRA),
        lambda c: candidate_evidence(c, width=lambda need: need + OUT * WIDTH_EXTRA)),
    Row("synthesis_candidates", "width at least the object across the jaw",
        lambda c: candidate_evidence(c, width=lambda need: need + 1e-6),
        lambda c: candidate_evidence(c, width=lambda need: need - 1e-6)),
    Row("synthesis_candidates", "a top grasp at most 6 cm above the object's top",
        lambda c: top_height_evidence(c, above_top=0.06 - 1e-5),
        lambda c: top_height_evidence(c, above_top=0.06 + 1e-5)),
    Row("synthesis_candidates", "a top pre-grasp at least 3 cm above its grasp",
        lambda c: top_height_evidence(c, pre_gap=0.03 + 1e-5), lambda c: top_height_evidence(c, pre_gap=0.03 - 1e-5)),
    Row("synthesis_feasible", "is_feasible agrees with the oracle on every hidden grasp",
        lambda c: feasible_evidence(c, flip=False), lambda c: feasible_evidence(c, flip=True)),
    Row("synthesis_ranking", "the top-ranked grasp lifts at least 5 of the 6 objects",
        lambda c: ranking_evidence(c, lifted=5), lambda c: ranking_evidence(c, lifted=4)),
    Row("perception_position", "position within 5 mm",
        lambda c: perception_evidence(c, shift=IN * POSITION_TOL),
        lambda c: perception_evidence(c, shift=OUT * POSITION_TOL)),
    Row("perception_yaw", "yaw within 5 deg",
        lambda c: perception_evidence(c, turn=IN * YAW_TOL), lambda c: perception_evidence(c, turn=OUT * YAW_TOL)),
    Row("perception_yaw", "yaw within 5 deg of the box turned by pi",
        lambda c: perception_evidence(c, turn=np.pi - IN * YAW_TOL),
        lambda c: perception_evidence(c, turn=np.pi - OUT * YAW_TOL)),
    Row("perception_size", "each half-size within 3 mm",
        lambda c: perception_evidence(c, grow=IN * SIZE_TOL), lambda c: perception_evidence(c, grow=OUT * SIZE_TOL)),
    Row("closure_contacts", "contact positions within 1e-6 m",
        lambda c: held_evidence(c, at=0.9e-6), lambda c: held_evidence(c, at=1.1e-6)),
    Row("closure_contacts", "contact normals within 1e-6",
        lambda c: held_evidence(c, normal=0.9e-6), lambda c: held_evidence(c, normal=1.1e-6)),
    Row("closure_contacts", "contact friction within 1e-9",
        lambda c: held_evidence(c, mu=0.9e-9), lambda c: held_evidence(c, mu=1.1e-9)),
    Row("closure_cone", "each edge pushes 1 along the normal and mu sideways, to 1e-6",
        lambda c: cone_evidence(c, scale=1 + 0.9 * NUM_TOL), lambda c: cone_evidence(c, scale=1 + 1.1 * NUM_TOL)),
    Row("closure_wrenches", "torques within 1e-9 + 1e-6 of the largest",
        lambda c: wrench_evidence(c, step=0.9), lambda c: wrench_evidence(c, step=1.1)),
    Row("closure_epsilon", "epsilon within 1e-6 (relative above 1)",
        lambda c: epsilon_evidence(c, step=0.9), lambda c: epsilon_evidence(c, step=1.1)),
    Row("closure_degenerate", "epsilon exactly 0 on a degenerate set",
        lambda c: degenerate_evidence(c, epsilon=0.0), lambda c: degenerate_evidence(c, epsilon=1e-12)),
    Row("reactive_slip", "slip speed within 1e-9 + 1e-6 relative",
        lambda c: slip_evidence(c, step=0.9), lambda c: slip_evidence(c, step=1.1)),
    Row("reactive_holds", "the object ends at least 5 cm above its start",
        picks(outcome(rise=LIFT_MIN + STEP_LIFT), "holds"), picks(outcome(rise=LIFT_MIN - STEP_LIFT), "holds")),
    Row("reactive_holds", "the object stays at least 5 cm up through the hold",
        picks(outcome(hold=LIFT_MIN + STEP_LIFT), "holds"), picks(outcome(hold=LIFT_MIN - STEP_LIFT), "holds")),
    Row("reactive_holds", "reactive_pick returns True",
        picks(outcome(returned=True), "holds"), picks(outcome(returned=1), "holds")),
    Row("reactive_gentle", "no finger pushes harder than 36 N",
        picks(outcome(grip=IN * GRIP_GENTLE), "gentle"), picks(outcome(grip=OUT * GRIP_GENTLE), "gentle")),
    Row("reactive_gentle", "the object stays at least 5 cm up through the hold",
        picks(outcome(hold=LIFT_MIN + STEP_LIFT), "gentle"), picks(outcome(hold=LIFT_MIN - STEP_LIFT), "gentle")),
)

TABLES = {"lab07_01": (lab_judges, LAB07_01_BOUNDARIES, lab_context),
          "lab07_01_extensions": (ext_judges, EXTENSIONS_BOUNDARIES, ext_context)}


@pytest.mark.parametrize("assignment", sorted(TABLES))
def test_every_judge_has_boundary_rows(assignment):
    """Does every judge of the assignment (its declared cells' judges) have at least one boundary row, and every row
    a real judge?"""
    _, rows, _ = TABLES[assignment]
    assert {row.judge for row in rows} == set(registry.get(assignment).judges)


def test_the_metric_rows_meet_both_regimes():
    """Do the hidden metric states include a grasp with force and a state without contacts, so that both the
    relative tolerance and its 1e-6 floor are met by the rows?"""
    forces = [m["total_force"] for m in lab_context().metrics]
    assert any(f > 1.0 for f in forces) and 0.0 in forces, forces


ROWS = [(a, i) for a, (_, rows, _) in sorted(TABLES.items()) for i in range(len(rows))]


@pytest.mark.parametrize(("assignment", "index"), ROWS,
                         ids=[f"{a}:{TABLES[a][1][i].judge}:{TABLES[a][1][i].limit}" for a, i in ROWS])
def test_just_inside_passes_and_just_outside_fails(assignment, index):
    """Does the judge pass a right answer just inside this limit and fail a wrong one just outside it?"""
    module, rows, _ = TABLES[assignment]
    row = rows[index]
    ctx = TABLES[assignment][2]()  # made once per session: the contexts are read, never changed
    assert passes(module, ctx, row, row.inside), f"{row.judge} failed just inside: {row.limit}"
    assert not passes(module, ctx, row, row.outside), f"{row.judge} passed just outside: {row.limit}"
