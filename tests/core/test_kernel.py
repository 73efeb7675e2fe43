"""autograder.core.kernel: the graded call inside the kernel (recorded once per run, in a forked child, with the
recording code loaded afresh from the harness folder) and how it finds the processes it stops.

These tests run its parts in the test process, with fakes in place of fork and the channel; a real graded call in a
sandbox is tested in tests/engine/test_channel.py, tests/engine/test_sandbox.py and tests/e2e/.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import types
from pathlib import Path

import pytest

from autograder.core import kernel
from autograder.core.recording import Inputs

PLAN = {"recorders": "toy_recorders", "cells": {
    "pose_a": {"recorder": "record_pose", "run": "pose_a", "options": {"n": 3}, "function": "plan", "extra": []},
    "pose_b": {"recorder": "record_pose", "run": "pose_a", "options": {"n": 3}, "function": "plan", "extra": []},
    "pick_c": {"recorder": "record_pick", "run": None, "options": {}, "function": "pick", "extra": ["Controller"]}}}


def _recorders(calls: list) -> types.SimpleNamespace:
    def record_pose(fn, inputs, **options):
        calls.append(("record_pose", fn, options))
        return {"outputs": [fn()], "n": options["n"]}

    def record_pick(fn, inputs, *extra, **options):
        calls.append(("record_pick", fn, extra))
        return {"traces": [], "extra": [e.__name__ for e in extra]}

    return types.SimpleNamespace(record_pose=record_pose, record_pick=record_pick)


def _plan() -> int:
    return 7


class Controller:
    pass


# --- run_recorder ----------------------------------------------------------------------------------------------


def test_run_recorder_records_each_run_once_with_its_options():
    """Do two cells of one run share one recording, made by their recorder with the plan's options, while a cell
    whose run is None is its own run and gets its extra names passed on?"""
    calls, done = [], {}
    recorders = _recorders(calls)
    inputs = Inputs({})
    first = kernel.run_recorder(PLAN, "pose_a", _plan, inputs, done, recorders=recorders)
    again = kernel.run_recorder(PLAN, "pose_b", _plan, inputs, done, recorders=recorders)
    assert first is again and first == {"outputs": [7], "n": 3}
    pick = kernel.run_recorder(PLAN, "pick_c", _plan, inputs, done, Controller, recorders=recorders)
    assert pick == {"traces": [], "extra": ["Controller"]}
    assert calls == [("record_pose", _plan, {"n": 3}), ("record_pick", _plan, (Controller,))]
    assert sorted(done) == ["pick_c", "pose_a"]


def test_run_recorder_imports_the_plans_recorders_module_by_name(monkeypatch):
    """Without a recorders module given, does run_recorder use the module the plan names?"""
    calls = []
    module = types.ModuleType("toy_recorders")
    module.__dict__.update(vars(_recorders(calls)))
    monkeypatch.setitem(sys.modules, "toy_recorders", module)
    assert kernel.run_recorder(PLAN, "pose_a", _plan, Inputs({}), {}) == {"outputs": [7], "n": 3}
    assert [c[0] for c in calls] == ["record_pose"]


# --- loading the recording code afresh -------------------------------------------------------------------------


def _harness(tmp_path: Path) -> Path:
    """A harness folder with a stand-in recording module and a recorders module that imports it."""
    (tmp_path / "autograder" / "core").mkdir(parents=True)
    (tmp_path / "autograder" / "core" / "recording.py").write_text("MARK = 'fresh'\n")
    (tmp_path / "toy").mkdir()
    (tmp_path / "toy" / "recorders.py").write_text("from autograder.core.recording import MARK\nSEEN = MARK\n")
    return tmp_path


def test_fresh_recorders_load_the_harness_copies_in_place_of_the_imported_ones(tmp_path, monkeypatch):
    """Does fresh_recorders put the harness folder's recording module in sys.modules before it loads the recorders
    (which therefore import that one), and return the recorders loaded from the harness file?"""
    harness = _harness(tmp_path)
    monkeypatch.setitem(sys.modules, "autograder.core.recording", sys.modules["autograder.core.recording"])
    monkeypatch.delitem(sys.modules, "toy.recorders", raising=False)
    recorders = kernel.fresh_recorders(harness, "toy.recorders")
    assert recorders.SEEN == "fresh" and recorders.__file__ == str(harness / "toy" / "recorders.py")
    assert sys.modules["toy.recorders"] is recorders
    assert sys.modules["autograder.core.recording"].__file__ == str(harness / "autograder" / "core" / "recording.py")
    monkeypatch.delitem(sys.modules, "toy.recorders")


def test_each_load_is_a_new_module_untouched_by_changes_to_the_last(tmp_path):
    """Does the loader run the file again on every load, into a new module it registers under its name, so that
    what was patched in the module it loaded before is gone?"""
    harness = _harness(tmp_path)
    modules: dict = {}
    load = kernel._make_loader(modules=modules)
    first = load(harness, "autograder.core.recording")
    first.MARK = "patched by a cell"
    second = load(harness, "autograder.core.recording")
    assert second is not first and second.MARK == "fresh"
    assert modules == {"autograder.core.recording": second}


# --- the student's names ----------------------------------------------------------------------------------------


def test_the_students_names_are_taken_from_the_notebook_as_it_is_now():
    """Are the function and extra names read from the caller's namespace (None for an extra it lacks), and the
    values passed kept when the plan names no function, or a different number of extras?"""
    cell = PLAN["cells"]["pick_c"]
    caller = {"pick": _plan}
    assert kernel._student_names(cell, print, (Controller,), caller) == (_plan, (None,))
    caller["Controller"] = int
    assert kernel._student_names(cell, print, (Controller,), caller) == (_plan, (int,))
    assert kernel._student_names(cell, print, (), caller) == (_plan, ())
    assert kernel._student_names({"function": ""}, print, (Controller,), caller) == (print, (Controller,))


# --- record: once per run, in a forked child ---------------------------------------------------------------------


def _record(tmp_path: Path, pid: int, events: list, waits: list):
    (tmp_path / "plan.json").write_text(json.dumps(PLAN))

    def wait(child, options):
        events.append(("wait", child, options))
        outcome = waits.pop(0) if waits else None
        if outcome is not None:
            raise outcome

    child = types.SimpleNamespace(_child=lambda *args: events.append(("child", *args)))

    def fresh(harness, name):
        events.append(("fresh", harness, name))
        return child

    def leave(code):
        events.append(("leave", code))

    return kernel._make_record(fork=lambda: pid, wait=wait, environ={"GRASPLAB_HARNESS_DIR": str(tmp_path)},
                               flush=(lambda: events.append("flush"),), leave=leave, fresh=fresh)


def test_record_forks_once_per_run_and_waits_for_the_child(tmp_path):
    """Does the parent flush its streams, fork, and wait for that child, once for the two cells of one run, and
    retry a wait that a signal interrupted?"""
    events: list = []
    record = _record(tmp_path, 4242, events, [InterruptedError()])
    assert record("pose_a", _plan) is None
    record("pose_b", _plan)
    assert events == ["flush", ("wait", 4242, 0), ("wait", 4242, 0)]


def test_record_returns_when_the_child_is_already_reaped(tmp_path):
    """Does a wait that finds no child (ChildProcessError) end the call instead of raising?"""
    events: list = []
    record = _record(tmp_path, 4242, events, [ChildProcessError()])
    record("pick_c", _plan, Controller)
    assert events == ["flush", ("wait", 4242, 0)]


def test_in_the_child_record_runs_the_fresh_modules_child_with_the_callers_namespace(tmp_path):
    """In the child (fork returns 0), does record load the module afresh from the harness folder, run its _child
    with the grade id, function, extras and the calling notebook's globals, and then leave?"""
    events: list = []
    record = _record(tmp_path, 0, events, [])
    record("pick_c", _plan, Controller)
    assert events[:4] == ["flush", ("fresh", tmp_path, "autograder.core.kernel"),
                          ("child", "pick_c", _plan, (Controller,), globals()), ("leave", 0)]


# --- finding and stopping the other processes ----------------------------------------------------------------------


@pytest.fixture
def sleeper():
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    yield proc
    proc.kill()
    proc.wait()


def _state(pid: int) -> str:
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]


def test_a_running_process_is_not_stopped_and_a_stopped_or_gone_one_is(sleeper):
    """Is a process with a thread running or sleeping not stopped, the same process after SIGSTOP stopped, and a
    process that has exited (a zombie, then reaped and gone) stopped too?"""
    assert kernel.stopped(os.getpid()) is False
    assert kernel.stopped(sleeper.pid) is False
    os.kill(sleeper.pid, signal.SIGSTOP)
    deadline = time.monotonic() + 10
    while _state(sleeper.pid) != "T" and time.monotonic() < deadline:
        time.sleep(0.01)
    assert kernel.stopped(sleeper.pid) is True
    os.kill(sleeper.pid, signal.SIGKILL)
    while _state(sleeper.pid) != "Z" and time.monotonic() < deadline:
        time.sleep(0.01)
    assert kernel.stopped(sleeper.pid) is True
    sleeper.wait()
    assert kernel.stopped(sleeper.pid) is True


def test_the_others_are_the_kernels_family_or_the_whole_namespace(sleeper):
    """Without a pid namespace, are the others the parent and its descendants (a child of this process among them),
    this process left out; in one, every process but init and this one?"""
    family = kernel._others(False)
    assert os.getppid() in family and sleeper.pid in family and os.getpid() not in family
    everyone = kernel._others(True)
    assert sleeper.pid in everyone and os.getpid() not in everyone and 1 not in everyone
    assert family == sorted(family)
