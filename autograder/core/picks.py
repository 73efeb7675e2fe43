"""What a replayed pick did: lifted, held through the grader's hold, between both pads, off the table.

Every assignment whose graded cells run a pick (``pick(controller, pre_grasp, grasp)``, see
:func:`autograder.core.recording.record_picks`) judges it here. The 1 s hold after it is the
judge's own: it simulates it from the replayed state, holding the commands the pick left.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np

from autograder.core.recording import scene
from autograder.core.replay import pad_normal_forces, replay
from autograder.core.verdict import Fail, value_of
from grasplab.scene import scene_ids

LIFT_MIN = 0.05  # m above the object's start height
HOLD_S = 1.0  # s the judge simulates after a pick returns, with the commands the pick left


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
        rep = replay(case, trace, {0: int(round(HOLD_S / model.opt.timestep))})
        returned = value_of(rep.calls[0], name)
        ids = scene_ids(rep.model)
        start_z = float(start.xpos[ids.object_body, 2])
        hold = rep.object_z[rep.student_steps:]
        outcomes.append(PickOutcome(
            returned=returned, start_z=start_z, end_z=float(rep.snapshots[0].xpos[ids.object_body, 2]),
            min_hold_z=float(hold.min()) if len(hold) else -np.inf,
            both_pads=bool(np.all(pad_normal_forces(rep.model, rep.waited[0]) > 0.1)),
            finger_table_steps=rep.finger_table_steps, n_steps=len(rep.object_z), grip_peak=rep.grip_peak))
    return outcomes


def require_lift(outcome: PickOutcome) -> None:
    if outcome.end_z < outcome.start_z + LIFT_MIN:
        raise Fail(f"the object ended {100 * (outcome.end_z - outcome.start_z):.1f} cm above its start height; "
                   f"a pick must lift it at least {100 * LIFT_MIN:.0f} cm")
