"""Measurements of the handout's faults and of the lab's Common Errors, on the lab scene.

Each experiment runs the handout's own code (:mod:`grasplab.handout`) or the code you pass in,
and returns its numbers with per-step series for plotting (:mod:`grasplab.plots`). Nothing here
is a lab answer: grasp poses come from the planner you pass (your ``generate_top_grasp``), and a
pick is always the one you pass.

A *planner* is a function ``planner(object_pos (3,) m, object_size (3,) m) -> (pre_grasp (7,),
grasp (7,), width m)``, such as ``generate_top_grasp``. Everything is deterministic: the same
arguments give the same numbers.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple, TypeVar

import mujoco
import numpy as np

from grasplab import handout
from grasplab.kinematics import arm_targets, quat_angle
from grasplab.plots import PickRecorder, pad_forces
from grasplab.scene import load_scene, object_size, scene_ids
from grasplab.variants import SceneVariant, build_variant, variant_spec

T = TypeVar("T")
Planner = Callable[[np.ndarray, np.ndarray], tuple]
STATE = mujoco.mjtState.mjSTATE_INTEGRATION
SLIDES = 3  # the first three arm actuators and dofs are the x, y and z slides
LIFT_MIN = 0.05  # m above its own start height that counts as lifted
HOLD_S = 1.0  # s of hold after a pick, with the commands it left in ctrl
DEFAULT_BOX = SceneVariant(xy=(0.5, 0.0), half_size=(0.02, 0.025, 0.03), mass=0.2, friction=0.9)  # the scene's own


# -- recording ------------------------------------------------------------------------------


class StepSeries(NamedTuple):
    """The state at the start of each simulation step of a run (n steps).

    Attributes:
        time: (n,) s since the run started.
        gripper_z: (n,) height of gripper_base, m.
        gripper_speed: (n,) speed of gripper_base, m/s (the norm of the three slide velocities).
        pads_on_table: (n,) contacts between a finger pad and the table top.
        pad_object: (n, 2) contacts between the left / right pad and the object.
        pad_force: (n, 2) normal force of the left / right pad on the object, N.
        pad_object_dist: (n,) m, the smallest ``dist`` of a pad-object contact (nan when there is none);
            positive: reported before the surfaces touch (within the geoms' margin).
        object_z: (n,) height of the object's centre, m.
        finger_q: (n, 2) left / right finger joint (half the opening each), m.
        finger_force: (n, 2) force of the left / right finger actuator, N (negative: closing).
        ctrl: (n, nu) the commands as written into ``data.ctrl`` (MuJoCo clamps them when it uses them).
    """

    time: np.ndarray
    gripper_z: np.ndarray
    gripper_speed: np.ndarray
    pads_on_table: np.ndarray
    pad_object: np.ndarray
    pad_force: np.ndarray
    pad_object_dist: np.ndarray
    object_z: np.ndarray
    finger_q: np.ndarray
    finger_force: np.ndarray
    ctrl: np.ndarray

    @property
    def steps(self) -> np.ndarray:
        """(n,) step index, from 0."""
        return np.arange(len(self.time))


def finger_actuators(model: mujoco.MjModel) -> np.ndarray:
    """Ids (2,) of the left and right finger actuators (the ones named with 'finger')."""
    return np.array([i for i in range(model.nu) if "finger" in model.actuator(i).name.lower()])


def _pair_counts(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, np.ndarray, float]:
    ids = scene_ids(model)
    table, pad_object, dist = 0, np.zeros(2, dtype=int), np.inf
    for i in range(data.ncon):
        pair = {int(data.contact.geom1[i]), int(data.contact.geom2[i])}
        for side, pad in enumerate(ids.finger_pad_geoms):
            if pad in pair:
                table += ids.table_geom in pair
                if ids.object_geom in pair:
                    pad_object[side] += 1
                    dist = min(dist, float(data.contact.dist[i]))
    return table, pad_object, dist if np.isfinite(dist) else np.nan


def pad_normal_forces(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """(2,) normal force, N, of the left and right pad on the object, summed over their contacts."""
    return pad_forces(model, data)


def series_of(model: mujoco.MjModel, states: Sequence[np.ndarray]) -> StepSeries:
    """Replay integration states (from :class:`~grasplab.plots.PickRecorder`) into a :class:`StepSeries`."""
    ids = scene_ids(model)
    fingers = finger_actuators(model)
    finger_adr = model.jnt_qposadr[model.actuator_trnid[fingers, 0]]
    slide_dofs = model.jnt_dofadr[model.actuator_trnid[:SLIDES, 0]]
    scratch = mujoco.MjData(model)
    rows: dict[str, list] = {k: [] for k in StepSeries._fields}
    for state in states:
        mujoco.mj_setState(model, scratch, state, STATE)
        mujoco.mj_forward(model, scratch)
        table, pad_object, dist = _pair_counts(model, scratch)
        rows["time"].append(scratch.time)
        rows["gripper_z"].append(scratch.xpos[ids.gripper_body, 2])
        rows["gripper_speed"].append(np.linalg.norm(scratch.qvel[slide_dofs]))
        rows["pads_on_table"].append(table)
        rows["pad_object"].append(pad_object)
        rows["pad_force"].append(pad_normal_forces(model, scratch))
        rows["pad_object_dist"].append(dist)
        rows["object_z"].append(scratch.xpos[ids.object_body, 2])
        rows["finger_q"].append(scratch.qpos[finger_adr].copy())
        rows["finger_force"].append(scratch.actuator_force[fingers].copy())
        rows["ctrl"].append(scratch.ctrl.copy())
    arrays = {k: np.asarray(v) for k, v in rows.items()}
    arrays["time"] = arrays["time"] - arrays["time"][0] if len(states) else arrays["time"]
    return StepSeries(**arrays)


def record_steps(model: mujoco.MjModel, data: mujoco.MjData, run: Callable[[], T]) -> tuple[T, StepSeries]:
    """Run ``run()`` (which steps ``data``) and return its result and the state at each of its steps.

    Whatever ``run`` prints is dropped. Every ``mj_step`` of ``data`` is recorded, ``nstep`` included.
    """
    with contextlib.redirect_stdout(io.StringIO()), PickRecorder(model, data) as recording:
        result = run()
    return result, series_of(model, recording.states[:-1])  # the last state is where the last step ended


def steps_since(model: mujoco.MjModel, data: mujoco.MjData, start_time: float) -> int:
    """Simulation steps between ``start_time`` (s) and now."""
    return int(round((data.time - start_time) / model.opt.timestep))


def _quiet(fn: Callable[..., T], *args, **kwargs) -> T:
    with contextlib.redirect_stdout(io.StringIO()):
        return fn(*args, **kwargs)


def _fresh(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return data


def _poses(model: mujoco.MjModel, data: mujoco.MjData, planner: Planner) -> tuple[np.ndarray, np.ndarray]:
    position = data.xpos[scene_ids(model).object_body].copy()
    pre, grasp, _ = planner(position, object_size(model))
    return np.asarray(pre, dtype=float), np.asarray(grasp, dtype=float)


# -- 1 and 7: kp * error into position servos -------------------------------------------------


class Phase(NamedTuple):
    """One call of the pick: its name and the steps [start, stop) it ran."""

    name: str
    start: int
    stop: int


@dataclass(frozen=True)
class HandoutPick:
    """The handout's pick on the lab scene (see :func:`handout_pick`).

    Attributes:
        lifted: what the handout's ``execute_pick`` returned.
        phases: each controller call and the steps it ran, in order.
        pre_grasp_steps, grasp_steps: steps ``move_to_pose`` took to the pre-grasp and the grasp.
        peak_speed: m/s, the gripper's largest speed on the way down (pre-grasp and grasp moves); with the
            servos saturated it is the slides' top speed, forcerange / damping = 300 N / 200 N s/m.
        peak_speed_lift: m/s, its largest speed after the grasp (close, lift and hold: the y and z slides
            then both run at their top speed).
        pads_on_table_steps: steps in which a finger pad touched the table during the pick.
        pads_on_table_with_hold: the same over the pick and the hold (what the hidden test pick_table counts).
        object_moved_xy: m, how far the box was from where it stood, horizontally, when the pick returned.
        object_moved_xy_hold: m, the same after the hold (the x and y servos saturate too: 500 times a
            millimetre of error is already past their ctrlrange, and that command stays in ctrl).
        z_ctrl_after_grasp: the z servo's ctrl as written when ``move_to_pose(grasp)`` returned (kp * error).
        z_target_after_grasp: m, that ctrl clamped to the servo's ctrlrange: the target MuJoCo uses.
        z_ctrlrange: (2,) m, the z servo's ctrlrange (MuJoCo clamps ctrl into it: ctrllimited).
        series: the state at every step.
    """

    lifted: bool
    phases: tuple[Phase, ...]
    pre_grasp_steps: int
    grasp_steps: int
    peak_speed: float
    peak_speed_lift: float
    pads_on_table_steps: int
    pads_on_table_with_hold: int
    object_moved_xy: float
    object_moved_xy_hold: float
    z_ctrl_after_grasp: float
    z_target_after_grasp: float
    z_ctrlrange: tuple[float, float]
    series: StepSeries

    def phase(self, name: str) -> Phase:
        """The first phase called ``name`` ('open', 'pre-grasp', 'grasp', 'close', 'lift')."""
        return next(p for p in self.phases if p.name == name)

    @property
    def table_steps_after_grasp(self) -> int:
        """Steps with a pad on the table after ``move_to_pose(grasp)`` returned (the arm kept going down)."""
        return int(np.count_nonzero(self.series.pads_on_table[self.phase("grasp").stop:]))


def _logged(controller, data: mujoco.MjData, model: mujoco.MjModel, phases: list[Phase]) -> None:
    """Wrap the controller's methods so that each call's steps are logged as a Phase."""
    names = iter(("pre-grasp", "grasp", "lift"))
    start_time = data.time

    def wrap(method, label):
        def logged(*args, **kwargs):
            start = steps_since(model, data, start_time)
            result = method(*args, **kwargs)
            phases.append(Phase(label() if callable(label) else label, start, steps_since(model, data, start_time)))
            return result
        return logged

    controller.open_gripper = wrap(controller.open_gripper, "open")
    controller.close_gripper = wrap(controller.close_gripper, "close")
    controller.move_to_pose = wrap(controller.move_to_pose, lambda: next(names, "move"))


def phase_stop(phases: Sequence[Phase], name: str) -> int:
    """The step at which the first phase called ``name`` ended (0 if there is none)."""
    return next((p.stop for p in phases if p.name == name), 0)


def _filled_phases(phases: list[Phase], n_steps: int) -> tuple[Phase, ...]:
    """Give each call the steps up to the next call (the handout steps after open and close itself)."""
    filled = []
    for i, p in enumerate(phases):
        stop = phases[i + 1].start if i + 1 < len(phases) else n_steps
        filled.append(Phase(p.name, p.start, max(p.stop, stop)))
    return tuple(filled)


def handout_pick(planner: Planner, model: mujoco.MjModel | None = None, *, hold_s: float = HOLD_S) -> HandoutPick:
    """Run the handout's ``execute_pick`` with its ``GripperController`` on a fresh default scene.

    After the pick the simulation runs ``hold_s`` s more with the commands the pick left in ctrl, as
    the grader's hold does (its phase is called 'hold').
    """
    model = model if model is not None else load_scene()[0]
    data = _fresh(model)
    pre, grasp = _poses(model, data, planner)
    controller = _quiet(handout.GripperController, model, data)
    body = scene_ids(model).object_body
    start_xy = data.xpos[body, :2].copy()
    phases: list[Phase] = []
    _logged(controller, data, model, phases)
    z_after_grasp: list[float] = []
    move = controller.move_to_pose

    def move_and_note(target, n_steps=500):
        done = move(target, n_steps)
        z_after_grasp.append(float(data.ctrl[controller.arm_actuator_ids[2]]))
        return done

    controller.move_to_pose = move_and_note
    after_pick: list[np.ndarray] = []

    def pick_and_hold():
        lifted = handout.execute_pick(controller, pre, grasp)
        phases.append(Phase("hold", steps_since(model, data, start_time), steps_since(model, data, start_time)))
        after_pick.append(data.xpos[body, :2].copy())
        mujoco.mj_step(model, data, nstep=int(round(hold_s / model.opt.timestep)))
        return lifted

    start_time = data.time
    lifted, series = record_steps(model, data, pick_and_hold)
    pick_steps = phases[-1].start
    z_servo = controller.arm_actuator_ids[2]
    low, high = model.actuator_ctrlrange[z_servo]
    z_ctrl = z_after_grasp[1] if len(z_after_grasp) > 1 else float("nan")
    calls = {p.name: p.stop - p.start for p in reversed(phases)}
    return HandoutPick(
        lifted=bool(lifted), phases=_filled_phases(phases, len(series.time)),
        pre_grasp_steps=calls.get("pre-grasp", 0), grasp_steps=calls.get("grasp", 0),
        peak_speed=float(series.gripper_speed[:phase_stop(phases, "grasp")].max()),
        peak_speed_lift=float(series.gripper_speed[phase_stop(phases, "grasp"):].max()),
        pads_on_table_steps=int(np.count_nonzero(series.pads_on_table[:pick_steps])),
        pads_on_table_with_hold=int(np.count_nonzero(series.pads_on_table)),
        object_moved_xy=float(np.linalg.norm(after_pick[0] - start_xy)),
        object_moved_xy_hold=float(np.linalg.norm(data.xpos[body, :2] - start_xy)),
        z_ctrl_after_grasp=z_ctrl, z_target_after_grasp=float(np.clip(z_ctrl, low, high)),
        z_ctrlrange=(float(low), float(high)), series=series)


class WristCheck(NamedTuple):
    """The handout's ``move_to_pose`` asked for a turned gripper.

    Attributes:
        converged: what ``move_to_pose`` returned.
        steps: steps it ran.
        yaw: rad, how far the target pose is turned about the vertical from pointing straight down.
        orientation_error: rad, the angle between the gripper's orientation and the target's when it returned.
    """

    converged: bool
    steps: int
    yaw: float
    orientation_error: float


def turned_about_vertical(pose: np.ndarray, yaw: float) -> np.ndarray:
    """``pose`` (7,) with its orientation turned by ``yaw`` rad about world z (position unchanged)."""
    turn = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, turn, np.asarray(pose[3:], dtype=float))
    return np.concatenate([pose[:3], quat])


def handout_wrist(planner: Planner, yaw: float = np.pi / 4) -> WristCheck:
    """Ask the handout's ``move_to_pose`` for the pre-grasp turned by ``yaw``: does it notice the wrist?"""
    model, data = load_scene()
    pre, _ = _poses(model, data, planner)
    target = turned_about_vertical(pre, yaw)
    controller = _quiet(handout.GripperController, model, data)
    start = data.time
    converged = controller.move_to_pose(target, n_steps=500)
    error = quat_angle(data.xquat[scene_ids(model).gripper_body], target[3:])
    return WristCheck(bool(converged), steps_since(model, data, start), float(yaw), error)


def pads_on_table_steps(model: mujoco.MjModel, states: Sequence[np.ndarray]) -> int:
    """Steps, among recorded states, in which a finger pad touches the table top (what ``pick_table`` counts)."""
    return int(np.count_nonzero(series_of(model, states).pads_on_table))


# -- 2: -force into the finger position servos ------------------------------------------------


class SqueezeRun(NamedTuple):
    """The handout's ``close_gripper(force)`` on the default box, the arm held at the grasp.

    Attributes:
        asked: N, the force passed to ``close_gripper``.
        ctrl: (2,) the fingers' ctrl as written (``-force``).
        target: (2,) m, that ctrl clamped to the finger servos' ctrlrange: the target MuJoCo uses.
        pad_force: (2,) N, the left / right pad's normal force on the box at the end of the close.
        actuator_force: (2,) N, the finger actuators' force then (their forcerange is +-60 N).
        series: every step of the close.
    """

    asked: float
    ctrl: np.ndarray
    target: np.ndarray
    pad_force: np.ndarray
    actuator_force: np.ndarray
    series: StepSeries


def approach_with_handout(model: mujoco.MjModel, planner: Planner) -> tuple[mujoco.MjData, np.ndarray]:
    """The handout's open, pre-grasp and grasp moves, then the arm held where the grasp pose is.

    The hold writes the grasp's joint targets (:func:`grasplab.kinematics.arm_targets`) into the arm
    servos, so that the arm stops going down (the handout left a saturated command there): what
    follows measures the jaw alone. Returns the data and the grasp pose (7,).
    """
    data = _fresh(model)
    pre, grasp = _poses(model, data, planner)
    controller = _quiet(handout.GripperController, model, data)
    controller.open_gripper(width=0.1)
    mujoco.mj_step(model, data, nstep=100)
    controller.move_to_pose(pre, n_steps=500)
    controller.move_to_pose(grasp, n_steps=300)
    arm = controller.arm_actuator_ids
    data.ctrl[arm] = arm_targets(model, grasp).q
    mujoco.mj_step(model, data, nstep=100)  # settle at the grasp, jaw still open
    return data, grasp


def handout_squeeze(planner: Planner, forces: Sequence[float] = (5.0, 20.0, 30.0, 60.0),
                    steps: int = 200) -> tuple[SqueezeRun, ...]:
    """Close with the handout's ``close_gripper(force)`` for each force, ``steps`` steps (the handout's 200)."""
    runs = []
    for force in forces:
        model = load_scene()[0]
        data, _ = approach_with_handout(model, planner)
        controller = _quiet(handout.GripperController, model, data)
        fingers = np.asarray(controller.finger_actuator_ids)

        def close(controller=controller, force=force, model=model, data=data):
            controller.close_gripper(force=force)
            mujoco.mj_step(model, data, nstep=steps)

        _, series = record_steps(model, data, close)
        mujoco.mj_forward(model, data)
        ctrl = data.ctrl[fingers].copy()
        low, high = model.actuator_ctrlrange[fingers].T
        runs.append(SqueezeRun(float(force), ctrl, np.clip(ctrl, low, high), pad_normal_forces(model, data),
                               data.actuator_force[fingers].copy(), series))
    return tuple(runs)


# -- 3: the guessed table height ---------------------------------------------------------------


class GuessCheck(NamedTuple):
    """The handout's lift check on one box, against the box's real start.

    Attributes:
        box_height: m, the box's full height.
        start_z: m, where its centre rests on the table (measured after 0.2 s of settling).
        guessed_z: m, the handout's guess of it, ``grasp[2] - 0.05``.
        rise_needed: m, how far the box must rise before the handout's check says lifted.
        grasp: (7,) the planner's grasp pose, which the guess is made from.
    """

    box_height: float
    start_z: float
    guessed_z: float
    rise_needed: float
    grasp: np.ndarray

    def passes(self, rise: float) -> bool:
        """What the handout's check says of the box raised ``rise`` m above its real start."""
        return handout.lift_check(self.start_z + rise, self.grasp)

    @property
    def guess_error(self) -> float:
        """m, the guess minus the real start height (0: the guess is exact)."""
        return self.guessed_z - self.start_z


def guessed_start(planner: Planner, half_height: float, *, xy=(0.5, 0.0), half_xy=(0.02, 0.025)) -> GuessCheck:
    """Build a box of ``half_height`` (m) on the table and test the handout's lift check on it."""
    variant = SceneVariant(xy=tuple(xy), half_size=(*half_xy, float(half_height)), mass=0.2, friction=0.9)
    model = build_variant(variant)
    data = _fresh(model)
    mujoco.mj_step(model, data, nstep=100)
    body = scene_ids(model).object_body
    start_z = float(data.xpos[body, 2])
    _, grasp = _poses(model, data, planner)
    guessed = float(grasp[2] - handout.GUESSED_TABLE_OFFSET)
    needed = guessed + handout.LIFT_MARGIN - start_z
    return GuessCheck(2 * float(half_height), start_z, guessed, float(needed), grasp)


def exact_guess_box_height(planner: Planner) -> float:
    """The box height (m) for which the handout's guess equals the real start (the guess error is linear in it)."""
    a, b = guessed_start(planner, 0.02), guessed_start(planner, 0.05)
    slope = (b.guess_error - a.guess_error) / (b.box_height - a.box_height)
    return float(a.box_height - a.guess_error / slope)


# -- 4: table contacts in the grasp metric -----------------------------------------------------


class ContactCount(NamedTuple):
    """The object's contacts by partner, and the handout's metric on them.

    Attributes:
        by_partner: partner geom name -> number of contacts with the object.
        handout: the dict the handout's ``evaluate_grasp_quality`` returned.
        table_force: N, the table's normal force on the object (sum over its contacts).
    """

    by_partner: dict
    handout: dict
    table_force: float


def contacts_by_partner(model: mujoco.MjModel, data: mujoco.MjData, body: int) -> dict[str, int]:
    """Partner geom name -> number of the current contacts between that geom and a geom of ``body``."""
    counts: dict[str, int] = {}
    for i in range(data.ncon):
        g1, g2 = int(data.contact.geom1[i]), int(data.contact.geom2[i])
        if model.geom_bodyid[g1] == body or model.geom_bodyid[g2] == body:
            other = g2 if model.geom_bodyid[g1] == body else g1
            name = model.geom(other).name
            counts[name] = counts.get(name, 0) + 1
    return counts


def _count(model: mujoco.MjModel, data: mujoco.MjData) -> ContactCount:
    ids = scene_ids(model)
    table, wrench = 0.0, np.zeros(6)
    for i in range(data.ncon):
        if {int(data.contact.geom1[i]), int(data.contact.geom2[i])} == {ids.table_geom, ids.object_geom}:
            mujoco.mj_contactForce(model, data, i, wrench)
            table += wrench[0]
    return ContactCount(contacts_by_partner(model, data, ids.object_body),
                        handout.evaluate_grasp_quality(model, data, ids.object_body), float(table))


def resting_box_contacts(settle_s: float = 0.5) -> ContactCount:
    """The default box resting on the table, untouched, after ``settle_s`` s."""
    model, data = load_scene()
    mujoco.mj_step(model, data, nstep=int(round(settle_s / model.opt.timestep)))
    mujoco.mj_forward(model, data)
    return _count(model, data)


def squeezed_box_contacts(planner: Planner, steps: int = 200) -> ContactCount:
    """The default box squeezed by the handout's ``close_gripper`` while it still stands on the table."""
    model = load_scene()[0]
    data, _ = approach_with_handout(model, planner)
    _quiet(handout.GripperController, model, data).close_gripper(force=30)
    mujoco.mj_step(model, data, nstep=steps)
    mujoco.mj_forward(model, data)
    return _count(model, data)


# -- 5: slip ----------------------------------------------------------------------------------


def combined_friction(model: mujoco.MjModel, geom1: int, geom2: int) -> np.ndarray:
    """Friction (3,) [sliding, torsional, rolling] that MuJoCo gives a contact of ``geom1`` and ``geom2``.

    An explicit ``<pair>`` of the two sets it (its first, third and fourth values). Otherwise the geom
    with the higher ``priority`` gives its own; at equal priority each coefficient is the larger of the
    two geoms' (MuJoCo's default).
    """
    for p in range(model.npair):
        if {int(model.pair_geom1[p]), int(model.pair_geom2[p])} == {geom1, geom2}:
            return model.pair_friction[p, [0, 2, 3]].copy()
    p1, p2 = model.geom_priority[geom1], model.geom_priority[geom2]
    if p1 != p2:
        return model.geom_friction[geom1 if p1 > p2 else geom2].copy()
    return np.maximum(model.geom_friction[geom1], model.geom_friction[geom2])


class PickOutcome(NamedTuple):
    """One pick and a hold after it (see :func:`pick_on`).

    Attributes:
        returned: what the pick returned.
        start_z: m, the object's centre before the pick.
        end_z: m, after the pick.
        held_z: m, after the hold (the pick's commands left in ctrl).
        lifted: the object ended the hold at least 5 cm above its start.
        pad_force: (2,) N, each pad's normal force on the object at the end of the hold.
        series: every step of the pick and the hold.
    """

    returned: object
    start_z: float
    end_z: float
    held_z: float
    lifted: bool
    pad_force: np.ndarray
    series: StepSeries


def pick_on(model: mujoco.MjModel, controller_cls: type, execute_pick: Callable, planner: Planner, *,
            hold_s: float = HOLD_S) -> PickOutcome:
    """Run ``execute_pick(controller_cls(model, data), pre_grasp, grasp)`` on a fresh ``data`` of ``model``.

    The poses come from ``planner``. After the pick the simulation runs ``hold_s`` s more with whatever
    commands the pick left, and the object counts as lifted if it is then 5 cm above its start.
    """
    data = _fresh(model)
    body = scene_ids(model).object_body
    start_z = float(data.xpos[body, 2])
    pre, grasp = _poses(model, data, planner)
    controller = _quiet(controller_cls, model, data)
    end: list[float] = []

    def run():
        returned = execute_pick(controller, pre, grasp)
        end.append(float(data.xpos[body, 2]))
        mujoco.mj_step(model, data, nstep=int(round(hold_s / model.opt.timestep)))
        return returned

    returned, series = record_steps(model, data, run)
    mujoco.mj_forward(model, data)
    held_z = float(data.xpos[body, 2])
    return PickOutcome(returned, start_z, end[0], held_z, held_z >= start_z + LIFT_MIN,
                       pad_normal_forces(model, data), series)


def weight(model: mujoco.MjModel, body: int) -> float:
    """N, the weight of ``body`` and everything attached below it."""
    return float(model.body_subtreemass[body] * np.linalg.norm(model.opt.gravity))


def main_lab_most_grip_needed() -> float:
    """N per pad that the main lab's heaviest, most slippery box needs at the least: m g / (2 mu).

    From the ranges the main lab draws from (:mod:`grasplab.variants`): its mass at most and its
    friction at least (above the pads' 0.3, so the box's friction is the contact's).
    """
    from grasplab.variants import FRICTION_RANGE, MASS_RANGE

    return float(MASS_RANGE[1] * 9.81 / (2.0 * FRICTION_RANGE[0]))


def gripping_with(controller_cls: type, grip: float) -> type:
    """A subclass of ``controller_cls`` whose ``close_gripper`` squeezes with ``grip`` N, whatever force it is asked."""

    class Gripping(controller_cls):
        def close_gripper(self, force=20):
            del force  # the pick's own force is replaced by ``grip``
            return super().close_gripper(force=grip)

    Gripping.__name__ = Gripping.__qualname__ = f"{controller_cls.__name__}At{grip:.0f}N"
    return Gripping


# -- 6: no contacts ---------------------------------------------------------------------------

PADS = ("finger_left_pad", "finger_right_pad")


def pad_collision_model(*, contype: int = 1, conaffinity: int = 1, margin: float = 0.0, gap: float = 0.0,
                        pads: Sequence[str] = PADS, variant: SceneVariant | None = None) -> mujoco.MjModel:
    """The lab scene (or ``variant`` of it) with the pads' collision settings changed.

    Args:
        contype, conaffinity: the pads' collision bitmasks. Two geoms may touch when
            ``(contype1 & conaffinity2) or (contype2 & conaffinity1)`` is non-zero.
        margin: m, the pads' contact margin: their contacts push once dist < margin.
        gap: m, the pads' gap. Measured in this scene with this MuJoCo: contacts are reported from
            dist < margin + gap, and those with dist >= margin do not push (see :func:`closing_contacts`).
        pads: which pad geoms to change.
    """
    spec = variant_spec(variant if variant is not None else DEFAULT_BOX)
    for name in pads:
        geom = spec.geom(name)
        geom.contype, geom.conaffinity, geom.margin, geom.gap = int(contype), int(conaffinity), margin, gap
    return spec.compile()


class ClosingContacts(NamedTuple):
    """The handout's close on the default box, counted contact by contact.

    Attributes:
        pad_object_contacts: (2,) steps in which the left / right pad had a contact with the box.
        first_contact_dist: m, the ``dist`` of the first pad-box contact reported (nan if none):
            positive means reported before the surfaces touch.
        first_force_dist: m, the ``dist`` of the pad-box contacts at the first step a pad pushed on the box
            (nan if never): positive means it pushes across a gap.
        rest_finger_q: (2,) m, each finger's joint at the end (0 is fully closed: passed through the box).
        pad_force: (2,) N, each pad's normal force on the box at the end.
        series: every step of the close.
    """

    pad_object_contacts: np.ndarray
    first_contact_dist: float
    first_force_dist: float
    rest_finger_q: np.ndarray
    pad_force: np.ndarray
    series: StepSeries


def closing_contacts(model: mujoco.MjModel, planner: Planner, steps: int = 200) -> ClosingContacts:
    """Approach the box, close with the handout's ``close_gripper`` for ``steps`` steps, and count the pad contacts."""
    data, _ = approach_with_handout(model, planner)

    def close():
        _quiet(handout.GripperController, model, data).close_gripper(force=30)
        mujoco.mj_step(model, data, nstep=steps)

    _, series = record_steps(model, data, close)
    mujoco.mj_forward(model, data)
    reported = np.flatnonzero(np.isfinite(series.pad_object_dist))
    first = float(series.pad_object_dist[reported[0]]) if reported.size else float("nan")
    pushed = np.flatnonzero(series.pad_force.max(axis=1) > 0)
    pushing = float(series.pad_object_dist[pushed[0]]) if pushed.size else float("nan")
    return ClosingContacts(np.count_nonzero(series.pad_object, axis=0), first, pushing, series.finger_q[-1].copy(),
                           pad_normal_forces(model, data), series)


# -- the numbers the notebook quotes -----------------------------------------------------------


class Quoted(NamedTuple):
    """A measured number as the notebook's text quotes it.

    Attributes:
        value: the number, in ``unit``, as quoted.
        unit: its unit as written after it ('' for a count or a score).
        decimals: the digits after the point in the text.
        what: what was measured.
        high: for a number that the supported MuJoCo releases measure differently, the top of the range the
            text quotes ('33 to 35'), ``value`` being its bottom; None for one number.
    """

    value: float
    unit: str
    decimals: int
    what: str
    high: float | None = None

    @property
    def text(self) -> str:
        """The number as the text writes it, e.g. '60.0', or a range such as '33 to 35'."""
        low = f"{self.value:.{self.decimals}f}"
        return low if self.high is None else f"{low} to {self.high:.{self.decimals}f}"

    def matches(self, measured: float) -> bool:
        """Does ``measured`` round to the quoted text (or into its range)?"""
        rounded = round(float(measured), self.decimals) + 0.0  # + 0.0: no "-0.0"
        if self.high is not None:
            return round(self.value, self.decimals) <= rounded <= round(self.high, self.decimals)
        return f"{rounded:.{self.decimals}f}" == self.text


QUOTED: dict[str, Quoted] = {
    # 1. kp * error into the arm's position servos
    "pre_grasp_steps": Quoted(83, "steps", 0, "handout move_to_pose to the pre-grasp, steps until it returns True"),
    "grasp_steps": Quoted(27, "steps", 0, "handout move_to_pose from the pre-grasp to the grasp"),
    "peak_speed": Quoted(1.5, "m/s", 1, "gripper's top speed on the way down (300 N / 200 N s/m)"),
    "z_ctrl_after_grasp": Quoted(-1.94, "m", 2, "z servo ctrl as written when move_to_pose(grasp) returned"),
    "z_target_after_grasp": Quoted(-0.45, "m", 2, "that ctrl clamped to the z servo's ctrlrange"),
    "wrist_yaw_deg": Quoted(45, "deg", 0, "pre-grasp turned about the vertical, asked of move_to_pose"),
    "wrist_error_deg": Quoted(45, "deg", 0, "orientation error when the handout's move_to_pose returned True"),
    "pads_on_table_steps": Quoted(178, "steps", 0, "steps with a finger pad on the table during the handout's pick"),
    "pads_on_table_with_hold": Quoted(178, "steps", 0, "the same with the grader's 1 s hold (pick_table)"),
    "object_moved_hold_cm": Quoted(33, "cm", 0, "box carried sideways during the 1 s hold after the handout's pick "
                                   "(33 cm on MuJoCo 4.1.0, 35 cm on 4.2.0)", high=35),
    # 2. -force into the finger position servos
    "finger_target": Quoted(-0.05, "m", 2, "finger servo target used for close_gripper(force), any force >= 0.05"),
    "handout_pad_force": Quoted(60.0, "N", 1, "each pad's normal force after the handout's close, any asked force"),
    # 3. the guessed table height
    "exact_box_height_cm": Quoted(6, "cm", 0, "box height for which grasp z - 0.05 is the box's real start"),
    "rise_needed_4cm_cm": Quoted(4.0, "cm", 1, "rise the handout's check demands of a 4 cm box"),
    "rise_needed_12cm_cm": Quoted(8.0, "cm", 1, "rise the handout's check demands of a 12 cm box"),
    # 4. table contacts in the metric
    "resting_contacts": Quoted(4, "contacts", 0, "contacts of the untouched box resting on the table"),
    "resting_force": Quoted(1.96, "N", 2, "their total force (the box's weight)"),
    "resting_score": Quoted(0, "", 0, "the handout's quality score of the untouched box"),
    "squeezed_contacts": Quoted(12, "contacts", 0, "contacts the handout counts, the box squeezed on the table"),
    "squeezed_pad_contacts": Quoted(8, "contacts", 0, "of those, between the box and the pads"),
    "contacts_per_pad": Quoted(4, "contacts", 0, "box-box contacts between one pad and the box"),
    "squeezed_score": Quoted(1.00, "", 2, "the handout's quality score then"),
    # 5. slip
    "main_lab_grip_max": Quoted(4.1, "N", 1, "most grip per pad a main-lab box needs: 0.5 kg g / (2 * 0.6)"),
    "slip_mu": Quoted(0.3, "", 1, "MuJoCo's pad-box friction on the heavy slippery box (max of 0.3 and 0.2)"),
    "slip_weight": Quoted(24.5, "N", 1, "the heavy slippery box's weight (2.5 kg)"),
    "slip_grip_needed": Quoted(40.9, "N", 1, "m g / (2 mu) for it"),
    "slip_30N_rise_cm": Quoted(0.0, "cm", 1, "its rise after a 30 N pick and the 1 s hold"),
    "slip_exact_rise_cm": Quoted(0.0, "cm", 1, "its rise with exactly m g / (2 mu) and no margin"),
    "slip_margin_grip": Quoted(49.1, "N", 1, "m g / (2 mu) times a margin of 1.2"),
    "slip_margin_rise_cm": Quoted(12.7, "cm", 1, "its rise with that grip, after the 1 s hold"),
    # 6. no contacts
    "normal_rest_q_mm": Quoted(16.5, "mm", 1, "left finger joint after the handout's close, normal pads"),
    "no_collision_pad_steps": Quoted(0, "steps", 0, "steps with a pad-box contact, pad contype = conaffinity = 0"),
    "no_collision_rest_q_mm": Quoted(-13.6, "mm", 1, "left finger joint then (through the box and past its 0 limit)"),
    "contype_only_pad_steps": Quoted(186, "steps", 0, "steps with a pad-box contact, pads with only contype = 0"),
    "normal_pad_steps": Quoted(186, "steps", 0, "steps with a pad-box contact, normal pads"),
    "margin_first_dist_mm": Quoted(9.7, "mm", 1, "dist of the first pad-box contact with a 1 cm pad margin"),
    "margin_rest_q_mm": Quoted(26.5, "mm", 1, "left finger joint after the close with that margin"),
}
