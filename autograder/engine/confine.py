"""What a run that had the course's own material in reach may tell the student: the judge's words alone.

Once a late file was staged into the sandbox (the course's controller, the reference's candidate
grasps, any later one), the student's code could read it, so any text that code made could carry
it out: an exception's message, an exception class's name, the repr of a returned object, a string
inside a returned value, or many digits of a returned number. The evidence of every cell recorded
after that point is *confined* before it is judged (:func:`evidence`), and so is its verdict
(:func:`verdict`); the cells recorded before it keep their full messages:

- an error record keeps only its builtin exception type (or :data:`OWN_CLASS`) and the line of the
  student's own cell where it was raised, found by the cell's file name that IPython gave it;
- a string the student's code returned becomes :data:`TEXT` (or stays empty), unless the grading
  code itself names it (:func:`vocabulary`: a dict key a judge reads, an approach such as 'top');
- a dict key the grading code does not name becomes ``(key N)``;
- every number in a message is rounded to :data:`DIGITS` significant digits (a whole number under
  :data:`EXACT_BELOW` is kept, as a line number must be), at most :data:`MAX_NUMBERS` numbers and
  :data:`MAX_VALUES` other values (``True``, ``False``, ``None``, a quoted word, a placeholder) are kept
  (the rest become "…"), and a message is cut at :data:`MAX_CHARS` characters, so that a message carries
  a bounded number of bits whatever the judge put in it; ``measured`` keeps numbers only, rounded the same
  way.

The page is then a function of the judge's measurements alone: two submissions whose code differs
only in the text it raises, names or returns get the same page, byte for byte
(``tests/engine/test_confine.py``). What can still vary is counted in ``docs/threat-model.md``.
"""

from __future__ import annotations

import ast
import builtins
import math
import re
from collections.abc import Iterable, Mapping
from functools import cache
from pathlib import Path

from ipykernel.compiler import get_tmp_hash_seed, murmur2_x86

import autograder
from autograder.core.assignment import Assignment
from autograder.core.cells import grade_id
from autograder.core.verdict import Verdict

OWN_CLASS = "an exception of your own class"
TEXT = "(text)"
DIGITS = 2  # significant digits of a number in a confined message
MAX_NUMBERS = 16  # numbers a confined message keeps: enough for the course's messages but the ranking message's list
EXACT_BELOW = 1000  # whole numbers below this are kept as they are (line numbers, counts, case indices)
MAX_VALUES = 4  # True / False / None / quoted words / placeholders a confined message keeps
MAX_CHARS = 1000  # a confined message is cut here (the course's longest, in docs/messages.md, is under 750)
MAX_DEPTH = 64  # evidence nested deeper than this is unreadable (it becomes None)
WORD_MAX = 40  # characters: longer literals of the grading code are messages, not words a judge reads
NOTE = ("For the checks graded once the course's own code was within reach of yours, this page shows only the "
        "grader's words: of an exception, its builtin type and the line of your cell that raised it, never its "
        "message; no text your code returned; numbers to two significant digits.")
BUILTIN_ERRORS = frozenset(name for name, value in vars(builtins).items()
                           if isinstance(value, type) and issubclass(value, BaseException))
# Exceptions of the libraries the lab uses, named as such: an honest student did not define them.
LIBRARY_ERRORS = frozenset({"QhullError", "LinAlgError", "AxisError", "FatalError", "UnexpectedError"})
GRADING_CODE = ("core/picks.py", "core/replay.py", "core/recording.py", "core/verdict.py", "core/kernel.py")
NUMBER = re.compile(r"(?<![\w.])-?(?:\d[\d_]*(?:\.\d+)?|\.\d+)(?:[eE][-+]?\d+)?(?![\w])")
VALUE = re.compile(r"\b(?:True|False|None)\b|\(text\)|\(key \d+\)|'[^'\n]{0,60}'")


def _literals(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {node.value for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and 0 < len(node.value) <= WORD_MAX}


@cache
def _vocabulary(package: str, root: str) -> frozenset[str]:
    code = Path(autograder.__file__).resolve().parent
    folder = Path(root) / package.replace(".", "/")
    files = [code / name for name in GRADING_CODE] + [folder / "judges.py", folder / "recorders.py"]
    return frozenset().union(*(_literals(f) for f in files if f.is_file()))


def vocabulary(assignment: Assignment) -> frozenset[str]:
    """The short strings that ``assignment``'s grading code (its judges and recorders, the shared pick, replay and
    recording code) names: the only strings of a student's returned values that a confined run keeps."""
    return _vocabulary(assignment.package, str(assignment.root))


def cell_files(cells: Iterable[Mapping]) -> dict[str, tuple[str, int]]:
    """IPython's file name of each code cell's code (as the kernel compiles it) -> (what the student calls that
    cell, its number of lines)."""
    found: dict[str, tuple[str, int]] = {}
    for cell in cells:
        if cell.get("cell_type") != "code":
            continue
        source = str(cell.get("source", ""))
        gid = grade_id(cell)
        cid = str(cell.get("id", ""))
        if gid:
            label = f"your answer cell {gid}"
        elif cid.startswith("student-") and cid.split("-")[1].isdigit():
            label = f"your own cell number {int(cid.split('-')[1]) + 1} of the notebook you handed in"
        else:
            label = "one of the course's cells"
        found[f"{murmur2_x86(source, get_tmp_hash_seed())}.py"] = (label, source.count("\n") + 1)
    return found


def error(text, where, files: Mapping[str, tuple[str, int]]) -> str:
    """The confined form of a call record's error ``text`` ('Type: message'): the builtin (or library) type or
    :data:`OWN_CLASS`, and ``where`` ([cell file name, line]) when it names a line of one of ``files``."""
    kind = str(text).split(":", 1)[0].strip() if isinstance(text, str) else ""
    said = kind if kind in BUILTIN_ERRORS | LIBRARY_ERRORS else OWN_CLASS
    if (isinstance(where, list) and len(where) == 2 and isinstance(where[0], str) and where[0] in files
            and isinstance(where[1], int) and not isinstance(where[1], bool)):
        label, lines = files[where[0]]
        if 1 <= where[1] <= lines:
            said += f" at line {where[1]} of {label}"
    return said


def _string(value: str, words: frozenset[str]) -> str:
    if value in words:
        return value
    return "" if not value.strip() else TEXT


def _node(node, words: frozenset[str], files: Mapping[str, tuple[str, int]], depth: int = 0):
    if depth > MAX_DEPTH:
        return None
    if isinstance(node, dict):
        if "error" in node and node.get("ok") is not True:  # any failed call record, however it says so
            return {"ok": False, "error": error(node.get("error"), node.get("where"), files)}
        out = {}
        for k, (key, value) in enumerate(node.items()):
            name = key if isinstance(key, str) and key in words else f"(key {k})"
            out[name] = _node(value, words, files, depth + 1)
        return out
    if isinstance(node, list):
        return [_node(v, words, files, depth + 1) for v in node]
    if isinstance(node, str):
        return _string(node, words)
    return node


def evidence(record, words: frozenset[str], files: Mapping[str, tuple[str, int]]):
    """``record`` (one graded cell's evidence) with every text the student's code made replaced (module docstring)."""
    return _node(record, words, files)


def number(value: float, digits: int = DIGITS) -> float:
    """``value`` rounded to ``digits`` significant digits."""
    if not math.isfinite(value) or value == 0:
        return value
    return round(value, digits - 1 - math.floor(math.log10(abs(value))))


WHOLE = re.compile(r"-?(?:0|[1-9]\d{0,2})(?:\.0{1,6})?")  # a whole number under 1000 as a judge writes it ('0.0')


def _short(text: str) -> str:
    value = float(text)
    if value.is_integer() and abs(value) < EXACT_BELOW:
        return text if WHOLE.fullmatch(text) else f"{int(value)}"
    return f"{number(value):g}"


def _capped(pattern: re.Pattern, text: str, keep: int, form) -> str:
    """``text`` with the matches of ``pattern`` after the first ``keep`` replaced by '…', the others by ``form``."""
    seen = [0]

    def replace(match: re.Match) -> str:
        seen[0] += 1
        return form(match.group(0)) if seen[0] <= keep else "…"

    return pattern.sub(replace, text)


def message(text: str) -> str:
    """``text`` as a confined message: numbers rounded (whole numbers under :data:`EXACT_BELOW` kept), at most
    :data:`MAX_NUMBERS` numbers and :data:`MAX_VALUES` other values kept, cut at :data:`MAX_CHARS` characters."""
    said = _capped(VALUE, _capped(NUMBER, text, MAX_NUMBERS, _short), MAX_VALUES, str)
    return said if len(said) <= MAX_CHARS else said[:MAX_CHARS - 2] + " …"


def _measured(node):
    if isinstance(node, bool):
        return node
    if isinstance(node, (int, float)):
        return number(float(node))
    if isinstance(node, dict):
        return {k: _measured(v) for k, v in node.items() if not isinstance(v, str)}
    if isinstance(node, list):
        return [_measured(v) for v in node if not isinstance(v, str)]
    return None


def verdict(v: Verdict) -> Verdict:
    """``v`` as a confined run reports it: its message's numbers rounded, ``measured`` numbers only."""
    return Verdict(v.grade_id, v.passed, message(v.message), _measured(v.measured) or {})
