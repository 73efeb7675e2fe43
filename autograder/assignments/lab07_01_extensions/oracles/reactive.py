"""Reactive grasping in simulation: objects the main lab's open-loop pick drops, and objects it holds.

A slippery object has friction 0.3-0.5 and a mass of ``friction`` times 7-9 kg: two pads
squeezing with the open-loop 30 N carry at most 2 * 30 * mu newtons, less than its weight,
while the fingers' 60 N force limit carries up to twice that. A grippy object is light and
rough, so a reactive pick has no reason to squeeze harder than 30 N.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import replace

import mujoco
import numpy as np

from autograder.assignments.lab07_01 import reference
from grasplab.variants import SceneVariant, build_variant, sample_variant

SLIPPERY_FRICTION = (0.3, 0.5)
MASS_PER_MU = (7.0, 9.0)  # kg per unit of friction
GRIPPY_FRICTION = (0.8, 1.1)
GRIPPY_MASS = (0.1, 0.4)  # kg
GRIP_GENTLE = 36.0  # N: a finger pushing harder than this on an object that never slips has not been gentle


def sample_slippery(rng: np.random.Generator) -> SceneVariant:
    """A box on the main lab's ranges, made slippery and heavy."""
    variant = sample_variant(rng, friction_range=SLIPPERY_FRICTION)
    return replace(variant, mass=float(variant.friction * rng.uniform(*MASS_PER_MU)))


def sample_grippy(rng: np.random.Generator) -> SceneVariant:
    """A box on the main lab's ranges, light and rough."""
    variant = sample_variant(rng, friction_range=GRIPPY_FRICTION)
    return replace(variant, mass=float(rng.uniform(*GRIPPY_MASS)))


def pick_trial(variant: SceneVariant, pick) -> bool:
    """Whether ``pick(controller, pre_grasp, grasp)`` with the reference controller and top grasp, then a
    1 s hold, leaves the object at least 5 cm above its start."""
    return _trial(variant, pick, watch_grip=False)[0]


def grip_trial(variant: SceneVariant, pick) -> tuple[bool, float]:
    """:func:`pick_trial`, and the largest force (N) either finger's actuator made in any step of it."""
    return _trial(variant, pick, watch_grip=True)


def _trial(variant: SceneVariant, pick, *, watch_grip: bool) -> tuple[bool, float]:
    """:func:`grip_trial`; without ``watch_grip`` no control callback watches the steps, and the force is 0.0.

    The callback only reads the fingers' forces, so a trial steps the same with it or without it.
    """
    model = build_variant(variant)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    pre, grasp, _ = reference.generate_top_grasp(variant.position, np.array(variant.half_size))
    controller = reference.GripperController(model, data)
    peak = [0.0]

    def watch(m, d) -> None:
        if d._address == data._address:
            peak[0] = max(peak[0], float(np.abs(d.actuator_force[controller.finger_actuator_ids]).max()))

    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(watch if watch_grip else None)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            pick(controller, pre, grasp)
        mujoco.mj_step(model, data, nstep=int(round(1.0 / model.opt.timestep)))
    finally:
        mujoco.set_mjcb_control(previous)
    return bool(data.body("target_object").xpos[2] > variant.position[2] + 0.05), peak[0]
