"""Recording evidence inside the student's kernel: the primitives every assignment's recorders share.

This module, :mod:`autograder.core.kernel` and one assignment's ``recorders`` module are the only
grading code a student's kernel ever sees (see :func:`autograder.engine.runner.stage_harness`).
They hold no answers, no thresholds and no secret: they take plain inputs, computed by the
trusted side, and return plain evidence, which the assignment's judges score in a process that
never runs student code. They import nothing but numpy, mujoco and ``grasplab``.

Evidence format (JSON-compatible dicts, documented in ``docs/evidence.md``):

- a **call record** ``{"ok": true, "value": ...}`` or ``{"ok": false, "error": "Type: message"}``, the latter
  with ``"where": [file name, line]`` of the innermost notebook cell the error passed through, when there is one;
- a **trace** of a physical test: ``initial`` (the full ``mjSTATE_INTEGRATION`` state the test
  started from), ``ctrl`` (one list of actuator commands per simulation step, in order) and
  ``checkpoints`` (after each student call: the step count, the state, and the call record).

The judge replays a trace from its initial state in a fresh model and data; physics that was
not caused by the logged commands does not replay, and scores nothing.
"""

from __future__ import annotations

import contextlib
import inspect
import io
import json
from pathlib import Path

import mujoco
import numpy as np

from grasplab.variants import SceneVariant, build_variant

STATE = mujoco.mjtState.mjSTATE_INTEGRATION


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


def _cell_line(tb) -> list | None:
    """[file name, line] of the innermost frame of traceback ``tb`` that runs a notebook cell's code (IPython names
    it ``<tmp>/ipykernel_<pid>/<hash of the cell>.py``), or None."""
    found = None
    while tb is not None:
        path = Path(tb.tb_frame.f_code.co_filename)
        if path.parent.name.startswith("ipykernel_"):
            found = [path.name, int(tb.tb_lineno)]
        tb = tb.tb_next
    return found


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
        record = {"ok": False, "error": f"{type(exc).__name__}: {exc}"[:500]}
        where = _cell_line(exc.__traceback__)
        return {**record, "where": where} if where else record


# MuJoCo's own functions, from the modules that define them: a copy of this module loaded after the hooks
# are in place (a graded call loads the recording code afresh) must not take the hooks for them.
_REAL = {"set": getattr(mujoco, "_callbacks", mujoco).set_mjcb_control,
         "get": getattr(mujoco, "_callbacks", mujoco).get_mjcb_control,
         "step2": getattr(mujoco, "_functions", mujoco).mj_step2}
# The recorders now logging, innermost last. Kept on the mujoco module, so that a hook a student took
# by name (``from mujoco import mj_step2``) before the recording code was loaded afresh logs too.
_ACTIVE: list[Recorder] = mujoco.__dict__.setdefault("_grasplab_recorders", [])


class Recorder:
    """Logs the commands of every simulation step of one ``(model, data)``, whoever steps it.

    A step's commands are read where the step uses them: in the control callback, which MuJoCo
    calls inside ``mj_step`` (once per step, ``nstep`` included) and ``mj_forward``, and right
    before ``mj_step2``, whose step ``mj_step1`` began (see :func:`install_step_hooks`); the last
    commands seen at each simulation time are the ones that step used. A control callback the
    student sets, before or during the recording, keeps running: it is chained before the log.

    ``mujoco.rollout.rollout`` on the recorded data (one data, one or more rollouts) is a step
    boundary too: the steps of its last rollout are logged when it returns, as the data is left
    there, provided that rollout started from the state the data was in and its controls are
    actuator commands (see :func:`_rollout`).

    The grader's own phases (:meth:`wait`) are not logged: the judge simulates them itself from
    the replayed state, with the commands the student's code left in ``ctrl``.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        self.trace = {"initial": get_state(model, data), "ctrl": [], "checkpoints": []}
        self._times: list[float] = []
        self._chained = None
        self._waited = 0  # steps of the grader's own phases so far
        self._paused = False
        self._muted = False  # inside mujoco.rollout, whose steps are logged when it returns

    def _student_steps(self) -> int:
        elapsed = int(round((self.data.time - self.trace["initial"][0]) / self.model.opt.timestep))
        return elapsed - self._waited

    def note(self, data: mujoco.MjData) -> None:
        """Log the commands that the step starting now will use (called at every step boundary)."""
        if self._paused or self._muted or data._address != self.data._address:
            return
        if self._times and self._times[-1] == data.time:
            self.trace["ctrl"][-1] = data.ctrl.tolist()
        else:
            self._times.append(float(data.time))
            self.trace["ctrl"].append(data.ctrl.tolist())

    def _callback(self, model, data) -> None:
        if self._paused:
            return  # the grader's phase: the commands stay as the student left them
        if self._chained is not None:
            self._chained(model, data)
        self.note(data)

    def rolled(self, start: np.ndarray, rows: np.ndarray | None) -> None:
        """Log the ``rows`` of commands (nstep, nu) of a rollout that started from the FULLPHYSICS state ``start``
        and left the data at its end. Nothing is logged (and the replay will disagree) unless it started from the
        state the data was in."""
        if rows is None or not np.array_equal(start, self._rollout_start):
            return
        dt, t0 = self.model.opt.timestep, float(start[0])
        for t, row in enumerate(rows):
            self._times.append(t0 + t * dt)
            self.trace["ctrl"].append(np.asarray(row, dtype=float).tolist())

    def _drop_pending(self) -> None:
        # A logged step whose time is still current has not happened (an mj_forward, or a step1 alone).
        del self.trace["ctrl"][self._student_steps():]
        del self._times[self._student_steps():]

    def checkpoint(self, record: dict | None = None, **extra) -> None:
        """Note the state now (with the commands left in ``ctrl``), after a student call described by ``record``."""
        self.trace["checkpoints"].append({"steps": self._student_steps(), "state": get_state(self.model, self.data),
                                          "call": record, **extra})

    def wait(self, n: int) -> None:
        """The grader's phase: simulate ``n`` steps with the commands as the student left them, unlogged."""
        self._drop_pending()
        self._paused = True
        try:
            mujoco.mj_step(self.model, self.data, nstep=n)
        finally:
            self._paused = False
            self._waited += n

    def __enter__(self) -> Recorder:
        install_step_hooks()
        self._chained = _REAL["get"]()
        _ACTIVE.append(self)
        _REAL["set"](self._callback)
        return self

    def __exit__(self, *exc) -> None:
        _ACTIVE.remove(self)
        _REAL["set"](self._chained)
        self._drop_pending()


def _set_mjcb_control(callback) -> None:
    """``mujoco.set_mjcb_control`` while recording: the student's callback is chained, the log stays."""
    if _ACTIVE:
        _ACTIVE[-1]._chained = callback
    else:
        _REAL["set"](callback)


def _get_mjcb_control():
    return _ACTIVE[-1]._chained if _ACTIVE else _REAL["get"]()


def _mj_step2(m, d) -> None:
    for recorder in _ACTIVE:
        recorder.note(d)
    _REAL["step2"](m, d)


FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


def _rollout_rows(model, initial_state, control, control_spec, nstep, ctrl) -> tuple[np.ndarray, np.ndarray | None]:
    """(start state, commands of each step) of the last rollout of a ``mujoco.rollout.rollout`` call; the
    commands are None when they are not plain actuator commands."""
    start = np.asarray(initial_state, dtype=float)
    start = start.reshape(-1, start.shape[-1])[-1]
    if control is None:
        return start, (np.tile(ctrl, (int(nstep), 1)) if nstep else None)
    if int(control_spec) != int(mujoco.mjtState.mjSTATE_CTRL):
        return start, None
    rows = np.asarray(control, dtype=float)
    rows = rows.reshape(-1, rows.shape[-2], rows.shape[-1])[-1] if rows.ndim >= 2 else None
    return start, (None if rows is None or rows.shape[1] != model.nu else rows)


def _rollout(model, data, initial_state, control=None, *args, **kwargs):
    """``mujoco.rollout.rollout`` while recording: its steps on a recorded data are logged as they were taken."""
    recorders = [r for r in _ACTIVE if isinstance(data, mujoco.MjData) and data._address == r.data._address]
    if not recorders:
        return _REAL["rollout"](model, data, initial_state, control, *args, **kwargs)
    ctrl = data.ctrl.copy()
    for recorder in recorders:
        recorder._drop_pending()
        recorder._rollout_start = np.empty(mujoco.mj_stateSize(model, FULL))
        mujoco.mj_getState(model, data, recorder._rollout_start, FULL)
        recorder._muted = True
    try:
        result = _REAL["rollout"](model, data, initial_state, control, *args, **kwargs)
    finally:
        for recorder in recorders:
            recorder._muted = False
    spec = kwargs.get("control_spec", args[0] if args else mujoco.mjtState.mjSTATE_CTRL)
    start, rows = _rollout_rows(model, initial_state, control, spec, kwargs.get("nstep"), ctrl)
    for recorder in recorders:
        recorder.rolled(start, rows)
    return result


def install_step_hooks() -> None:
    """Make ``mujoco.mj_step2`` a step boundary and chain students' control callbacks (idempotent).

    Staged into the sandbox as ``sitecustomize``, so it runs before any student code imports mujoco's
    functions by name.
    """
    mujoco.set_mjcb_control = _set_mjcb_control
    mujoco.get_mjcb_control = _get_mjcb_control
    mujoco.mj_step2 = _mj_step2
    try:
        from mujoco import rollout
    except ImportError:  # a MuJoCo without rollout
        return
    if "rollout" not in _REAL:
        _REAL["rollout"] = getattr(rollout, "_grasplab_real_rollout", rollout.rollout)
    rollout._grasplab_real_rollout = _REAL["rollout"]
    rollout.rollout = _rollout


def scene(case: dict) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Model and data of a case: its variant, started from its ``state`` if it has one.

    A control callback left set (by a student's earlier cell, say) is put aside meanwhile: MuJoCo
    would call it while it compiles the model, and the case's start must not depend on it.
    """
    previous = _REAL["get"]()
    _REAL["set"](None)
    try:
        model = build_variant(variant_from(case))
        data = mujoco.MjData(model)
        if case.get("state") is not None:
            set_state(model, data, case["state"])
        else:
            mujoco.mj_forward(model, data)
    finally:
        _REAL["set"](previous)
    return model, data




def quietly(fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` with its prints dropped (a passing test cell stays silent)."""
    sink = io.StringIO()
    with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
        return fn(*args, **kwargs)


class Inputs:
    """What the trusted side hands the recorders of one student: the cases and named data files.

    Args:
        cases: the hidden inputs, as JSON types.
        folder: where the other files lie (the sandbox's read-only harness folder), or None.
        files: name -> bytes, for files held in memory instead.
    """

    def __init__(self, cases: dict, folder: Path | None = None, files: dict[str, bytes] | None = None) -> None:
        self.cases, self._folder, self._files = cases, folder, dict(files or {})

    @classmethod
    def from_folder(cls, folder: Path) -> Inputs:
        """The inputs staged in ``folder`` (its ``cases.json`` and the files beside it)."""
        return cls(json.loads((folder / "cases.json").read_text(encoding="utf-8")), folder)

    def read(self, name: str) -> bytes:
        """The bytes of the staged file ``name``; FileNotFoundError if the grader did not stage it (yet)."""
        if name in self._files:
            return self._files[name]
        if self._folder is None:
            raise FileNotFoundError(name)
        return (self._folder / name).read_bytes()

    def has(self, name: str) -> bool:
        """Whether the grader staged the file ``name``."""
        try:
            self.read(name)
        except FileNotFoundError:
            return False
        return True

    def arrays(self, name: str) -> dict[str, np.ndarray]:
        """The arrays of the staged ``.npz`` file ``name``."""
        with np.load(io.BytesIO(self.read(name)), allow_pickle=False) as archive:
            return {key: archive[key] for key in archive.files}

    def definition(self, name: str, symbol: str):
        """``symbol`` as defined by the staged Python source ``name`` (e.g. the course's controller)."""
        namespace: dict = {"__name__": f"staged_{Path(name).stem}"}
        exec(compile(self.read(name).decode("utf-8"), name, "exec"), namespace)  # code the grader staged
        return namespace[symbol]


def _takes(fn, name: str) -> bool:
    """Whether ``fn`` has a parameter called ``name`` (False when its signature cannot be read)."""
    try:
        return name in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


def record_picks(pick, controller_cls, cases: list) -> dict:
    """Traces of ``pick(controller, pre, grasp)`` on each case with a fresh ``controller_cls``.

    A case that holds its planned ``width`` passes it as ``gripper_width=`` to a pick that takes
    that parameter; a pick written to the handout's four parameters is called without it.
    The 1 s hold that follows is the grader's phase: the judge simulates it from the replayed state.
    """
    traces = []
    for case in cases:
        model, data = scene(case)
        extra = {"gripper_width": case["width"]} if "width" in case and _takes(pick, "gripper_width") else {}
        with Recorder(model, data) as rec:
            controller = quietly(controller_cls, model, data)
            rec.checkpoint(call(pick, controller, np.array(case["pre"]), np.array(case["grasp"]), **extra))
        traces.append(rec.trace)
    return {"traces": traces}
