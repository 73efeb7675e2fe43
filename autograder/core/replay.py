"""Replaying a trace: the physics a student's commands really cause, re-simulated outside the kernel.

A trace (see :mod:`autograder.core.recording`) is re-simulated from its initial state with its
logged commands in a fresh model and data of its case. The kernel's own checkpoints serve only
to detect divergence: a state or model changed by hand does not replay, and fails.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from autograder.core.recording import get_state, scene, set_state
from autograder.core.verdict import Fail
from grasplab.scene import scene_ids

QPOS_DIVERGENCE = 1e-6  # m or rad between a kernel checkpoint and its replay
QVEL_DIVERGENCE = 1e-4


@dataclass
class Replay:
    """A trace re-simulated in a fresh model and data.

    Attributes:
        model: the case's model, built afresh.
        snapshots: one MjData per checkpoint (after mj_forward), in order.
        calls: the call record of each checkpoint.
        extras: the other fields of each checkpoint.
        object_z: (n_steps,) object height after each step, m.
        finger_table_steps: steps in which a finger pad touched the table.
        grip_peak: N, the largest force either finger's actuator made in any step.
    """

    model: mujoco.MjModel
    snapshots: list
    calls: list
    extras: list
    object_z: np.ndarray
    finger_table_steps: int
    grip_peak: float = 0.0


def _physical(model, state) -> tuple[np.ndarray, np.ndarray, float]:
    data = mujoco.MjData(model)
    set_state(model, data, state)
    applied = float(np.abs(data.xfrc_applied).max(initial=0) + np.abs(data.qfrc_applied).max(initial=0))
    return data.qpos.copy(), data.qvel.copy(), applied


def replay(case: dict, trace) -> Replay:
    """Re-simulate ``trace`` of ``case``; Fail if it is inconsistent or diverges from the kernel's."""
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
    ids = scene_ids(model)
    pad_a, pad_b = ids.finger_pad_geoms
    table_geom, object_body = ids.table_geom, ids.object_body
    snapshots, calls, extras, object_z, touching, grip = [], [], [], [], 0, []
    fingers = [i for i in range(model.nu) if "finger" in model.actuator(i).name.lower()]
    step = 0
    for cp in trace["checkpoints"]:
        target = int(cp["steps"])
        if target < step or target > len(ctrl):
            raise Fail("the recorded steps are missing or out of order: the evidence is inconsistent")
        while step < target:
            data.ctrl[:] = ctrl[step]
            mujoco.mj_step(model, data)
            step += 1
            object_z.append(data.xpos[object_body, 2])
            grip.append(data.actuator_force[fingers])
            if data.ncon:
                geoms = data.contact.geom
                table = geoms == table_geom
                if table.any():
                    pad = (geoms == pad_a) | (geoms == pad_b)
                    touching += bool(((pad[:, 0] & table[:, 1]) | (pad[:, 1] & table[:, 0])).any())
        qpos, qvel, applied = _physical(model, cp["state"])
        gap_q, gap_v = np.abs(qpos - data.qpos).max(), np.abs(qvel - data.qvel).max()
        if gap_q > QPOS_DIVERGENCE or gap_v > QVEL_DIVERGENCE or applied > 0:
            raise Fail(
                f"the simulation in your kernel diverged from a replay of the commands it logged "
                f"(position gap {gap_q:.2g}, velocity gap {gap_v:.2g}, applied force {applied:.2g}): "
                "the state or the model was changed directly (qpos, qvel, xfrc_applied, qfrc_applied, "
                "mocap, gravity, masses or friction). Only actuator commands may move the robot and the box."
            )
        snap = copy.copy(data)
        mujoco.mj_forward(model, snap)
        snapshots.append(snap)
        calls.append(cp.get("call"))
        extras.append({k: v for k, v in cp.items() if k not in {"steps", "state", "call"}})
    grip_peak = float(np.abs(np.array(grip)).max()) if grip else 0.0
    return Replay(model, snapshots, calls, extras, np.array(object_z, dtype=float), touching, grip_peak)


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
