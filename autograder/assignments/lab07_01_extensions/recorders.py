"""What the graded cells of the extensions record in the student's kernel: one recorder per kind of test.

The same contract as the main lab's recorders: plain inputs in, plain evidence out (call records
and traces), no answers, thresholds or secret. What only graders may compute, the trusted side
computes before the run and stages as data (see :func:`autograder.assignments.lab07_01_extensions.
kernel_inputs`): the reference's candidate grasps to rank, and the top camera's images of each
perception scene with a decoy model's state. The reactive picks are traces of every step's
actuator commands, which the judge replays.
"""

from __future__ import annotations

import json

import numpy as np

from autograder.core.recording import Inputs, call, record_picks, scene, variant_from
from grasplab.grasps import Contact, Grasp
from grasplab.variants import build_variant

CONTROLLER_FILE = "pick_controller.py"  # the course's controller, staged before the first reactive pick cell
PERCEPTION_FILE = "perception.npz"  # depth_<k> and segmentation_<k> of each perception scene
RANKING_FILE = "ranking.json"  # the reference's candidates, staged before the ranking cell
CAMERA = "top"


def _grasp(d: dict) -> Grasp:
    return Grasp(np.array(d["pre_grasp"]), np.array(d["grasp"]), float(d["width"]), str(d["approach"]))


def _contact(d: dict) -> Contact:
    return Contact(np.array(d["position"]), np.array(d["normal"]), float(d["mu"]))


def record_synthesis_candidates(generate_candidates, inputs: Inputs) -> dict:
    """What generate_candidates returns for each hidden object."""
    outputs = []
    for obj in inputs.cases["synthesis"]:
        v = variant_from({"variant": obj})
        outputs.append(call(generate_candidates, v.position, np.array(v.half_size), v.yaw, v.shape))
    return {"outputs": outputs}


def record_synthesis_feasible(is_feasible, inputs: Inputs) -> dict:
    """is_feasible's verdict on each hidden grasp."""
    return {"outputs": [call(is_feasible, build_variant(variant_from(case)), _grasp(case["grasp"]))
                        for case in inputs.cases["feasibility"]]}


def record_synthesis_ranking(rank_grasps, inputs: Inputs) -> dict:
    """rank_grasps's ordering of the reference candidates (staged as data) of each hidden object."""
    outputs = []
    for obj, candidates in zip(inputs.cases["synthesis"], json.loads(inputs.read(RANKING_FILE)), strict=True):
        v = variant_from({"variant": obj})
        outputs.append(call(rank_grasps, build_variant(v), [_grasp(g) for g in candidates], v.position,
                            np.array(v.half_size), v.yaw, v.shape))
    return {"outputs": outputs}


def record_perception(estimate_object_pose, inputs: Inputs) -> dict:
    """estimate_object_pose on the top camera's images of each hidden box, with a decoy model and data."""
    images = inputs.arrays(PERCEPTION_FILE)
    outputs = []
    for k, decoy in enumerate(inputs.cases["perception_decoys"]):
        model, data = scene(decoy)
        outputs.append(call(estimate_object_pose, model, data, images[f"depth_{k}"], images[f"segmentation_{k}"],
                            CAMERA, model.geom("target_object_geom").id))
    return {"outputs": outputs}


def _on_states(fn, states: list) -> dict:
    """``fn(model, data, object_body_id)`` on the scene of each state case."""
    outputs = []
    for case in states:
        model, data = scene(case)
        outputs.append(call(fn, model, data, model.body("target_object").id))
    return {"outputs": outputs}


def record_closure_contacts(grasp_contacts, inputs: Inputs) -> dict:
    """grasp_contacts on each hidden held object."""
    return _on_states(grasp_contacts, inputs.cases["closure"]["contacts"])


def record_closure_cone(friction_cone, inputs: Inputs) -> dict:
    """friction_cone on each hidden normal, friction and edge count."""
    return {"outputs": [call(friction_cone, np.array(c["normal"]), c["mu"], c["m"])
                        for c in inputs.cases["closure"]["cones"]]}


def record_closure_wrenches(contact_wrenches, inputs: Inputs) -> dict:
    """contact_wrenches on each hidden contact set."""
    return {"outputs": [call(contact_wrenches, [_contact(c) for c in w["contacts"]], np.array(w["center"]),
                             m=w["m"], length=w["length"]) for w in inputs.cases["closure"]["wrenches"]]}


def record_closure(closure, inputs: Inputs, *, key: str) -> dict:
    """closure on each hidden wrench set of ``cases['closure'][key]``."""
    return {"outputs": [call(closure, np.array(w, dtype=float).reshape(-1, 6)) for w in inputs.cases["closure"][key]]}


def record_reactive_slip(slip_speed, inputs: Inputs) -> dict:
    """slip_speed on each hidden moving state."""
    return _on_states(slip_speed, inputs.cases["reactive"]["slip"])


def record_reactive_picks(reactive_pick, inputs: Inputs, *, key: str) -> dict:
    """Traces of reactive_pick with the course's controller on ``cases['reactive'][key]``, each with a 1 s hold."""
    controller_cls = inputs.definition(CONTROLLER_FILE, "GripperController")
    return record_picks(reactive_pick, controller_cls, inputs.cases["reactive"][key])
