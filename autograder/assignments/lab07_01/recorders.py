"""What the graded cells of Lab 07-01 record in the student's kernel: one recorder per kind of test.

Each recorder takes the student's function and the :class:`~autograder.core.recording.Inputs`
of their hidden cases and returns plain evidence (call records and traces); the judges in
:mod:`autograder.assignments.lab07_01.judges` score it outside the kernel. Staged into the
sandbox: it imports only the shared recording primitives, numpy and ``grasplab``.
"""

from __future__ import annotations

import numpy as np

from autograder.core.recording import Inputs, Recorder, call, quietly, record_picks, scene

CONTROL_SETTLE_STEPS = 250  # grader's steps after each jaw command, before get_width() is asked
FORCE_SETTLE_STEPS = 300  # grader's steps after close_gripper, before the pad forces are measured (judge only)
CONTROLLER_FILE = "pick_controller.py"  # the course's controller, staged before the first pick cell


def record_pose(generate_top_grasp, inputs: Inputs) -> dict:
    """Outputs of ``generate_top_grasp`` on the hidden boxes."""
    return {"outputs": [call(generate_top_grasp, np.array(case["position"]), np.array(case["half_size"]),
                             case["gripper_height"]) for case in inputs.cases["pose"]]}


def _make_controller(controller_cls, model, data, recorder: Recorder):
    """The student's controller, or None (with the error checkpointed) if it cannot be made."""
    try:
        return quietly(controller_cls, model, data)
    except Exception as exc:  # noqa: BLE001 - the student's error is the evidence
        recorder.checkpoint({"ok": False, "error": f"{type(exc).__name__}: {exc}"[:500]})
        return None


def record_control_reach(controller_cls, inputs: Inputs) -> dict:
    """A trace of move_to_pose on the hidden targets, then on one out of reach."""
    case = inputs.cases["control_reach"]
    model, data = scene(case)
    with Recorder(model, data) as rec:
        controller = _make_controller(controller_cls, model, data, rec)
        if controller is not None:
            for target in [*case["targets"], case["far"]]:
                rec.checkpoint(call(controller.move_to_pose, np.array(target), n_steps=case["n_steps"]))
    return {"trace": rec.trace}


def record_control_width(controller_cls, inputs: Inputs) -> dict:
    """A trace of the jaw commands, each followed by the grader's settle and what get_width() then reported."""
    case = inputs.cases["control_width"]
    model, data = scene(case)
    with Recorder(model, data) as rec:
        controller = _make_controller(controller_cls, model, data, rec)
        if controller is not None:
            for method, width in case["commands"]:
                rec.checkpoint(call(getattr(controller, method), width))
                rec.wait(CONTROL_SETTLE_STEPS)
                rec.checkpoint(call(controller.get_width))
    return {"trace": rec.trace}


def record_control_force(controller_cls, inputs: Inputs) -> dict:
    """Traces of close_gripper(force) around hidden boxes (the judge simulates the settle that follows)."""
    traces = []
    for case in inputs.cases["control_force"]:
        model, data = scene(case)
        with Recorder(model, data) as rec:
            controller = _make_controller(controller_cls, model, data, rec)
            if controller is not None:
                rec.checkpoint(call(controller.close_gripper, force=case["force"]))
        traces.append(rec.trace)
    return {"traces": traces}


def record_pick(execute_pick, inputs: Inputs, controller_cls=None) -> dict:
    """Traces of execute_pick on the hidden picks, with the student's own ``controller_cls`` unless the grader
    staged the course's controller (it does so only when the student's Gripper Control checks did not all pass)."""
    if inputs.has(CONTROLLER_FILE):
        controller_cls = inputs.definition(CONTROLLER_FILE, "GripperController")
    if controller_cls is None:
        return {"traces": [], "error": "GripperController is not defined"}
    return record_picks(execute_pick, controller_cls, inputs.cases["pick"])


def record_metrics(evaluate_grasp_quality, inputs: Inputs) -> dict:
    """Outputs of evaluate_grasp_quality on the hidden contact states."""
    outputs = []
    for case in inputs.cases["metrics"]:
        model, data = scene(case)
        outputs.append(call(evaluate_grasp_quality, model, data, model.body("target_object").id))
    return {"outputs": outputs}
