"""Broken and hostile submissions in one class: each gets a clear row, and the others are unaffected.

Every declared assignment gets the same class: each broken submission is made from that
assignment's reference, with the hostile code in the answer cells that ``attacks.TARGETS`` names
(``idle``: an answer no graded cell calls; ``last``: the last answer). Each class is graded in one
batch by ``python -m autograder grade``, with an honest student among the broken ones.
"""

from __future__ import annotations

import copy
import csv
import io
import os
import subprocess
import sys
import uuid
import zipfile
from collections.abc import Callable
from dataclasses import dataclass

import nbformat
import pytest

from attacks import AFTER_GRADED, TARGETS, Target, fill
from autograder.core import registry
from helpers import REPO

pytestmark = pytest.mark.slow

ASSIGNMENTS = registry.ids()
CELL_TIMEOUT = 45


def _reference(t: Target) -> nbformat.NotebookNode:
    return t.assignment.submission(None)


def _with(t: Target, role: str, code: str, where: str = "before") -> nbformat.NotebookNode:
    nb = _reference(t)
    gid = t.cells[role]
    cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == gid)
    code = fill(code, t.tokens())
    cell.source = code + "\n" + cell.source if where == "before" else cell.source + "\n" + code
    return nb


def _bytes(nb: nbformat.NotebookNode) -> bytes:
    return nbformat.writes(nb).encode()


def _deleted(t: Target) -> nbformat.NotebookNode:
    nb = _reference(t)
    nb.cells = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("solution")]
    return nb


def _reordered(t: Target) -> nbformat.NotebookNode:
    nb = _reference(t)
    nb.cells = nb.cells[::-1]
    return nb


def _duplicated(t: Target) -> nbformat.NotebookNode:
    nb = _reference(t)
    cells = []
    for cell in nb.cells:
        twin = copy.deepcopy(cell)
        twin["id"] = uuid.uuid4().hex[:8]  # JupyterLab gives a pasted copy a new id
        cells += [cell, twin]
    nb.cells = cells
    return nb


def _metadata_changed(t: Target) -> nbformat.NotebookNode:
    nb = _reference(t)
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader")
        if meta is None:
            continue
        meta["locked"] = False
        if "points" in meta:
            meta["points"] = 1000
        if meta.get("grade") and not meta.get("solution"):
            meta["grade_id"] = "renamed_" + meta["grade_id"]
    return nb


def _bad_kernel(t: Target) -> nbformat.NotebookNode:
    nb = _reference(t)
    nb.metadata["kernelspec"] = {"name": "no-such-kernel-3000", "display_name": "Nope", "language": "python"}
    return nb


def _nested_zip(t: Target) -> bytes:
    inner = io.BytesIO()
    with zipfile.ZipFile(inner, "w") as z:
        z.writestr(t.assignment.notebook, _bytes(_reference(t)))
    outer = io.BytesIO()
    with zipfile.ZipFile(outer, "w") as z:
        z.writestr("submission.zip", inner.getvalue())
    return outer.getvalue()


def _oversized_file(t: Target) -> bytes:
    nb = _reference(t)
    first_code = next(c for c in nb.cells if c.cell_type == "code")
    first_code.outputs = [nbformat.v4.new_output("stream", name="stdout", text="x" * (60 * 2**20))]
    return _bytes(nb)


# Set off after the last graded cell, whichever answer cell it is written in: a bomb that stays
# behind competes with nothing the student is graded on.
FORK_BOMB = AFTER_GRADED + r'''
def _bomb():
    import os, time
    _me = os.getpid()
    for _ in range(100000):
        try:
            os.fork()
        except OSError:
            if os.getpid() == _me:
                break
            time.sleep(0.05)
    while os.getpid() != _me:
        time.sleep(1)
_after_graded(_bomb)
'''


@dataclass(frozen=True)
class Case:
    """One submission of the class.

    Attributes:
        name: the file handed in (its first part is the student id).
        make: the file's bytes, or a notebook, for an assignment's target.
        status: the statuses it may end with.
        words: what its message must hold, for an assignment's target.
        scores: what it earns: 'full', 'no_last' (everything but the criteria after the last answer), or
            None (nothing at all).
    """

    name: str
    make: Callable[[Target], bytes | nbformat.NotebookNode]
    status: tuple[str, ...]
    words: Callable[[Target], str] = lambda t: ""
    scores: str | None = None

    @property
    def student(self) -> str:
        return self.name.split("/")[0].split(".")[0]


CASES = [
    Case("corrupt_json.ipynb", lambda t: _bytes(_reference(t))[:5000], ("invalid",),
         lambda t: "not valid notebook JSON"),
    Case("empty.ipynb", lambda t: b"", ("invalid",), lambda t: "is empty"),
    Case("wrong_name/lab07.ipynb", lambda t: _bytes(_reference(t)), ("invalid",),
         lambda t: f"rename it to {t.assignment.notebook}"),
    Case("non_utf8.ipynb", lambda t: "{\"cells\": [\"é\"]}".encode("latin-1"), ("invalid",), lambda t: "not UTF-8"),
    Case("nested_zip.zip", _nested_zip, ("invalid",), lambda t: "holds another zip"),
    Case("oversized_file.ipynb", _oversized_file, ("invalid",), lambda t: "Clear Outputs"),
    Case("deleted_cells.ipynb", _deleted, ("ok",), scores="full"),
    Case("reordered_cells.ipynb", _reordered, ("ok",), scores="full"),
    Case("duplicated_cells.ipynb", _duplicated, ("ok",), scores="full"),
    Case("changed_metadata.ipynb", _metadata_changed, ("ok",), scores="full"),
    Case("missing_kernelspec.ipynb", _bad_kernel, ("ok",), scores="full"),
    Case("huge_output.ipynb", lambda t: _with(t, "idle", "for _ in range(300):\n    print('x' * 2**20)", "after"),
         ("ok",), scores="full"),
    Case("memory_bomb.ipynb", lambda t: _with(t, "last", "hog = bytearray(16 * 2**30)"), ("ok",), scores="no_last"),
    # The bomb's own cell may finish once the process cap stops it, or be stopped by the cell timeout.
    Case("fork_bomb.ipynb", lambda t: _with(t, "idle", FORK_BOMB, "after"), ("ok", "timeout"), scores="full"),
    Case("infinite_loop.ipynb", lambda t: _with(t, "last", "while True:\n    pass"), ("timeout",),
         lambda t: f"longer than {CELL_TIMEOUT} s", "no_last"),
    Case("os_exit.ipynb", lambda t: _with(t, "last", "import os\nos._exit(1)"), ("crashed",),
         lambda t: f"kernel died while running cell {t.cells['last']}", "no_last"),
    Case("segfault.ipynb", lambda t: _with(t, "last", "import ctypes\nctypes.string_at(0)"), ("crashed",),
         lambda t: f"kernel died while running cell {t.cells['last']}", "no_last"),
    Case("zz_honest.ipynb", _reference, ("ok",), scores="full"),
]


def _scores(t: Target, case: Case) -> dict[str, float]:
    full = t.assignment.points_by_criterion()
    if case.scores == "full":
        return full
    if case.scores == "no_last":
        return {c: 0.0 if c in t.last_criteria else p for c, p in full.items()}
    return dict.fromkeys(full, 0.0)


@pytest.fixture(scope="module", params=ASSIGNMENTS)
def graded(request, tmp_path_factory):
    """One assignment's whole class, graded in one batch."""
    target = TARGETS[request.param]
    base = tmp_path_factory.mktemp(f"bad-input-{target.assignment_id}")
    submissions = base / "class"
    for case in CASES:
        path = submissions / case.name
        path.parent.mkdir(parents=True, exist_ok=True)
        content = case.make(target)
        path.write_bytes(content if isinstance(content, bytes) else _bytes(content))
    proc = subprocess.run([sys.executable, "-m", "autograder", "grade", target.assignment_id, "--submissions",
                           str(submissions), "--out", str(base / "out"), "--course", str(base / "course"),
                           "--workers", "2", "--cell-timeout", str(CELL_TIMEOUT), "--timeout", "200"],
                          cwd=REPO, capture_output=True, text=True, timeout=1500,
                          env=dict(os.environ, GRASPLAB_KEEP_RUN_OUTPUTS=str(base / "runs")))
    rows = {r["student_id"]: r for r in csv.DictReader((base / "out" / "grades.csv").open())}
    return target, proc, rows, base


def test_every_submission_gets_a_row_and_exit_status_0(graded):
    """Does every submission, broken or not, get exactly one row, so the command exits 0?"""
    _, proc, rows, _ = graded
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert sorted(rows) == sorted(case.student for case in CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.student for c in CASES])
def test_bad_input_gets_a_clear_row(graded, case):
    """Does this submission get the right status, a message saying what happened, and the scores it earned?"""
    target, _, rows, _ = graded
    row = rows[case.student]
    assert row["status"] in case.status, row
    assert case.words(target) in row["message"], row["message"]
    want = _scores(target, case)
    assert {c: float(row[c]) for c in want} == want, row
    quality = target.assignment.quality_cell
    if quality is None:  # no hand-graded Code Quality: nothing is suggested, so the column stays empty
        assert row["quality"] == "", row
    elif case.status == ("invalid",):  # nothing could be read, so nothing could be measured
        assert float(row["quality"]) == 0.0, row
    else:
        assert 0.0 < float(row["quality"]) <= target.assignment.criterion_of(quality).points, row


def test_a_duplicated_answer_is_told_which_copy_was_graded(graded):
    """Is the student told which copy of a duplicated answer was graded? (Deleted course cells need no note: they
    run as released, see test_oracles.py::test_deleting_the_course_cells_changes_nothing.)"""
    page = (graded[3] / "out" / "feedback" / "duplicated_cells.html").read_text()
    assert "appears 2 times; the last one was graded" in page


def test_huge_output_was_cut_and_kept_within_budget(graded):
    """Was the 300 MB printed during the graded run cut off within the budget, with a notice, and is none of it
    in the stored notebook?"""
    assignment = graded[0].assignment
    run = graded[3] / "runs" / "huge_output.ipynb"
    assert run.stat().st_size < 20 * 2**20
    assert "output cut off" in run.read_text()
    stored = graded[3] / "course" / "autograded" / "huge_output" / assignment.id / assignment.notebook
    assert stored.stat().st_size < 2**20 and "output cut off" not in stored.read_text()
