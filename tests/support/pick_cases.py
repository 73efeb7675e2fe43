"""The one box, its hidden case and small traces that the replay and pick tests share."""

from __future__ import annotations

import re

import mujoco
import numpy as np

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01.cases import variant_dict
from autograder.core.recording import get_state, record_picks, scene
from grasplab.variants import SceneVariant

BOX = SceneVariant(xy=(0.5, 0.0), half_size=(0.02, 0.025, 0.03), mass=0.2, friction=1.0)
CASE = {"variant": variant_dict(BOX)}


def pick_case() -> dict:
    """BOX's case with the reference's top grasp: {"variant", "pre", "grasp"} (poses as 7-lists, m and quaternion)."""
    pre, grasp, _ = reference.generate_top_grasp(BOX.position, np.array(BOX.half_size))
    return {"variant": variant_dict(BOX), "pre": pre.tolist(), "grasp": grasp.tolist()}


def honest_pick() -> tuple[dict, dict]:
    """(case, evidence) of the reference's pick of BOX, recorded as the kernel records it."""
    case = pick_case()
    return case, record_picks(reference.execute_pick, reference.GripperController, [case])


def idle_trace(edit=None, call=None) -> dict:
    """A trace of no steps: its one checkpoint is the start state, changed by ``edit(model, data)``."""
    model, data = scene(CASE)
    initial = get_state(model, data)
    if edit is not None:
        edit(model, data)
        mujoco.mj_forward(model, data)
    return {"initial": initial, "ctrl": [],
            "checkpoints": [{"steps": 0, "state": get_state(model, data), "call": call}]}


def exact(message: str) -> str:
    """A regular expression that matches ``message`` and nothing else."""
    return "^" + re.escape(message) + "$"
