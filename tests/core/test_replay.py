"""autograder.core.replay and autograder.core.picks: the judge re-simulates the trace and owns the grader's phases.

autograder.core.replay and autograder.core.picks: exact Fail messages, exact limits, the outcome of a pick.
"""

from __future__ import annotations

import copy
import re
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01.cases import variant_dict
from autograder.core import picks as picks_mod
from autograder.core import replay as replay_mod
from autograder.core.picks import (
    HOLD_S,
    PickOutcome,
    PickWatch,
    pick_outcomes,
    replayed_picks,
    require_lift,
    watch_pick,
)
from autograder.core.recording import Recorder, get_state, record_picks, scene
from autograder.core.replay import QPOS_DIVERGENCE, QVEL_DIVERGENCE, replay
from autograder.core.verdict import Fail
from grasplab.scene import scene_ids
from grasplab.sweep import LIFT_MIN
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


CASE = {"variant": variant_dict(BOX)}
SLIDE = 7  # a qpos entry (a gantry slide) that starts at exactly 0
DIVERGED = ("the simulation in your kernel diverged from a replay of the commands it logged "
            "(position gap {q}, velocity gap {v}, applied force {f}): "
            "the state or the model was changed directly (qpos, qvel, xfrc_applied, qfrc_applied, "
            "mocap, gravity, masses or friction). Only actuator commands may move the robot and the box.")


def _idle_trace(edit=None, call=None) -> dict:
    """A trace of no steps: its one checkpoint is the start state, changed by ``edit(model, data)``."""
    model, data = scene(CASE)
    initial = get_state(model, data)
    if edit is not None:
        edit(model, data)
        mujoco.mj_forward(model, data)
    return {"initial": initial, "ctrl": [],
            "checkpoints": [{"steps": 0, "state": get_state(model, data), "call": call}]}


def _exact(message: str) -> str:
    return "^" + re.escape(message) + "$"


# --- replay: refused evidence, exact messages -------------------------------------------------------------


@pytest.mark.parametrize("trace", ["junk", None, {"initial": [], "ctrl": []}])
def test_unreadable_evidence_has_its_message(trace):
    """Is a trace that is no dict, or lacks a key, refused as unreadable, in exactly those words?"""
    with pytest.raises(Fail, match=_exact("the recorded evidence is unreadable, so this test cannot be replayed")):
        replay(CASE, trace)


def test_a_different_start_state_is_inconsistent():
    """Is a trace whose recorded start qpos differs from the case's start refused, in exactly those words?"""
    trace = _idle_trace()
    trace["initial"][1 + SLIDE] += 1e-3  # the state starts with the time, then qpos
    with pytest.raises(Fail, match=_exact(
            "the recorded start state is not the test's start state: the evidence is inconsistent")):
        replay(CASE, trace)


def test_a_nan_command_is_refused_with_its_message():
    """Is a logged NaN command refused, in exactly those words, before anything is simulated?"""
    model, _ = scene(CASE)
    trace = _idle_trace()
    trace["ctrl"] = [[0.0] * model.nu, [0.0] * (model.nu - 1) + [float("nan")]]
    trace["checkpoints"][0]["steps"] = 2
    with pytest.raises(Fail, match=_exact(
            "the recorded commands are not all finite numbers: the evidence is inconsistent")):
        replay(CASE, trace)


def test_an_applied_force_is_a_change_by_something_other_than_actuators():
    """Is a checkpoint whose state carries a qfrc_applied refused with the divergence message and its numbers?"""
    trace = _idle_trace(lambda m, d: d.qfrc_applied.__setitem__(0, 1.5))
    with pytest.raises(Fail, match=_exact(DIVERGED.format(q="0", v="0", f="1.5"))):
        replay(CASE, trace)


def test_a_moved_slide_is_refused_with_the_gaps():
    """Is a checkpoint whose qpos was moved 2e-6 (twice the limit) refused with that position gap in the message?"""
    trace = _idle_trace(lambda m, d: d.qpos.__setitem__(SLIDE, 2 * QPOS_DIVERGENCE))
    with pytest.raises(Fail, match=_exact(DIVERGED.format(q="2e-06", v="0", f="0"))):
        replay(CASE, trace)


def test_the_position_limit_itself_replays():
    """Does a checkpoint exactly QPOS_DIVERGENCE away still replay (the limit is inclusive)?"""
    rep = replay(CASE, _idle_trace(lambda m, d: d.qpos.__setitem__(SLIDE, QPOS_DIVERGENCE)))
    assert len(rep.snapshots) == 1 and rep.student_steps == 0


def test_the_velocity_limit_itself_replays_and_just_past_it_fails():
    """Does a qvel gap of exactly QVEL_DIVERGENCE replay, and one of twice it fail with that velocity gap?"""
    replay(CASE, _idle_trace(lambda m, d: d.qvel.__setitem__(0, QVEL_DIVERGENCE)))
    with pytest.raises(Fail, match=_exact(DIVERGED.format(q="0", v="0.0002", f="0"))):
        replay(CASE, _idle_trace(lambda m, d: d.qvel.__setitem__(0, 2 * QVEL_DIVERGENCE)))


def test_non_finite_commands_left_for_a_grader_phase_are_refused(monkeypatch, tmp_path):
    """If ctrl holds a NaN at a checkpoint the grader then waits after, is that refused in exactly those words?"""
    monkeypatch.chdir(tmp_path)  # MuJoCo warns about the NaN in MUJOCO_LOG.TXT of the working directory
    trace = _idle_trace(lambda m, d: d.ctrl.__setitem__(2, float("nan")))
    with pytest.raises(Fail, match=_exact("the commands left in ctrl are not finite numbers")):
        replay(CASE, trace, {0: 3})
    assert replay(CASE, trace).waited == {}  # without a phase after it, the NaN is never used


def test_an_idle_replay_counts_no_table_steps():
    """Is finger_table_steps of a replay the integer count (0 when nothing touched), never missing?"""
    rep = replay(CASE, _idle_trace(), {0: 5})
    assert rep.finger_table_steps == 0 and isinstance(rep.finger_table_steps, int)
    assert rep.object_z.shape == (5,) and rep.grip_peak == 0.0


@pytest.mark.parametrize("part", ["initial", "ctrl"])
def test_malformed_evidence_has_its_message(part):
    """Is a trace whose start state or commands are not numbers (strings) refused as malformed, in exactly those
    words, rather than compared or checked as text?"""
    model, _ = scene(CASE)
    trace = _idle_trace()
    trace[part] = ["x"] * len(trace["initial"]) if part == "initial" else [["x"] * model.nu]
    with pytest.raises(Fail, match=_exact("the recorded evidence is malformed, so this test cannot be replayed")):
        replay(CASE, trace)


@pytest.mark.parametrize("checkpoints", ["tuple", [1], "junk"])
def test_unreadable_checkpoints_have_their_message(checkpoints):
    """Are checkpoints that are not a list (even a tuple of good checkpoints, or a string) or hold a non-dict refused
    as unreadable, in exactly those words?"""
    trace = _idle_trace()
    trace["checkpoints"] = tuple(trace["checkpoints"]) if checkpoints == "tuple" else checkpoints
    with pytest.raises(Fail, match=_exact("the recorded checkpoints are unreadable: the evidence is inconsistent")):
        replay(CASE, trace)


def test_a_checkpoint_past_the_logged_commands_has_its_message():
    """Is a checkpoint claiming 1 step when no command was logged refused, in exactly those words?"""
    trace = _idle_trace()
    trace["checkpoints"][0]["steps"] = 1
    with pytest.raises(Fail, match=_exact(
            "the recorded steps are missing or out of order: the evidence is inconsistent")):
        replay(CASE, trace)


def test_a_command_logged_after_the_last_call_has_its_message():
    """Is a command logged after the only checkpoint (at step 0) refused, in exactly those words?"""
    model, _ = scene(CASE)
    trace = _idle_trace()
    trace["ctrl"] = [[0.0] * model.nu]
    with pytest.raises(Fail, match=_exact("commands were logged after the last call: the evidence is inconsistent")):
        replay(CASE, trace)


def test_the_smallest_applied_force_is_refused():
    """Is an applied force of the smallest positive float (5e-324 N, printed 4.9e-324) already refused (the limit is
    0, exclusive)?"""
    trace = _idle_trace(lambda m, d: d.qfrc_applied.__setitem__(0, 5e-324))
    with pytest.raises(Fail, match=_exact(DIVERGED.format(q="0", v="0", f="4.9e-324"))):
        replay(CASE, trace)


def test_the_grip_peak_is_the_largest_finger_force_and_zero_without_steps():
    """Is grip_peak 0.0 for a replay of no steps, and, for one grader step with the fingers at 0 commanded to 1/64 and
    -1/32 m (kp 1000 N/m: 15.625 N and -31.25 N), the largest magnitude, exactly 31.25 N?"""
    assert replay(CASE, _idle_trace()).grip_peak == 0.0

    def fingers(model, data):
        data.ctrl[model.actuator("finger_left").id] = 1 / 64
        data.ctrl[model.actuator("finger_right").id] = -1 / 32

    assert replay(CASE, _idle_trace(fingers), {0: 1}).grip_peak == 31.25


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


# --- picks: names in messages ------------------------------------------------------------------------------


def _twice_run() -> dict:
    trace = _idle_trace()
    trace["checkpoints"].append(copy.deepcopy(trace["checkpoints"][0]))
    return {"traces": [trace]}


def test_the_default_pick_name_is_execute_pick():
    """Without a name, do pick_outcomes and replayed_picks name the student's function execute_pick?"""
    message = _exact("execute_pick was not run once: the evidence is inconsistent")
    with pytest.raises(Fail, match=message):
        pick_outcomes([CASE], _twice_run())
    with pytest.raises(Fail, match=message):
        replayed_picks([CASE], _twice_run())


def test_a_given_pick_name_reaches_the_message():
    """Does a name passed to pick_outcomes (outside a session and inside one) appear in the Fail?"""
    message = _exact("pick_it was not run once: the evidence is inconsistent")
    with pytest.raises(Fail, match=message):
        pick_outcomes([CASE], _twice_run(), "pick_it")
    with picks_mod.session(), pytest.raises(Fail, match=message):
        pick_outcomes([CASE], _twice_run(), "pick_it")


def test_missing_pick_evidence_has_its_message():
    """Is evidence with fewer traces than cases refused as missing, in exactly those words?"""
    with pytest.raises(Fail, match=_exact("the pick evidence is missing or unreadable")):
        replayed_picks([CASE, CASE], {"traces": [_idle_trace()]})


# --- picks: the LIFT_MIN boundary of a replayed pick --------------------------------------------------------


def _lifted_by(monkeypatch, rise_of):
    """replayed_picks of an idle pick whose end height is set to ``rise_of(start_z)``; watch_pick is a sentinel."""
    real = picks_mod.replay

    def fake(case, trace, waits=None):
        rep = real(case, trace, waits)
        obj = scene_ids(rep.model).object_body
        rep.snapshots[0].xpos[obj, 2] = rise_of(float(rep.snapshots[0].xpos[obj, 2]))
        return rep

    monkeypatch.setattr(picks_mod, "replay", fake)
    monkeypatch.setattr(picks_mod, "watch_pick", lambda case, trace: PickWatch(0.125, 7, False))
    (outcome,) = replayed_picks([CASE], {"traces": [_idle_trace(call={"ok": True, "value": True})]})
    return outcome


def _end_rising_just_lift_min(start_z: float) -> float:
    """The lowest end height whose rise end - start_z is at least LIFT_MIN (the rise cannot be exactly LIFT_MIN from
    every start: from this scene's start the smallest such rise is 0.050000000000000044 m)."""
    end = start_z + LIFT_MIN
    while end - start_z < LIFT_MIN:
        end = float(np.nextafter(end, np.inf))
    while float(np.nextafter(end, -np.inf)) - start_z >= LIFT_MIN:
        end = float(np.nextafter(end, -np.inf))
    return end


def test_a_pick_rising_just_lift_min_is_a_lift(monkeypatch):
    """Does a pick whose rise end_z - start_z is the smallest float rise at least LIFT_MIN count as lifted: its own
    rise its peak, unwatched, no failure mode, and require_lift passes?"""
    outcome = _lifted_by(monkeypatch, _end_rising_just_lift_min)
    assert outcome.end_z - outcome.start_z == 0.050000000000000044
    assert outcome.peak_rise == 0.050000000000000044 and outcome.table_steps == 0 and outcome.mode == ""
    assert outcome.returned is True
    require_lift(outcome)


def test_a_pick_rising_one_float_less_is_watched_and_failed(monkeypatch):
    """Does a pick that ends one float lower than that get watched, its mode taken from what the watch saw, and
    fail require_lift with it?"""
    outcome = _lifted_by(monkeypatch, lambda z: float(np.nextafter(_end_rising_just_lift_min(z), -np.inf)))
    assert outcome.end_z - outcome.start_z < LIFT_MIN
    assert outcome.peak_rise == 0.125 and outcome.table_steps == 7 and outcome.mode == "collided"
    with pytest.raises(Fail, match="Failure mode: collided"):
        require_lift(outcome)


@pytest.mark.parametrize(("forces", "both"), [((0.5, 0.5), True), ((0.1, 0.5), False), ((0.5, 0.0), False)])
def test_both_pads_means_each_presses_more_than_a_tenth_of_a_newton(monkeypatch, forces, both):
    """Is both_pads True exactly when each pad presses with more than 0.1 N at the end of the hold?"""
    monkeypatch.setattr(picks_mod, "pad_normal_forces", lambda model, data: np.array(forces))
    idle = {**CASE, "grasp": [0.0, 0.0, 5.0, 1.0, 0.0, 0.0, 0.0]}
    (outcome,) = replayed_picks([idle], {"traces": [_idle_trace(call={"ok": True, "value": None})]})
    assert outcome.both_pads is both


# --- picks: the outcome of a real pick ------------------------------------------------------------------------


def test_the_reference_pick_outcome(honest):
    """For the reference pick of the default box: lifted, between both pads, no finger on the table, peak = rise?"""
    case, evidence = honest
    (outcome,) = replayed_picks([case], evidence)
    rise = outcome.end_z - outcome.start_z
    assert outcome.start_z == pytest.approx(0.43, abs=2e-3)
    assert 0.1 < rise < 0.2 and outcome.peak_rise == rise
    assert outcome.both_pads is True and outcome.finger_table_steps == 0 and outcome.table_steps == 0
    assert outcome.mode == "" and outcome.returned is True and outcome.variant == case["variant"]


def test_a_gripper_pushed_into_the_table_counts_every_step():
    """Does watch_pick count each step in which the gripper touches the table, not only whether it did?"""
    model, _ = scene(CASE)
    down = [0.0] * model.nu
    down[2] = -1.0  # gantry_z far below the table
    down[0] = 0.3  # away from the box
    trace = {"ctrl": [down] * 600}
    seen = watch_pick({**CASE, "grasp": [0.0, 0.0, 5.0, 1.0, 0.0, 0.0, 0.0]}, trace)
    assert seen.table_steps > 1 and not seen.reached_grasp


def test_the_reach_tolerance_is_inclusive():
    """Does a gripper exactly REACH_POS_TOL from the grasp position, at its orientation, count as reached?"""
    model, data = scene(CASE)
    row = [0.0] * model.nu
    data.ctrl[:] = row
    mujoco.mj_step(model, data)
    body = scene_ids(model).gripper_body
    pos, quat = data.xpos[body].copy(), data.xquat[body].copy()
    assert pos[1] == 0.0  # so that the gap below is exactly REACH_POS_TOL
    grasp = [pos[0], -picks_mod.REACH_POS_TOL, pos[2], *quat]
    assert watch_pick({**CASE, "grasp": grasp}, {"ctrl": [row]}).reached_grasp is True
    grasp[1] = -2 * picks_mod.REACH_POS_TOL
    assert watch_pick({**CASE, "grasp": grasp}, {"ctrl": [row]}).reached_grasp is False


# --- require_lift: the message ---------------------------------------------------------------------------


def _outcome(rise: float, variant=None, mode: str = "") -> PickOutcome:
    return PickOutcome(returned=True, start_z=0.0, end_z=rise, min_hold_z=rise, both_pads=True,
                       finger_table_steps=0, n_steps=1, variant=variant or {}, mode=mode)


def test_require_lift_message_of_an_unknown_object():
    """For a pick that ended a hair below its start with no mode, does the message say 0.0 cm, the object, missed?"""
    with pytest.raises(Fail, match=_exact(
            "the pick did not lift the object: it ended 0.0 cm above its start, and a pick must lift it at "
            "least 5 cm. Failure mode: missed. It never rose 1 cm. Check that the jaw closes on the box "
            "(close_gripper after reaching the grasp pose, before the lift) and that your pick then moves up.")):
        require_lift(_outcome(-0.0001))


def test_require_lift_names_the_object_and_rounds_the_rise():
    """Does the message describe the box (shape defaulting to box, half-sizes to mm) and round the rise to 1 mm?"""
    variant = {"half_size": [0.01234, 0.02, 0.03], "mass": 0.2, "friction": 0.8}
    with pytest.raises(Fail) as info:
        require_lift(_outcome(0.01049, variant, mode="slipped"), "my_pick")
    assert str(info.value).startswith(
        "my_pick did not lift the box of 2.5 x 4.0 x 6.0 cm (half-sizes [0.012, 0.02, 0.03] m), 0.20 kg, "
        "friction 0.80: it ended 1.0 cm above its start, and a pick must lift it at least 5 cm. "
        "Failure mode: slipped. ")


# --- picks: the replay memo of a session, the outcome's fields ------------------------------------------------


def test_a_session_replays_equal_evidence_once_and_other_picks_afresh(monkeypatch):
    """Within a session, is evidence replayed once per content: the same picks and evidence again give the first
    replay's outcomes without a second replay, while other picks with the same evidence get their own replay?"""
    replays = []

    def counted(picks, evidence, name):
        replays.append(copy.deepcopy(picks))
        return [f"outcome {len(replays)}"]

    monkeypatch.setattr(picks_mod, "replayed_picks", counted)
    evidence = {"traces": [_idle_trace()]}
    other = {**CASE, "grasp": [0.0, 0.0, 5.0, 1.0, 0.0, 0.0, 0.0]}
    with picks_mod.session():
        assert pick_outcomes([CASE], evidence) == ["outcome 1"]
        assert pick_outcomes([copy.deepcopy(CASE)], copy.deepcopy(evidence)) == ["outcome 1"]
        assert pick_outcomes([other], evidence) == ["outcome 2"]
    assert replays == [[CASE], [other]]


def test_a_failed_or_unreadable_pick_call_is_named_in_its_fail():
    """Is a pick call that raised, or whose record is unreadable, failed naming the student's function: the default
    execute_pick, or the name given?"""
    raised = {"traces": [_idle_trace(call={"ok": False, "error": "ZeroDivisionError: division by zero"})]}
    with pytest.raises(Fail, match=_exact("execute_pick raised ZeroDivisionError: division by zero")):
        replayed_picks([CASE], raised)
    with pytest.raises(Fail, match=_exact("the evidence of pick_it is unreadable")):
        replayed_picks([CASE], {"traces": [_idle_trace(call="junk")]}, "pick_it")


def test_a_pick_rising_just_lift_min_keeps_its_grip_peak_and_no_failure_mode(monkeypatch):
    """Does the outcome of a pick that rises just LIFT_MIN (the smallest float rise at least LIFT_MIN) carry the
    replay's grip peak (12.5 N here), and no failure mode at all (the same rise the sweep's classifier reads), never
    "did not converge"?"""
    real = picks_mod.replay

    def gripped(case, trace, waits=None):
        rep = real(case, trace, waits)
        rep.grip_peak = 12.5
        return rep

    monkeypatch.setattr(picks_mod, "replay", gripped)
    outcome = _lifted_by(monkeypatch, _end_rising_just_lift_min)
    assert outcome.end_z - outcome.start_z == 0.050000000000000044
    assert outcome.grip_peak == 12.5 and outcome.mode == ""


def test_an_object_resting_on_the_table_is_no_gripper_on_the_table():
    """Does watch_pick count only a gripper geom touching the table: a capsule resting on it for 5 steps (MuJoCo lists
    the capsule first in their contact, the table second), the gripper at home, gives 0 table steps?"""
    capsule = {"variant": variant_dict(SceneVariant((0.5, 0.0), (0.02, 0.02, 0.04), 0.2, 0.8, shape="capsule")),
               "grasp": [0.0, 0.0, 5.0, 1.0, 0.0, 0.0, 0.0]}
    model, _ = scene(capsule)
    seen = watch_pick(capsule, {"ctrl": [[0.0] * model.nu] * 5})
    assert seen.table_steps == 0 and seen.reached_grasp is False


def test_the_reach_angle_tolerance_is_inclusive(monkeypatch):
    """Does a gripper at the grasp position count as having reached the grasp when its orientation is exactly
    REACH_ANGLE_TOL (0.02 rad) off, and not when it is one float more?"""
    model, data = scene(CASE)
    row = [0.0] * model.nu
    data.ctrl[:] = row
    mujoco.mj_step(model, data)
    body = scene_ids(model).gripper_body
    grasp = [*data.xpos[body], *data.xquat[body]]
    for angle, reached in ((0.02, True), (float(np.nextafter(0.02, 1.0)), False)):
        monkeypatch.setattr(picks_mod, "quat_angle", lambda q1, q2, angle=angle: angle)
        assert watch_pick({**CASE, "grasp": grasp}, {"ctrl": [row]}).reached_grasp is reached


def test_require_lift_names_a_cylinder_and_the_collisions_in_full():
    """Does the message of a collided pick name a cylinder with its sizes (half-sizes 7.5 x 7.5 x 2 cm: 15.0 x 15.0 x
    4.0 cm), round its rise from its own start (0.44 m to 0.4537 m: 1.4 cm) and count the table steps (12), word for
    word?"""
    variant = {"shape": "cylinder", "half_size": [0.075, 0.075, 0.02], "mass": 0.5, "friction": 0.6}
    outcome = PickOutcome(returned=False, start_z=0.44, end_z=0.4537, min_hold_z=0.4537, both_pads=False,
                          finger_table_steps=3, n_steps=900, variant=variant, mode="collided", table_steps=12)
    with pytest.raises(Fail, match=_exact(
            "my_pick did not lift the cylinder of 15.0 x 15.0 x 4.0 cm (half-sizes [0.075, 0.075, 0.02] m), 0.50 kg, "
            "friction 0.60: it ended 1.4 cm above its start, and a pick must lift it at least 5 cm. Failure mode: "
            "collided. The gripper touched the table in 12 simulation steps before your pick returned. Check the "
            "heights you send to move_to_pose (the pads reach below gripper_base), and the last arm command your "
            "pick leaves in ctrl: the arm keeps driving towards it, pads and all.")):
        require_lift(outcome, "my_pick")


def test_require_lift_says_how_high_a_slipped_object_rose():
    """Does the message of a slipped pick say how high the object rose (2.34 cm: 2.3 cm), word for word?"""
    outcome = PickOutcome(returned=True, start_z=0.0, end_z=0.002, min_hold_z=0.0, both_pads=False,
                          finger_table_steps=0, n_steps=900, mode="slipped", peak_rise=0.0234)
    with pytest.raises(Fail, match=_exact(
            "the pick did not lift the object: it ended 0.2 cm above its start, and a pick must lift it at least 5 "
            "cm. Failure mode: slipped. It rose 2.3 cm and then slid out of the jaw. Compare your grip force with m g "
            "/ (2 mu) for this box (two pads, each holding by friction), and keep the jaw closed until the pick "
            "returns.")):
        require_lift(outcome)
