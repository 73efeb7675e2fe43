"""Hidden inputs of Lab 07-01 for one student: plain JSON, drawn from the course secret.

Cases hold inputs only (boxes, targets, start states made by the reference), never expected
answers, so they can be handed to a student's sandboxed kernel. The judge recomputes what the
answers should be.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import asdict, replace

import mujoco
import numpy as np

from autograder.assignments.lab07_01 import reference
from autograder.core.recording import get_state
from autograder.core.secret import cached_cases
from grasplab.variants import SceneVariant, build_variant, sample_variant

ASSIGNMENT = "lab07_01"
FORMAT = "grasplab-cases/1"
QUAT_FROM_PLUS_Y = [2 ** -0.5, 2 ** -0.5, 0.0, 0.0]  # facing -Y
OUT_OF_REACH = [1.6, 0.0, 0.7, 0.0, 1.0, 0.0, 0.0]  # x beyond the gantry's 0.85 m


def variant_dict(variant: SceneVariant) -> dict:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(variant).items()}


def _aside(variant: SceneVariant) -> SceneVariant:
    """The same object moved to a table corner, out of the gripper's way."""
    return replace(variant, xy=(0.16, 0.34))


def _quiet(fn, *args, **kwargs):
    with contextlib.redirect_stdout(io.StringIO()):
        return fn(*args, **kwargs)


def around_box(variant: SceneVariant) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The reference controller holding an open jaw around the box, ready to close."""
    model = build_variant(variant)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    oracle = reference.GripperController(model, data)
    pre, grasp, _ = reference.generate_top_grasp(variant.position, np.array(variant.half_size))
    oracle.open_gripper(0.1)
    oracle.move_to_pose(pre, 500)
    oracle.move_to_pose(grasp, 300)
    return model, data


def _pose_cases(rng) -> list[dict]:
    cases = []
    for _ in range(6):
        v = sample_variant(rng)
        cases.append({"position": v.position.tolist(), "half_size": list(v.half_size),
                      "gripper_height": float(rng.uniform(0.05, 0.2))})
    return cases


def _reach_case(rng) -> dict:
    targets = []
    for yaw in rng.uniform(-np.pi / 2, np.pi / 2, size=2):
        quat = [0.0, float(np.cos(yaw / 2)), float(np.sin(yaw / 2)), 0.0]  # down, yawed about z
        targets.append([float(rng.uniform(0.3, 0.7)), float(rng.uniform(-0.2, 0.2)), float(rng.uniform(0.6, 0.85)),
                        *quat])
    targets.append([float(rng.uniform(0.4, 0.6)), float(rng.uniform(0.1, 0.2)), float(rng.uniform(0.6, 0.8)),
                    *QUAT_FROM_PLUS_Y])
    return {"variant": variant_dict(_aside(sample_variant(rng))), "targets": targets, "far": OUT_OF_REACH,
            "n_steps": 800}


def _width_case(rng) -> dict:
    commands = [["set_gripper_width", float(w)] for w in rng.uniform(0.02, 0.11, size=3)]
    commands.insert(1, ["open_gripper", float(rng.uniform(0.06, 0.1))])
    return {"variant": variant_dict(_aside(sample_variant(rng))), "commands": commands}


def _force_cases(rng) -> list[dict]:
    cases = []
    for low, high in ((10.0, 15.0), (30.0, 40.0)):
        force = float(rng.uniform(low, high))
        variant = sample_variant(rng)
        model, data = around_box(variant)
        cases.append({"variant": variant_dict(variant), "state": get_state(model, data), "force": force})
    return cases


def _pick_cases(rng) -> list[dict]:
    cases = []
    for _ in range(2):
        variant = sample_variant(rng)
        pre, grasp, width = reference.generate_top_grasp(variant.position, np.array(variant.half_size))
        cases.append({"variant": variant_dict(variant), "pre": pre.tolist(), "grasp": grasp.tolist(),
                      "width": float(width)})
    return cases


def _metric_cases(rng) -> list[dict]:
    """The box held in the air, squeezed on the table, and resting alone."""
    states = []
    variant = sample_variant(rng)
    model = build_variant(variant)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    pre, grasp, _ = reference.generate_top_grasp(variant.position, np.array(variant.half_size))
    _quiet(reference.execute_pick, reference.GripperController(model, data), pre, grasp)
    states.append(("held in the air", variant, model, data))
    variant = sample_variant(rng)
    model, data = around_box(variant)
    # A grip under 25 N per pad keeps the grasp force under 50 N, so counting table contacts changes the score.
    reference.GripperController(model, data).close_gripper(force=float(rng.uniform(8, 20)))
    mujoco.mj_step(model, data, nstep=100)
    states.append(("squeezed on the table", variant, model, data))
    variant = _aside(sample_variant(rng))
    model = build_variant(variant)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=50)
    states.append(("resting on the table", variant, model, data))
    return [{"name": name, "variant": variant_dict(v), "state": get_state(m, d)} for name, v, m, d in states]


def _draw(rng) -> dict:
    """Every hidden input, each part drawn from its own purpose's generator ``rng(purpose)``."""
    return {
        "format": FORMAT,
        "pose": _pose_cases(rng("pose")),
        "control_reach": _reach_case(rng("control_reach")),
        "control_width": _width_case(rng("control_width")),
        "control_force": _force_cases(rng("control_force")),
        "pick": _pick_cases(rng("pick")),
        "metrics": _metric_cases(rng("metrics")),
    }


make_cases = cached_cases(ASSIGNMENT, _draw, maxsize=8)
