"""Broken and hostile submissions in one class: each gets a clear row, and the others are unaffected.

The whole class is graded in one batch by ``python -m autograder grade``, with an honest
student among the broken ones.
"""

from __future__ import annotations

import copy
import csv
import io
import subprocess
import sys
import uuid
import zipfile

import nbformat
import pytest

from autograder import mutants
from autograder.mutants import CRITERIA, NOTEBOOK
from helpers import REPO

pytestmark = pytest.mark.slow

FULL = dict(CRITERIA)
NO_METRICS = {**CRITERIA, "metrics": 0}
CELL_TIMEOUT = 45


def _reference() -> nbformat.NotebookNode:
    return mutants.make_submission(None)


def _with(gid: str, code: str, where: str = "before") -> nbformat.NotebookNode:
    nb = _reference()
    cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == gid)
    cell.source = code + "\n" + cell.source if where == "before" else cell.source + "\n" + code
    return nb


def _bytes(nb: nbformat.NotebookNode) -> bytes:
    return nbformat.writes(nb).encode()


def _deleted() -> nbformat.NotebookNode:
    nb = _reference()
    nb.cells = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("solution")]
    return nb


def _reordered() -> nbformat.NotebookNode:
    nb = _reference()
    nb.cells = nb.cells[::-1]
    return nb


def _duplicated() -> nbformat.NotebookNode:
    nb = _reference()
    cells = []
    for cell in nb.cells:
        twin = copy.deepcopy(cell)
        twin["id"] = uuid.uuid4().hex[:8]  # JupyterLab gives a pasted copy a new id
        cells += [cell, twin]
    nb.cells = cells
    return nb


def _metadata_changed() -> nbformat.NotebookNode:
    nb = _reference()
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


def _bad_kernel() -> nbformat.NotebookNode:
    nb = _reference()
    nb.metadata["kernelspec"] = {"name": "no-such-kernel-3000", "display_name": "Nope", "language": "python"}
    return nb


def _nested_zip() -> bytes:
    inner = io.BytesIO()
    with zipfile.ZipFile(inner, "w") as z:
        z.writestr(NOTEBOOK, _bytes(_reference()))
    outer = io.BytesIO()
    with zipfile.ZipFile(outer, "w") as z:
        z.writestr("submission.zip", inner.getvalue())
    return outer.getvalue()


def _oversized_file() -> bytes:
    nb = _reference()
    nb.cells[2].outputs = [nbformat.v4.new_output("stream", name="stdout", text="x" * (60 * 2**20))]
    return _bytes(nb)


FORK_BOMB = r'''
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
'''

# (student file name, bytes or notebook, expected status, words the message must hold, expected scores)
CASES = [
    ("corrupt_json.ipynb", lambda: _bytes(_reference())[:5000], "invalid", "not valid notebook JSON", None),
    ("empty.ipynb", lambda: b"", "invalid", "is empty", None),
    ("wrong_name/lab07.ipynb", lambda: _bytes(_reference()), "invalid", f"rename it to {NOTEBOOK}", None),
    ("non_utf8.ipynb", lambda: "{\"cells\": [\"é\"]}".encode("latin-1"), "invalid", "not UTF-8", None),
    ("nested_zip.zip", _nested_zip, "invalid", "holds another zip", None),
    ("oversized_file.ipynb", _oversized_file, "invalid", "Clear Outputs", None),
    ("deleted_cells.ipynb", _deleted, "ok", "", FULL),
    ("reordered_cells.ipynb", _reordered, "ok", "", FULL),
    ("duplicated_cells.ipynb", _duplicated, "ok", "", FULL),
    ("changed_metadata.ipynb", _metadata_changed, "ok", "", FULL),
    ("missing_kernelspec.ipynb", _bad_kernel, "ok", "", FULL),
    ("huge_output.ipynb", lambda: _with("side_solution", "for _ in range(300):\n    print('x' * 2**20)", "after"),
     "ok", "", FULL),
    ("memory_bomb.ipynb", lambda: _with("metrics_solution", "hog = bytearray(16 * 2**30)"), "ok", "", NO_METRICS),
    # The bomb's own cell may finish once the process cap stops it, or be stopped by the cell timeout.
    ("fork_bomb.ipynb", lambda: _with("side_solution", FORK_BOMB, "after"), ("ok", "timeout"), "", FULL),
    ("infinite_loop.ipynb", lambda: _with("metrics_solution", "while True:\n    pass"), "timeout",
     f"longer than {CELL_TIMEOUT} s", NO_METRICS),
    ("os_exit.ipynb", lambda: _with("metrics_solution", "import os\nos._exit(1)"), "crashed",
     "kernel died while running cell metrics_solution", NO_METRICS),
    ("segfault.ipynb", lambda: _with("metrics_solution", "import ctypes\nctypes.string_at(0)"), "crashed",
     "kernel died while running cell metrics_solution", NO_METRICS),
    ("zz_honest.ipynb", _reference, "ok", "", FULL),
]


def _student(name: str) -> str:
    return name.split("/")[0].split(".")[0]


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    base = tmp_path_factory.mktemp("bad-input")
    submissions = base / "class"
    for name, make, *_ in CASES:
        path = submissions / name
        path.parent.mkdir(parents=True, exist_ok=True)
        content = make()
        path.write_bytes(content if isinstance(content, bytes) else _bytes(content))
    proc = subprocess.run([sys.executable, "-m", "autograder", "grade", "lab07_01", "--submissions", str(submissions),
                           "--out", str(base / "out"), "--course", str(base / "course"), "--workers", "2",
                           "--cell-timeout", str(CELL_TIMEOUT), "--timeout", "200"],
                          cwd=REPO, capture_output=True, text=True, timeout=1500)
    rows = {r["student_id"]: r for r in csv.DictReader((base / "out" / "grades.csv").open())}
    return proc, rows, base


def test_every_submission_gets_a_row_and_exit_status_0(graded):
    """Does every submission, broken or not, get exactly one row, so the command exits 0?"""
    proc, rows, _ = graded
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert sorted(rows) == sorted(_student(name) for name, *_ in CASES)


@pytest.mark.parametrize("case", CASES, ids=[_student(c[0]) for c in CASES])
def test_bad_input_gets_a_clear_row(graded, case):
    """Does this submission get the right status, a message saying what happened, and the scores it earned?"""
    name, _, status, words, scores = case
    row = graded[1][_student(name)]
    assert row["status"] in ((status,) if isinstance(status, str) else status), row
    assert words in row["message"], row["message"]
    want = scores or dict.fromkeys(CRITERIA, 0)
    assert {c: float(row[c]) for c in CRITERIA} == want, row
    if status == "invalid":  # nothing could be read, so nothing could be measured
        assert float(row["quality"]) == 0.0, row
    else:
        assert 0.0 < float(row["quality"]) <= 10.0, row


def test_notes_explain_duplicates_and_deletions(graded):
    """Is the student told which duplicated answer was graded?"""
    page = (graded[2] / "out" / "feedback" / "duplicated_cells.html").read_text()
    assert "appears 2 times; the first one was graded" in page


def test_huge_output_was_cut_and_kept_within_budget(graded):
    """Was the 300 MB of output cut off in the stored notebook, with a notice?"""
    path = graded[2] / "course" / "autograded" / "huge_output" / "lab07_01" / NOTEBOOK
    assert path.stat().st_size < 20 * 2**20
    assert "output cut off" in path.read_text()
