"""Evidence recording: runs student code on given inputs and writes down what it did.

This module is the only grading code a student's kernel ever sees. It holds no answers, no
thresholds and no secret: it takes plain hidden inputs (``cases``) and returns plain evidence,
which :mod:`autograder.judge` scores in a process that never runs student code.

Evidence format (JSON-compatible dicts, documented in ``docs/evidence.md``):

- a **call record** ``{"ok": true, "value": ...}`` or ``{"ok": false, "error": "Type: message"}``;
- a **trace** of a physical test: ``initial`` (the full ``mjSTATE_INTEGRATION`` state the test
  started from), ``ctrl`` (one list of actuator commands per simulation step, in order) and
  ``checkpoints`` (after each student call: the step count, the state, and the call record).

The judge replays a trace from its initial state in a fresh model and data; physics that was
not caused by the logged commands does not replay, and scores nothing.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
from pathlib import Path

import mujoco
import numpy as np

from grasplab.variants import SceneVariant, build_variant

STATE = mujoco.mjtState.mjSTATE_INTEGRATION
HOLD_S = 1.0  # s the harness keeps simulating after execute_pick returns
CONTROL_SETTLE_STEPS = 250  # steps after each jaw command, for commands that only set targets
FORCE_SETTLE_STEPS = 300


def variant_from(case: dict) -> SceneVariant:
    """The SceneVariant of a case's ``variant`` entry."""
    v = case["variant"]
    return SceneVariant(tuple(v["xy"]), tuple(v["half_size"]), float(v["mass"]), float(v["friction"]),
                        str(v.get("shape", "box")), float(v.get("yaw", 0.0)))


def get_state(model: mujoco.MjModel, data: mujoco.MjData) -> list[float]:
    """The full integration state of ``data`` as a list of floats."""
    state = np.empty(mujoco.mj_stateSize(model, STATE))
    mujoco.mj_getState(model, data, state, STATE)
    return state.tolist()


def set_state(model: mujoco.MjModel, data: mujoco.MjData, state: list[float]) -> None:
    """Restore a state made by :func:`get_state`, then run ``mj_forward``."""
    mujoco.mj_setState(model, data, np.asarray(state, dtype=float), STATE)
    mujoco.mj_forward(model, data)


def _plain(value):
    """``value`` as JSON types: floats, lists, dicts, str, bool, None (numbers via float())."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return int(value)
    return float(value)


def call(fn, *args, **kwargs) -> dict:
    """Call student code; return a call record with its plain result or its error.

    Student output to stdout and stderr is dropped, so that a passing test cell stays silent.
    """
    sink = io.StringIO()
    try:
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
            value = fn(*args, **kwargs)
        return {"ok": True, "value": _plain(value)}
    except Exception as exc:  # noqa: BLE001 - the student's error is the evidence
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}"[:500]}


class Recorder:
    """Logs the commands of every simulation step of one ``(model, data)``, whoever steps it.

    MuJoCo calls the control callback once per step (and once per ``mj_forward``); the last
    commands seen at each simulation time are the ones that step used.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        self.trace = {"initial": get_state(model, data), "ctrl": [], "checkpoints": []}
        self._times: list[float] = []
        self._previous = None

    def _callback(self, model, data) -> None:
        if data._address != self.data._address:
            return
        if self._times and self._times[-1] == data.time:
            self.trace["ctrl"][-1] = data.ctrl.tolist()
        else:
            self._times.append(float(data.time))
            self.trace["ctrl"].append(data.ctrl.tolist())

    def checkpoint(self, record: dict | None = None, **extra) -> None:
        """Note the state now, after a student call described by ``record``."""
        steps = int(round((self.data.time - self.trace["initial"][0]) / self.model.opt.timestep))
        self.trace["checkpoints"].append({"steps": steps, "state": get_state(self.model, self.data),
                                          "call": record, **extra})

    def step(self, n: int) -> None:
        """Simulate ``n`` steps with the commands as they are (the harness's own waiting)."""
        mujoco.mj_step(self.model, self.data, nstep=n)

    def __enter__(self) -> Recorder:
        self._previous = mujoco.get_mjcb_control()
        mujoco.set_mjcb_control(self._callback)
        return self

    def __exit__(self, *exc) -> None:
        mujoco.set_mjcb_control(self._previous)
        # A step whose time is still current has not happened: drop its pending entry.
        steps = int(round((self.data.time - self.trace["initial"][0]) / self.model.opt.timestep))
        del self.trace["ctrl"][steps:]


def scene(case: dict) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Model and data of a case: its variant, started from its ``state`` if it has one."""
    model = build_variant(variant_from(case))
    data = mujoco.MjData(model)
    if case.get("state") is not None:
        set_state(model, data, case["state"])
    else:
        mujoco.mj_forward(model, data)
    return model, data


# -- recorders, one per kind of test ---------------------------------------------------------


def record_pose(generate_top_grasp, cases: dict) -> dict:
    """Outputs of ``generate_top_grasp`` on the hidden boxes."""
    outputs = []
    for case in cases["pose"]:
        outputs.append(call(generate_top_grasp, np.array(case["position"]), np.array(case["half_size"]),
                            case["gripper_height"]))
    return {"outputs": outputs}


def _make_controller(controller_cls, model, data, recorder: Recorder):
    """The student's controller, or None (with the error checkpointed) if it cannot be made."""
    sink = io.StringIO()
    try:
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
            return controller_cls(model, data)
    except Exception as exc:  # noqa: BLE001 - the student's error is the evidence
        recorder.checkpoint({"ok": False, "error": f"{type(exc).__name__}: {exc}"[:500]})
        return None


def record_control_reach(controller_cls, cases: dict) -> dict:
    """A trace of move_to_pose on the hidden targets, then on one out of reach."""
    case = cases["control_reach"]
    model, data = scene(case)
    with Recorder(model, data) as rec:
        controller = _make_controller(controller_cls, model, data, rec)
        if controller is not None:
            for target in [*case["targets"], case["far"]]:
                rec.checkpoint(call(controller.move_to_pose, np.array(target), n_steps=case["n_steps"]))
    return {"trace": rec.trace}


def record_control_width(controller_cls, cases: dict) -> dict:
    """A trace of the jaw commands, with what get_width() reported after each."""
    case = cases["control_width"]
    model, data = scene(case)
    with Recorder(model, data) as rec:
        controller = _make_controller(controller_cls, model, data, rec)
        if controller is not None:
            for method, width in case["commands"]:
                record = call(getattr(controller, method), width)
                rec.step(CONTROL_SETTLE_STEPS)
                rec.checkpoint(record, reported=call(controller.get_width))
    return {"trace": rec.trace}


def record_control_force(controller_cls, cases: dict) -> dict:
    """Traces of close_gripper(force) around hidden boxes."""
    traces = []
    for case in cases["control_force"]:
        model, data = scene(case)
        with Recorder(model, data) as rec:
            controller = _make_controller(controller_cls, model, data, rec)
            if controller is not None:
                record = call(controller.close_gripper, force=case["force"])
                rec.step(FORCE_SETTLE_STEPS)
                rec.checkpoint(record)
        traces.append(rec.trace)
    return {"traces": traces}


def record_pick(execute_pick, controller_cls, cases: dict) -> dict:
    """Traces of execute_pick with the given controller and poses, plus a 1 s hold."""
    traces = []
    for case in cases["pick"]:
        model, data = scene(case)
        with Recorder(model, data) as rec:
            sink = io.StringIO()
            with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
                controller = controller_cls(model, data)
            rec.checkpoint(call(execute_pick, controller, np.array(case["pre"]), np.array(case["grasp"])))
            rec.step(int(round(HOLD_S / model.opt.timestep)))
            rec.checkpoint(None)
        traces.append(rec.trace)
    return {"traces": traces}


def record_metrics(evaluate_grasp_quality, cases: dict) -> dict:
    """Outputs of evaluate_grasp_quality on the hidden contact states."""
    outputs = []
    for case in cases["metrics"]:
        model, data = scene(case)
        outputs.append(call(evaluate_grasp_quality, model, data, model.body("target_object").id))
    return {"outputs": outputs}


# -- inside a sandboxed kernel ---------------------------------------------------------------

_DONE: dict[str, dict] = {}


def _kind(grade_id: str) -> str:
    if grade_id.startswith(("pose_", "pick_", "metrics_")):
        return grade_id.split("_")[0]
    return grade_id


def record(grade_id: str, fn) -> None:
    """Record the evidence of one graded cell into ``$GRASPLAB_EVIDENCE_DIR/<grade_id>.json``.

    The hidden inputs come from ``$GRASPLAB_HARNESS_DIR/cases.json``.

    Cells of one criterion that share a run (all pose, pick or metrics cells) run it once.
    """
    base = Path(os.environ["GRASPLAB_HARNESS_DIR"])
    cases = json.loads((base / "cases.json").read_text(encoding="utf-8"))
    kind = _kind(grade_id)
    if kind not in _DONE:
        if kind == "pick":
            namespace: dict = {}
            exec((base / "pick_controller.py").read_text(encoding="utf-8"), namespace)  # staged by the grader
            _DONE[kind] = record_pick(fn, namespace["GripperController"], cases)
        else:
            _DONE[kind] = globals()[f"record_{kind}"](fn, cases)
    out = Path(os.environ["GRASPLAB_EVIDENCE_DIR"]) / f"{grade_id}.json"
    out.write_text(json.dumps(_DONE[kind]), encoding="utf-8")
