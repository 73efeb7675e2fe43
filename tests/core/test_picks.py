"""autograder.core.picks: what a replayed pick did (lifted, held through the judge's own hold, between both pads, off
the table), the replay memo of a judging session, and the message of a pick that did not lift.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest
from pick_cases import CASE, exact, honest_pick, idle_trace, pick_case

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01.cases import variant_dict
from autograder.core import picks as picks_mod
from autograder.core import replay as replay_mod
from autograder.core.picks import (
    HOLD_S,
    PickOutcome,
    PickWatch,
    describe_object,
    pick_outcomes,
    replayed_picks,
    require_lift,
    watch_pick,
)
from autograder.core.recording import Recorder, record_picks, scene
from autograder.core.replay import replay
from autograder.core.verdict import Fail
from grasplab.kinematics import quat_angle
from grasplab.scene import scene_ids
from grasplab.sweep import LIFT_MIN, failure_mode, gripper_geoms
from grasplab.variants import SceneVariant


@pytest.fixture(scope="module")
def honest():
    return honest_pick()


def _logged(case: dict, rows: list) -> dict:
    """The trace of one call that steps ``case`` once with each command of ``rows``, as the kernel records it."""
    model, data = scene(case)
    with Recorder(model, data) as rec:
        for row in rows:
            data.ctrl[:] = row
            mujoco.mj_step(model, data)
        rec.checkpoint(None)
    return rec.trace


def _watch(case: dict, rows: list) -> PickWatch:
    """What watch_pick sees of a pick of ``case`` that logged the commands ``rows``, replayed with watch=True."""
    return watch_pick(case, replay(case, _logged(case, rows), watch=True))


def _watched_apart(case: dict, trace: dict) -> PickWatch:
    """What a second simulation of the pick's own steps of ``trace`` sees, each step checked on its own: the way the
    judge once found a failed pick's mode, kept here to check the one-pass watch against."""
    model, data = scene(case)
    ids = scene_ids(model)
    is_gripper = np.zeros(model.ngeom, dtype=bool)
    is_gripper[gripper_geoms(model)] = True
    grasp = np.asarray(case["grasp"], dtype=float)
    start_z = peak = float(data.xpos[ids.object_body, 2])
    table_steps, reached = 0, False
    for row in np.asarray(trace["ctrl"], dtype=float).reshape(-1, model.nu):
        data.ctrl[:] = row
        mujoco.mj_step(model, data)
        peak = max(peak, float(data.xpos[ids.object_body, 2]))
        if data.ncon:
            a, b = data.contact.geom[:, 0], data.contact.geom[:, 1]
            on_table = ((a == ids.table_geom) & is_gripper[b]) | ((b == ids.table_geom) & is_gripper[a])
            table_steps += bool(on_table.any())
        if not reached and np.linalg.norm(data.xpos[ids.gripper_body] - grasp[:3]) <= picks_mod.REACH_POS_TOL:
            reached = bool(quat_angle(data.xquat[ids.gripper_body], grasp[3:]) <= picks_mod.REACH_ANGLE_TOL)
    return PickWatch(peak - start_z, table_steps, reached)


def _descends_and_rises(controller, pre_grasp, grasp) -> bool:
    """A pick that reaches the grasp pose and rises again without closing the jaw: it misses."""
    controller.open_gripper()
    controller.move_to_pose(pre_grasp)
    controller.move_to_pose(grasp)
    controller.move_to_pose(pre_grasp)
    return True


def _presses_into_the_table(controller, pre_grasp, grasp) -> bool:
    """A pick that drives the gantry down into the table beside the box (as far as it goes) for 600 steps."""
    controller.data.ctrl[0], controller.data.ctrl[2] = 0.3, -1.0
    mujoco.mj_step(controller.model, controller.data, nstep=600)
    return False


# --- picks: the judge's hold after a real pick ---------------------------------------------------------------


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


# --- picks: names in messages ------------------------------------------------------------------------------


def _twice_run() -> dict:
    trace = idle_trace()
    trace["checkpoints"].append(copy.deepcopy(trace["checkpoints"][0]))
    return {"traces": [trace]}


def test_the_default_pick_name_is_execute_pick():
    """Without a name, do pick_outcomes and replayed_picks name the student's function execute_pick?"""
    message = exact("execute_pick was not run once: the evidence is inconsistent")
    with pytest.raises(Fail, match=message):
        pick_outcomes([CASE], _twice_run())
    with pytest.raises(Fail, match=message):
        replayed_picks([CASE], _twice_run())


def test_a_given_pick_name_reaches_the_message():
    """Does a name passed to pick_outcomes (outside a session and inside one) appear in the Fail?"""
    message = exact("pick_it was not run once: the evidence is inconsistent")
    with pytest.raises(Fail, match=message):
        pick_outcomes([CASE], _twice_run(), "pick_it")
    with picks_mod.session(), pytest.raises(Fail, match=message):
        pick_outcomes([CASE], _twice_run(), "pick_it")


def test_missing_pick_evidence_has_its_message():
    """Is evidence with fewer traces than cases refused as missing, in exactly those words?"""
    with pytest.raises(Fail, match=exact("the pick evidence is missing or unreadable")):
        replayed_picks([CASE, CASE], {"traces": [idle_trace()]})


# --- picks: the LIFT_MIN boundary of a replayed pick --------------------------------------------------------


def _lifted_by(monkeypatch, rise_of):
    """replayed_picks of an idle pick whose end height is set to ``rise_of(start_z)``; watch_pick is a sentinel."""
    real = picks_mod.replay

    def fake(case, trace, waits=None, **kwargs):
        rep = real(case, trace, waits, **kwargs)
        obj = scene_ids(rep.model).object_body
        rep.snapshots[0].xpos[obj, 2] = rise_of(float(rep.snapshots[0].xpos[obj, 2]))
        return rep

    monkeypatch.setattr(picks_mod, "replay", fake)
    monkeypatch.setattr(picks_mod, "watch_pick", lambda case, rep: PickWatch(0.125, 7, False))
    (outcome,) = replayed_picks([CASE], {"traces": [idle_trace(call={"ok": True, "value": True})]})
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
    (outcome,) = replayed_picks([idle], {"traces": [idle_trace(call={"ok": True, "value": None})]})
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
    seen = _watch({**CASE, "grasp": [0.0, 0.0, 5.0, 1.0, 0.0, 0.0, 0.0]}, [down] * 600)
    assert seen.table_steps > 1 and not seen.reached_grasp


@pytest.mark.parametrize(("pick", "mode"), [(_descends_and_rises, "missed"), (_presses_into_the_table, "collided")])
def test_a_failed_pick_is_simulated_once_and_watched_as_a_second_simulation_would(monkeypatch, pick, mode):
    """Does the judge step a pick that failed exactly once (its own steps, then the hold), with no second pass to
    find its failure mode, and does what it watched in that pass (peak, table steps, grasp reached) equal what a
    separate simulation of the same commands sees?"""
    case = pick_case()
    (trace,) = record_picks(pick, reference.GripperController, [case])["traces"]
    real, steps = replay_mod._Stepper.step, []

    def counted(self):
        steps.append(1)
        real(self)

    monkeypatch.setattr(replay_mod._Stepper, "step", counted)
    (outcome,) = replayed_picks([case], {"traces": [trace]})
    assert len(steps) == len(trace["ctrl"]) + round(HOLD_S / scene(case)[0].opt.timestep)
    assert outcome.end_z - outcome.start_z < LIFT_MIN and outcome.mode == mode
    apart = _watched_apart(case, trace)
    assert (outcome.peak_rise, outcome.table_steps) == (apart.peak_rise, apart.table_steps)
    assert outcome.mode == failure_mode(outcome.end_z - outcome.start_z, apart.peak_rise, apart.table_steps,
                                        0 if apart.reached_grasp else 1)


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
    assert _watch({**CASE, "grasp": grasp}, [row]).reached_grasp is True
    grasp[1] = -2 * picks_mod.REACH_POS_TOL
    assert _watch({**CASE, "grasp": grasp}, [row]).reached_grasp is False


# --- require_lift: the message ---------------------------------------------------------------------------


def _outcome(rise: float, variant=None, mode: str = "") -> PickOutcome:
    return PickOutcome(returned=True, start_z=0.0, end_z=rise, min_hold_z=rise, both_pads=True,
                       finger_table_steps=0, n_steps=1, variant=variant or {}, mode=mode)


def test_require_lift_message_of_an_unknown_object():
    """For a pick that ended a hair below its start with no mode, does the message say 0.0 cm, the object, missed?"""
    with pytest.raises(Fail, match=exact(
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
    evidence = {"traces": [idle_trace()]}
    other = {**CASE, "grasp": [0.0, 0.0, 5.0, 1.0, 0.0, 0.0, 0.0]}
    with picks_mod.session():
        assert pick_outcomes([CASE], evidence) == ["outcome 1"]
        assert pick_outcomes([copy.deepcopy(CASE)], copy.deepcopy(evidence)) == ["outcome 1"]
        assert pick_outcomes([other], evidence) == ["outcome 2"]
    assert replays == [[CASE], [other]]


def test_a_failed_or_unreadable_pick_call_is_named_in_its_fail():
    """Is a pick call that raised, or whose record is unreadable, failed naming the student's function: the default
    execute_pick, or the name given?"""
    raised = {"traces": [idle_trace(call={"ok": False, "error": "ZeroDivisionError: division by zero"})]}
    with pytest.raises(Fail, match=exact("execute_pick raised ZeroDivisionError: division by zero")):
        replayed_picks([CASE], raised)
    with pytest.raises(Fail, match=exact("the evidence of pick_it is unreadable")):
        replayed_picks([CASE], {"traces": [idle_trace(call="junk")]}, "pick_it")


def test_a_pick_rising_just_lift_min_keeps_its_grip_peak_and_no_failure_mode(monkeypatch):
    """Does the outcome of a pick that rises just LIFT_MIN (the smallest float rise at least LIFT_MIN) carry the
    replay's grip peak (12.5 N here), and no failure mode at all (the same rise the sweep's classifier reads), never
    "did not converge"?"""
    real = picks_mod.replay

    def gripped(case, trace, waits=None, **kwargs):
        rep = real(case, trace, waits, **kwargs)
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
    seen = _watch(capsule, [[0.0] * model.nu] * 5)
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
        assert _watch({**CASE, "grasp": grasp}, [row]).reached_grasp is reached


def test_require_lift_names_a_cylinder_and_the_collisions_in_full():
    """Does the message of a collided pick name a cylinder with its sizes (half-sizes 7.5 x 7.5 x 2 cm: 15.0 x 15.0 x
    4.0 cm), round its rise from its own start (0.44 m to 0.4537 m: 1.4 cm) and count the table steps (12), word for
    word?"""
    variant = {"shape": "cylinder", "half_size": [0.075, 0.075, 0.02], "mass": 0.5, "friction": 0.6}
    outcome = PickOutcome(returned=False, start_z=0.44, end_z=0.4537, min_hold_z=0.4537, both_pads=False,
                          finger_table_steps=3, n_steps=900, variant=variant, mode="collided", table_steps=12)
    with pytest.raises(Fail, match=exact(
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
    with pytest.raises(Fail, match=exact(
            "the pick did not lift the object: it ended 0.2 cm above its start, and a pick must lift it at least 5 "
            "cm. Failure mode: slipped. It rose 2.3 cm and then slid out of the jaw. Compare your grip force with m g "
            "/ (2 mu) for this box (two pads, each holding by friction), and keep the jaw closed until the pick "
            "returns.")):
        require_lift(outcome)


# --- picks: the object's description, the memo's failures, the advice left untested above ---------------------


def test_describe_object_names_shape_sizes_mass_and_friction():
    """Is an empty variant "the object", and a sphere of half-sizes 3 cm, 0.1234 kg and friction 0.5 "the sphere of
    6.0 x 6.0 x 6.0 cm (half-sizes [0.03, 0.03, 0.03] m), 0.12 kg, friction 0.50", word for word?"""
    assert describe_object({}) == "the object"
    sphere = {"shape": "sphere", "half_size": [0.03, 0.03, 0.03], "mass": 0.1234, "friction": 0.5}
    assert describe_object(sphere) == ("the sphere of 6.0 x 6.0 x 6.0 cm (half-sizes [0.03, 0.03, 0.03] m), 0.12 kg, "
                                       "friction 0.50")


def test_a_session_remembers_a_failed_replay_and_fails_it_again_unreplayed(monkeypatch):
    """Within a session, does evidence whose replay failed fail again with the same message, without a second
    replay, while outside any session the same evidence is replayed every time?"""
    replays = []

    def failing(picks, evidence, name):
        replays.append(name)
        raise Fail(f"{name} failed ({len(replays)})")

    monkeypatch.setattr(picks_mod, "replayed_picks", failing)
    evidence = {"traces": [idle_trace()]}
    with picks_mod.session():
        for _ in range(2):
            with pytest.raises(Fail, match=exact("execute_pick failed (1)")):
                pick_outcomes([CASE], evidence)
    assert replays == ["execute_pick"]
    for count in (2, 3):
        with pytest.raises(Fail, match=exact(f"execute_pick failed ({count})")):
            pick_outcomes([CASE], evidence)


def test_a_session_forgets_its_replays_when_it_ends_and_an_inner_one_keeps_its_own(monkeypatch):
    """Does an inner session start with an empty memo (replaying what the outer one already has), and is all of it
    dropped when the sessions end, so the next call replays afresh?"""
    replays = []

    def counted(picks, evidence, name):
        replays.append(1)
        return [f"outcome {len(replays)}"]

    monkeypatch.setattr(picks_mod, "replayed_picks", counted)
    evidence = {"traces": [idle_trace()]}
    with picks_mod.session():
        assert pick_outcomes([CASE], evidence) == ["outcome 1"]
        with picks_mod.session():
            assert pick_outcomes([CASE], evidence) == ["outcome 2"]
            assert pick_outcomes([CASE], evidence) == ["outcome 2"]
        assert pick_outcomes([CASE], evidence) == ["outcome 1"]
    assert pick_outcomes([CASE], evidence) == ["outcome 3"]
    assert picks_mod._SESSION == []


def test_require_lift_of_a_pick_that_never_reached_the_grasp_says_so_in_full():
    """Does the message of a pick whose gripper never reached the grasp pose (mode "did not converge") give the rise
    (0.3 cm) and the advice about move_to_pose, word for word?"""
    outcome = PickOutcome(returned=False, start_z=0.43, end_z=0.433, min_hold_z=0.43, both_pads=False,
                          finger_table_steps=0, n_steps=900, mode="did not converge")
    with pytest.raises(Fail, match=exact(
            "the pick did not lift the object: it ended 0.3 cm above its start, and a pick must lift it at least 5 "
            "cm. Failure mode: did not converge. gripper_base never came within 5 mm of the grasp pose, so a "
            "move_to_pose of your pick did not converge and most likely returned False (the grader sees the arm, not "
            "the calls inside your pick). Check that the jaw is open before the descent and that your pick stops, or "
            "retries, when move_to_pose returns False.")):
        require_lift(outcome)
