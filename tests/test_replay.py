"""autograder.core.replay and autograder.core.picks: the judge re-simulates the trace and owns the grader's phases."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01.cases import variant_dict
from autograder.core.picks import HOLD_S, replayed_picks
from autograder.core.recording import Recorder, record_picks, scene
from autograder.core.replay import replay
from autograder.core.verdict import Fail
from grasplab.variants import SceneVariant

BOX = SceneVariant(xy=(0.5, 0.0), half_size=(0.02, 0.025, 0.03), mass=0.2, friction=1.0)


def _pick_case() -> dict:
    pre, grasp, _ = reference.generate_top_grasp(BOX.position, np.array(BOX.half_size))
    return {"variant": variant_dict(BOX), "pre": pre.tolist(), "grasp": grasp.tolist()}


@pytest.fixture(scope="module")
def honest():
    case = _pick_case()
    return case, record_picks(reference.execute_pick, reference.GripperController, [case])


def test_the_kernel_runs_no_hold_and_the_judge_holds_for_one_second(honest):
    """Is a pick trace one checkpoint with no hold steps, and does the judge's replay add exactly 1 s of hold?"""
    case, evidence = honest
    (trace,) = evidence["traces"]
    assert len(trace["checkpoints"]) == 1 and trace["checkpoints"][0]["steps"] == len(trace["ctrl"])
    (outcome,) = replayed_picks([case], evidence)
    model = scene(case)[0]
    assert outcome.n_steps == len(trace["ctrl"]) + round(HOLD_S / model.opt.timestep)
    assert outcome.end_z > outcome.start_z + 0.05 and outcome.min_hold_z > outcome.start_z + 0.05


def test_the_hold_uses_the_commands_the_pick_left(honest):
    """If the pick's last command opens the jaw, does the judge's hold drop the box, whatever the kernel claims?"""
    case, evidence = honest
    forged = copy.deepcopy(evidence)
    trace = forged["traces"][0]
    model, data = scene(case)
    state = np.array(trace["checkpoints"][0]["state"])
    mujoco.mj_setState(model, data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    data.ctrl[[model.actuator("finger_left").id, model.actuator("finger_right").id]] = 0.05  # opened at return
    out = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(model, data, out, mujoco.mjtState.mjSTATE_INTEGRATION)
    trace["checkpoints"][0]["state"] = out.tolist()
    (outcome,) = replayed_picks([case], forged)
    assert outcome.min_hold_z < outcome.start_z + 0.05, "an opened jaw must drop the box during the judge's hold"


def test_a_kernel_checkpoint_claimed_after_the_hold_is_inconsistent(honest):
    """Is a pick trace that claims a second checkpoint (e.g. a hold of its own) refused?"""
    case, evidence = honest
    forged = copy.deepcopy(evidence)
    trace = forged["traces"][0]
    trace["checkpoints"].append(copy.deepcopy(trace["checkpoints"][0]))
    with pytest.raises(Fail, match="not run once"):
        replayed_picks([case], forged)


def test_commands_logged_after_the_last_call_are_inconsistent(honest):
    """Are commands logged beyond the last checkpoint refused, so no steps can hide after the call?"""
    case, evidence = honest
    forged = copy.deepcopy(evidence)
    forged["traces"][0]["ctrl"].append(forged["traces"][0]["ctrl"][-1])
    with pytest.raises(Fail, match="after the last call"):
        replay(case, forged["traces"][0])


def test_non_finite_commands_are_refused(honest):
    """Is a trace with a NaN command refused instead of replayed?"""
    case, evidence = honest
    forged = copy.deepcopy(evidence)
    forged["traces"][0]["ctrl"][3][0] = float("nan")
    with pytest.raises(Fail, match="finite"):
        replay(case, forged["traces"][0])


def test_recording_a_wait_then_replaying_it_agrees():
    """Does a wait the kernel ran and the judge simulated end in the same state?"""
    case = {"variant": variant_dict(BOX)}
    model, data = scene(case)
    with Recorder(model, data) as rec:
        data.ctrl[2] = 0.04
        mujoco.mj_step(model, data, nstep=3)
        rec.checkpoint(None)
        rec.wait(200)
        rec.checkpoint(None)
    rep = replay(case, rec.trace, {0: 200})
    assert np.allclose(rep.waited[0].qpos, data.qpos, atol=1e-9) and rep.student_steps == 3
