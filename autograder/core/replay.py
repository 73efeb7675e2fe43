"""Replaying a trace: the physics a student's commands really cause, re-simulated outside the kernel.

A trace (see :mod:`autograder.core.recording`) is re-simulated from its initial state with its
logged commands in a fresh model and data of its case. The kernel's own checkpoints serve only
to detect divergence: a state or model changed by hand does not replay, and fails.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass, field

import mujoco
import numpy as np

from autograder.core.recording import get_state, scene, set_state
from autograder.core.verdict import Fail
from grasplab.scene import scene_ids
from grasplab.sweep import gripper_geoms

QPOS_DIVERGENCE = 1e-6  # m or rad between a kernel checkpoint and its replay
QVEL_DIVERGENCE = 1e-4


@dataclass
class Replay:
    """A trace re-simulated in a fresh model and data, the grader's own phases simulated by the judge.

    Attributes:
        model: the case's model, built afresh.
        snapshots: one MjData per checkpoint (after mj_forward), in order: the state right after that
            student call, before any grader phase that follows it.
        calls: the call record of each checkpoint.
        object_z: (n_steps,) object height after each step (student and grader steps alike), m.
        finger_table_steps: steps in which a finger pad touched the table.
        grip_peak: N, the largest force either finger's actuator made in any step.
        waited: one MjData per grader phase, at its end, keyed by the checkpoint it follows.
        student_steps: steps the student's code ran.
        watch: what the judge saw of the student's own steps, when the replay was asked to watch them
            (see :class:`StudentSteps`); None otherwise.
    """

    model: mujoco.MjModel
    snapshots: list
    calls: list
    object_z: np.ndarray
    finger_table_steps: int
    grip_peak: float = 0.0
    waited: dict = field(default_factory=dict)
    student_steps: int = 0
    watch: StudentSteps | None = None


@dataclass(frozen=True)
class StudentSteps:
    """Measurements of the student's own steps of a replay (never of the grader's phases), one row per step.

    Attributes:
        object_start_z: m, the object's height before the first of them.
        gripper_on_table: (n,) bool, whether any gripper geom (palm or pad) touched the table in that step.
        gripper_pos: (n, 3) gripper_base's position in that step, m (as ``data.xpos`` reads after ``mj_step``).
        gripper_quat: (n, 4) gripper_base's orientation in that step, unit quaternion [w, x, y, z].
    """

    object_start_z: float
    gripper_on_table: np.ndarray
    gripper_pos: np.ndarray
    gripper_quat: np.ndarray


TABLE, PAD, GRIPPER = 1, 2, 4  # bit flags of a geom's role in a contact, see _Stepper


class _Stepper:
    """Steps a replay and measures every step: object height, finger pads on the table, finger forces.

    While ``watching`` is set (the student's own steps of a watched replay), it also notes in which steps any
    gripper geom touched the table and where gripper_base was, in one pass with the rest.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        ids = scene_ids(model)
        self.pads, self.table, self.object_body = ids.finger_pad_geoms, ids.table_geom, ids.object_body
        self.gripper_body = ids.gripper_body
        self.fingers = [i for i in range(model.nu) if "finger" in model.actuator(i).name.lower()]
        role = np.zeros(model.ngeom, dtype=int)
        role[gripper_geoms(model)] |= GRIPPER
        role[list(self.pads)] |= PAD
        role[self.table] = TABLE
        self.role: list[int] = role.tolist()
        self.object_z: list[float] = []
        self.grip: list[float] = []  # each finger actuator's force in each step, N
        self.touching = 0
        self.watching = False
        self.start_z = float(data.xpos[self.object_body, 2])
        self.on_table: list[bool] = []
        self.gripper_pos: list[np.ndarray] = []
        self.gripper_quat: list[np.ndarray] = []

    def step(self) -> None:
        data = self.data
        mujoco.mj_step(self.model, data)
        self.object_z.append(float(data.xpos[self.object_body, 2]))
        force = data.actuator_force
        self.grip.extend([force[i] for i in self.fingers])
        pad_on_table = gripper_on_table = False
        if data.ncon:
            role = self.role
            for a, b in data.contact.geom.tolist():
                other = role[b] if role[a] == TABLE else role[a] if role[b] == TABLE else 0
                pad_on_table = pad_on_table or bool(other & PAD)
                gripper_on_table = gripper_on_table or bool(other & GRIPPER)
        self.touching += pad_on_table
        if self.watching:
            self.on_table.append(gripper_on_table)
            self.gripper_pos.append(data.xpos[self.gripper_body].copy())
            self.gripper_quat.append(data.xquat[self.gripper_body].copy())

    def watched(self) -> StudentSteps:
        """What the watched steps saw, as arrays."""
        n = len(self.on_table)
        return StudentSteps(self.start_z, np.array(self.on_table, dtype=bool), np.array(self.gripper_pos).reshape(n, 3),
                            np.array(self.gripper_quat).reshape(n, 4))


def _physical(model, state) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    data = mujoco.MjData(model)
    set_state(model, data, state)
    applied = float(np.abs(data.xfrc_applied).max(initial=0) + np.abs(data.qfrc_applied).max(initial=0))
    return data.qpos.copy(), data.qvel.copy(), applied, data.ctrl.copy()


def _snapshot(model, data) -> mujoco.MjData:
    snap = copy.copy(data)
    mujoco.mj_forward(model, snap)
    return snap


def replay(case: dict, trace, waits: Mapping[int, int] | None = None, *, watch: bool = False) -> Replay:
    """Re-simulate ``trace`` of ``case``; Fail if it is inconsistent or diverges from the kernel's.

    Args:
        case: the case, whose scene (and start state) the judge builds itself.
        trace: the kernel's trace: the commands of each student step, and a checkpoint after each call.
        waits: checkpoint index -> steps of the grader's own phase after it. The judge simulates them
            with the commands the student's code left in ``ctrl`` at that checkpoint; whatever the
            kernel logged or did during them is not used. A phase after a checkpoint that the trace
            lacks is not simulated; the judge checks that every call it expects was run.
        watch: also note what the student's own steps did to the gripper (:class:`StudentSteps`, in
            ``Replay.watch``), in the same pass: what a failed pick's failure mode is read from.
    """
    waits = dict(waits or {})
    if not isinstance(trace, dict) or not {"initial", "ctrl", "checkpoints"} <= set(trace):
        raise Fail("the recorded evidence is unreadable, so this test cannot be replayed")
    model, data = scene(case)
    try:
        initial = np.asarray(trace["initial"], dtype=float)
        ctrl = np.asarray(trace["ctrl"], dtype=float).reshape(-1, model.nu)
    except (TypeError, ValueError) as exc:
        raise Fail("the recorded evidence is malformed, so this test cannot be replayed") from exc
    if initial.shape != (len(get_state(model, data)),) or not np.array_equal(initial, get_state(model, data)):
        raise Fail("the recorded start state is not the test's start state: the evidence is inconsistent")
    if not np.all(np.isfinite(ctrl)):
        raise Fail("the recorded commands are not all finite numbers: the evidence is inconsistent")
    stepper = _Stepper(model, data)
    snapshots, calls, waited = [], [], {}
    checkpoints = trace["checkpoints"]
    if not isinstance(checkpoints, list) or any(not isinstance(cp, dict) for cp in checkpoints):
        raise Fail("the recorded checkpoints are unreadable: the evidence is inconsistent")
    step = 0
    for index, cp in enumerate(checkpoints):
        target = int(cp["steps"])
        if target < step or target > len(ctrl):
            raise Fail("the recorded steps are missing or out of order: the evidence is inconsistent")
        stepper.watching = watch
        while step < target:
            data.ctrl[:] = ctrl[step]
            stepper.step()
            step += 1
        stepper.watching = False
        qpos, qvel, applied, left = _physical(model, cp["state"])
        gap_q, gap_v = np.abs(qpos - data.qpos).max(), np.abs(qvel - data.qvel).max()
        if gap_q > QPOS_DIVERGENCE or gap_v > QVEL_DIVERGENCE or applied > 0:
            raise Fail(
                f"the simulation in your kernel diverged from a replay of the commands it logged "
                f"(position gap {gap_q:.2g}, velocity gap {gap_v:.2g}, applied force {applied:.2g}): "
                "the state or the model was changed directly (qpos, qvel, xfrc_applied, qfrc_applied, "
                "mocap, gravity, masses or friction). Only actuator commands may move the robot and the box."
            )
        snapshots.append(_snapshot(model, data))
        calls.append(cp.get("call"))
        if waits.get(index):
            if not np.all(np.isfinite(left)):
                raise Fail("the commands left in ctrl are not finite numbers")
            data.ctrl[:] = left
            for _ in range(waits[index]):
                stepper.step()
            waited[index] = _snapshot(model, data)
    if step != len(ctrl):
        raise Fail("commands were logged after the last call: the evidence is inconsistent")
    grip_peak = float(np.abs(np.array(stepper.grip)).max()) if stepper.grip else 0.0
    return Replay(model, snapshots, calls, np.array(stepper.object_z, dtype=float), stepper.touching,
                  grip_peak, waited, step, stepper.watched() if watch else None)


def pad_normal_forces(model, data) -> np.ndarray:
    """Normal force (2,) in N that each finger pad presses on the object with."""
    ids = scene_ids(model)
    forces, wrench = np.zeros(2), np.zeros(6)
    for i in range(data.ncon):
        pair = (data.contact.geom1[i], data.contact.geom2[i])
        if ids.object_geom in pair:
            for k, pad in enumerate(ids.finger_pad_geoms):
                if pad in pair:
                    mujoco.mj_contactForce(model, data, i, wrench)
                    forces[k] += wrench[0]
    return forces


def jaw_width(model, data) -> float:
    """The jaw opening, m: the sum of the two finger joints."""
    ids = [model.joint("finger_left_joint").id, model.joint("finger_right_joint").id]
    return float(data.qpos[model.jnt_qposadr[ids]].sum())
