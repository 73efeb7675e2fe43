"""autograder.engine.executor: grading and the robustness sweep on a Dask cluster, as on the local pool.

A real cluster runs on 127.0.0.1: ``dask scheduler`` and two ``dask worker`` processes (one
thread and one ``sandbox`` resource each), started as subprocesses from this checkout.
"""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from wheelhouse import offline

from autograder.core import registry
from autograder.core.versions import grading_versions
from autograder.engine import executor
from helpers import REPO, open_folder

# Each test grades the class once or twice (up to 1500 s each, below): the file's limit is above their sum, so that
# a slow run fails with its own message, not pytest-timeout's.
pytestmark = [pytest.mark.slow, pytest.mark.timeout(3600)]
STARTUP_TIMEOUT = 600.0  # s for the scheduler or a worker to start: a bound for a hang, not a speed

LAB = registry.get("lab07_01")
DASK = Path(sys.executable).parent / "dask"


class Cluster:
    """A scheduler and workers on this machine, each a subprocess, with ``root`` on their Python path."""

    def __init__(self, base: Path, root: Path = REPO) -> None:
        self.base, self.root = base, root
        self.file = base / "scheduler.json"
        self.env = dict(os.environ, PYTHONPATH=str(root), DASK_DISTRIBUTED__WORKER__DAEMON="False")
        self.scheduler = subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                           "--scheduler-file", str(self.file), "--no-dashboard"], env=self.env,
                                          stdout=subprocess.DEVNULL, stderr=open(base / "scheduler.log", "w"))
        self.address = self._address(base)
        self.workers: list[subprocess.Popen] = []

    def _address(self, base: Path) -> str:
        """The scheduler's address from its file, once the file is whole (it is written in place, not renamed)."""
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while True:
            try:
                return json.loads(self.file.read_text())["address"]
            except (OSError, ValueError, KeyError):
                pass
            if self.scheduler.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"the scheduler wrote no address to {self.file.name} (exit status "
                                   f"{self.scheduler.poll()}):\n" + (base / "scheduler.log").read_text()[-3000:])
            time.sleep(0.2)

    def add_worker(self, name: str, root: Path | None = None, dask: Path = DASK) -> subprocess.Popen:
        env = dict(self.env, PYTHONPATH=str(root or self.root))
        worker = subprocess.Popen([str(dask), "worker", "--scheduler-file", str(self.file), "--nthreads", "1",
                                   "--nworkers", "1", "--resources", "sandbox=1", "--no-dashboard", "--name", name],
                                  env=env, cwd=str(root or self.root), stdout=subprocess.DEVNULL,
                                  stderr=open(self.base / f"{name}.log", "w"), start_new_session=True)
        self.workers.append(worker)
        return worker

    def wait_for(self, n: int) -> None:
        from distributed import Client

        with Client(self.address, timeout=f"{STARTUP_TIMEOUT:g}s") as client:
            client.wait_for_workers(n, timeout=STARTUP_TIMEOUT)

    def close(self) -> None:
        for process in [*self.workers, self.scheduler]:
            if process.poll() is None:
                try:
                    os.killpg(process.pid, signal.SIGKILL) if process in self.workers else process.kill()
                except OSError:
                    pass
            process.wait(30)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two workers on 127.0.0.1."""
    made = Cluster(tmp_path_factory.mktemp("dask"))
    try:
        made.add_worker("w1")
        made.add_worker("w2")
        made.wait_for(2)
        yield made
    finally:
        made.close()


@pytest.fixture(scope="module")
def a_class(tmp_path_factory):
    """The demo class plus 10 mutants of Lab 07-01, as submissions."""
    folder = tmp_path_factory.mktemp("class")
    for path in LAB.demo_dir.glob("*.ipynb"):
        shutil.copy(path, folder / path.name)
    for mutant in LAB.mutants[:10]:
        LAB.write_submission(mutant, folder / f"{mutant.name}.ipynb")
    assert len(list(folder.glob("*.ipynb"))) == 15
    return folder


def _grade(submissions: Path, out: Path, *extra: str, wait: bool = True):
    command = [sys.executable, "-m", "autograder", "grade", LAB.id, "--submissions", str(submissions), "--out",
               str(out), "--course", str(out.parent / f"{out.name}-course"), *extra]
    if not wait:
        return subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=1500)


@pytest.fixture(scope="module")
def local_grades(a_class, tmp_path_factory):
    """The class graded by the local pool: its grades.csv."""
    out = tmp_path_factory.mktemp("local") / "out"
    proc = _grade(a_class, out, "--workers", "2")
    assert proc.returncode == 0, proc.stderr[-3000:]
    return (out / "grades.csv").read_bytes()


def test_the_cluster_grades_byte_for_byte_as_the_local_pool(cluster, a_class, local_grades, tmp_path):
    """Graded through --scheduler on two Dask workers, are the demo class and 10 mutants given the very grades.csv
    of the local pool?"""
    proc = _grade(a_class, tmp_path / "out", "--scheduler", cluster.address)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "on the Dask cluster at" in proc.stderr
    assert (tmp_path / "out" / "grades.csv").read_bytes() == local_grades


def test_a_lost_worker_loses_no_grade_and_writes_none_twice(cluster, a_class, local_grades, tmp_path):
    """When one worker is killed mid-run (and a new one joins), is every student still graded exactly once, with the
    same grades as the local pool?"""
    out = tmp_path / "out"
    run = _grade(a_class, out, "--scheduler", cluster.address, wait=False)
    deadline = time.monotonic() + 1500
    while len(list((out / "results").glob("*.json"))) < 3 and run.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    assert run.poll() is None, f"the grade run ended before a worker was lost: {run.communicate()[1][-3000:]}"
    victim = cluster.workers[0]
    os.killpg(victim.pid, signal.SIGKILL)
    cluster.add_worker("w3")
    _, stderr = run.communicate(timeout=1500)
    assert run.returncode == 0, stderr[-3000:]
    assert (out / "grades.csv").read_bytes() == local_grades
    students = re.findall(r"\): (\S+): [\d.]+/90 ", stderr)
    assert sorted(students) == sorted(p.stem for p in a_class.glob("*.ipynb")), "a student graded twice or never"


def _refusal(cluster: Cluster, a_class: Path, out: Path, worker: str, **where) -> str:
    """Grade ``a_class`` on ``cluster`` with its one worker ``worker`` (``where``: its root or its dask), expecting
    the grader to stop with exit status 2; the error line it printed."""
    try:
        cluster.add_worker(worker, **where)
        cluster.wait_for(1)
        proc = _grade(a_class, out, "--scheduler", cluster.address)
    finally:
        cluster.close()
    assert proc.returncode == 2, proc.stderr[-3000:]
    return next(line for line in proc.stderr.splitlines() if line.startswith("error:"))


def test_a_worker_with_another_bundle_is_refused(tmp_path, a_class):
    """Does a worker whose course differs (one byte of the instructor notebook) refuse the task, and the grader stop
    with a message that names the mismatch and what to do?"""
    copy = tmp_path / "course"
    shutil.copytree(REPO, copy, ignore=shutil.ignore_patterns(".git", ".venv", "out", "__pycache__", "*.egg-info"))
    notebook = copy / LAB.source.relative_to(REPO)
    notebook.write_bytes(notebook.read_bytes().replace(b"Lab 07-01", b"Lab 07-0I", 1))
    line = _refusal(Cluster(tmp_path, root=copy), a_class, tmp_path / "out", "stale", root=copy)
    digest = executor.bundle_digest(LAB.id)[:12]
    assert "holds another version of lab07_01" in line and digest in line and "same course checkout" in line


def test_a_worker_on_another_mujoco_is_refused(tmp_path, a_class):
    """Does a worker of this very checkout whose venv holds the other end of the MuJoCo range (.venv-range, made from
    environment.range.lock) refuse the task, and the grader stop with a message that names both MuJoCo versions?"""
    made = subprocess.run(["./scripts/range.sh", "--venv"], cwd=REPO, capture_output=True, text=True, timeout=1200,
                          env=offline(dict(os.environ)))
    assert made.returncode == 0, made.stderr[-3000:]
    theirs = subprocess.run([str(REPO / ".venv-range/bin/python"), "-c", "import mujoco; print(mujoco.__version__)"],
                            capture_output=True, text=True, check=True).stdout.strip()
    mine = grading_versions()["mujoco"]
    assert theirs != mine
    line = _refusal(Cluster(tmp_path), a_class, tmp_path / "out", "other-mujoco", dask=REPO / ".venv-range/bin/dask")
    assert "holds another version of lab07_01: other versions" in line
    assert "the worker has Python" in line and f"MuJoCo {theirs}" in line and f"MuJoCo {mine}" in line
    assert not (tmp_path / "out" / "results").exists() or not list((tmp_path / "out" / "results").iterdir())


def test_a_worker_that_cannot_sandbox_is_named_before_anyone_is_graded(tmp_path, a_class):
    """Does a worker whose bubblewrap cannot make namespaces (a failing bwrap first on its PATH) get named, with the
    reason, before any student is graded?"""
    fake = open_folder() / "bwrap"  # the probe runs it as nobody when the grader is root
    fake.write_text("#!/bin/sh\necho 'bwrap: setting up uid map: Permission denied' >&2\nexit 1\n")
    fake.chmod(0o755)
    broken = Cluster(tmp_path)
    try:
        broken.env = dict(broken.env, PATH=f"{fake.parent}:{os.environ['PATH']}")
        broken.add_worker("no-sandbox")
        broken.wait_for(1)
        proc = _grade(a_class, tmp_path / "out", "--scheduler", broken.address)
    finally:
        broken.close()
    assert proc.returncode == 2, proc.stderr[-3000:]
    line = next(line for line in proc.stderr.splitlines() if line.startswith("error:"))
    assert "these Dask workers cannot sandbox student code" in line and "setting up uid map" in line
    assert not (tmp_path / "out" / "results").exists()


def test_the_sweep_on_the_cluster_counts_as_the_local_run(cluster):
    """Run on the cluster, does the reference's robustness sweep give, per approach, the success counts of a local
    run with the same seed?"""
    from distributed import Client

    from autograder.assignments.lab07_01_extensions.study import reference_sweep

    local = reference_sweep(1, seed=3, workers=2)
    with Client(cluster.address, timeout="30s") as client:
        remote = reference_sweep(1, seed=3, executor=client.get_executor())

    def counts(results):
        return {a: sum(r.success for r in results if r.approach == a) for a in {r.approach for r in results}}

    assert counts(remote) == counts(local) and len(remote) == len(local) == 36
    assert remote == local


def test_a_cluster_that_does_not_answer_is_said(a_class, tmp_path):
    """Does grading against a scheduler that is not there stop with one line saying how to start one?"""
    proc = _grade(a_class, tmp_path / "out", "--scheduler", "tcp://127.0.0.1:9")
    assert proc.returncode == 2
    assert any(line.startswith("error: no Dask scheduler answers") for line in proc.stderr.splitlines()), proc.stderr


def test_grades_csv_has_every_student_once(local_grades, a_class):
    """Does the local run's grades.csv hold each submission of the class exactly once?"""
    rows = list(csv.DictReader(local_grades.decode().splitlines()))
    assert sorted(r["student_id"] for r in rows) == sorted(p.stem for p in a_class.glob("*.ipynb"))
