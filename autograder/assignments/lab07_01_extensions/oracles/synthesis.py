"""Grasp synthesis in simulation: the objects it is tried on, and the trial of one grasp.

Synthesis objects are boxes with one long side (up to 13 cm, wider than the jaw opens), upright
cylinders and capsules, turned by any yaw, heavier and more slippery than the main lab's boxes,
so that a careless grasp fails where a good one holds. A trial runs the main lab's reference
controller through :func:`autograder.assignments.lab07_01_extensions.reference.execute_grasp`;
the student's code only chooses the grasp.
"""

from __future__ import annotations

import contextlib
import io
from collections import OrderedDict
from typing import NamedTuple

import mujoco
import numpy as np

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from grasplab.grasps import Grasp
from grasplab.variants import SHAPES, SceneVariant, build_variant

MASS_RANGE = (0.3, 1.0)  # kg
FRICTION_RANGE = (0.4, 0.8)
TRIALS_KEPT = 64  # the latest trials remembered by content (a student's cases try about 10)


class Trial(NamedTuple):
    """The outcome of one grasp: lifted (bool), the object's rise after the hold (m)."""

    lifted: bool
    rise: float


def sample_object(rng: np.random.Generator, shape: str | None = None) -> SceneVariant:
    """A synthesis object: a random shape (or ``shape``), size, pose, mass and friction."""
    shape = str(rng.choice(SHAPES)) if shape is None else shape
    if shape == "box":
        narrow, long = rng.uniform(0.015, 0.035), rng.uniform(0.03, 0.065)
        half = (narrow, long) if rng.random() < 0.5 else (long, narrow)
        half_z = rng.uniform(0.02, 0.06)
    else:
        radius = rng.uniform(0.015, 0.04)
        half = (radius, radius)
        half_z = rng.uniform(max(0.02, 1.3 * radius), 0.07)
    return SceneVariant((float(rng.uniform(0.4, 0.6)), float(rng.uniform(-0.12, 0.12))),
                        (float(half[0]), float(half[1]), float(half_z)), float(rng.uniform(*MASS_RANGE)),
                        float(rng.uniform(*FRICTION_RANGE)), shape, float(rng.uniform(-np.pi, np.pi)))


def candidates_of(variant: SceneVariant) -> list[Grasp]:
    """The reference's candidate grasps of ``variant``."""
    return reference_ext.generate_candidates(variant.position, variant.half_size, variant.yaw, variant.shape)


def trial_key(variant: SceneVariant, grasp: Grasp) -> bytes:
    """The exact content a trial of ``grasp`` on ``variant`` depends on, as bytes: every number bit for bit
    (so 0.0 and -0.0 differ), the shape and the approach."""
    numbers = np.concatenate([variant.xy, variant.half_size, [variant.mass, variant.friction, variant.yaw],
                              np.asarray(grasp.pre_grasp, dtype=float).ravel(),
                              np.asarray(grasp.grasp, dtype=float).ravel(), [grasp.width]]).astype(float)
    return numbers.tobytes() + f"|{variant.shape}|{grasp.approach}".encode()


_TRIALS: OrderedDict[bytes, Trial] = OrderedDict()  # trial_key -> Trial, the latest TRIALS_KEPT


def try_grasp(variant: SceneVariant, grasp: Grasp) -> Trial:
    """Run ``grasp`` on a fresh scene of ``variant`` with the reference controller.

    A trial is a function of its object and grasp alone, so one whose content was tried before in this process is
    not simulated again: the case generator tries the reference's top grasp of each synthesis object, and a
    ranking that puts the same grasp first is judged by that same simulation.
    """
    key = trial_key(variant, grasp)
    if key in _TRIALS:
        _TRIALS.move_to_end(key)
        return _TRIALS[key]
    trial = simulate_grasp(variant, grasp)
    _TRIALS[key] = trial
    while len(_TRIALS) > TRIALS_KEPT:
        _TRIALS.popitem(last=False)
    return trial


def simulate_grasp(variant: SceneVariant, grasp: Grasp) -> Trial:
    """:func:`try_grasp`, always simulated."""
    model = build_variant(variant)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with contextlib.redirect_stdout(io.StringIO()):
        lifted = reference_ext.execute_grasp(reference.GripperController(model, data), grasp)
    return Trial(bool(lifted), float(data.body("target_object").xpos[2] - variant.position[2]))


def as_grasp(value) -> Grasp:
    """A Grasp from a Grasp or a plain (pre_grasp, grasp, width, approach) sequence; ValueError if malformed."""
    try:
        pre, grasp, width, approach = value
        pre, grasp = np.asarray(pre, dtype=float).reshape(7), np.asarray(grasp, dtype=float).reshape(7)
        width = float(width)
    except (TypeError, ValueError) as exc:
        raise ValueError("a grasp must be Grasp(pre_grasp (7,), grasp (7,), width, approach)") from exc
    if not (np.all(np.isfinite(pre)) and np.all(np.isfinite(grasp)) and np.isfinite(width)):
        raise ValueError("a grasp holds a NaN or an infinite number")
    return Grasp(pre, grasp, width, str(approach))


def infeasible_because(model: mujoco.MjModel, grasp: Grasp) -> str:
    """Why the oracle finds ``grasp`` infeasible ('' if it is feasible)."""
    from grasplab.kinematics import arm_targets

    limit = reference_ext.jaw_limit(model)
    if not 0.0 < grasp.width <= limit:
        return f"its width {grasp.width:.3f} m is outside the jaw's range (0, {limit:.3f}] m"
    for name, pose in (("pre-grasp", grasp.pre_grasp), ("grasp", grasp.grasp)):
        targets = arm_targets(model, np.asarray(pose, dtype=float))
        if not targets.in_range:
            return f"its {name} pose is outside the gantry's joint ranges (targets {np.round(targets.q, 3).tolist()})"
        if targets.roll_residual > 1e-6:
            return f"its {name} orientation needs a wrist roll the gantry does not have"
    if reference_ext.touches_table(model, np.asarray(grasp.grasp, dtype=float), grasp.width):
        return "at its grasp pose, with the jaw open to its width, a gripper geom touches the table"
    return ""
