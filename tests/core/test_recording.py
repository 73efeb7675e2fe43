"""autograder.core.recording: commands are logged at the step that uses them, however the student steps."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from autograder.assignments.lab07_01.cases import variant_dict
from autograder.core.recording import Recorder, install_step_hooks, scene
from autograder.core.replay import replay
from autograder.core.verdict import Fail
from grasplab.variants import SceneVariant

BOX = SceneVariant(xy=(0.5, 0.0), half_size=(0.02, 0.025, 0.03), mass=0.2, friction=1.0)
CASE = {"variant": variant_dict(BOX)}
Z = 2  # gantry_z



def _record(drive) -> tuple[dict, mujoco.MjModel, mujoco.MjData]:
    model, data = scene(CASE)
    with Recorder(model, data) as rec:
        drive(model, data)
        rec.checkpoint({"ok": True, "value": None})
    return rec.trace, model, data


def test_commands_set_between_step1_and_step2_are_the_ones_logged():
    """Does a controller that steps with mj_step1, then sets ctrl, then mj_step2, replay without divergence?"""
    install_step_hooks()

    def drive(model, data):
        for k in range(40):
            mujoco.mj_step1(model, data)
            data.ctrl[Z] = 0.001 * k
            mujoco.mj_step2(model, data)

    trace, _, data = _record(drive)
    assert len(trace["ctrl"]) == 40 and trace["ctrl"][-1][Z] == pytest.approx(0.039)
    rep = replay(CASE, trace)
    assert np.allclose(rep.snapshots[0].qpos, data.qpos)


def test_nstep_logs_every_step():
    """Does mj_step with nstep=25 log 25 steps, each with the commands it used?"""
    def drive(model, data):
        data.ctrl[Z] = 0.03
        mujoco.mj_step(model, data, nstep=25)
        data.ctrl[Z] = -0.02
        mujoco.mj_step(model, data, nstep=5)

    trace, _, _ = _record(drive)
    assert [row[Z] for row in trace["ctrl"]] == [0.03] * 25 + [-0.02] * 5
    replay(CASE, trace)


def test_a_students_own_control_callback_keeps_running_and_replays():
    """Does a student's mjcb_control, set inside the recording, still drive the arm, with its commands logged?"""
    install_step_hooks()

    def drive(model, data):
        mujoco.set_mjcb_control(lambda m, d: d.ctrl.__setitem__(Z, 0.02 + 0.0 * d.time))
        assert mujoco.get_mjcb_control() is not None
        mujoco.mj_step(model, data, nstep=60)
        mujoco.set_mjcb_control(None)

    trace, _, data = _record(drive)
    assert all(row[Z] == 0.02 for row in trace["ctrl"])
    rep = replay(CASE, trace)
    assert np.allclose(rep.snapshots[0].qpos, data.qpos) and data.qpos[Z] > 0.005


def test_a_callback_set_before_the_recording_is_chained_and_restored():
    """Is a control callback set before the recording kept running in it, and back in place after it?"""
    install_step_hooks()
    seen = []

    def mine(m, d):
        seen.append(d.time)

    mujoco.set_mjcb_control(mine)
    try:
        trace, _, _ = _record(lambda m, d: mujoco.mj_step(m, d, nstep=10))
        assert len(seen) >= 10 and len(trace["ctrl"]) == 10
        assert mujoco.get_mjcb_control() is mine
    finally:
        mujoco.set_mjcb_control(None)


def test_the_graders_wait_is_not_logged_and_runs_no_student_callback():
    """During the grader's own phase, are no commands logged and does the student's callback stay silent?"""
    install_step_hooks()
    calls = []
    model, data = scene(CASE)
    with Recorder(model, data) as rec:
        mujoco.set_mjcb_control(lambda m, d: calls.append(d.time))
        data.ctrl[Z] = 0.02
        mujoco.mj_step(model, data, nstep=5)
        rec.checkpoint(None)
        before = len(calls)
        rec.wait(50)
        assert len(calls) == before
        mujoco.mj_step(model, data, nstep=5)
        rec.checkpoint(None)
        mujoco.set_mjcb_control(None)
    assert len(rec.trace["ctrl"]) == 10
    assert [cp["steps"] for cp in rec.trace["checkpoints"]] == [5, 10]
    rep = replay(CASE, rec.trace, {0: 50})
    assert np.allclose(rep.snapshots[1].qpos, data.qpos, atol=1e-9)


def test_a_wait_the_judge_does_not_simulate_is_a_divergence():
    """If the kernel's grader phase is left out of the judge's replay, does the next checkpoint diverge?"""
    model, data = scene(CASE)
    with Recorder(model, data) as rec:
        data.ctrl[Z] = 0.05
        rec.checkpoint(None)
        rec.wait(100)
        rec.checkpoint(None)
    with pytest.raises(Fail, match="diverged"):
        replay(CASE, rec.trace)
    replay(CASE, rec.trace, {0: 100})


def _full_state(model, data) -> np.ndarray:
    state = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    return state


def test_only_the_last_of_side_by_side_rollouts_is_logged_and_replays():
    """When mujoco.rollout runs two rollouts from the data's state (a what-if, then the command kept), is only the
    last one logged, as the data is left at its end, and does the trace replay?"""
    install_step_hooks()
    from mujoco import rollout

    def drive(model, data):
        now = _full_state(model, data)
        held = np.tile(data.ctrl, (30, 1))
        moved = held.copy()
        moved[:, Z] = 0.02
        rollout.rollout(model, data, np.stack([now, now]), np.stack([held, moved]))

    trace, model, data = _record(drive)
    assert len(trace["ctrl"]) == 30 and all(row[Z] == pytest.approx(0.02) for row in trace["ctrl"])
    assert data.time == pytest.approx(30 * model.opt.timestep)
    replay(CASE, trace)


def test_a_rollout_from_another_state_logs_nothing_and_does_not_replay():
    """Is a rollout that started from a state the data was not in logged as nothing, so that the replay disagrees?"""
    install_step_hooks()
    from mujoco import rollout

    def drive(model, data):
        other = _full_state(model, data)
        other[1 + Z] += 0.05  # the gantry's z, 5 cm off
        rollout.rollout(model, data, other, np.tile(data.ctrl, (20, 1)))

    trace, _, _ = _record(drive)
    assert trace["ctrl"] == []
    with pytest.raises(Fail):
        replay(CASE, trace)


def test_the_planned_width_reaches_a_pick_that_takes_it_and_only_such_a_pick():
    """Is a case's planned width passed as gripper_width= to a pick that has that parameter, and is a pick
    written to the handout's four parameters still called, without it?"""
    from autograder.core.recording import record_picks

    seen = []

    def pick_with_width(controller, pre_grasp, grasp, lift_height=0.15, gripper_width=0.1):
        seen.append(("with", gripper_width))
        return True

    def handout_pick(controller, pre_grasp, grasp, lift_height=0.15):
        seen.append(("handout", None))
        return True

    pose = [0.5, 0.0, 0.5, 0.0, 1.0, 0.0, 0.0]
    case = dict(CASE, pre=pose, grasp=pose, width=0.0512)
    for pick in (pick_with_width, handout_pick):
        evidence = record_picks(pick, lambda model, data: None, [case])
        assert evidence["traces"][0]["checkpoints"][0]["call"] == {"ok": True, "value": True}
    assert seen == [("with", 0.0512), ("handout", None)]
    record_picks(pick_with_width, lambda model, data: None, [dict(CASE, pre=pose, grasp=pose)])
    assert seen[-1] == ("with", 0.1), "a case without a planned width leaves the pick's own default"
