"""What a replayed pick did: lifted, held through the grader's hold, between both pads, off the table.

Every assignment whose graded cells run a pick (``pick(controller, pre_grasp, grasp)``, see
:func:`autograder.core.recording.record_picks`) judges it here. The 1 s hold after it is the
judge's own: it simulates it from the replayed state, holding the commands the pick left.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field

import numpy as np

from autograder.core.recording import scene
from autograder.core.replay import Replay, pad_normal_forces, replay
from autograder.core.verdict import Fail, value_of
from grasplab.kinematics import quat_angle
from grasplab.scene import scene_ids
from grasplab.sweep import LIFT_MIN, SLIP_RISE, failure_mode

HOLD_S = 1.0  # s the judge simulates after a pick returns, with the commands the pick left
# gripper_base this close to a target pose has reached it: a pick's grasp pose, and move_to_pose's target
REACH_POS_TOL = 0.005  # m
REACH_ANGLE_TOL = 0.02  # rad
ADVICE = {  # what to check next, per failure mode of grasplab.sweep.failure_mode
    "collided": "The gripper touched the table in {table_steps} simulation steps before your pick returned. Check "
                "the heights you send to move_to_pose (the pads reach below gripper_base), and the last arm command "
                "your pick leaves in ctrl: the arm keeps driving towards it, pads and all.",
    "did not converge": "gripper_base never came within 5 mm of the grasp pose, so a move_to_pose of your pick did "
                        "not converge and most likely returned False (the grader sees the arm, not the calls inside "
                        "your pick). Check that the jaw is open before the descent and that your pick stops, or "
                        "retries, when move_to_pose returns False.",
    "slipped": "It rose {peak_cm:.1f} cm and then slid out of the jaw. Compare your grip force with m g / (2 mu) for "
               "this box (two pads, each holding by friction), and keep the jaw closed until the pick returns.",
    "missed": "It never rose {slip_cm:.0f} cm. Check that the jaw closes on the box (close_gripper after reaching the "
              "grasp pose, before the lift) and that your pick then moves up.",
}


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
    variant: dict = field(default_factory=dict)
    mode: str = ""
    peak_rise: float = 0.0
    table_steps: int = 0


@dataclass(frozen=True)
class PickWatch:
    """What the judge sees of a pick's own steps (before the hold), measured while it replays them.

    Attributes:
        peak_rise: m, the highest the object rose above its start.
        table_steps: steps in which any gripper geom (palm or pad) touched the table, as the sweep counts them.
        reached_grasp: whether gripper_base ever came within REACH_POS_TOL and REACH_ANGLE_TOL of the grasp pose.
    """

    peak_rise: float
    table_steps: int
    reached_grasp: bool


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


def pick_outcomes(picks: list, evidence, name: str = "execute_pick") -> list[PickOutcome]:
    """What each pick of ``evidence`` did, replayed (once per content within a :func:`session`)."""
    if not _SESSION:
        return replayed_picks(picks, evidence, name)
    memo = _SESSION[-1]
    result = next((out for c, e, out in memo if c == picks and e == evidence), None)
    if result is None:
        try:
            result = replayed_picks(picks, evidence, name)
        except Fail as exc:
            result = exc
        memo.append((picks, evidence, result))  # sealed evidence is never changed after it is read
    if isinstance(result, Fail):
        raise Fail(str(result))
    return result


def replayed_picks(picks: list, evidence, name: str = "execute_pick") -> list[PickOutcome]:
    """What each traced pick of ``evidence`` (one per pick case) did, replayed and then held by the judge for
    ``HOLD_S``; ``name`` is the student's pick function, for messages."""
    traces = evidence.get("traces") if isinstance(evidence, dict) else None
    if not isinstance(traces, list) or len(traces) != len(picks):
        raise Fail("the pick evidence is missing or unreadable")
    outcomes = []
    for case, trace in zip(picks, traces, strict=True):
        if not isinstance(trace, dict) or not isinstance(trace.get("checkpoints"), list) \
                or len(trace["checkpoints"]) != 1:
            raise Fail(f"{name} was not run once: the evidence is inconsistent")
        model, start = scene(case)
        rep = replay(case, trace, {0: int(round(HOLD_S / model.opt.timestep))}, watch=True)
        returned = value_of(rep.calls[0], name)
        ids = scene_ids(rep.model)
        start_z = float(start.xpos[ids.object_body, 2])
        end_z = float(rep.snapshots[0].xpos[ids.object_body, 2])
        hold = rep.object_z[rep.student_steps:]
        lifted = end_z - start_z >= LIFT_MIN  # the rise, as the sweep's failure_mode and require_lift read it
        seen = PickWatch(end_z - start_z, 0, True) if lifted else watch_pick(case, rep)
        outcomes.append(PickOutcome(
            returned=returned, start_z=start_z, end_z=end_z,
            min_hold_z=float(hold.min()) if len(hold) else -np.inf,
            both_pads=bool(np.all(pad_normal_forces(rep.model, rep.waited[0]) > 0.1)),
            finger_table_steps=rep.finger_table_steps, n_steps=len(rep.object_z), grip_peak=rep.grip_peak,
            variant=dict(case.get("variant", {})), peak_rise=seen.peak_rise, table_steps=seen.table_steps,
            mode=failure_mode(end_z - start_z, seen.peak_rise, seen.table_steps, 0 if seen.reached_grasp else 1)))
    return outcomes


def watch_pick(case: dict, rep: Replay) -> PickWatch:
    """What the sweep's classifier needs of the pick's own steps, read from ``rep`` (a replay of them, made with
    ``watch=True``): the object's peak, the steps with the gripper on the table, whether the grasp was reached."""
    seen = rep.watch
    n = len(seen.gripper_on_table)
    start_z = seen.object_start_z
    peak = max([start_z, *rep.object_z[:n].tolist()])
    grasp = np.asarray(case["grasp"], dtype=float)
    return PickWatch(peak - start_z, int(np.count_nonzero(seen.gripper_on_table)),
                     _reached(seen.gripper_pos, seen.gripper_quat, grasp))


def _reached(positions: np.ndarray, quats: np.ndarray, grasp: np.ndarray) -> bool:
    """Whether in any step gripper_base (``positions`` (n, 3) m, ``quats`` (n, 4)) was within REACH_POS_TOL and
    REACH_ANGLE_TOL of ``grasp`` (7,). Each step near enough is decided by the same norm as one step alone."""
    near = np.linalg.norm(positions - grasp[:3], axis=1) <= REACH_POS_TOL * (1 + 1e-9)
    return any(np.linalg.norm(positions[i] - grasp[:3]) <= REACH_POS_TOL
               and quat_angle(quats[i], grasp[3:]) <= REACH_ANGLE_TOL for i in np.flatnonzero(near))


def describe_object(variant: dict) -> str:
    """The object of a case's ``variant`` entry as a student knows it: shape, size, mass and friction."""
    if not variant:
        return "the object"
    dims = " x ".join(f"{200 * h:.1f}" for h in variant["half_size"])
    return (f"the {variant.get('shape', 'box')} of {dims} cm (half-sizes "
            f"{np.round(variant['half_size'], 3).tolist()} m), {variant['mass']:.2f} kg, friction "
            f"{variant['friction']:.2f}")


def require_lift(outcome: PickOutcome, name: str = "the pick") -> None:
    """Fail, naming the object and how the pick failed (the sweep's failure modes), unless it lifted LIFT_MIN."""
    if outcome.end_z - outcome.start_z >= LIFT_MIN:
        return
    advice = ADVICE[outcome.mode or "missed"].format(table_steps=outcome.table_steps,
                                                     peak_cm=100 * outcome.peak_rise, slip_cm=100 * SLIP_RISE)
    rise = round(100 * (outcome.end_z - outcome.start_z), 1) + 0.0  # never "-0.0"
    raise Fail(f"{name} did not lift {describe_object(outcome.variant)}: it ended {rise:.1f} cm above its start, "
               f"and a pick must lift it at least {100 * LIFT_MIN:.0f} cm. Failure mode: {outcome.mode or 'missed'}. "
               f"{advice}")
