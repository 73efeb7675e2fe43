"""autograder.core.replay: the judge re-simulates a trace, refuses inconsistent evidence in exact words, and
measures every step it simulates.

What a replayed pick did (autograder.core.picks) is tested in test_picks.py.
"""

from __future__ import annotations

import copy
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
from pick_cases import BOX, CASE, exact, honest_pick, idle_trace

from autograder.assignments.lab07_01.cases import variant_dict
from autograder.core import replay as replay_mod
from autograder.core.recording import Recorder, scene
from autograder.core.replay import QPOS_DIVERGENCE, QVEL_DIVERGENCE, replay
from autograder.core.verdict import Fail
from grasplab.scene import scene_ids


@pytest.fixture(scope="module")
def honest():
    return honest_pick()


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


SLIDE = 7  # a qpos entry (a gantry slide) that starts at exactly 0
DIVERGED = ("the simulation in your kernel diverged from a replay of the commands it logged "
            "(position gap {q}, velocity gap {v}, applied force {f}): "
            "the state or the model was changed directly (qpos, qvel, xfrc_applied, qfrc_applied, "
            "mocap, gravity, masses or friction). Only actuator commands may move the robot and the box.")


# --- replay: refused evidence, exact messages -------------------------------------------------------------


@pytest.mark.parametrize("trace", ["junk", None, {"initial": [], "ctrl": []}])
def test_unreadable_evidence_has_its_message(trace):
    """Is a trace that is no dict, or lacks a key, refused as unreadable, in exactly those words?"""
    with pytest.raises(Fail, match=exact("the recorded evidence is unreadable, so this test cannot be replayed")):
        replay(CASE, trace)


def test_a_different_start_state_is_inconsistent():
    """Is a trace whose recorded start qpos differs from the case's start refused, in exactly those words?"""
    trace = idle_trace()
    trace["initial"][1 + SLIDE] += 1e-3  # the state starts with the time, then qpos
    with pytest.raises(Fail, match=exact(
            "the recorded start state is not the test's start state: the evidence is inconsistent")):
        replay(CASE, trace)


def test_a_nan_command_is_refused_with_its_message():
    """Is a logged NaN command refused, in exactly those words, before anything is simulated?"""
    model, _ = scene(CASE)
    trace = idle_trace()
    trace["ctrl"] = [[0.0] * model.nu, [0.0] * (model.nu - 1) + [float("nan")]]
    trace["checkpoints"][0]["steps"] = 2
    with pytest.raises(Fail, match=exact(
            "the recorded commands are not all finite numbers: the evidence is inconsistent")):
        replay(CASE, trace)


def test_an_applied_force_is_a_change_by_something_other_than_actuators():
    """Is a checkpoint whose state carries a qfrc_applied refused with the divergence message and its numbers?"""
    trace = idle_trace(lambda m, d: d.qfrc_applied.__setitem__(0, 1.5))
    with pytest.raises(Fail, match=exact(DIVERGED.format(q="0", v="0", f="1.5"))):
        replay(CASE, trace)


def test_a_moved_slide_is_refused_with_the_gaps():
    """Is a checkpoint whose qpos was moved 2e-6 (twice the limit) refused with that position gap in the message?"""
    trace = idle_trace(lambda m, d: d.qpos.__setitem__(SLIDE, 2 * QPOS_DIVERGENCE))
    with pytest.raises(Fail, match=exact(DIVERGED.format(q="2e-06", v="0", f="0"))):
        replay(CASE, trace)


def test_the_position_limit_itself_replays():
    """Does a checkpoint exactly QPOS_DIVERGENCE away still replay (the limit is inclusive)?"""
    rep = replay(CASE, idle_trace(lambda m, d: d.qpos.__setitem__(SLIDE, QPOS_DIVERGENCE)))
    assert len(rep.snapshots) == 1 and rep.student_steps == 0


def test_the_velocity_limit_itself_replays_and_just_past_it_fails():
    """Does a qvel gap of exactly QVEL_DIVERGENCE replay, and one of twice it fail with that velocity gap?"""
    replay(CASE, idle_trace(lambda m, d: d.qvel.__setitem__(0, QVEL_DIVERGENCE)))
    with pytest.raises(Fail, match=exact(DIVERGED.format(q="0", v="0.0002", f="0"))):
        replay(CASE, idle_trace(lambda m, d: d.qvel.__setitem__(0, 2 * QVEL_DIVERGENCE)))


def test_non_finite_commands_left_for_a_grader_phase_are_refused(monkeypatch, tmp_path):
    """If ctrl holds a NaN at a checkpoint the grader then waits after, is that refused in exactly those words?"""
    monkeypatch.chdir(tmp_path)  # MuJoCo warns about the NaN in MUJOCO_LOG.TXT of the working directory
    trace = idle_trace(lambda m, d: d.ctrl.__setitem__(2, float("nan")))
    with pytest.raises(Fail, match=exact("the commands left in ctrl are not finite numbers")):
        replay(CASE, trace, {0: 3})
    assert replay(CASE, trace).waited == {}  # without a phase after it, the NaN is never used


def test_a_replay_keeps_the_students_steps_only_when_asked_to_watch():
    """Is what the student's own steps looked like (``Replay.watch``) kept only by a replay asked to watch them, and
    None for one that was not?"""
    assert replay(CASE, idle_trace(), {0: 5}).watch is None
    watched = replay(CASE, idle_trace(), {0: 5}, watch=True).watch
    assert watched is not None and len(watched.gripper_on_table) == len(watched.gripper_pos)


def test_an_idle_replay_counts_no_table_steps():
    """Is finger_table_steps of a replay the integer count (0 when nothing touched), never missing?"""
    rep = replay(CASE, idle_trace(), {0: 5})
    assert rep.finger_table_steps == 0 and isinstance(rep.finger_table_steps, int)
    assert rep.object_z.shape == (5,) and rep.grip_peak == 0.0


@pytest.mark.parametrize("part", ["initial", "ctrl"])
def test_malformed_evidence_has_its_message(part):
    """Is a trace whose start state or commands are not numbers (strings) refused as malformed, in exactly those
    words, rather than compared or checked as text?"""
    model, _ = scene(CASE)
    trace = idle_trace()
    trace[part] = ["x"] * len(trace["initial"]) if part == "initial" else [["x"] * model.nu]
    with pytest.raises(Fail, match=exact("the recorded evidence is malformed, so this test cannot be replayed")):
        replay(CASE, trace)


@pytest.mark.parametrize("checkpoints", ["tuple", [1], "junk"])
def test_unreadable_checkpoints_have_their_message(checkpoints):
    """Are checkpoints that are not a list (even a tuple of good checkpoints, or a string) or hold a non-dict refused
    as unreadable, in exactly those words?"""
    trace = idle_trace()
    trace["checkpoints"] = tuple(trace["checkpoints"]) if checkpoints == "tuple" else checkpoints
    with pytest.raises(Fail, match=exact("the recorded checkpoints are unreadable: the evidence is inconsistent")):
        replay(CASE, trace)


def test_a_checkpoint_past_the_logged_commands_has_its_message():
    """Is a checkpoint claiming 1 step when no command was logged refused, in exactly those words?"""
    trace = idle_trace()
    trace["checkpoints"][0]["steps"] = 1
    with pytest.raises(Fail, match=exact(
            "the recorded steps are missing or out of order: the evidence is inconsistent")):
        replay(CASE, trace)


def test_a_command_logged_after_the_last_call_has_its_message():
    """Is a command logged after the only checkpoint (at step 0) refused, in exactly those words?"""
    model, _ = scene(CASE)
    trace = idle_trace()
    trace["ctrl"] = [[0.0] * model.nu]
    with pytest.raises(Fail, match=exact("commands were logged after the last call: the evidence is inconsistent")):
        replay(CASE, trace)


def test_the_smallest_applied_force_is_refused():
    """Is an applied force of the smallest positive float (5e-324 N, printed 4.9e-324) already refused (the limit is
    0, exclusive)?"""
    trace = idle_trace(lambda m, d: d.qfrc_applied.__setitem__(0, 5e-324))
    with pytest.raises(Fail, match=exact(DIVERGED.format(q="0", v="0", f="4.9e-324"))):
        replay(CASE, trace)


def test_the_grip_peak_is_the_largest_finger_force_and_zero_without_steps():
    """Is grip_peak 0.0 for a replay of no steps, and, for one grader step with the fingers at 0 commanded to 1/64 and
    -1/32 m (kp 1000 N/m: 15.625 N and -31.25 N), the largest magnitude, exactly 31.25 N?"""
    assert replay(CASE, idle_trace()).grip_peak == 0.0

    def fingers(model, data):
        data.ctrl[model.actuator("finger_left").id] = 1 / 64
        data.ctrl[model.actuator("finger_right").id] = -1 / 32

    assert replay(CASE, idle_trace(fingers), {0: 1}).grip_peak == 31.25


def test_each_logged_command_is_simulated_once(monkeypatch):
    """Does the replay of 3 logged commands step exactly 3 times (a height per step), not more?"""
    model, data = scene(CASE)
    with Recorder(model, data) as rec:
        data.ctrl[2] = 0.01
        mujoco.mj_step(model, data, nstep=3)
        rec.checkpoint(None)
    real, steps = replay_mod._Stepper.step, []

    def counted(self):
        steps.append(len(steps))
        if len(steps) > 3:
            raise AssertionError("the replay stepped more often than the 3 logged commands")
        real(self)

    monkeypatch.setattr(replay_mod._Stepper, "step", counted)
    rep = replay(CASE, rec.trace)
    assert steps == [0, 1, 2] and rep.student_steps == 3 and rep.object_z.shape == (3,)


def test_finger_table_steps_count_each_step_a_pad_touches_the_table_whichever_is_listed_first(monkeypatch):
    """Does the stepper count 1 per step in which either finger pad touches the table, with the pad listed first or
    the table first, and nothing for a step in which only the object touches it (3 of these 5 steps)?"""
    model, _ = scene(CASE)
    ids = scene_ids(model)
    table, (left, right), box = ids.table_geom, ids.finger_pad_geoms, ids.object_geom
    frames = iter([[(left, table)], [(table, right)], [(box, table), (left, box)], [], [(table, left), (right, box)]])
    data = SimpleNamespace(ncon=0, contact=SimpleNamespace(geom=np.zeros((0, 2), dtype=int)),
                           xpos=np.zeros((model.nbody, 3)), actuator_force=np.zeros(model.nu))

    def step(model, data):
        data.contact.geom = np.array(next(frames), dtype=int).reshape(-1, 2)
        data.ncon = len(data.contact.geom)

    monkeypatch.setattr(mujoco, "mj_step", step)
    stepper = replay_mod._Stepper(model, data)
    for _ in range(5):
        stepper.step()
    assert stepper.touching == 3 and type(stepper.touching) is int
