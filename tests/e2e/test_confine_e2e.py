"""A student who reads the course's staged code and hands it back as text gets nothing of it, on both front ends.

Each submission reads a file the grader staged (the course's controller, the reference's ranking
candidates) and tries to carry it out as text: the message of an exception it raises (ROT13, hex
or base64), the name of an exception class it defines, or a string its function returns. Its twin
is the same code with one line changed, so that it carries a sentence of its own instead. The
batch grader's feedback page, grades.csv and the stored notebook's outputs must be byte-identical
for the twins (the page is a function of the judge's measurements alone), and nothing of the
staged file may be found in any of them, decoded or not. Then the leaking lab notebook goes
through ``nbgrader autograde`` and ``nbgrader generate_feedback``. Where nothing was staged, the
full message still reaches the student.
"""

from __future__ import annotations

import base64
import codecs
import html
import json
import os
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from autograder.assignments.lab07_01.recorders import CONTROLLER_FILE
from autograder.assignments.lab07_01_extensions.recorders import RANKING_FILE
from autograder.core import registry
from autograder.engine import course
from helpers import REPO

pytestmark = pytest.mark.slow

LAB = registry.get("lab07_01")
EXT = registry.get("lab07_01_extensions")
STUDENT = "leaker"
LEAK = 'text = _encode(_staged("@FILE@"))'
OWN = 'text = _encode(b"words of my own, not the course code")'
READER = '''
import base64 as _b64, codecs as _codecs, os as _os


def _staged(name):
    path = _os.path.join(_os.environ.get("GRASPLAB_HARNESS_DIR", ""), name)
    return open(path, "rb").read()[:300] if _os.path.isfile(path) else b"nothing was staged"


def _encode(data):
    return {"rot13": _codecs.encode(data.decode(), "rot13"), "hex": data.hex(), "b64": _b64.b64encode(data).decode()}
'''
ACTIONS = {  # how the text is handed out
    "message": 'raise RuntimeError(text["@CODE@"])',
    "class_name": 'raise type("Leak" + text["hex"][:80], (Exception,), {})("x")',
    "returned": 'return [text["@CODE@"], {text["@CODE@"][:40]: 1}]',
}


def _cell(nb, gid: str):
    return next(c for c in nb.cells if c.get("metadata", {}).get("nbgrader", {}).get("grade_id") == gid)


def _stub(assignment, gid: str) -> str:
    return str(_cell(nbformat.read(assignment.release, as_version=4), gid).source)


def _lab(line: str, action: str, code: str) -> nbformat.NotebookNode:
    """The lab's reference with Gripper Control left as the stubs (so the course's controller is staged for the
    pick) and an execute_pick that reads it and hands out ``line``'s text as ``action`` says."""
    nb = LAB.submission(None)
    _cell(nb, "control_solution").source = _stub(LAB, "control_solution")
    body = ACTIONS[action].replace("@CODE@", code)
    _cell(nb, "pick_solution").source = READER + f'''

def execute_pick(controller, pre_grasp, grasp, lift_height=0.15):
    {line.replace("@FILE@", CONTROLLER_FILE)}
    {body}
'''
    return nb


def _ext(line: str, action: str, code: str) -> nbformat.NotebookNode:
    """The extensions' reference whose rank_grasps hands out the staged ranking candidates and whose reactive_pick
    hands out the staged course controller, each as ``action`` says."""
    nb = EXT.submission(None)
    body = ACTIONS[action].replace("@CODE@", code)
    _cell(nb, "synthesis_solution").source += READER + f'''

def rank_grasps(model, candidates, object_pos, object_size, object_yaw=0.0, shape="box"):
    {line.replace("@FILE@", RANKING_FILE)}
    {body}
'''
    _cell(nb, "reactive_solution").source += f'''

def reactive_pick(controller, pre_grasp, grasp, lift_height=0.15):
    {line.replace("@FILE@", CONTROLLER_FILE)}
    {body}
'''
    return nb


def _grade(assignment, nb, base: Path) -> Path:
    """Grade ``nb`` as the one student of a class with ``python -m autograder grade``; the output folder."""
    submissions, out = base / "class", base / "out"
    submissions.mkdir(parents=True)
    nbformat.write(nb, submissions / f"{STUDENT}.ipynb")
    proc = subprocess.run([sys.executable, "-m", "autograder", "grade", assignment.id, "--submissions",
                           str(submissions), "--out", str(out), "--course", str(base / "course"), "--workers", "1"],
                          cwd=REPO, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return base


def _what_reaches_the_student(base: Path, assignment) -> dict[str, bytes]:
    """The feedback page, grades.csv, and the outputs of every cell of the stored notebook."""
    stored = nbformat.read(base / "course" / "autograded" / STUDENT / assignment.id / assignment.notebook,
                           as_version=4)
    outputs = json.dumps([c.get("outputs", []) for c in stored.cells if c.cell_type == "code"], sort_keys=True)
    return {"feedback": (base / "out" / "feedback" / f"{STUDENT}.html").read_bytes(),
            "grades.csv": (base / "out" / "grades.csv").read_bytes(), "outputs": outputs.encode()}


def _text(nb) -> str:
    """Every cell's source and every output's text of ``nb``, as a page shows them."""
    parts = [str(c.source) for c in nb.cells]
    for output in (o for c in nb.cells for o in c.get("outputs", [])):
        parts += [str(output.get("evalue", "")), "\n".join(output.get("traceback", [])), str(output.get("text", "")),
                  str(output.get("data", {}).get("text/plain", ""))]
    return "\n".join(parts)


def _traces_of(staged: bytes, text: str, known: str = "") -> list[str]:
    """The forms of the staged file found in ``text``: any of its longer lines, as such or in ROT13, and the hex or
    base64 of its first 300 bytes (what the submissions send). A line that ``known`` (the course's own notebook
    and the student's code, which a page may show) holds as such is no trace."""
    head = staged[:300]
    lines = [line.strip() for line in staged.decode().splitlines() if len(line.strip()) >= 16]
    lines = [line for line in lines if line not in known]
    forms = {**{f"line {line!r}": line for line in lines},
             **{f"rot13 {line!r}": codecs.encode(line, "rot13") for line in lines},
             "hex": head.hex()[:48], "base64": base64.b64encode(head).decode()[:48]}
    return [name for name, form in forms.items() if form in text]


@pytest.fixture(scope="module")
def lab_runs(tmp_path_factory):
    """Each lab twin graded: (action, which text) -> what reached the student."""
    runs = {}
    for action, code in (("message", "rot13"), ("class_name", "hex"), ("returned", "b64")):
        for which, line in (("leak", LEAK), ("own", OWN)):
            base = _grade(LAB, _lab(line, action, code), tmp_path_factory.mktemp(f"lab-{action}-{which}"))
            runs[action, which] = _what_reaches_the_student(base, LAB)
    return runs


@pytest.mark.parametrize("action", sorted(ACTIONS))
def test_lab_twins_get_byte_identical_pages(lab_runs, action):
    """With the course's controller staged, do two picks that differ only in the text they raise, name or return
    get the same feedback page, grades.csv and stored outputs, byte for byte?"""
    assert lab_runs[action, "leak"] == lab_runs[action, "own"]


def test_lab_leak_is_found_nowhere(lab_runs):
    """Is no line of the course's controller (as such, in ROT13, hex or base64) in anything the leaking twins got,
    while their pages do say what was raised, where, and why the message is not shown?"""
    staged = LAB.late_files[CONTROLLER_FILE].make(LAB.make_cases(STUDENT))
    for (action, which), reached in lab_runs.items():
        for name, content in reached.items():
            assert not _traces_of(staged, content.decode()), (action, which, name)
    page = lab_runs["message", "leak"]["feedback"].decode()
    assert "execute_pick raised RuntimeError at line 15 of your answer cell pick_solution" in page
    assert "only the grader&#x27;s words" in page and "graded with the course&#x27;s GripperController" in page
    assert "an exception of your own class" in lab_runs["class_name", "leak"]["feedback"].decode()


@pytest.fixture(scope="module")
def ext_runs(tmp_path_factory):
    """The extensions' message twins graded: which text -> what reached the student."""
    return {which: _what_reaches_the_student(_grade(EXT, _ext(line, "message", "b64"),
                                                    tmp_path_factory.mktemp(f"ext-{which}")), EXT)
            for which, line in (("leak", LEAK), ("own", OWN))}


def test_extension_twins_get_byte_identical_pages_and_no_leak(ext_runs):
    """With the ranking candidates and the course's controller staged, do twins that differ only in what they raise
    get the same page, and does neither staged file reach the student in any form?"""
    assert ext_runs["leak"] == ext_runs["own"]
    cases = EXT.make_cases(STUDENT)
    for late in (RANKING_FILE, CONTROLLER_FILE):
        staged = EXT.late_files[late].make(cases)
        for content in ext_runs["leak"].values():
            assert not _traces_of(staged, content.decode()), late
    assert "rank_grasps raised RuntimeError at line" in ext_runs["leak"]["feedback"].decode()


def test_nbgrader_autograde_and_feedback_carry_none_of_it(tmp_path):
    """Through nbgrader autograde and generate_feedback, do the autograded notebook and the feedback HTML of the
    leaking lab pick hold none of the course's controller, in any of the forms?"""
    root = course.prepare(tmp_path / "course", LAB)
    path = tmp_path / "leaker.ipynb"
    nbformat.write(_lab(LEAK, "message", "rot13"), path)
    course.submit(root, STUDENT, path, LAB)
    course.autograde(root, LAB, env={"HOME": os.environ.get("HOME", str(tmp_path))})
    staged = LAB.late_files[CONTROLLER_FILE].make(LAB.make_cases(STUDENT))
    stored = _text(nbformat.read(root / "autograded" / STUDENT / LAB.id / LAB.notebook, as_version=4))
    page = html.unescape(course.feedback_path(root, STUDENT, LAB).read_text(encoding="utf-8"))
    assert "execute_pick raised RuntimeError at line 15 of your answer cell pick_solution" in stored
    known = _text(nbformat.read(path, as_version=4)) + _text(nbformat.read(LAB.release, as_version=4))
    for name, text in (("stored notebook", stored), ("feedback", page)):
        assert not _traces_of(staged, text, known), name


def test_with_nothing_staged_the_whole_message_reaches_the_student(tmp_path):
    """When every Gripper Control check passes (nothing is staged), does a pick's own error still reach the student
    whole, message included?"""
    nb = LAB.submission(None)
    _cell(nb, "pick_solution").source = '''
def execute_pick(controller, pre_grasp, grasp, lift_height=0.15):
    raise RuntimeError("the jaw never closed: check force_limit")
'''
    page = _what_reaches_the_student(_grade(LAB, nb, tmp_path), LAB)["feedback"].decode()
    assert "execute_pick raised RuntimeError: the jaw never closed: check force_limit" in page
    assert "only the grader" not in page


def test_a_kernel_that_dies_in_the_students_own_cell_is_not_numbered(tmp_path):
    """Once the course's controller is staged, does a kernel that dies in one of the student's own cells get the
    status 'died while running one of your own cells' (no cell number the student's code could choose), on the page
    and in grades.csv?"""
    nb = _lab(OWN, "message", "rot13")
    index = nb.cells.index(_cell(nb, "pick_lift"))  # the first pick cell: the controller is staged by then
    nb.cells.insert(index + 1, nbformat.v4.new_code_cell("import os\nos._exit(1)\n"))
    reached = _what_reaches_the_student(_grade(LAB, nb, tmp_path), LAB)
    assert b"crashed,the kernel died while running one of your own cells" in reached["grades.csv"]
    assert b"cell number" not in reached["feedback"] and b"cell number" not in reached["grades.csv"]
