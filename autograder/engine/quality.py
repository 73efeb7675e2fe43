"""Code Quality: a suggested score (0 to 10) measured on a student's answer cells.

The instructor grades Code Quality by hand; this module only suggests a score, with a comment
that names every deduction, so that the instructor starts from facts rather than a blank box.
It reads the answer cells only (the cells the release marks as solution cells, matched by
nbgrader ``grade_id``, the first code cell of each), never runs them, and asks ruff for its
findings in a subprocess.

Rubric (the notebook's ``quality_code`` cell shows the same text to students):

- **documented (3 points):** 1 point off for each function, method or class without a
  docstring. Dunder methods such as ``__init__`` are described by their class's docstring and
  functions nested inside a function by their outer function's, so neither needs one.
- **modular (3 points):** the longest function may have 50 code lines (blank lines, comments
  and the docstring do not count); 1 point off when it is longer, and 1 more for each further
  25 lines. 1 point off for each block of 6 or more code lines that repeats an earlier block
  (whitespace and comments ignored).
- **clean (4 points):** 1 point off for each unused import, unused local variable, unused
  redefinition or line of commented-out code (ruff F401, F841, F811, ERA001); 2 points off for
  each answer cell that does not parse or is too long to measure; 0.5 off for each other ruff
  finding (the rules ``E``, ``W``, ``F``, ``B``, ``N`` at line length 120, minus F821 and E402,
  which a notebook's names from other cells set off). ``# noqa`` comments are ignored.
- **answered:** the three parts add up to 10, which is then scaled by the share of the
  release's stub functions (``raise NotImplementedError()``) that have an answer. Code Quality
  is earned, not given: a function counts as answered only when

  1. its body is no variant of a stub: ``pass``, ``...``, ``return None``, ``return``, a bare
     ``raise``, ``raise NotImplementedError(...)``, a docstring alone, or any mix of these with
     comments and strings (its last definition in the answer cells counts), and
  2. its own criterion earned at least one autograded point in this grading (``earned``). The
     criterion of a function is that of the release's answer cell that asks for it, by the
     cell's grade-id prefix (``pose_solution`` -> ``pose``), wherever the student defines it.

  A function that carries no points (its cell's prefix names no autograded criterion, e.g.
  ``generate_side_grasp`` in ``side_solution``) should count when its own self-check passes in
  the graded run. Self-check cells are left out of graded runs, and no other evidence of such a
  function is recorded there, so for it rule 2 is skipped: it counts when it is no stub variant.
  That is weaker than the rule it stands for (``return 0`` passes it); the instructor's review
  covers it. A blank release, and one whose stubs say ``return None`` instead, score 0.
  Without ``earned`` (``earned=None``: callers that have no grades, such as a quick look at a
  notebook), rule 2 is skipped for every function.

No part goes below 0; the score is rounded to the nearest half point.
"""

from __future__ import annotations

import ast
import io
import json
import math
import re
import subprocess
import sys
import tempfile
import tokenize
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import nbformat

from autograder.core import cells
from autograder.core.assignment import Assignment, UnknownCell
from autograder.engine.assemble import answer_sources

MAX_POINTS = 10.0
PARTS = {"documented": 3.0, "modular": 3.0, "clean": 4.0}
RUFF_SELECT = ("E", "W", "F", "B", "N", "ERA")
RUFF_IGNORE = ("F821", "E402")  # names and imports that come from other cells
LINE_LENGTH = 120
UNUSED_CODES = frozenset({"F401", "F841", "F811", "ERA001"})
FREE_FUNCTION_LINES = 50  # code lines a function may have before it costs a point
LINES_PER_POINT = 25  # each further this many lines costs one more point
DUPLICATE_LINES = 6  # a repeated block of this many code lines costs a point
UNPARSED_COST = 2.0
FINDING_COST = 0.5
MARKER = re.compile(r"^Suggested Code Quality: (\d+(?:\.\d+)?) / 10\b")
RUFF_TIMEOUT_S = 60.0
MAX_CELL_CHARS = 200_000  # a longer answer cell is not measured (it counts as not parsing)
EARNED_MIN = 1.0  # autograded points a function's criterion must earn for the function to count as answered
_LISTED = 6  # findings listed by name in the comment before "and N more"


class RuffFailed(RuntimeError):
    """ruff could not check the answer cells; the message holds its output."""


@dataclass(frozen=True)
class Answer:
    """One answer cell: its nbgrader ``grade_id`` and its source text."""

    grade_id: str
    source: str


@dataclass(frozen=True)
class Function:
    """A function, method or class defined in an answer cell.

    Attributes:
        name: qualified name, e.g. ``GripperController.move_to_pose``.
        cell: grade_id of the answer cell that defines it.
        line: its first line in that cell (1-based).
        code_lines: lines of its body that hold code (no blank, comment or docstring lines).
        documented: whether it has a docstring.
        needs_docstring: False for dunder methods, nested functions and stubs.
        stub: its body is a stub variant (see :func:`is_stub_body`).
        is_class: a class rather than a function.
    """

    name: str
    cell: str
    line: int
    code_lines: int
    documented: bool
    needs_docstring: bool
    stub: bool
    is_class: bool = False


@dataclass(frozen=True)
class Finding:
    """One ruff finding in an answer cell (``line`` is 1-based within the cell)."""

    cell: str
    line: int
    code: str
    message: str


@dataclass(frozen=True)
class Duplicate:
    """A block of ``length`` code lines that repeats the block at ``first_cell``:``first_line``."""

    cell: str
    line: int
    length: int
    first_cell: str
    first_line: int


@dataclass(frozen=True)
class Signals:
    """Everything measured on a submission's answer cells.

    Attributes:
        functions: every function, method and class, in source order.
        findings: ruff findings (syntax errors excluded; see ``unparsed``).
        duplicates: repeated blocks of code.
        unparsed: (grade_id, what is wrong) of each answer cell that is not valid Python or is too long.
        asked: qualified names of the functions the release leaves as stubs.
        ruff_error: why ruff could not check the cells (empty when it did).
        asked_in: asked name -> grade id of the release's answer cell that asks for it.
    """

    functions: tuple[Function, ...]
    findings: tuple[Finding, ...]
    duplicates: tuple[Duplicate, ...]
    unparsed: tuple[tuple[str, str], ...]
    asked: tuple[str, ...]
    ruff_error: str = ""
    asked_in: Mapping[str, str] = field(default_factory=dict)

    @property
    def written(self) -> tuple[str, ...]:
        """The asked functions whose last definition in the answer cells is no stub variant."""
        last = {f.name: f for f in self.functions}
        return tuple(name for name in self.asked
                     if name in last and not last[name].stub and not last[name].is_class)

    @property
    def answered(self) -> tuple[str, ...]:
        """The asked functions that are written (:attr:`written`), whatever their criterion earned."""
        return self.written

    def unearned(self, earned: Earned | None) -> tuple[str, ...]:
        """The written functions whose own criterion earned under ``EARNED_MIN`` points (none if ``earned=None``)."""
        if earned is None:
            return ()
        return tuple(name for name in self.written
                     if (c := earned.criterion(self.asked_in.get(name, ""))) is not None
                     and float(earned.points[c]) < EARNED_MIN)

    def answered_given(self, earned: Earned | None) -> tuple[str, ...]:
        """The asked functions that count as answered: written, and (with ``earned``) their criterion earned points."""
        unearned = set(self.unearned(earned))
        return tuple(name for name in self.written if name not in unearned)


class Earned(NamedTuple):
    """The autograded points each criterion of ``assignment`` earned in one grading.

    Attributes:
        assignment: whose rubric ties an answer cell to its criterion.
        points: criterion name -> points earned, naming every autograded criterion (0 for none earned).
    """

    assignment: Assignment
    points: Mapping[str, float]

    def criterion(self, grade_id: str) -> str | None:
        """The criterion answer cell ``grade_id`` belongs to (:meth:`Assignment.criterion_of`), if ``points`` names it;
        None when the cell carries no autograded points (no criterion's prefix, or a criterion graded by hand)."""
        try:
            name = self.assignment.criterion_of(grade_id).name
        except UnknownCell:
            return None
        return name if name in self.points else None


@dataclass(frozen=True)
class Deduction:
    """Points taken off one rubric part, and why (in words a student understands)."""

    part: str
    points: float
    reason: str


@dataclass(frozen=True)
class Suggestion:
    """A suggested Code Quality score.

    Attributes:
        points: the suggestion, 0 to 10 in steps of 0.5.
        parts: rubric part -> points earned in it before scaling (max in ``PARTS``).
        deductions: every deduction, in rubric order.
        answered: asked functions that count as answered (see the module docstring).
        asked: functions the release leaves for the student.
        comment: the human-readable explanation; its first line matches ``MARKER``.
    """

    points: float
    parts: dict[str, float]
    deductions: tuple[Deduction, ...]
    answered: int
    asked: int
    comment: str


# -- reading the answer cells ----------------------------------------------------------------


def _strip_magics(source: str) -> str:
    """``source`` with IPython magics and shell lines blanked, so line numbers stay put."""
    return "\n".join("" if line.lstrip().startswith(("%", "!")) else line for line in source.split("\n"))


def answer_cells(nb: nbformat.NotebookNode | None, template: nbformat.NotebookNode) -> tuple[Answer, ...]:
    """The student's answer cells, in the template's order (a missing one is an empty cell).

    They are the cells grading took as the answers (:func:`autograder.engine.assemble.answer_sources`):
    found by grade id, cell id, stub text or signature, the last of duplicates.

    Args:
        nb: the submission, or None when there is none.
        template: the release notebook, which says which grade_ids are answer cells.
    """
    theirs = answer_sources(template, nb) if nb is not None else {}
    return tuple(Answer(gid, _strip_magics(theirs.get(gid) or "")) for gid in cells.answer_ids(template))


# -- functions and docstrings ----------------------------------------------------------------


def _is_stub_statement(stmt: ast.stmt) -> bool:
    """One statement of a stub: ``pass``, a bare constant (a string or ``...``), ``return``, ``return None``,
    a bare ``raise`` or ``raise NotImplementedError`` (called or not, ``from`` anything)."""
    if isinstance(stmt, ast.Pass):
        return True
    if isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant):
        return isinstance(stmt.value.value, str) or stmt.value.value is Ellipsis
    if isinstance(stmt, ast.Return):
        return stmt.value is None or (isinstance(stmt.value, ast.Constant) and stmt.value.value is None)
    if isinstance(stmt, ast.Raise):
        if stmt.exc is None:
            return True
        exc = stmt.exc.func if isinstance(stmt.exc, ast.Call) else stmt.exc
        name = exc.id if isinstance(exc, ast.Name) else exc.attr if isinstance(exc, ast.Attribute) else ""
        return name in ("NotImplementedError", "NotImplemented")
    return False


def is_stub_body(body: list[ast.stmt]) -> bool:
    """Whether a function body is a variant of a stub: it holds only stub statements (:func:`_is_stub_statement`).

    Comments are not statements, so ``pass``, ``...``, ``return None``, ``return``, a bare
    ``raise``, ``raise NotImplementedError(...)``, a docstring alone, and any mix of these with
    comments and strings, are all stubs; a body with any other statement is not.
    """
    return all(_is_stub_statement(stmt) for stmt in body)


def _docstring_node(stmt: ast.stmt) -> bool:
    return isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant) and isinstance(stmt.value.value, str)


def _docstring_lines(tree: ast.AST) -> set[int]:
    """Line numbers (1-based) taken by docstrings of the module, its classes and functions."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            if node.body and _docstring_node(node.body[0]):
                first = node.body[0]
                lines.update(range(first.lineno, (first.end_lineno or first.lineno) + 1))
    return lines


def _code_lines(source: str, tree: ast.AST) -> list[int]:
    """Line numbers (1-based) of ``source`` that hold code: not blank, comment or docstring."""
    docs = _docstring_lines(tree)
    return [i for i, line in enumerate(source.split("\n"), start=1)
            if line.strip() and not line.strip().startswith("#") and i not in docs]


def _functions_in(answer: Answer, tree: ast.Module) -> list[Function]:
    code = _code_lines(answer.source, tree)
    found: list[Function] = []

    def visit(nodes: Iterable[ast.stmt], prefix: str, in_function: bool) -> None:
        for node in nodes:
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                continue
            is_class = isinstance(node, ast.ClassDef)
            name = f"{prefix}{node.name}"
            end = node.end_lineno or node.lineno
            stub = not is_class and is_stub_body(node.body)
            dunder = node.name.startswith("__") and node.name.endswith("__")
            found.append(Function(
                name=name, cell=answer.grade_id, line=node.lineno,
                code_lines=sum(1 for i in code if node.lineno < i <= end),
                documented=bool(node.body) and _docstring_node(node.body[0]),
                needs_docstring=not (dunder or in_function or stub), stub=stub, is_class=is_class))
            visit(node.body, f"{name}.", in_function or not is_class)

    visit(tree.body, "", False)
    return found


def _parse(answer: Answer) -> ast.Module | str:
    """The cell's syntax tree, or why it does not parse (a phrase that follows the cell's name)."""
    try:
        return ast.parse(answer.source)
    except SyntaxError as exc:
        return f"is not valid Python (line {exc.lineno}: {exc.msg})"
    except (ValueError, RecursionError, MemoryError) as exc:
        return f"is not valid Python ({type(exc).__name__})"


# -- ruff ------------------------------------------------------------------------------------


def _joined(answers: tuple[Answer, ...]) -> tuple[str, list[tuple[str, int]]]:
    """All cells in one file, and for each file line (0-based) its (grade_id, cell line)."""
    lines: list[str] = []
    origin: list[tuple[str, int]] = []
    for answer in answers:
        for i, line in enumerate(answer.source.split("\n"), start=1):
            lines.append(line)
            origin.append((answer.grade_id, i))
        lines.append("")
        origin.append((answer.grade_id, len(answer.source.split("\n")) + 1))
    return "\n".join(lines) + "\n", origin


_FILE_LINE = re.compile(r"\bfrom line (\d+)\b")  # ruff naming another line of the one file (F811, F402)


def _place(origin: list[tuple[str, int]], row: int) -> tuple[str, int]:
    """(grade id, line in that cell) of line ``row`` (1-based) of the one file of all cells."""
    return origin[min(row, len(origin)) - 1]


def _cell_line(origin: list[tuple[str, int]], row: int) -> str:
    """``from <grade_id> line <n>``: a line of the one file of all cells, named by its cell."""
    cell, line = _place(origin, row)
    return f"from {cell} line {line}"


def ruff_findings(answers: tuple[Answer, ...]) -> tuple[Finding, ...]:
    """ruff's findings on the answer cells, with the project's own configuration kept out.

    The cells are written to one temporary file (so an import in one cell counts as used in
    another) and checked with ``--isolated`` and this module's fixed rule selection.
    """
    text, origin = _joined(answers)
    if not text.strip():
        return ()
    with tempfile.TemporaryDirectory(prefix="grasplab-quality-") as tmp:
        path = Path(tmp) / "answers.py"
        path.write_text(text, encoding="utf-8")
        command = [sys.executable, "-m", "ruff", "check", "--isolated", "--no-cache", "--ignore-noqa",
                   "--output-format", "json", "--select", ",".join(RUFF_SELECT), "--ignore", ",".join(RUFF_IGNORE),
                   "--line-length", str(LINE_LENGTH), "--target-version", "py310", str(path)]
        try:
            proc = subprocess.run(command, cwd=tmp, capture_output=True, text=True, timeout=RUFF_TIMEOUT_S)
        except subprocess.TimeoutExpired as exc:
            raise RuffFailed(f"ruff took longer than {RUFF_TIMEOUT_S:g} s") from exc
    if proc.returncode not in (0, 1):
        raise RuffFailed(f"ruff exited {proc.returncode}: {proc.stderr.strip()[-2000:]} "
                         "(install it with: python -m pip install ruff)")
    findings = []
    for item in json.loads(proc.stdout or "[]"):
        code = item.get("code") or "invalid-syntax"
        if code == "invalid-syntax":
            continue  # reported once per cell as "does not parse"
        cell, line = _place(origin, int(item["location"]["row"]))
        message = _FILE_LINE.sub(lambda m: _cell_line(origin, int(m.group(1))), str(item.get("message", "")))
        findings.append(Finding(cell, line, code, message))
    return tuple(findings)


# -- duplicated code -------------------------------------------------------------------------

_PUNCTUATION = re.compile(r"[()\[\]{},:;]*")


def _without_comments(source: str) -> str:
    """``source`` with its comments removed (the text is kept as is if it does not tokenize)."""
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(source).readline))
    except (tokenize.TokenError, SyntaxError):
        return source
    lines = source.split("\n")
    for tok in reversed(tokens):
        if tok.type == tokenize.COMMENT:
            row, col = tok.start
            lines[row - 1] = lines[row - 1][:col]
    return "\n".join(lines)


def normalized_lines(answer: Answer, tree: ast.Module) -> list[tuple[str, int]]:
    """(line with whitespace collapsed, cell line) of each code line; bracket-only lines dropped."""
    text = _without_comments(answer.source).split("\n")
    out = []
    for i in _code_lines(answer.source, tree):
        norm = " ".join(text[i - 1].split())
        if norm and not _PUNCTUATION.fullmatch(norm):
            out.append((norm, i))
    return out


def duplicates(parsed: list[tuple[Answer, ast.Module]], size: int = DUPLICATE_LINES) -> tuple[Duplicate, ...]:
    """Blocks of at least ``size`` normalized code lines that repeat an earlier block.

    Each maximal run of repeated ``size``-line windows is one block; a window counts only when
    it does not overlap the earlier copy it repeats.
    """
    seq = [(norm, answer.grade_id, line) for answer, tree in parsed for norm, line in normalized_lines(answer, tree)]
    first: dict[tuple[str, ...], int] = {}
    repeats: dict[int, int] = {}  # window start -> start of the earlier copy
    for i in range(len(seq) - size + 1):
        key = tuple(norm for norm, _, _ in seq[i:i + size])
        if key in first and first[key] + size <= i:
            repeats[i] = first[key]
        first.setdefault(key, i)
    found = []
    start = None
    for i in range(len(seq) + 1):
        if i in repeats and start is None:
            start = i
        elif i not in repeats and start is not None:
            _, cell, line = seq[start]
            _, first_cell, first_line = seq[repeats[start]]
            found.append(Duplicate(cell, line, i - start + size - 1, first_cell, first_line))
            start = None
    return tuple(found)


# -- measuring and scoring -------------------------------------------------------------------


def _asked(template: nbformat.NotebookNode) -> dict[str, str]:
    """Qualified name -> answer cell of each function the release leaves as a stub, in the release's order."""
    names: dict[str, str] = {}
    for answer in answer_cells(template, template):
        tree = _parse(answer)
        if isinstance(tree, ast.Module):
            names.update((f.name, f.cell) for f in _functions_in(answer, tree) if f.stub and f.name not in names)
    return names


def measure(nb: nbformat.NotebookNode | None, template: nbformat.NotebookNode) -> Signals:
    """Every signal of the rubric, measured on ``nb``'s answer cells.

    Args:
        nb: the submission (None: nothing handed in).
        template: the assignment's release notebook, which says which cells are answers.
    """
    answers = answer_cells(nb, template)
    parsed, unparsed, functions = [], [], []
    oversized = {a.grade_id for a in answers if len(a.source) > MAX_CELL_CHARS}
    answers = tuple(Answer(a.grade_id, "") if a.grade_id in oversized else a for a in answers)
    too_long = f"is longer than {MAX_CELL_CHARS} characters, so it was not measured"
    unparsed += [(gid, too_long) for gid in sorted(oversized)]
    for answer in answers:
        if answer.grade_id in oversized:
            continue
        tree = _parse(answer)
        if isinstance(tree, str):
            unparsed.append((answer.grade_id, tree))
            continue
        parsed.append((answer, tree))
        functions += _functions_in(answer, tree)
    try:
        findings, ruff_error = ruff_findings(answers), ""
    except RuffFailed as exc:  # the instructor is told in the comment; grading goes on
        findings, ruff_error = (), str(exc)
    asked = _asked(template)
    return Signals(tuple(functions), findings, duplicates(parsed), tuple(unparsed), tuple(asked), ruff_error, asked)


def _capped(part: str, deductions: list[Deduction]) -> float:
    return max(0.0, PARTS[part] - sum(d.points for d in deductions if d.part == part))


def deductions(signals: Signals) -> tuple[Deduction, ...]:
    """Every deduction the rubric makes for ``signals`` (before each part's floor of 0)."""
    out: list[Deduction] = []
    for f in signals.functions:
        if f.needs_docstring and not f.documented:
            kind = "class" if f.is_class else "function"
            out.append(Deduction("documented", 1.0, f"{kind} `{f.name}` ({f.cell} line {f.line}) has no docstring"))
    real = [f for f in signals.functions if not f.is_class and not f.stub]
    if real:
        longest = max(real, key=lambda f: f.code_lines)
        extra = longest.code_lines - FREE_FUNCTION_LINES
        if extra > 0:
            cost = min(PARTS["modular"], 1.0 + (extra - 1) // LINES_PER_POINT)
            out.append(Deduction("modular", cost, f"the longest function, `{longest.name}` ({longest.cell} line "
                                 f"{longest.line}), has {longest.code_lines} code lines (up to {FREE_FUNCTION_LINES} "
                                 f"are free, 1 point off beyond that and 1 more per {LINES_PER_POINT} lines)"))
    for d in signals.duplicates:
        out.append(Deduction("modular", 1.0, f"{d.length} code lines at {d.cell} line {d.line} repeat "
                             f"{d.first_cell} line {d.first_line}; make them one function"))
    for cell, error in signals.unparsed:
        out.append(Deduction("clean", UNPARSED_COST, f"{cell} {error}"))
    for f in signals.findings:
        cost = 1.0 if f.code in UNUSED_CODES else FINDING_COST
        out.append(Deduction("clean", cost, f"{f.cell} line {f.line}: {f.message} ({f.code})"))
    return tuple(out)


def round_half(value: float) -> float:
    """``value`` rounded to the nearest half point, halves rounded up (0.75 -> 1.0)."""
    return math.floor(value * 2.0 + 0.5) / 2.0


def _part_line(part: str, earned: float, items: list[Deduction]) -> str:
    head = f"{part.capitalize()} {earned:g}/{PARTS[part]:g}"
    if not items:
        return head + ": nothing to deduct."
    listed = [f"{d.points:g} {'point' if d.points == 1 else 'points'} off: {d.reason}" for d in items[:_LISTED]]
    if len(items) > _LISTED:
        listed.append(f"and {len(items) - _LISTED} more like these")
    return head + ":\n" + "\n".join(f"    - {line}" for line in listed)


def score(signals: Signals, earned: Earned | None = None) -> Suggestion:
    """The rubric applied to ``signals``: points, per-part points and the comment (Markdown, as formgrader shows it).

    ``earned``: the autograded points per criterion of this grading; None skips the rule that a
    function's criterion must have earned points (see the module docstring).
    """
    found = deductions(signals)
    parts = {part: _capped(part, list(found)) for part in PARTS}
    done, unearned = signals.answered_given(earned), signals.unearned(earned)
    answered, asked = len(done), len(signals.asked)
    share = answered / asked if asked else 1.0
    points = round_half(sum(parts.values()) * share)
    lines = [f"Suggested Code Quality: {points:g} / 10 (measured by the autograder on your answer cells; "
             "your instructor reviews it and may change it).", ""]
    items = [_part_line(part, parts[part], [d for d in found if d.part == part]) for part in PARTS]
    if signals.ruff_error:
        items.append(f"ruff could not check these cells ({signals.ruff_error}), so Clean counts no ruff findings.")
    if asked:
        missing = [name for name in signals.asked if name not in signals.written]
        why = []
        if missing:
            why.append(f"still stubs or missing: {', '.join(f'`{name}`' for name in missing)}")
        if unearned:
            named = ", ".join(f"`{name}` ({earned.criterion(signals.asked_in[name])})" for name in unearned)
            why.append(f"written, but their criterion earned no autograded point: {named}")
        line = f"Answered {answered} of {asked} functions"
        if why:
            line += f"; {'; '.join(why)}. The parts' {sum(parts.values()):g} points are scaled by {answered}/{asked}"
        items.append(line + ".")
    lines += [f"- {item}" for item in items]
    return Suggestion(points, parts, found, answered, asked, "\n".join(lines))


def suggest(nb: nbformat.NotebookNode | None, assignment: Assignment,
            earned: Mapping[str, float] | None = None) -> Suggestion:
    """The suggested Code Quality of submission ``nb`` of ``assignment`` (see the module docstring for the rubric).

    Args:
        nb: the submission (None: nothing handed in).
        assignment: whose release notebook says which cells are answers, and whose rubric which
            criterion each answer cell belongs to.
        earned: autograded points per criterion that this student earned in this grading, naming
            every autograded criterion (``result["criteria"]`` of the batch grader, or
            ``course.scores(...)[student].criteria``). A function whose criterion earned less than
            ``EARNED_MIN`` points counts as unanswered. None skips that rule, as callers without
            grades need (then only stub variants count as unanswered).
    """
    template = nbformat.read(assignment.release, as_version=4)
    return score(measure(nb, template), None if earned is None else Earned(assignment, earned))


def suggested_points(comment: str | None) -> float | None:
    """The score a comment written by :func:`score` suggested, or None if it is not one."""
    match = MARKER.match(comment or "")
    return float(match.group(1)) if match else None
