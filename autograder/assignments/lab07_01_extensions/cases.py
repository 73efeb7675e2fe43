"""Hidden inputs of the extensions assignment for one student: plain JSON, drawn from the course secret.

Like :mod:`autograder.assignments.lab07_01.cases`, cases hold inputs only (objects, grasps, states,
wrench sets), never the expected answers; the judge recomputes those with the oracles. Some inputs
are chosen with an oracle's help, e.g. slippery objects are kept only if the main lab's open-loop
pick really drops them, and feasibility grasps only where the verdict does not flip within 3 mm.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01.cases import variant_dict
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.assignments.lab07_01_extensions.oracles import closure, reactive, synthesis
from autograder.core.recording import get_state
from autograder.core.secret import cached_cases
from grasplab.grasps import Contact
from grasplab.variants import SceneVariant, build_variant, sample_variant

ASSIGNMENT = "lab07_01_extensions"
FORMAT = "grasplab-ext-cases/1"


def grasp_dict(grasp) -> dict:
    return {"pre_grasp": list(map(float, grasp.pre_grasp)), "grasp": list(map(float, grasp.grasp)),
            "width": float(grasp.width), "approach": grasp.approach}


def _synthesis_objects(rng) -> list[dict]:
    """Six objects of every shape that the reference's top-ranked grasp lifts; the first box is low (under
    5 cm), so a deep top grasp would hit the table."""
    objects = []
    for i, shape in enumerate(("box", "cylinder", "capsule", "box", None, None)):
        while True:
            v = synthesis.sample_object(rng, shape)
            if i == 0:
                v = replace(v, half_size=(*v.half_size[:2], float(rng.uniform(0.02, 0.023))))
            ranked = reference_ext.rank_grasps(build_variant(v), synthesis.candidates_of(v), v.position,
                                               np.array(v.half_size), v.yaw, v.shape)
            if ranked and synthesis.try_grasp(v, ranked[0]).lifted:
                break
        objects.append(v)
    return [variant_dict(v) for v in objects]


def _robust_verdict(model, grasp) -> bool | None:
    """The oracle's feasibility of ``grasp``, or None if moving it 3 mm or opening it 3 mm more changes it."""
    verdicts = set()
    for dz in (-0.003, 0.0, 0.003):
        for dw in (-0.003, 0.0, 0.003):
            moved = grasp._replace(grasp=np.asarray(grasp.grasp) + [0, 0, dz, 0, 0, 0, 0], width=grasp.width + dw)
            verdicts.add(reference_ext.is_feasible(model, moved))
    return verdicts.pop() if len(verdicts) == 1 else None


def _feasibility_cases(rng) -> list[dict]:
    """Grasps of three objects: some of the reference's candidates, and candidates spoiled on purpose."""
    cases = []
    objects = [synthesis.sample_object(rng, "box"), synthesis.sample_object(rng, "cylinder"),
               SceneVariant((0.5, 0.0), (0.03, 0.02, 0.02), 0.3, 0.6, "box", float(rng.uniform(-1, 1)))]
    for variant in objects:
        model = build_variant(variant)
        candidates = synthesis.candidates_of(variant)
        picks = [candidates[i] for i in rng.choice(len(candidates), size=4, replace=False)]
        top = candidates[int(rng.integers(12))]
        spoiled = [
            top._replace(width=float(rng.uniform(0.125, 0.14))),  # wider than the jaw opens
            top._replace(pre_grasp=np.asarray(top.pre_grasp) + [0.45, 0, 0, 0, 0, 0, 0],
                         grasp=np.asarray(top.grasp) + [0.45, 0, 0, 0, 0, 0, 0]),  # beyond the gantry's x
            top._replace(grasp=np.concatenate([[*top.grasp[:2], 0.4 + rng.uniform(0.01, 0.03)], top.grasp[3:]])),
            candidates[12 + int(rng.integers(4))],  # a side grasp
        ]
        side = spoiled[-1]
        spoiled.append(side._replace(grasp=np.concatenate([[*side.grasp[:2], 0.4 + 0.004], side.grasp[3:]])))
        for grasp in picks + spoiled:
            if _robust_verdict(model, grasp) is not None:
                cases.append({"variant": variant_dict(variant), "grasp": grasp_dict(grasp)})
    return cases


def _perception_cases(rng) -> list[dict]:
    return [variant_dict(sample_variant(rng, yaw_range=(-np.pi / 2, np.pi / 2))) for _ in range(3)]


def _unit(rng) -> list[float]:
    v = rng.normal(size=3)
    return (v / np.linalg.norm(v)).tolist()


def _contact(rng) -> dict:
    return {"position": rng.uniform(-0.05, 0.05, size=3).tolist(), "normal": _unit(rng),
            "mu": float(rng.uniform(0.2, 1.0))}


def _closure_cases(rng) -> dict:
    cones = [{"normal": _unit(rng), "mu": float(rng.uniform(0.2, 1.0)), "m": int(rng.choice([4, 6, 8]))}
             for _ in range(4)]
    wrenches = [{"contacts": [_contact(rng) for _ in range(int(rng.integers(2, 5)))],
                 "center": rng.uniform(-0.02, 0.02, size=3).tolist(), "m": int(rng.choice([6, 8])),
                 "length": float(rng.uniform(0.03, 0.1))} for _ in range(2)]
    inside = [rng.normal(size=(40, 6)) * rng.uniform(0.5, 2.0, size=6) for _ in range(2)]
    outside = rng.normal(size=(40, 6)) + [3.0, 0, 0, 0, 0, 0]
    held_variant = sample_variant(rng)
    model, data = closure.held(held_variant, grip=float(rng.uniform(10, 30)))
    body = model.body("target_object").id
    real = reference_ext.contact_wrenches(reference_ext.grasp_contacts(model, data, body), data.xipos[body])
    a = float(rng.uniform(0.01, 0.04))
    pinch = [{"position": [-a, 0.0, 0.0], "normal": [1.0, 0.0, 0.0], "mu": 0.5},
             {"position": [a, 0.0, 0.0], "normal": [-1.0, 0.0, 0.0], "mu": 0.5}]
    flat = rng.normal(size=(30, 6))
    flat[:, 5] = 0.0
    degenerate = [reference_ext.contact_wrenches([Contact(np.array(c["position"]), np.array(c["normal"]),
                                                                       c["mu"]) for c in pinch], np.zeros(3)),
                  np.zeros((0, 6)), reference_ext.friction_cone(_unit(rng), 0.5) @ np.eye(3, 6), flat]
    held = []
    for shape in ("box", "cylinder", "capsule"):
        variant = sample_variant(rng, shapes=(shape,), yaw_range=(-0.3, 0.3))
        m, d = closure.held(variant, grip=float(rng.uniform(10, 30)))
        held.append({"variant": variant_dict(variant), "state": get_state(m, d)})
    return {"cones": cones, "wrenches": wrenches,
            "epsilon": [w.tolist() for w in (*inside, outside, real)],
            "degenerate": [np.asarray(w).tolist() for w in degenerate], "contacts": held}


def _slip_states(rng) -> list[dict]:
    states = []
    for _ in range(4):
        variant = sample_variant(rng)
        model = build_variant(variant)
        data = mujoco.MjData(model)
        data.qvel[:] = rng.normal(scale=0.05, size=model.nv)
        mujoco.mj_forward(model, data)
        states.append({"variant": variant_dict(variant), "state": get_state(model, data)})
    return states


def _pick_case(variant: SceneVariant) -> dict:
    """A replayable pick of ``variant`` with the main lab's top grasp."""
    pre, grasp, _ = reference.generate_top_grasp(variant.position, np.array(variant.half_size))
    return {"variant": variant_dict(variant), "pre": pre.tolist(), "grasp": grasp.tolist()}


def _reactive_cases(rng) -> dict:
    """Slippery boxes the open-loop pick drops and the reference's reactive pick holds; rough boxes the reference
    holds with no finger above 33 N (the judge allows 36 N)."""
    slippery, grippy = [], []
    while len(slippery) < 3:
        variant = reactive.sample_slippery(rng)
        if (not reactive.pick_trial(variant, reference.execute_pick)
                and reactive.pick_trial(variant, reference_ext.reactive_pick)):
            slippery.append(_pick_case(variant))
    while len(grippy) < 2:
        variant = reactive.sample_grippy(rng)
        held, peak = reactive.grip_trial(variant, reference_ext.reactive_pick)
        if held and peak <= reactive.GRIP_GENTLE - 3.0:
            grippy.append(_pick_case(variant))
    return {"slip": _slip_states(rng), "holds": slippery, "gentle": grippy}


def _draw(rng) -> dict:
    """Every hidden input, each part drawn from its own purpose's generator ``rng(purpose)``."""
    return {
        "format": FORMAT,
        "synthesis": _synthesis_objects(rng("synthesis")),
        "feasibility": _feasibility_cases(rng("feasibility")),
        "perception": _perception_cases(rng("perception")),
        "closure": _closure_cases(rng("closure")),
        "reactive": _reactive_cases(rng("reactive")),
    }


make_cases = cached_cases(ASSIGNMENT, _draw, maxsize=4)
