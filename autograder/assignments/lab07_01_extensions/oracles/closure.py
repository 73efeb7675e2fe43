"""Grasp stability in simulation: the closure of a held grasp, and the push that makes it slip.

The wrench-cone mathematics is the reference solution
(:mod:`autograder.assignments.lab07_01_extensions.reference`): a contact at ``p`` with inward unit
normal ``n`` and friction ``mu`` pushes with any force of its cone, linearized into ``m`` edges
``n + mu (cos a t1 + sin a t2)``; an edge's wrench is ``[f, (p - c) x f / L]``; the grasp is force
closure when the origin lies strictly inside the hull of all edge wrenches, and the Ferrari-Canny
L1 epsilon is the distance from the origin to the nearest facet. This module measures what that
number should predict.
"""

from __future__ import annotations

import contextlib
import io

import mujoco
import numpy as np

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01.cases import around_box
from autograder.assignments.lab07_01_extensions.reference import closure, contact_wrenches, grasp_contacts
from grasplab.grasps import Closure
from grasplab.variants import SceneVariant


def grasp_closure(model: mujoco.MjModel, data: mujoco.MjData, object_body_id: int, *, m: int = 8,
                  length: float = 0.05) -> Closure:
    """Closure of the object's current grasp, about its centre of mass."""
    contacts = grasp_contacts(model, data, object_body_id)
    return closure(contact_wrenches(contacts, data.xipos[object_body_id], m=m, length=length))


def held(variant: SceneVariant, *, grip: float = 10.0, lift: float = 0.1) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The reference controller holding ``variant``'s object ``lift`` m up, squeezed with ``grip`` N per pad."""
    model, data = around_box(variant)
    _, grasp, _ = reference.generate_top_grasp(variant.position, np.array(variant.half_size))
    controller = reference.GripperController(model, data)
    with contextlib.redirect_stdout(io.StringIO()):
        controller.close_gripper(force=grip)
        up = grasp.copy()
        up[2] += lift
        controller.move_to_pose(up, n_steps=500)
    return model, data


def slip_force(model: mujoco.MjModel, data: mujoco.MjData, *, step_n: float = 0.25, slip_m: float = 0.003,
               limit_n: float = 100.0) -> float:
    """The downward push (N) on the held object, raised by ``step_n`` every 25 steps, at which it slides
    ``slip_m`` in the jaw (``limit_n`` if it never does). Changes ``data``."""
    body, gripper = model.body("target_object").id, model.body("gripper_base").id
    start = data.xpos[body] - data.xpos[gripper]
    force = 0.0
    while force < limit_n:
        force += step_n
        data.xfrc_applied[body, 2] = -force
        mujoco.mj_step(model, data, nstep=25)
        if np.linalg.norm(data.xpos[body] - data.xpos[gripper] - start) > slip_m:
            break
    return force
