"""The notebook that is run for a submission: the instructor's cells, the student's answers and the student's own cells.

The course's cells come from the instructor notebook, always, in its order, with its metadata and
points: markdown and task cells, locked cells, and the graded (test) cells. A graded cell becomes
one line that records evidence (see :mod:`autograder.core.kernel`); no hidden test code ever
enters the student's kernel. A submitted cell can never take a course cell's place: deleting,
reordering, duplicating or editing test cells, or changing points, has no effect, and a submitted
cell that claims a course cell (by nbgrader grade id, cell id or text) is that cell's copy and is
not run (a note says so when it was changed).

The student's code runs as it ran for them, wherever their editor put it:

1. **Answers.** A submitted code cell is the answer of a solution cell when it carries that cell's
   nbgrader ``grade_id``; failing that, its cell ``id`` (nbformat 4.5, the release's ids); failing
   that (an editor that drops nbgrader's metadata, such as Google Colab, or a cell re-created by
   hand), its text is the release cell's, or it defines every top-level function and class that the
   release stub defines (it may define more; a cell that matches several stubs is the answer of the
   first one; a cell that does not parse defines nothing, as in Python). The answer is run in the
   solution cell's place.
2. **Copies.** When several cells match one answer, the last one is the answer, as it is in the
   student's own run, and every earlier copy is kept, in place, as one of the student's own cells
   (rule 3): the notebook then runs as the student's did, and Python's last definition wins. A note
   says how many copies there were and that the last one was graded.
3. **The student's own cells.** Every other code cell (a helper, an import cell, the second half of
   an answer, a cell with nbgrader metadata that names no course cell) is kept, in the submission's
   order, right after the course cell or answer that it follows in the submission (cells before any
   of them open the notebook; a second copy of a course cell moves nothing). Markdown and raw cells
   of the student are left out. A student cell carries no nbgrader metadata in the assembled
   notebook and gets an id of its own (``student-<index in the submission>``), so that nothing (the
   runner seals evidence by a cell's grade id) can take it for a graded cell.
4. **Missing answers.** A solution cell that no cell matches runs the release stub (graded as not
   attempted), unless the student's code binds at top level a name the stub defines (say, a class
   inside ``if``, or two answers merged into one cell): then it runs nothing, so that the stub never
   overwrites the student's own definitions, and those are graded.

A student's cell may stand before a graded cell and run before it in the sandbox: that is fine,
since grading records in the sandbox and judges outside it (see :mod:`autograder.core.kernel`);
the student's answers run in the same kernel anyway.

Graded runs also leave out the instructor cells that only draw or self-check (the assignment's
``skipped`` cells): they cannot change a score, and the student's own pick filmstrip still renders
for the feedback. A skipped cell is kept, though, whenever the student's code (answers and own
cells) reads a global name that cell assigns, so that no answer loses anything it relied on; if any
of the student's code does not parse, every skipped cell is kept.
"""

from __future__ import annotations

import ast
import copy
import symtable
from dataclasses import dataclass
from enum import Enum
from typing import NamedTuple

import nbformat

from autograder.core import cells
from autograder.core.assignment import Assignment

SKIP_NOTE = "# Not run when graded: this cell only draws or self-checks. Run it yourself in JupyterLab.\n"
KERNEL_MODULE = "autograder.core.kernel"  # staged into the sandbox with the assignment's recorders
PARSE_ERRORS = (SyntaxError, ValueError, RecursionError, MemoryError, TypeError)


@dataclass(frozen=True)
class Assembled:
    """The notebook to run, and notes on what was taken from the submission."""

    notebook: nbformat.NotebookNode
    notes: tuple[str, ...]
    graded: tuple[str, ...]


def harness_line(grade_id: str, function: str, extra: tuple[str, ...] = ()) -> str:
    """The code a graded cell runs in the sandbox (``extra`` names are passed as they are, None if undefined)."""
    more = "".join(f", globals().get({name!r})" for name in extra)
    return f'__import__("{KERNEL_MODULE}", fromlist=["record"]).record("{grade_id}", {function}{more})'


def python_source(source: str) -> str:
    """``source`` as the kernel runs it: IPython's magics and shell escapes become plain Python calls."""
    try:
        from IPython.core.inputtransformer2 import TransformerManager
    except ImportError:  # pragma: no cover - IPython comes with Jupyter
        return "\n".join("pass" if line.lstrip().startswith(("%", "!")) else line for line in source.split("\n"))
    try:
        return TransformerManager().transform_cell(source)
    except Exception:  # noqa: BLE001 - whatever IPython cannot transform is left as it is
        return source


def global_reads(source: str) -> set[str] | None:
    """Global names the code reads (at top level or inside its functions); None if it does not parse."""
    try:
        table = symtable.symtable(python_source(source), "<answer>", "exec")
    except PARSE_ERRORS:
        return None
    names = {s.get_name() for s in table.get_symbols() if s.is_referenced() and not s.is_assigned()
             and not s.is_imported()}
    stack = list(table.get_children())
    while stack:
        child = stack.pop()
        names |= {s.get_name() for s in child.get_symbols() if s.is_referenced() and s.is_global()}
        stack.extend(child.get_children())
    return names


def assigned_names(source: str) -> set[str] | None:
    """Top-level names the code assigns; None if it does not parse."""
    try:
        table = symtable.symtable(python_source(source), "<cell>", "exec")
    except PARSE_ERRORS:
        return None
    return {s.get_name() for s in table.get_symbols() if s.is_assigned() or s.is_imported()}


def defined_names(source: str) -> frozenset[str]:
    """The top-level functions and classes the code defines (none if it does not parse: then it defines nothing)."""
    try:
        tree = ast.parse(python_source(source))
    except PARSE_ERRORS:
        return frozenset()
    kinds = (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)
    return frozenset(node.name for node in tree.body if isinstance(node, kinds))


# -- matching a submission's cells to the course's ---------------------------------------------


def _text(cell) -> str:
    source = cell.get("source", "")
    return "".join(map(str, source)) if isinstance(source, list) else str(source)


def _same(text: str) -> str:
    """Text compared for sameness: trailing spaces and blank lines at either end do not count."""
    return "\n".join(line.rstrip() for line in text.strip().splitlines())


def _cell_id(cell) -> str | None:
    cid = cell.get("id")
    return cid if isinstance(cid, str) and cid else None


@dataclass(frozen=True)
class _Course:
    """One cell of the instructor notebook, with its release twin."""

    cell: nbformat.NotebookNode
    release: nbformat.NotebookNode
    kind: str  # 'answer' (a code solution cell), 'graded' (a code test cell) or 'course' (anything else)
    gid: str | None
    stub_names: frozenset[str] = frozenset()


class Role(Enum):
    """What a submitted cell is to the notebook that runs."""

    ANSWER = "answer"  # a copy of an answer (the last copy is graded, earlier ones run as the student's own)
    COURSE = "course"  # the first copy of a course cell: it runs as the course's, and the student's cells follow it
    OWN = "own"  # one of the student's own code cells
    DROP = "drop"  # nothing: a second copy of a course cell, or a markdown, raw or empty cell of the student's


class Placed(NamedTuple):
    """A submitted cell's role, and the index of the course cell it is a copy of (None for no course cell)."""

    role: Role
    course: int | None = None


@dataclass
class Match:
    """How the cells of a submission map onto the course's cells.

    Attributes:
        course: the instructor notebook's cells, in order, each with its release twin and kind.
        answer: course index -> index in the submission of the cell graded as that answer.
        copies: course index -> indices of every submitted cell matched to that answer, in order.
        own: course index (None: before the first course cell) -> indices of the student's cells that follow it.
        changed: (grade id, kind) of the course's code cells whose submitted copy was edited (it is not run).
        by_signature: grade ids of answers found by the names they define (their metadata was gone).
    """

    course: list[_Course]
    answer: dict[int, int]
    copies: dict[int, list[int]]
    own: dict[int | None, list[int]]
    changed: list[tuple[str, str]]
    by_signature: list[str]


def _kind(cell) -> str:
    if cell.cell_type != "code":
        return "course"
    if cells.is_solution(cell):
        return "answer"
    return "graded" if cells.is_graded(cell) else "course"


def _twins(source, release) -> list:
    """For each instructor cell, the release's cell of the same grade id, else of the same id, else itself."""
    by_gid = {g: c for c in release.cells if (g := cells.grade_id(c))}
    by_id = {i: c for c in release.cells if (i := _cell_id(c))}
    same_shape = len(source.cells) == len(release.cells)
    twins = []
    for k, cell in enumerate(source.cells):
        gid, cid = cells.grade_id(cell), _cell_id(cell)
        twin = by_gid.get(gid) if gid else None
        twin = twin if twin is not None else by_id.get(cid) if cid else None
        if twin is None and same_shape and release.cells[k].cell_type == cell.cell_type:
            twin = release.cells[k]
        twins.append(twin if twin is not None else cell)
    return twins


def _course_cells(source: nbformat.NotebookNode, release: nbformat.NotebookNode) -> list[_Course]:
    """The instructor notebook's cells, each with its release twin, kind and (for an answer) its stub's names."""
    course = []
    for cell, twin in zip(source.cells, _twins(source, release), strict=True):
        kind = _kind(cell)
        stub = defined_names(_text(twin)) if kind == "answer" else frozenset()
        course.append(_Course(cell, twin, kind, cells.grade_id(cell), stub))
    return course


@dataclass(frozen=True)
class _Lookup:
    """Where a submitted cell's grade id, (cell id, type) or (type, text) point in the course (first wins)."""

    by_gid: dict[str, int]
    by_id: dict[tuple[str, str], int]
    by_text: dict[tuple[str, str], int]
    answers: list[int]  # the answers whose stub defines names, in order: a cell defining them all is that answer


def _lookup(course: list[_Course]) -> _Lookup:
    by_gid, by_id, by_text = {}, {}, {}
    for k, c in enumerate(course):
        if c.gid:
            by_gid.setdefault(c.gid, k)
        for cell in (c.release, c.cell):
            if _cell_id(cell):
                by_id.setdefault((_cell_id(cell), cell.cell_type), k)
            if _same(_text(cell)) and (cell is c.release or c.kind != "answer"):  # never by the solution's text
                by_text.setdefault((cell.cell_type, _same(_text(cell))), k)
    return _Lookup(by_gid, by_id, by_text, [k for k, c in enumerate(course) if c.kind == "answer" and c.stub_names])


class _Claim(NamedTuple):
    """The course cell a submitted cell is a copy of (None: none), and whether only its definitions said so."""

    course: int | None
    by_signature: bool = False


def _claim(lookup: _Lookup, course: list[_Course], cell) -> _Claim:
    """Which course cell ``cell`` copies: by grade id, else cell id, else text, else (code) the stub's names."""
    ctype, text = cell.get("cell_type"), _text(cell)
    gid, cid = cells.grade_id(cell), _cell_id(cell)
    k = lookup.by_gid.get(gid) if gid else None
    if k is None and cid:
        k = lookup.by_id.get((cid, ctype))
    if k is None and _same(text):
        k = lookup.by_text.get((ctype, _same(text)))
    if k is not None or ctype != "code":
        return _Claim(k)
    names = defined_names(text)
    k = next((a for a in lookup.answers if course[a].stub_names <= names), None)
    return _Claim(k, k is not None)


def _roles(course: list[_Course], submission: nbformat.NotebookNode,
           claims: list[_Claim]) -> tuple[list[Placed], list[tuple[str, str]]]:
    """Each submitted cell's role, and the (grade id, kind) of the course's code cells whose copy was edited."""
    roles, changed, claimed = [], [], set()
    for cell, (k, _) in zip(submission.cells, claims, strict=True):
        ctype, text = cell.get("cell_type"), _text(cell)
        if k is not None and course[k].kind == "answer" and ctype == "code":
            roles.append(Placed(Role.ANSWER, k))
        elif k is not None:
            roles.append(Placed(Role.COURSE, k) if k not in claimed else Placed(Role.DROP))  # a second copy: nothing
            claimed.add(k)
            c = course[k]
            edited = _same(text) not in {_same(_text(c.release)), _same(_text(c.cell))}
            if c.kind != "answer" and c.cell.cell_type == "code" and ctype == "code" and edited and c.gid:
                if (c.gid, c.kind) not in changed:
                    changed.append((c.gid, c.kind))
        else:
            roles.append(Placed(Role.OWN) if ctype == "code" and text.strip() else Placed(Role.DROP))
    return roles, changed


def _own_cells(roles: list[Placed], answer: dict[int, int]) -> dict[int | None, list[int]]:
    """Course index (None: before the first) -> the student's cells that follow it: their own cells, and every
    copy of an answer but the graded (last) one."""
    own: dict[int | None, list[int]] = {None: []}
    anchor: int | None = None
    for j, (role, k) in enumerate(roles):
        if role is Role.COURSE or (role is Role.ANSWER and answer[k] == j):
            anchor = k
        elif role in (Role.OWN, Role.ANSWER):
            own.setdefault(anchor, []).append(j)
    return own


def match(source: nbformat.NotebookNode, release: nbformat.NotebookNode,
          submission: nbformat.NotebookNode) -> Match:
    """Which submitted cell is which answer, which are the student's own, and where those go (see the module)."""
    course = _course_cells(source, release)
    lookup = _lookup(course)
    claims = [_claim(lookup, course, cell) for cell in submission.cells]
    roles, changed = _roles(course, submission, claims)
    copies: dict[int, list[int]] = {}
    for j, (role, k) in enumerate(roles):
        if role is Role.ANSWER:
            copies.setdefault(k, []).append(j)
    copies = {k: copies[k] for k in sorted(copies)}
    answer = {k: js[-1] for k, js in copies.items()}
    by_signature = [course[k].gid for k, j in answer.items() if claims[j].by_signature]
    return Match(course, answer, copies, _own_cells(roles, answer), changed, by_signature)


def answer_sources(release: nbformat.NotebookNode, submission: nbformat.NotebookNode) -> dict[str, str | None]:
    """Solution grade id -> the text graded as that answer (the last matching cell), None when none matches."""
    found = match(release, release, submission)
    return {c.gid: _text(submission.cells[found.answer[k]]) if k in found.answer else None
            for k, c in enumerate(found.course) if c.kind == "answer" and c.gid}


# -- the notebook to run ------------------------------------------------------------------------


def _own_cell(cell, index: int, taken: set[str], with_id: bool) -> nbformat.NotebookNode:
    """A student's cell as it runs: its code only, no metadata, an id of its own."""
    new = nbformat.v4.new_code_cell(source=_text(cell))
    if with_id:
        cid, n = f"student-{index}", 1
        while cid in taken:
            cid, n = f"student-{index}-{n}", n + 1
        taken.add(cid)
        new["id"] = cid
    else:
        new.pop("id", None)
    return new


def _names(names) -> str:
    names = list(names)
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def assemble(assignment: Assignment, submission: nbformat.NotebookNode, *, skip_drawing: bool = True) -> Assembled:
    """The runnable notebook of ``assignment`` for ``submission`` (the rules are in the module docstring)."""
    source = nbformat.read(assignment.source, as_version=4)
    release = nbformat.read(assignment.release, as_version=4)
    declared = {cell.grade_id: cell for cell in assignment.cells}
    found = match(source, release, submission)
    with_id = (source.nbformat, source.nbformat_minor) >= (4, 5)
    taken = {cid for cell in source.cells if (cid := _cell_id(cell))}
    own = {k: [_own_cell(submission.cells[j], j, taken, with_id) for j in js] for k, js in found.own.items()}
    theirs = [c for group in own.values() for c in group]
    theirs += [submission.cells[j] for j in found.answer.values()]
    defined = frozenset().union(*(assigned_names(_text(c)) or () for c in theirs))  # at top level, any way

    notes, graded, run, student_code = [], [], list(own[None]), [c.source for c in own[None]]
    if found.by_signature:
        several = len(found.by_signature) > 1
        notes.append(f"your answer cell{'s' if several else ''} {_names(found.by_signature)} "
                     f"{'were' if several else 'was'} found by the functions and classes "
                     f"{'they define' if several else 'it defines'}, since nbgrader's cell metadata was gone")
    for k, course in enumerate(found.course):
        cell, gid = course.cell, course.gid
        new = copy.deepcopy(cell)
        if course.kind == "answer":
            if k in found.answer:
                new.source = _text(submission.cells[found.answer[k]])
                if len(found.copies[k]) > 1:
                    notes.append(f"your answer cell {gid} appears {len(found.copies[k])} times; the last one was "
                                 f"graded, as in your own run")
            elif course.stub_names & defined:
                names = _names(sorted(course.stub_names & defined))
                notes.append(f"your answer cell {gid} is missing, so the definitions of {names} in your own "
                             f"cells were graded in its place")
                new.source = f"# Your answer cell {gid} is missing; your own cells define {names}.\n"
            else:
                notes.append(f"your answer cell {gid} is missing; it was graded as not attempted")
                new.source = _text(course.release)
            student_code.append(new.source)
        elif course.kind == "graded":
            if gid not in declared:
                raise KeyError(f"{assignment.id}: the notebook's graded cell {gid!r} is not declared; add it to "
                               f"the cells of autograder/assignments/{assignment.id}/__init__.py")
            new.source = f"# graded: {gid}\n{harness_line(gid, declared[gid].function, declared[gid].extra)}"
            graded.append(gid)
        elif cells.is_solution(cell):
            new.source = _text(course.release)  # an answer that is not code: never the instructor's text
        if new.cell_type == "code":
            new.outputs = []
            new.execution_count = None
        else:
            new.pop("outputs", None)
        run.append(new)
        run.extend(own.get(k, ()))
        student_code.extend(c.source for c in own.get(k, ()))
    for gid, kind in found.changed:
        what = "test cell" if kind == "graded" else "cell"
        notes.append(f"your copy of the course's {what} {gid} was changed; the course's cells always run as "
                     f"released, so your changes were not run")
    if skip_drawing:
        reads = [global_reads(text) for text in student_code]
        if all(r is not None for r in reads):  # code of the student's that does not parse keeps every cell
            student_reads = set().union(*reads)
            for cell in run:
                if cells.grade_id(cell) in assignment.skipped:
                    assigned = assigned_names(cell.source)
                    if assigned is not None and not assigned & student_reads:
                        cell.source = SKIP_NOTE
    nb = copy.deepcopy(source)
    nb.cells = run
    return Assembled(nb, tuple(notes), tuple(graded))
