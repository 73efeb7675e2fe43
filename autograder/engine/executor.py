"""Where grading tasks run: a local process pool, or a Dask cluster, behind one ``concurrent.futures`` interface.

With no scheduler, tasks run in a pool of local processes (the default). With
``--scheduler tcp://HOST:8786`` they run on a Dask cluster, through
``distributed.Client(...).get_executor()``; each task asks for one ``sandbox`` resource, so a
worker started with ``--nthreads 1 --resources sandbox=1`` grades one submission at a time.
``--cluster slurm`` starts the workers through dask-jobqueue instead.

A task carries the digest of the course bundle it was made for (:func:`bundle_digest`: the
instructor notebook, the assignment package, the grading code of ``autograder/core`` and
``autograder/engine``, the ``grasplab`` library, and the Python, MuJoCo and NumPy versions that
grade). A worker whose own bundle differs refuses it (:class:`BundleMismatch`, naming both sides'
versions), so no student is graded against another version of the course or of its physics.
A worker plugin checks at start-up that the worker can sandbox (bubblewrap and user namespaces);
:func:`sandbox_report` says which workers cannot.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from functools import cache
from multiprocessing import get_context
from pathlib import Path

import grasplab
from autograder.core import registry
from autograder.core.assignment import Assignment
from autograder.core.versions import describe, grading_versions
from autograder.engine import logs

SANDBOX_RESOURCE = "sandbox"


class BundleMismatch(RuntimeError):
    """A worker holds another version of the course than the coordinator; the message names both digests."""


class ClusterUnavailable(RuntimeError):
    """The Dask scheduler cannot be reached, or Dask is not installed; the message says what to do."""


GRADING_CODE = ("__init__.py", "core", "engine")  # of the autograder package: what can change any grade


def _python_files(folder: Path, label: str) -> list[tuple[str, Path]]:
    return [(f"{label}/{p.relative_to(folder)}", p) for p in sorted(folder.rglob("*"))
            if p.is_file() and "__pycache__" not in p.parts]


def _bundle_files(assignment: Assignment) -> list[tuple[str, Path]]:
    package = assignment.root / assignment.package.replace(".", "/")
    library = Path(grasplab.__file__).resolve().parent
    code = Path(__file__).resolve().parent.parent
    files = [("notebook", assignment.source)]
    for name in GRADING_CODE:
        files += _python_files(code / name, f"autograder/{name}") if (code / name).is_dir() else \
            [(f"autograder/{name}", code / name)]
    files += [(f"package/{p.relative_to(package)}", p) for p in sorted(package.rglob("*"))
              if p.is_file() and "__pycache__" not in p.parts and "demo" not in p.relative_to(package).parts]
    files += _python_files(library, "grasplab")
    return files


@cache
def bundle_digest(assignment_id: str) -> str:
    """sha256 of what grading ``assignment_id`` depends on here: the instructor notebook, the assignment package
    (its demo class left out), ``autograder/core`` and ``autograder/engine``, the grasplab library (file names
    included) and the versions of Python, MuJoCo and NumPy (:func:`~autograder.core.versions.grading_versions`)."""
    digest = hashlib.sha256()
    for name, path in _bundle_files(registry.get(assignment_id)):
        digest.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    for name, version in sorted(grading_versions().items()):
        digest.update(f"version/{name}".encode() + b"\0" + version.encode() + b"\0")
    return digest.hexdigest()


def bundle(assignment_id: str) -> dict:
    """What a task carries of the coordinator: its bundle digest and the versions it grades with."""
    return {"digest": bundle_digest(assignment_id), "versions": grading_versions()}


def check_bundle(assignment_id: str, expected: dict) -> None:
    """Refuse to grade when this machine's bundle of ``assignment_id`` is not the coordinator's (``expected``, as
    :func:`bundle` made it there); the message names both sides' digests and versions."""
    mine = bundle(assignment_id)
    if mine["digest"] != expected["digest"]:
        theirs = expected.get("versions", {})
        physics = ("other versions: " if theirs != mine["versions"] else "the same versions, other course files: ")
        raise BundleMismatch(
            f"worker {os.uname().nodename} (pid {os.getpid()}) holds another version of {assignment_id}: "
            f"{physics}the worker has {describe(mine['versions'])} (course bundle {mine['digest'][:12]}), the "
            f"coordinator has {describe(theirs)} (bundle {expected['digest'][:12]}). A grade depends on both, so the "
            "worker refuses to grade. Install the same course checkout on every worker with scripts/setup.sh (it "
            "installs environment.lock; see the README, 'Grading on a Dask cluster'), then grade again.")


def sandbox_problem() -> str:
    """'' if this machine can sandbox student code, else why not (run on each worker)."""
    from autograder.engine.sandbox import SandboxUnavailable, require_bwrap

    try:
        require_bwrap()
    except SandboxUnavailable as exc:
        return str(exc)
    return ""


@cache
def sandbox_check_class() -> type:
    """``SandboxCheck``, a Dask ``WorkerPlugin``, made once on first use: importing Dask costs about a second in
    every process, and local grading (the parent and each pool worker) never needs it."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class SandboxCheck(WorkerPlugin):
        """A Dask worker plugin: at start-up the worker checks that it can sandbox, and keeps the answer."""

        name = "grasplab-sandbox-check"

        def setup(self, worker) -> None:
            worker.grasplab_sandbox_problem = sandbox_problem()

    SandboxCheck.__module__, SandboxCheck.__qualname__ = __name__, "SandboxCheck"  # pickled by reference
    return SandboxCheck


def __getattr__(name: str):
    # A Dask worker unpickling the plugin looks ``SandboxCheck`` up by name: the one class made above.
    if name == "SandboxCheck":
        return sandbox_check_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _worker_problem(dask_worker=None) -> str:
    problem = getattr(dask_worker, "grasplab_sandbox_problem", None)
    return sandbox_problem() if problem is None else problem


def sandbox_report(client) -> dict[str, str]:
    """address -> why that worker cannot sandbox, for each worker of the cluster that cannot."""
    answers = client.run(_worker_problem)
    return {address: problem for address, problem in answers.items() if problem}


@contextlib.contextmanager
def local(workers: int) -> Iterator[Executor]:
    """A pool of ``workers`` local processes (spawned: no state of the coordinator is shared; each logs at the
    coordinator's level, :func:`autograder.engine.logs.inherit`)."""
    with ProcessPoolExecutor(max_workers=max(1, workers), mp_context=get_context("spawn"), initializer=logs.inherit,
                             initargs=(logs.current_level(),)) as pool:
        yield pool


@contextlib.contextmanager
def dask(scheduler: str | None = None, *, cluster: str | None = None, workers: int = 1,
         require_sandbox: bool = True) -> Iterator[Executor]:
    """An executor on a Dask cluster: the scheduler at ``scheduler``, or a dask-jobqueue ``cluster`` ('slurm').

    Raises ClusterUnavailable if Dask is missing or the scheduler does not answer, and
    SandboxUnavailable (naming each worker) if a worker cannot sandbox while ``require_sandbox``.
    """
    try:
        from distributed import Client
    except ImportError as exc:
        raise ClusterUnavailable("grading on a cluster needs Dask: pip install 'distributed>=2024.1'") from exc
    managed = None
    if cluster is not None:
        if cluster != "slurm":
            raise ClusterUnavailable(f"unknown --cluster {cluster!r}: the one supported is 'slurm'")
        try:
            from dask_jobqueue import SLURMCluster
        except ImportError as exc:
            raise ClusterUnavailable("--cluster slurm needs dask-jobqueue: pip install dask-jobqueue") from exc
        managed = SLURMCluster(cores=1, processes=1, memory="6GB",
                               worker_extra_args=["--nthreads", "1", "--resources", f"{SANDBOX_RESOURCE}=1"])
        managed.scale(workers)
        scheduler = managed
    try:
        client = Client(scheduler, timeout="30s")
    except OSError as exc:
        raise ClusterUnavailable(f"no Dask scheduler answers at {scheduler}: start one with 'dask scheduler', "
                                 f"or grade without --scheduler ({exc})") from exc
    try:
        client.register_plugin(sandbox_check_class()())
        if require_sandbox:
            from autograder.engine.sandbox import SandboxUnavailable

            problems = sandbox_report(client)
            if problems:
                raise SandboxUnavailable("these Dask workers cannot sandbox student code: " + "; ".join(
                    f"{address}: {problem}" for address, problem in sorted(problems.items())))
        yield client.get_executor(resources={SANDBOX_RESOURCE: 1}, pure=False)
    finally:
        client.close()
        if managed is not None:
            managed.close()
