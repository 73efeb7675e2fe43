"""Evidence recording for the extensions: runs student code on hidden inputs and writes down what it did.

The same contract as :mod:`autograder.harness`: no answers, thresholds or secret here, only
plain inputs in and plain evidence out (call records and traces), for :mod:`autograder.ext_judge`
to score. Physical tests (the reactive picks) are traces of every step's actuator commands,
which the judge replays.
"""

from __future__ import annotations

import contextlib
import io

import numpy as np

from autograder import perception, reference_ext
from autograder.harness import HOLD_S, Recorder, call, scene, variant_from
from grasplab.grasps import Contact, Grasp
from grasplab.variants import build_variant


def _grasp(d: dict) -> Grasp:
    return Grasp(np.array(d["pre_grasp"]), np.array(d["grasp"]), float(d["width"]), str(d["approach"]))


def _contact(d: dict) -> Contact:
    return Contact(np.array(d["position"]), np.array(d["normal"]), float(d["mu"]))


def record_synthesis_candidates(generate_candidates, cases: dict) -> dict:
    """What generate_candidates returns for each hidden object."""
    outputs = []
    for obj in cases["synthesis"]:
        v = variant_from({"variant": obj})
        outputs.append(call(generate_candidates, v.position, np.array(v.half_size), v.yaw, v.shape))
    return {"outputs": outputs}


def record_synthesis_feasible(is_feasible, cases: dict) -> dict:
    """is_feasible's verdict on each hidden grasp."""
    return {"outputs": [call(is_feasible, build_variant(variant_from(case)), _grasp(case["grasp"]))
                        for case in cases["feasibility"]]}


def record_synthesis_ranking(rank_grasps, cases: dict) -> dict:
    """rank_grasps's ordering of the reference candidates of each hidden object."""
    outputs = []
    for obj in cases["synthesis"]:
        v = variant_from({"variant": obj})
        candidates = reference_ext.generate_candidates(v.position, v.half_size, v.yaw, v.shape)
        outputs.append(call(rank_grasps, build_variant(v), candidates, v.position, np.array(v.half_size), v.yaw,
                            v.shape))
    return {"outputs": outputs}


def record_perception(estimate_object_pose, cases: dict) -> dict:
    """estimate_object_pose on the top camera's images of each hidden box, with a decoy model and data."""
    outputs = []
    for obj in cases["perception"]:
        variant = variant_from({"variant": obj})
        view = perception.observe(variant)
        model, data = perception.decoy(variant)
        outputs.append(call(estimate_object_pose, model, data, view.depth, view.segmentation,
                            perception.CAMERA, model.geom("target_object_geom").id))
    return {"outputs": outputs}


def _on_states(fn, states: list) -> dict:
    """``fn(model, data, object_body_id)`` on the scene of each state case."""
    outputs = []
    for case in states:
        model, data = scene(case)
        outputs.append(call(fn, model, data, model.body("target_object").id))
    return {"outputs": outputs}


def record_closure_contacts(grasp_contacts, cases: dict) -> dict:
    """grasp_contacts on each hidden held object."""
    return _on_states(grasp_contacts, cases["closure"]["contacts"])


def record_closure_cone(friction_cone, cases: dict) -> dict:
    """friction_cone on each hidden normal, friction and edge count."""
    return {"outputs": [call(friction_cone, np.array(c["normal"]), c["mu"], c["m"])
                        for c in cases["closure"]["cones"]]}


def record_closure_wrenches(contact_wrenches, cases: dict) -> dict:
    """contact_wrenches on each hidden contact set."""
    return {"outputs": [call(contact_wrenches, [_contact(c) for c in w["contacts"]], np.array(w["center"]),
                             m=w["m"], length=w["length"]) for w in cases["closure"]["wrenches"]]}


def record_closure(closure, cases: dict, key: str) -> dict:
    """closure on each hidden wrench set of ``cases['closure'][key]``."""
    return {"outputs": [call(closure, np.array(w, dtype=float).reshape(-1, 6)) for w in cases["closure"][key]]}


def record_reactive_slip(slip_speed, cases: dict) -> dict:
    """slip_speed on each hidden moving state."""
    return _on_states(slip_speed, cases["reactive"]["slip"])


def record_reactive_picks(reactive_pick, controller_cls, cases: dict, key: str) -> dict:
    """Traces of reactive_pick on the pick cases of ``cases['reactive'][key]``, then a 1 s hold."""
    traces = []
    for case in cases["reactive"][key]:
        model, data = scene(case)
        with Recorder(model, data) as rec:
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
                controller = controller_cls(model, data)
            rec.checkpoint(call(reactive_pick, controller, np.array(case["pre"]), np.array(case["grasp"])))
            rec.step(int(round(HOLD_S / model.opt.timestep)))
            rec.checkpoint(None)
        traces.append(rec.trace)
    return {"traces": traces}


