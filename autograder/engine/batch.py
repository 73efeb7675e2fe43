"""``python -m autograder grade``: sandboxed, parallel, resumable grading of a whole class.

The parallel front end of the one grading pipeline (:mod:`autograder.engine.worker`, which
``nbgrader autograde`` runs too): for each student, a worker process draws the hidden cases
from the course secret, assembles the notebook, runs it in a sandboxed kernel and judges the
sealed evidence outside it. The parent alone writes results: ``OUT/results/<student>.json``
(written last, atomically: a student with
one is finished), the gradebook, ``OUT/feedback/<student>.html`` and, at the end,
``OUT/grades.csv``.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import os
import shutil
import sys
import time
from concurrent.futures import as_completed
from pathlib import Path

import nbformat

from autograder.core.assignment import Assignment
from autograder.core.versions import describe, grading_versions
from autograder.engine import assemble, executor, feedback, outputs, quality
from autograder.engine.intake import Entry, discover
from autograder.engine.sandbox import Limits, SandboxUnavailable, require_bwrap

log = logging.getLogger(__name__)


def csv_columns(assignment: Assignment) -> tuple[str, ...]:
    """The columns of grades.csv: the student, each autograded criterion, quality, total, status and message."""
    return ("student_id", *(c.name for c in assignment.auto_criteria), "quality", "total", "status", "message")


def _grade_in_worker(bundle: dict, assignment_id: str, *args) -> dict:
    """Grade one student in a pool process or on a Dask worker, if its course bundle is ``bundle``
    (:func:`autograder.engine.executor.bundle` of the parent, which never imports the kernel runner)."""
    from autograder.engine.executor import check_bundle
    from autograder.engine.worker import grade_one

    check_bundle(assignment_id, bundle)
    return grade_one(assignment_id, *args)


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _fmt(value: float) -> str:
    return f"{value:g}"


def _quality(result: dict) -> float | None:
    """The Code Quality points that stood in the gradebook when ``result`` was stored (None: none)."""
    return result.get("quality", {}).get("points")


def versions_path(grades: Path) -> Path:
    """The sidecar of ``grades`` (grades.csv): grades.versions.json."""
    return grades.with_name(grades.stem + ".versions.json")


def write_versions(results: list[dict], path: Path) -> Path:
    """The sidecar of grades.csv at ``path``: which Python, MuJoCo and NumPy graded each student (grades are physics;
    a regrade on other versions may score otherwise). A result stored before versions were recorded says null."""
    students = {r["student_id"]: r.get("graded_with") for r in sorted(results, key=lambda r: r["student_id"])}
    distinct = [dict(v) for v in {tuple(sorted(v.items())) for v in students.values() if v}]
    _write_atomic(path, json.dumps({"versions": sorted(distinct, key=lambda v: sorted(v.items())),
                                    "students": students}, indent=1, sort_keys=True) + "\n")
    return path


def write_grades(assignment: Assignment, results: list[dict], path: Path) -> Path:
    """grades.csv: one row per student, sorted by id; quality is the gradebook's Code Quality, total includes it.
    Its sidecar (:func:`versions_path`) says which versions graded each row."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(csv_columns(assignment))
    names = [c.name for c in assignment.auto_criteria]
    for r in sorted(results, key=lambda r: r["student_id"]):
        q = _quality(r)
        writer.writerow([r["student_id"], *(_fmt(r["criteria"][c]) for c in names), "" if q is None else _fmt(q),
                         _fmt(r["autograded"] + (q or 0.0)), r["status"], r["message"]])
    _write_atomic(path, buffer.getvalue())
    write_versions(results, versions_path(path))
    return path


def summary_table(assignment: Assignment, results: list[dict]) -> str:
    """Per-criterion table of the class, with each criterion's mean.

    ``auto`` is the autograded sum, ``quality`` the Code Quality in the gradebook (the suggestion
    unless an instructor changed it) and ``total`` their sum; the ``(max)`` row is the rubric's.
    """
    names = [c.name for c in assignment.auto_criteria]
    manual = sum(c.points for c in assignment.manual_criteria)
    header = ["student_id", *names, "auto", "quality", "total", "status"]
    rows = [[r["student_id"], *(_fmt(r["criteria"][c]) for c in names), _fmt(r["autograded"]),
             "" if _quality(r) is None else _fmt(_quality(r)), _fmt(r["autograded"] + (_quality(r) or 0.0)),
             r["status"]] for r in sorted(results, key=lambda r: r["student_id"])]
    if results:
        means = [sum(r["criteria"][c] for r in results) / len(results) for c in names]
        auto = sum(r["autograded"] for r in results) / len(results)
        qual = sum(_quality(r) or 0.0 for r in results) / len(results)
        rows.append(["(mean)", *(f"{m:.1f}" for m in means), f"{auto:.1f}", f"{qual:.1f}" if manual else "",
                     f"{auto + qual:.1f}", ""])
    rows.insert(0, ["(max)", *(_fmt(c.points) for c in assignment.auto_criteria), _fmt(assignment.auto_points),
                    _fmt(manual) if manual else "", _fmt(assignment.total_points), ""])
    widths = [max(len(str(row[i])) for row in [header, *rows]) for i in range(len(header))]
    return "\n".join("  ".join(str(v).ljust(w) if i in (0, len(header) - 1) else str(v).rjust(w)
                               for i, (v, w) in enumerate(zip(row, widths, strict=True))) for row in [header, *rows])


def plain_line(done: int, total: int, text: str, *, elapsed_s: float) -> str:
    """A progress line for logs (not a terminal): ``3/5 graded (60 %, 12 s): alice: 90/90 ok``."""
    return f"{done}/{total} graded ({100 * done // max(total, 1)} %, {elapsed_s:.0f} s): {text}"


def _clock(seconds: float) -> str:
    minutes, secs = divmod(int(round(seconds)), 60)
    return f"{minutes // 60}:{minutes % 60:02d}:{secs:02d}" if minutes >= 60 else f"{minutes}:{secs:02d}"


def bar_line(done: int, total: int, text: str, *, elapsed_s: float, columns: int, width: int = 30) -> str:
    """A progress bar for a terminal, redrawn in place: ``\\r[####....] 3/5 60% 0:12 left 0:08 text``.

    It starts with a carriage return and ends by clearing the rest of the line; on a narrow terminal
    the bar gets shorter (down to 10 characters) and the text is cut, so the line fits in ``columns``.
    """
    width = max(10, min(width, columns - 50))
    filled = width * done // max(total, 1)
    left = f" left {_clock(elapsed_s / done * (total - done))}" if 0 < done < total else ""
    head = f"[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {100 * done // max(total, 1)}% " \
           f"{_clock(elapsed_s)}{left}"
    room = columns - len(head) - 2
    tail = "" if room < 4 or not text else " " + (text if len(text) <= room else text[: room - 3] + "...")
    return f"\r{head}{tail}\x1b[K"


class Progress:
    """Progress of a batch on ``stream``: a bar redrawn in place on a terminal, a plain line per step otherwise.

    Args:
        total: steps to come.
        stream: where to write (default: stderr).
        tty: draw a bar; default: whether ``stream`` is a terminal.
    """

    def __init__(self, total: int, *, stream=None, tty: bool | None = None) -> None:
        self.total, self.done = total, 0
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)()) if tty is None else tty
        self.started = time.monotonic()
        if self.tty and total:
            self._write(bar_line(0, total, "", elapsed_s=0.0, columns=self._columns()))

    def _columns(self) -> int:
        return shutil.get_terminal_size((100, 24)).columns

    def _write(self, text: str) -> None:
        self.stream.write(text)
        self.stream.flush()

    def step(self, text: str) -> None:
        """One more step done, described by ``text``."""
        self.done += 1
        elapsed = time.monotonic() - self.started
        if self.tty:
            self._write(bar_line(self.done, self.total, text, elapsed_s=elapsed, columns=self._columns()))
        else:
            self._write(plain_line(self.done, self.total, text, elapsed_s=elapsed) + "\n")

    def close(self) -> None:
        """End the bar's line (a terminal only)."""
        if self.tty and self.total:
            self._write("\n")


def _stored(assignment: Assignment, result: dict, ran: bool,
            handed_in: nbformat.NotebookNode | None) -> nbformat.NotebookNode | None:
    """The autograded notebook to store for ``result``, or None when the submission never ran.

    It is built from the notebook assembled from ``handed_in`` (the cells that ran), never from the
    executed one, whose outputs are the graded run's: see :func:`autograder.engine.outputs.stored_notebook`.
    """
    if not ran or handed_in is None:
        return None
    try:
        built = assemble.assemble(assignment, handed_in).notebook
    except Exception:  # noqa: BLE001 - it ran, so this cannot fail; if it does, nothing is stored
        return None
    return outputs.stored_notebook(assignment, built, result["verdicts"], handed_in, result.get("graded_with"))


# For debugging the course and for its own tests: a folder that receives each graded run's executed notebook,
# outputs included. Never set it for a class: students' feedback and the gradebook never get these notebooks.
KEEP_RUN_OUTPUTS = "GRASPLAB_KEEP_RUN_OUTPUTS"


def _finish(assignment: Assignment, out: Path, root: Path, payload: dict,
            handed_in: nbformat.NotebookNode | None) -> dict:
    """Store one graded student: gradebook, feedback (with the frames of the notebook handed in), result.

    The executed notebook in ``payload`` only says that the submission ran: nothing of it is stored.
    Code Quality is suggested with the points this grading gave each criterion.
    """
    from autograder.engine import gradebook  # nbgrader is slow to import; the workers never need it

    result = payload["result"]
    points = {gid: v["points"] for gid, v in result["verdicts"].items()}
    stored = _stored(assignment, result, bool(payload.get("notebook")), handed_in)
    gradebook.record(root, assignment, result["student_id"], points, stored)
    if assignment.quality_cell is not None:
        suggestion = quality.suggest(handed_in, assignment, earned=result["criteria"])
        standing = gradebook.record_quality(root, assignment, result["student_id"], suggestion)
        result["quality"] = {"points": standing.points, "suggested": standing.suggested,
                             "comment": standing.comment, "kept": standing.kept}
    feedback.write(assignment, result, handed_in, out / "feedback" / f"{result['student_id']}.html")
    keep = os.environ.get(KEEP_RUN_OUTPUTS)
    if keep and payload.get("notebook"):  # the course's own tests of the sandbox read what a run printed
        _write_atomic(Path(keep) / f"{result['student_id']}.ipynb", payload["notebook"])
    _write_atomic(out / "results" / f"{result['student_id']}.json", json.dumps(result, indent=1, sort_keys=True))
    return result


def grade(assignment: Assignment, submissions: Path, out: Path, *, course_root: Path, workers: int, force: bool,
          unsafe: bool, limits: Limits | None = None, scheduler: str | None = None, cluster: str | None = None) -> int:
    """Grade every submission of ``assignment`` in ``submissions`` into ``out``; 0 when every student got a row.

    The submissions are graded by a local pool of ``workers`` processes, or on the Dask cluster whose scheduler is
    ``scheduler`` (or a dask-jobqueue ``cluster``); either way this process alone writes the results.
    """
    limits = limits or Limits()
    on_cluster = scheduler is not None or cluster is not None
    if unsafe:
        log.warning("--unsafe: student code runs WITHOUT a sandbox, with your permissions, network and files. "
                    "Use this only for code you trust.")
    elif not on_cluster:  # a cluster's workers are checked when they join
        try:
            require_bwrap()
        except SandboxUnavailable as exc:
            log.error("%s", exc)
            return 2
    entries: list[Entry] = discover(submissions, assignment.notebook, assignment.id)
    results_dir = out / "results"
    done = {p.stem for p in results_dir.glob("*.json")} if results_dir.is_dir() else set()
    todo = [e for e in entries if force or e.student_id not in done]
    where = f"on the Dask cluster at {scheduler or cluster}" if on_cluster else f"with {workers} workers"
    log.info("grading %d of %d submissions %s (%d already graded)", len(todo), len(entries), where,
             len(entries) - len(todo))
    progress = Progress(len(todo))
    bundle = executor.bundle(assignment.id)
    pool_of = (executor.dask(scheduler, cluster=cluster, workers=workers, require_sandbox=not unsafe) if on_cluster
               else executor.local(workers))
    try:
        with pool_of as pool:
            futures = {pool.submit(_grade_in_worker, bundle, assignment.id, e.student_id,
                                   nbformat.writes(e.notebook) if e.notebook else None, e.message, limits,
                                   not unsafe): e
                       for e in todo}
            from autograder.engine import gradebook

            gradebook.ensure_assignment(course_root, assignment)  # while the workers start; before the first result
            for future in as_completed(futures):
                result = _finish(assignment, out, course_root, future.result(), futures[future].notebook)
                progress.step(f"{result['student_id']}: {result['autograded']:g}/{assignment.auto_points:g} "
                              f"{result['status']}")
    except (executor.BundleMismatch, executor.ClusterUnavailable, SandboxUnavailable) as exc:
        progress.close()
        log.error("%s", exc)
        return 2
    progress.close()
    results = []
    for e in entries:
        path = results_dir / f"{e.student_id}.json"
        if path.is_file():
            results.append(json.loads(path.read_text(encoding="utf-8")))
    write_grades(assignment, results, out / "grades.csv")
    print(summary_table(assignment, results))
    print(f"\ngrades:   {out / 'grades.csv'}\nfeedback: {out / 'feedback'}/\ngradebook: {course_root / 'gradebook.db'}"
          f"\nversions: {versions_path(out / 'grades.csv')} ({describe(grading_versions())})")
    missing = sorted({e.student_id for e in entries} - {r["student_id"] for r in results})
    if missing:
        log.error("no result for %s", missing)
        return 1
    return 0
