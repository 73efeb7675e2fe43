"""The one function a graded cell calls inside the sandboxed kernel, and how its record leaves the kernel.

An assembled graded cell is the single line ``record(grade_id, student_function, ...)``. What to
record is data the trusted side wrote into the harness folder (``plan.json``): for each graded
cell, the recorder of the assignment's ``recorders`` module, the run it belongs to (cells that
share a run record it once), and its options.

A graded call is kept apart from the rest of the student's notebook:

1. :func:`record` forks. The child is a copy of the kernel with one thread: threads that earlier
   cells started do not exist in it, and no IPython hook runs in it (it never runs a cell).
2. The child makes itself non-dumpable, so no other process of the sandbox can trace it or
   write its memory.
3. It loads the recording code afresh from the read-only harness folder, so names that earlier
   cells rebound (the recorders, the call wrapper, this module) are not the ones it uses, and it
   takes the student's functions by their names in the notebook's namespace.
4. It records, then stops every other process of the sandbox (``SIGSTOP``), and only then sends
   its record to the grader over the unix socket ``$GRASPLAB_CHANNEL``. The grader accepts a
   record only from a process it sees alone awake in the sandbox, and only while the cell that
   asked for it runs (see :mod:`autograder.engine.channel`). Nothing is left in a file.
5. It wakes the others and exits; the kernel goes on with the next cell.
"""

from __future__ import annotations

import ctypes
import importlib
import io
import json
import os
import signal
import socket
import struct
import sys
import time
import types
from pathlib import Path

from autograder.core.recording import Inputs

_EXIT, _KILL = os._exit, os.kill
PR_SET_DUMPABLE = 4
STOP_WAIT_S = 30.0
ACK_WAIT_S = 60.0


def run_recorder(plan: dict, grade_id: str, fn, inputs: Inputs, done: dict[str, dict], *extra,
                 recorders: types.ModuleType | None = None) -> dict:
    """The evidence of ``grade_id`` for the student's ``fn`` (and ``extra`` names), recorded once per run into
    ``done`` (with the assignment's ``recorders`` module, imported by name unless given)."""
    cell = plan["cells"][grade_id]
    run = cell.get("run") or grade_id
    if run not in done:
        recorders = recorders or importlib.import_module(plan["recorders"])
        done[run] = getattr(recorders, cell["recorder"])(fn, inputs, *extra, **cell.get("options", {}))
    return done[run]


def fresh_recorders(harness: Path, name: str) -> types.ModuleType:
    """The assignment's recorders module ``name``, and the recording code it imports, loaded anew from ``harness``.

    The new modules replace the old ones in ``sys.modules`` (of the child process only), so that
    what an earlier cell patched in the old ones is not used.
    """
    _LOAD(harness, "autograder.core.recording")
    return _LOAD(harness, name)


def _others(in_namespace: bool) -> list[int]:
    """The pids to stop: in the sandbox's pid namespace every process but its init and this one; without
    one (an unsandboxed run) the kernel and its other descendants."""
    me = os.getpid()
    pids = [int(p) for p in os.listdir("/proc") if p.isdigit()]
    if in_namespace:
        return [p for p in pids if p not in (1, me)]
    parents = {}
    for pid in pids:
        try:
            parents[pid] = int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
    family, grew = {os.getppid()}, True
    while grew:
        more = {p for p, parent in parents.items() if parent in family} - family
        family |= more
        grew = bool(more)
    return sorted(family - {me})


def stopped(pid: int) -> bool:
    """Whether every thread of ``pid`` is stopped, traced, a zombie or gone (read from /proc)."""
    try:
        tasks = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return True  # gone
    for tid in tasks:
        try:
            state = Path(f"/proc/{pid}/task/{tid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if state not in ("T", "t", "Z", "X"):
            return False
    return True


def _stop_others(in_namespace: bool) -> list[int]:
    """SIGSTOP every other process (see :func:`_others`) and wait until each is stopped; the pids stopped."""
    signalled: set[int] = set()
    deadline = time.monotonic() + STOP_WAIT_S
    while time.monotonic() < deadline:
        pids = set(_others(in_namespace))
        for pid in pids - signalled:
            try:
                _KILL(pid, signal.SIGSTOP)
            except OSError:
                pass
        signalled |= pids
        if all(stopped(p) for p in pids) and set(_others(in_namespace)) <= signalled:
            break
        time.sleep(0.002)
    return sorted(signalled)


def _send(channel: str, frame: bytes) -> bool:
    """Send one record to the grader; whether it was accepted."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(ACK_WAIT_S)
        sock.connect(channel)
        sock.sendall(struct.pack("!Q", len(frame)) + frame)
        return sock.recv(2) == b"ok"


def _nondumpable() -> None:
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_DUMPABLE, 0, 0, 0, 0)
    except (OSError, AttributeError):
        pass  # not Linux: nothing else is protected there either


def _student_names(cell: dict, fn, extra: tuple, caller: dict) -> tuple:
    """The student's function and extra names as the notebook's namespace holds them now."""
    fn = caller.get(cell["function"], fn) if cell.get("function") else fn
    names = cell.get("extra") or []
    if len(names) == len(extra):
        extra = tuple(caller.get(name) for name in names)
    return fn, extra


def _child(grade_id: str, fn, extra: tuple, caller: dict) -> None:
    """The graded call, in the forked child: record, stop the others, hand the record over, wake them."""
    stopped: list[int] = []
    try:
        _nondumpable()
        sys.stdout = sys.stderr = io.StringIO()  # the kernel's streams belong to threads the child has not
        base = Path(os.environ["GRASPLAB_HARNESS_DIR"])
        plan = json.loads((base / "plan.json").read_text(encoding="utf-8"))
        cell = plan["cells"][grade_id]
        recorders = fresh_recorders(base, plan["recorders"])
        inputs = sys.modules["autograder.core.recording"].Inputs.from_folder(base)
        fn, extra = _student_names(cell, fn, extra, caller)
        evidence = run_recorder(plan, grade_id, fn, inputs, {}, *extra, recorders=recorders)
        frame = json.dumps({"run": cell.get("run") or grade_id, "evidence": evidence}).encode("utf-8")
        stopped = _stop_others(os.environ.get("GRASPLAB_PID_NAMESPACE") == "1")
        _send(os.environ["GRASPLAB_CHANNEL"], frame)
    except BaseException as exc:  # noqa: BLE001 - nothing of the child may reach the kernel; no record means 0
        try:  # say why, for the course's own debugging (the grader keeps it with the refused records)
            _send(os.environ["GRASPLAB_CHANNEL"], json.dumps({"error": f"{type(exc).__name__}: {exc}"[:500]}).encode())
        except BaseException:  # noqa: BLE001
            pass
    finally:
        for pid in stopped:
            try:
                _KILL(pid, signal.SIGCONT)
            except OSError:
                pass
        _EXIT(0)


def _make_record(fork=os.fork, wait=os.waitpid, read=Path.read_text, loads=json.loads, getframe=sys._getframe,
                 environ=os.environ, flush=(sys.stdout.flush, sys.stderr.flush), path_type=Path, name=__name__,
                 leave=os._exit, fresh=None):
    """:func:`record`, holding every name it uses from the moment the kernel started (before any student code).

    Rebinding a name of this module, of ``os``, ``json`` or ``sys`` afterwards does not change what
    it calls. In the child it runs :func:`_child` of a copy of this module loaded afresh.
    """
    done: set[str] = set()

    def record(grade_id: str, fn, *extra) -> None:
        """Record the evidence of one graded cell in a forked child, which hands it to the grader."""
        base = environ["GRASPLAB_HARNESS_DIR"]
        plan = loads(read(path_type(base) / "plan.json", encoding="utf-8"))
        run = plan["cells"][grade_id].get("run") or grade_id
        if run in done:
            return
        done.add(run)
        caller = getframe(1).f_globals
        for flush_stream in flush:
            try:
                flush_stream()
            except (OSError, ValueError):
                pass
        pid = fork()
        if pid == 0:
            try:
                fresh(path_type(base), name)._child(grade_id, fn, extra, caller)
            finally:
                leave(0)  # the child never returns into the kernel's loop
        while True:
            try:
                wait(pid, 0)
                return
            except InterruptedError:
                continue
            except ChildProcessError:
                return

    return record


def _make_loader(module_type=types.ModuleType, modules=sys.modules, run=exec, build=compile,
                 read=Path.read_bytes):
    """A function that loads a staged module afresh from the harness folder, with what it uses taken now."""

    def load(harness: Path, name: str) -> types.ModuleType:
        path = harness.joinpath(*name.split(".")).with_suffix(".py")
        fresh = module_type(name)
        fresh.__file__ = str(path)
        modules[name] = fresh
        run(build(read(path), str(path), "exec"), fresh.__dict__)
        return fresh

    return load


_LOAD = _make_loader()
record = _make_record(fresh=_LOAD)
