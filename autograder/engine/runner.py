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

import contextlib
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
from autograder.engine.sandbox import Cgroup, Limits, ipc_connection, kernel_argv, write_kernelspec

# A kernel stopped mid-cell leaves nbclient's output poller pending; asyncio would log that as an error.
logging.getLogger("asyncio").setLevel(logging.CRITICAL)
log = logging.getLogger(__name__)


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


def _kernel_process(km: AsyncKernelManager) -> subprocess.Popen | None:
    """The process ``km`` started the kernel as (bubblewrap's, or the kernel's own), or None before it starts."""
    return getattr(km.provisioner, "process", None) if km.provisioner else None


def _kill_kernel(km: AsyncKernelManager) -> None:
    """SIGKILL the kernel's process, if it has one (a process that is gone already is left alone)."""
    process = _kernel_process(km)
    if process is not None:
        try:
            process.kill()
        except OSError:
            pass


def _make_folders(run_dir: Path) -> tuple[Path, Path, Path]:
    """The run's folders under ``run_dir``, made: (work, harness, channel).

    The kernel runs as another user: it may pass through ``run_dir`` and the channel's folder, and write in
    ``work`` (which also holds the connection file and the kernel's ipc sockets: the sandbox binds it).
    """
    work, box, channel_dir = (run_dir / n for n in ("work", "harness", "channel"))
    for d in (work, box, channel_dir):
        d.mkdir()
    os.chmod(run_dir, 0o711)
    os.chmod(work, 0o777)
    os.chmod(channel_dir, 0o711)
    return work, box, channel_dir


def _kernel_manager(run_dir: Path, work: Path, argv: list[str]) -> AsyncKernelManager:
    """An asynchronous kernel manager for the kernelspec ``argv``, over ipc sockets in ``work``.

    Asynchronous, because a blocking client waits on output forever and never times a cell out.
    """
    name = write_kernelspec(run_dir / "kernels", argv)
    km = AsyncKernelManager(kernel_name=name, **ipc_connection(work))
    km.kernel_spec_manager = KernelSpecManager(kernel_dirs=[str(run_dir / "kernels")])
    return km


class _Run:
    """What one run knows while its notebook executes: the hooks nbclient calls, the watch, and the outcome.

    The hooks (:meth:`on_cell_start`, :meth:`on_cell_executed`) run in the thread that executes the notebook;
    everything else in the grading thread, which reads the state only once that thread is done or given up on.
    """

    def __init__(self, assignment: Assignment, cases: dict, graded: tuple[str, ...], *, box: Path,
                 channel: Channel, km: AsyncKernelManager, cgroup: Cgroup | None) -> None:
        self.assignment, self.cases, self.graded = assignment, cases, set(graded)
        self.box, self.channel, self.km, self.cgroup = box, channel, km, cgroup
        self.stages = {c.grade_id: c.stage for c in assignment.cells}
        self.runs = {c.grade_id: c.run or c.grade_id for c in assignment.cells}
        self.decided: dict[str, bool] = {}  # late file -> staged or withheld
        self.staged: dict[str, bytes] = {}
        self.judged: dict[str, Verdict] = {}
        self.notes: list[str] = []
        self.sealed: dict[str, dict] = {}
        self.refused: dict[str, str] = {}
        self.early: frozenset | None = None  # the cells sealed when the first late file was staged
        self.cell = "a cell"  # the cell that last started, as the run's message names it
        self.timed_out = self.died = False
        self.error: BaseException | None = None
        self.thread: threading.Thread | None = None  # the one that executes the notebook, once started

    def on_cell_start(self, cell, cell_index, **_) -> None:
        """Attach the channel, open a graded cell's window, and stage the late files this cell needs."""
        # Once a late file is staged, a student's own cell is not numbered: which one the kernel died in would
        # be a number the student's code chooses (see docs/threat-model.md).
        self.cell = (f"cell {cells.grade_id(cell)}" if cells.grade_id(cell)
                     else "one of your own cells" if self.staged else f"cell number {cell_index}")
        process = _kernel_process(self.km)
        if process is not None:
            self.channel.attach(process.pid)
        if cells.grade_id(cell) in self.graded:
            self.channel.open({self.runs[cells.grade_id(cell)]})
        for name in self.stages.get(cells.grade_id(cell), ()):
            if name not in self.decided:
                self._decide(name)

    def _decide(self, name: str) -> None:
        """Stage the late file ``name`` into the harness folder, or withhold it, and note which."""
        late = self.assignment.late_files[name]
        self.decided[name] = not (late.unless_passed and all(self.passed(g) for g in late.unless_passed))
        if self.decided[name]:
            if self.early is None:
                self.early = frozenset(self.sealed)
            self.staged[name] = late.make(self.cases)
            (self.box / name).write_bytes(self.staged[name])
        note = late.note_staged if self.decided[name] else late.note_withheld
        if note:
            self.notes.append(note)

    def passed(self, gid: str) -> bool:
        """Whether graded cell ``gid`` passed on its sealed evidence (judged once, when first asked)."""
        if gid not in self.sealed:
            return False
        if gid not in self.judged:
            self.judged[gid] = self.assignment.judge(gid, self.cases, self.sealed[gid])
        return self.judged[gid].passed

    def on_cell_executed(self, cell, cell_index, execute_reply=None, **_) -> None:
        """Close the window and keep the graded cell's sealed record, or why its record was refused."""
        self.channel.close()
        gid = cells.grade_id(cell)
        if gid not in self.graded or gid in self.sealed:
            return
        if self.runs[gid] in self.channel.sealed:
            self.sealed[gid] = self.channel.sealed[self.runs[gid]]
        elif self.runs[gid] in self.channel.oversized:
            self.refused[gid] = self.channel.oversized[self.runs[gid]]

    def start(self, client: _Client, work: Path) -> None:
        """Start executing the notebook in a thread of its own, so that the wall-clock limit holds even if the
        kernel client never notices that the kernel is gone."""
        self.thread = threading.Thread(target=self._execute, args=(client, work), daemon=True)
        self.thread.start()

    def _execute(self, client: _Client, work: Path) -> None:
        try:
            client.execute(cwd=str(work), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        except BaseException as exc:  # noqa: BLE001 - handed to the grading thread
            self.error = exc

    def watch(self, wall_s: float) -> None:
        """Wait for the notebook at most ``wall_s`` seconds, and stop the kernel when it is over time; a dead kernel
        process ends the wait at once."""
        thread = self.thread
        deadline = time.monotonic() + wall_s
        while thread.is_alive() and time.monotonic() < deadline:
            thread.join(0.5)
            process = _kernel_process(self.km)
            if thread.is_alive() and process is not None and process.poll() is not None:
                self.died = True  # the kernel process is gone; do not wait for the client to notice
                thread.join(3)
                break
        if thread.is_alive() and not self.died:
            self.kill()
            thread.join(15)

    def kill(self) -> None:
        """Stop the run for taking too long: every process of the sandbox, and the kernel's own."""
        self.timed_out = True
        if self.cgroup is not None:
            self.cgroup.kill_all()
        _kill_kernel(self.km)

    def stop(self) -> None:
        """Stop the kernel at the end of the run, however it ended.

        While the notebook's thread still drives the kernel manager (whose event loop is that thread's), the kernel's
        process is killed; otherwise the kernel is shut down through the manager, as nbclient leaves running the
        kernels it did not start.
        """
        if self.thread is not None and self.thread.is_alive():
            _kill_kernel(self.km)
            return
        try:
            run_sync(self.km.shutdown_kernel)(now=True)
        except Exception as exc:  # noqa: BLE001 - it may be dead already
            log.debug("the kernel did not shut down cleanly: %s", exc)

    def outcome(self, limits: Limits) -> tuple[str, str]:
        """(status, message) of the run: 'ok', 'timeout' or 'crashed', and what the student is told."""
        error = self.error
        if self.died and not isinstance(error, CellTimeoutError):
            return "crashed", f"the kernel died while running {self.cell}"
        if self.timed_out:
            return "timeout", f"the notebook ran longer than {limits.wall_s:.0f} s and was stopped"
        if isinstance(error, CellTimeoutError):
            return "timeout", f"a cell ran longer than {limits.cell_timeout_s:.0f} s and was stopped"
        if isinstance(error, DeadKernelError):
            return "crashed", f"the kernel died while running {self.cell}"
        if error is not None:
            return "crashed", f"the kernel failed ({type(error).__name__}) in {self.cell}"
        return "ok", ""

    def result(self, client: _Client, limits: Limits) -> RunResult:
        """The run's result, its executed notebook marked where outputs were cut off."""
        notice = "[output cut off: the notebook printed too much]\n"
        for index in sorted(client.cut_cells):  # said once per cell, after the cell's kept outputs
            client.nb.cells[index].setdefault("outputs", []).append(
                nbformat.v4.new_output("stream", name="stdout", text=notice))
        # Why records were refused: only in the executed notebook, which is never stored (see batch.KEEP_RUN_OUTPUTS).
        client.nb.metadata["grasplab_refused_records"] = list(self.channel.refused)
        status, message = self.outcome(limits)
        log.debug("%s: run %s, %d records sealed, %d refused", self.assignment.id, status, len(self.sealed),
                  len(self.channel.refused))
        return RunResult(status, message, self.sealed, client.nb, self.judged, tuple(self.notes), self.staged,
                         self.refused, self.early if self.early is not None else frozenset(self.sealed))


def run_notebook(assignment: Assignment, nb: nbformat.NotebookNode, cases: dict, graded: tuple[str, ...], *,
                 limits: Limits, sandboxed: bool = True) -> RunResult:
    """Execute ``nb`` of ``assignment`` in a fresh sandboxed kernel with ``cases`` as its hidden inputs.

    Every resource of the run (its folders, the channel, the cgroup and the kernel) is released on the way out,
    in the reverse order of its making, whether the run ended or raised.
    """
    with contextlib.ExitStack() as resources:
        run_dir = Path(resources.enter_context(tempfile.TemporaryDirectory(prefix="grasplab-run-")))
        work, box, channel_dir = _make_folders(run_dir)
        stage_harness(assignment, box, cases)
        channel = resources.enter_context(
            Channel(channel_dir / "records", sandboxed=sandboxed, max_bytes=assignment.record_budget_bytes))
        cgroup = Cgroup(limits) if sandboxed else None
        if cgroup is not None:
            resources.callback(cgroup.remove)
        argv = kernel_argv(work=work, harness=box, channel=channel.path, limits=limits, sandboxed=sandboxed,
                           cgroup=cgroup, mounts=run_dir / "mounts")
        km = _kernel_manager(run_dir, work, argv)
        run = _Run(assignment, cases, graded, box=box, channel=channel, km=km, cgroup=cgroup)
        resources.callback(run.stop)
        client = _Client(nb, km=km, timeout=limits.cell_timeout_s, allow_errors=True, output_budget=limits.output_bytes,
                         on_cell_start=run.on_cell_start, on_cell_executed=run.on_cell_executed,
                         resources={"metadata": {"path": str(work)}}, shutdown_kernel="immediate")
        run.start(client, work)
        run.watch(limits.wall_s)
    return run.result(client, limits)  # the kernel, the cgroup, the channel and the folders are released by now
