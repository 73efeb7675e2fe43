"""Running one assembled notebook in a sandboxed kernel and collecting its evidence.

Before the kernel starts, the harness folder (read-only inside the sandbox) receives the
recording code (:func:`stage_harness`), the plan of the graded cells and the kernel inputs that
the trusted side computed. The grader then drives the kernel cell by cell. Right after each
graded cell runs, it accepts that cell's record over the sandbox's channel
(:mod:`autograder.engine.channel`) from the kernel's forked recording child, and keeps it ("seals"
it), so nothing the student's code does later can change it. Late files (such as the course's controller that the
pick tests hand to the student's pick) are staged only when the first cell that needs them
starts, after the evidence of the cells before it is sealed.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
from jupyter_client import AsyncKernelManager
from jupyter_client.kernelspec import KernelSpecManager
from nbclient import NotebookClient
from nbclient.exceptions import CellTimeoutError, DeadKernelError
from nbclient.util import ensure_async, run_sync

import autograder
from autograder.core import cells
from autograder.core.assignment import Assignment
from autograder.core.verdict import Verdict
from autograder.engine.channel import Channel
from autograder.engine.sandbox import Cgroup, Limits, kernel_argv, write_kernelspec

# A kernel stopped mid-cell leaves nbclient's output poller pending; asyncio would log that as an error.
logging.getLogger("asyncio").setLevel(logging.CRITICAL)


@dataclass
class RunResult:
    """What running a notebook produced.

    Attributes:
        status: 'ok', 'timeout' or 'crashed'.
        message: what went wrong, for the student ('' when nothing did).
        evidence: grade_id -> the sealed evidence of that cell (missing when it recorded none).
        notebook: the executed notebook, outputs included.
        judged: grade_id -> Verdict of the cells judged during the run (to decide what to stage).
        notes: what the student's feedback says about the run (e.g. which controller a pick was given).
        staged: name -> content of each late file that was staged into the sandbox.
        refused: grade_id -> why the record of that cell was refused unread (over the assignment's budget).
        before_staging: the cells whose evidence was sealed before the first late file was staged (every
            sealed cell when none was): nothing of the course's was within reach when they recorded.
    """

    status: str
    message: str
    evidence: dict = field(default_factory=dict)
    notebook: nbformat.NotebookNode | None = None
    judged: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    staged: dict = field(default_factory=dict)
    refused: dict = field(default_factory=dict)
    before_staging: frozenset = frozenset()


KERNEL_SIDE = ("core/recording.py", "core/kernel.py")  # of the autograder package: all the kernel may import
# Run by Python at start-up (the harness folder is first on the kernel's path), before any student code.
STEP_HOOKS = ("import autograder.core.kernel  # noqa: F401 - takes os.fork and kill before student code can\n"
              "from autograder.core.recording import install_step_hooks\n\ninstall_step_hooks()\n")


def stage_harness(assignment: Assignment, box: Path, cases: dict) -> None:
    """Write into ``box`` all the kernel may see of grading: the recording code, the plan and the inputs.

    The recording code is copied under its own package names, with empty package files, so that the
    kernel can import ``autograder.core.kernel`` and the assignment's ``recorders`` and nothing else:
    no reference, oracle, judge or case generator is in the folder. A ``sitecustomize`` installs the
    recording's step hooks (:func:`autograder.core.recording.install_step_hooks`) at start-up.
    """
    package = Path(autograder.__file__).resolve().parent
    recorders = assignment.recorders.split(".")
    files = [*KERNEL_SIDE, "/".join(recorders[1:]) + ".py"]
    for name in files:
        target = box / "autograder" / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes((package / name).read_bytes())
    for folder in {(box / "autograder" / name).parent for name in files}:
        while folder != box:
            (folder / "__init__.py").touch()
            folder = folder.parent
    (box / "sitecustomize.py").write_text(STEP_HOOKS, encoding="utf-8")
    (box / "plan.json").write_text(json.dumps(assignment.plan()), encoding="utf-8")
    inputs = assignment.kernel_inputs(cases)
    if "cases.json" not in inputs:
        raise ValueError(f"{assignment.id}: kernel_inputs must hand the kernel cases.json")
    for name, content in inputs.items():
        (box / name).write_bytes(content)


class _Client(NotebookClient):
    """nbclient with an output budget: outputs past it are dropped, with one notice."""

    def __init__(self, *args, output_budget: int, **kwargs):
        super().__init__(*args, **kwargs)
        self._budget = output_budget
        self.cut_cells: set[int] = set()

    async def _async_check_alive(self) -> None:
        # The sandboxed kernel's heartbeat is not a reliable sign of life; its process is.
        if not await ensure_async(self.km.is_alive()):
            raise DeadKernelError("Kernel died")

    def output(self, outs, msg, display_id, cell_index):
        size = len(json.dumps(msg.get("content", {}), default=str))
        self._budget -= size
        if self._budget < 0:
            self.cut_cells.add(cell_index)
            return None
        return super().output(outs, msg, display_id, cell_index)


def run_notebook(assignment: Assignment, nb: nbformat.NotebookNode, cases: dict, graded: tuple[str, ...], *,
                 limits: Limits, sandboxed: bool = True) -> RunResult:
    """Execute ``nb`` of ``assignment`` in a fresh sandboxed kernel with ``cases`` as its hidden inputs."""
    graded_set = set(graded)
    stages = {c.grade_id: c.stage for c in assignment.cells}
    decided: dict[str, bool] = {}  # late file -> staged or withheld
    staged: dict[str, bytes] = {}
    judged: dict[str, Verdict] = {}
    notes: list[str] = []
    with tempfile.TemporaryDirectory(prefix="grasplab-run-") as tmp:
        tmp_path = Path(tmp)
        work, box, channel_dir, runtime = (tmp_path / n for n in ("work", "harness", "channel", "runtime"))
        for d in (work, box, channel_dir, runtime):
            d.mkdir()
        # The kernel runs as another user: it may pass through the run folder and the channel's, and write in `work`.
        os.chmod(tmp_path, 0o711)
        os.chmod(work, 0o777)
        os.chmod(channel_dir, 0o711)
        stage_harness(assignment, box, cases)
        channel = Channel(channel_dir / "records", sandboxed=sandboxed, max_bytes=assignment.record_budget_bytes)
        cgroup = Cgroup(limits) if sandboxed else None
        argv = kernel_argv(work=work, harness=box, channel=channel.path, limits=limits, sandboxed=sandboxed,
                           cgroup=cgroup, mounts=tmp_path / "mounts")
        # The connection file and the kernel's ipc sockets live in `work`, which the sandbox binds.
        name = write_kernelspec(tmp_path / "kernels", argv)
        # An asynchronous client: a blocking one waits on output forever and never times a cell out.
        km = AsyncKernelManager(kernel_name=name, transport="ipc", ip=str(work / "kernel-ipc"),
                           connection_file=str(work / "kernel.json"))
        km.kernel_spec_manager = KernelSpecManager(kernel_dirs=[str(tmp_path / "kernels")])
        sealed: dict[str, dict] = {}
        refused: dict[str, str] = {}
        early: dict[str, frozenset] = {}  # "sealed": the cells sealed when the first late file was staged
        state = {"timed_out": False}

        runs = {c.grade_id: c.run or c.grade_id for c in assignment.cells}

        def on_cell_start(cell, cell_index, **_):
            # Once a late file is staged, a student's own cell is not numbered: which one the kernel died in would
            # be a number the student's code chooses (see docs/threat-model.md).
            state["cell"] = (f"cell {cells.grade_id(cell)}" if cells.grade_id(cell)
                             else "one of your own cells" if staged else f"cell number {cell_index}")
            process = getattr(km.provisioner, "process", None) if km.provisioner else None
            if process is not None:
                channel.attach(process.pid)
            if cells.grade_id(cell) in graded_set:
                channel.open({runs[cells.grade_id(cell)]})
            for name in stages.get(cells.grade_id(cell), ()):
                if name not in decided:
                    late = assignment.late_files[name]
                    decided[name] = not (late.unless_passed and all(passed(g) for g in late.unless_passed))
                    if decided[name]:
                        early.setdefault("sealed", frozenset(sealed))
                        staged[name] = late.make(cases)
                        (box / name).write_bytes(staged[name])
                    note = late.note_staged if decided[name] else late.note_withheld
                    if note:
                        notes.append(note)

        def passed(gid: str) -> bool:
            if gid not in sealed:
                return False
            if gid not in judged:
                judged[gid] = assignment.judge(gid, cases, sealed[gid])
            return judged[gid].passed

        def on_cell_executed(cell, cell_index, execute_reply=None, **_):
            channel.close()
            gid = cells.grade_id(cell)
            if gid in graded_set and gid not in sealed and runs[gid] in channel.sealed:
                sealed[gid] = channel.sealed[runs[gid]]
            elif gid in graded_set and gid not in sealed and runs[gid] in channel.oversized:
                refused[gid] = channel.oversized[runs[gid]]

        client = _Client(nb, km=km, timeout=limits.cell_timeout_s, allow_errors=True, output_budget=limits.output_bytes,
                         on_cell_start=on_cell_start, on_cell_executed=on_cell_executed,
                         resources={"metadata": {"path": str(work)}}, shutdown_kernel="immediate")

        def kill():
            state["timed_out"] = True
            if cgroup is not None:
                cgroup.kill_all()
            process = getattr(km.provisioner, "process", None) if km.provisioner else None
            if process is not None:
                try:
                    process.kill()
                except OSError:
                    pass

        def execute():
            try:
                client.execute(cwd=str(work), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            except BaseException as exc:  # noqa: BLE001 - handed to the grading thread below
                state["error"] = exc

        # The notebook runs in its own thread, so that the wall-clock limit holds even if the
        # kernel client never notices that the kernel is gone.
        thread = threading.Thread(target=execute, daemon=True)
        thread.start()
        deadline = time.monotonic() + limits.wall_s
        while thread.is_alive() and time.monotonic() < deadline:
            thread.join(0.5)
            process = getattr(km.provisioner, "process", None) if km.provisioner else None
            if thread.is_alive() and process is not None and process.poll() is not None:
                state["died"] = True  # the kernel process is gone; do not wait for the client to notice
                thread.join(3)
                break
        if thread.is_alive() and not state.get("died"):
            kill()
            thread.join(15)
        error = state.get("error")
        status, message = "ok", ""
        if state.get("died") and not isinstance(error, CellTimeoutError):
            status, message = "crashed", f"the kernel died while running {state.get('cell', 'a cell')}"
        elif state["timed_out"]:
            status, message = "timeout", f"the notebook ran longer than {limits.wall_s:.0f} s and was stopped"
        elif isinstance(error, CellTimeoutError):
            status, message = "timeout", f"a cell ran longer than {limits.cell_timeout_s:.0f} s and was stopped"
        elif isinstance(error, DeadKernelError):
            status, message = "crashed", f"the kernel died while running {state.get('cell', 'a cell')}"
        elif error is not None:
            status, message = "crashed", f"the kernel failed ({type(error).__name__}) in {state.get('cell', 'a cell')}"
        if not thread.is_alive():
            try:  # nbclient leaves kernels it did not start running
                run_sync(km.shutdown_kernel)(now=True)
            except Exception:  # noqa: BLE001 - it may be dead already
                pass
        if cgroup is not None:
            cgroup.remove()
        channel.__exit__(None, None, None)
        notice = "[output cut off: the notebook printed too much]\n"
        for index in sorted(client.cut_cells):  # said once per cell, after the cell's kept outputs
            client.nb.cells[index].setdefault("outputs", []).append(
                nbformat.v4.new_output("stream", name="stdout", text=notice))
        # Why records were refused: only in the executed notebook, which is never stored (see batch.KEEP_RUN_OUTPUTS).
        client.nb.metadata["grasplab_refused_records"] = list(channel.refused)
        return RunResult(status, message, sealed, client.nb, judged, tuple(notes), staged, refused,
                         early.get("sealed", frozenset(sealed)))

