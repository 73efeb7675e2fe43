"""What the graded cells of Lab 07-01 record in the student's kernel: one recorder per kind of test.

Each recorder takes the student's function and the :class:`~autograder.core.recording.Inputs`
of their hidden cases and returns plain evidence (call records and traces); the judges in
:mod:`autograder.assignments.lab07_01.judges` score it outside the kernel. Staged into the
sandbox: it imports only the shared recording primitives, numpy and ``grasplab``.
"""

from __future__ import annotations

import numpy as np

from autograder.core.recording import Inputs, Recorder, call, quietly, record_picks, scene

CONTROL_SETTLE_STEPS = 250  # steps after each jaw command, for commands that only set targets
FORCE_SETTLE_STEPS = 300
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
    """A trace of the jaw commands, with what get_width() reported after each."""
    case = inputs.cases["control_width"]
    model, data = scene(case)
    with Recorder(model, data) as rec:
        controller = _make_controller(controller_cls, model, data, rec)
        if controller is not None:
            for method, width in case["commands"]:
                record = call(getattr(controller, method), width)
                rec.step(CONTROL_SETTLE_STEPS)
                rec.checkpoint(record, reported=call(controller.get_width))
    return {"trace": rec.trace}


def record_control_force(controller_cls, inputs: Inputs) -> dict:
    """Traces of close_gripper(force) around hidden boxes."""
    traces = []
    for case in inputs.cases["control_force"]:
        model, data = scene(case)
        with Recorder(model, data) as rec:
            controller = _make_controller(controller_cls, model, data, rec)
            if controller is not None:
                record = call(controller.close_gripper, force=case["force"])
                rec.step(FORCE_SETTLE_STEPS)
                rec.checkpoint(record)
        traces.append(rec.trace)
    return {"traces": traces}


def record_pick(execute_pick, inputs: Inputs) -> dict:
    """Traces of execute_pick with the course's controller on the hidden picks, each with a 1 s hold."""
    controller_cls = inputs.definition(CONTROLLER_FILE, "GripperController")
    return record_picks(execute_pick, controller_cls, inputs.cases["pick"])


def record_metrics(evaluate_grasp_quality, inputs: Inputs) -> dict:
    """Outputs of evaluate_grasp_quality on the hidden contact states."""
    outputs = []
    for case in inputs.cases["metrics"]:
        model, data = scene(case)
        outputs.append(call(evaluate_grasp_quality, model, data, model.body("target_object").id))
    return {"outputs": outputs}
