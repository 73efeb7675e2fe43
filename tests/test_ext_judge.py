"""autograder.assignments.lab07_01_extensions.judges: the extensions' judges pass the reference, fail garbage
without crashing, and see through a teleported box."""

from __future__ import annotations

import json

import mujoco
import pytest

from autograder.assignments.lab07_01_extensions import judges as ext_judges
from autograder.assignments.lab07_01_extensions import recorders as ext_recorders
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.assignments.lab07_01_extensions.cases import make_cases
from autograder.core import registry
from autograder.core.recording import Inputs
from autograder.core.verdict import Fail, judge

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


@pytest.mark.parametrize("grade_id", sorted(ext_judges.JUDGES))
def test_garbage_evidence_fails_with_a_message_and_never_crashes(cases, grade_id):
    """Does every judge turn unreadable evidence, of the wrong length or with nonsense values (NaN, wrong types
    and shapes, errors without text), into a Fail with a message, never into an exception of another kind?"""
    for evidence in (None, 3, "x", [], {}, {"outputs": None}, *_garbage(grade_id, cases)):
        with pytest.raises(Fail) as failed:
            ext_judges.JUDGES[grade_id](cases, evidence)
        assert str(failed.value), (grade_id, evidence)


@pytest.mark.parametrize("grade_id", sorted(ext_judges.JUDGES))
def test_the_reference_passes(cases, inputs, grade_id):
    """Does the reference's own evidence pass each of the 14 judges, on this student's cases?"""
    assert len(ext_judges.JUDGES) == 14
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
