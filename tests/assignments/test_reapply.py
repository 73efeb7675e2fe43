"""Twelve bugs once planted in the grading code, planted again: does a fast test catch each one?

Each row is a text edit (file, old, new) of one module. The edit is applied to a copy of the
module, loaded from a temporary file under a name of its own (the real module is untouched), and
the row's check runs against the copy: it must fail there, and pass against the real module.
The checks are the fast tests' own: the boundary tables of ``test_boundaries.py``, the hand-worked
numbers of ``test_oracles.py`` and the engine checks below.
"""

from __future__ import annotations

import contextlib
import importlib.util
import sys
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import nbformat
import pytest
import test_boundaries as boundaries
import test_oracles as oracles

from autograder.core import registry
from autograder.engine import assemble, intake, quality
from grasplab import export
from helpers import REPO

LAB = registry.get("lab07_01")


# -- engine checks: each takes the module under test ------------------------------------------


def check_last_copy_is_graded(module: ModuleType) -> None:
    """Two different copies of an answer cell: the last one is the one assembled (as in the student's run)."""
    nb = LAB.submission(None)
    k, cell = next((i, c) for i, c in enumerate(nb.cells) if c.metadata.get("nbgrader", {}).get("solution")
                   and c.cell_type == "code")
    first = nbformat.from_dict(dict(cell, source="# the first attempt\n" + cell.source, id="first-attempt"))
    nb.cells.insert(k, first)
    gid = cell.metadata["nbgrader"]["grade_id"]
    built = module.assemble(LAB, nb)
    graded = next(c for c in built.notebook.cells if c.metadata.get("nbgrader", {}).get("grade_id") == gid)
    assert graded.source == cell.source, "an earlier copy was graded"
    assert any("the last one was graded" in note for note in built.notes)


def check_every_nested_scope_is_read(module: ModuleType) -> None:
    """Global names read in the second of two functions, and two scopes down, count as read."""
    source = ("def first():\n    return 1\n\n"
              "def second():\n    return FROM_SECOND\n\n"
              "def outer():\n    def inner():\n        return FROM_INNER\n    return inner\n")
    reads = module.global_reads(source)
    assert {"FROM_SECOND", "FROM_INNER"} <= reads, reads


def _notebook_bytes() -> bytes:
    return nbformat.writes(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1")])).encode()


def check_dot_files_are_skipped(module: ModuleType, folder: Path) -> None:
    """A .DS_Store beside one submission makes no entry of its own."""
    folder = folder / "class"
    folder.mkdir()
    (folder / ".DS_Store").write_bytes(b"\x00\x01binary")
    (folder / "alice.ipynb").write_bytes(_notebook_bytes())
    entries = module.discover(folder, "lab.ipynb", "lab")
    assert [(e.student_id, e.valid) for e in entries] == [("alice", True)], entries


def check_student_ids_up_to_64_characters(module: ModuleType) -> None:
    """A student id of 64 characters is usable, one of 65 is not."""
    assert module.STUDENT_ID.match("a" * 64)
    assert not module.STUDENT_ID.match("a" * 65)
    assert module.STUDENT_ID.match("s" + "1" * 16 + "@uni.example")


def check_two_module_tags_are_refused(module: ModuleType) -> None:
    """A cell tagged for two modules is an export error that says to keep one tag."""
    cells = [module.Cell(0, f"cell {i}", f"x{i} = {i}", (f"module:{m}",), True)
             for i, m in enumerate(module.MODULES)]
    cells.append(module.Cell(9, "twice", "y = 2", ("module:grasp_planner", "module:grasp_evaluation"), True))
    try:
        module.group_cells(cells)
    except module.ExportError as exc:
        assert "twice: tagged for 2 modules (grasp_planner, grasp_evaluation); keep one tag" in str(exc)
    else:
        raise AssertionError("a cell with two module tags was exported")
    module.group_cells(cells[:-1])  # the same cells with one tag each export


def check_grasplab_is_imported_first(module: ModuleType) -> None:
    """grasplab's imports come before mujoco's and numpy's, whatever their alphabetical order."""
    block = module.import_block({"import mujoco", "import numpy as np", "from grasplab.scene import load_scene",
                                 "import grasplab", "from autograder import x"})
    lines = block.splitlines()
    assert [line.split()[1].split(".")[0] for line in lines[:2]] == ["grasplab", "grasplab"], lines


def check_one_line_past_the_free_lines_costs_a_point(module: ModuleType) -> None:
    """The longest function one code line past the free 50 costs one Modular point; at 50 it costs none."""
    def signals(lines: int):
        f = module.Function("long", "pick_solution", 1, lines, True, True, False, False)
        return module.Signals((f,), (), (), (), ("long",))

    modular = [d for d in module.deductions(signals(51)) if d.part == "modular"]
    assert [d.points for d in modular] == [1.0], modular
    assert not [d for d in module.deductions(signals(50)) if d.part == "modular"]


# -- the table --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Reapplied:
    """One planted bug: where, the text it changes, and the fast check that must catch it."""

    function: str
    mutation: str
    path: str
    old: str
    new: str
    check: Callable[[ModuleType, Path], None]


def _boundary(assignment: str, *judges: str) -> Callable[[ModuleType, Path], None]:
    """The boundary rows of ``judges`` in ``assignment``'s table, run against a judges module."""
    module, rows, make = boundaries.TABLES[assignment]
    chosen = [r for r in rows if r.judge in judges]
    assert chosen, judges

    def check(mod: ModuleType, _: Path) -> None:
        ctx = make()
        assert boundaries.wrong_rows(mod, ctx, chosen) == []
    return check


def _plain(check) -> Callable[[ModuleType, Path], None]:
    return lambda mod, _: check(mod)


LAB_JUDGES = "autograder/assignments/lab07_01/judges.py"
TABLE = (
    Reapplied("judge.metrics_force", "tolerance 0.01 -> 0.1", LAB_JUDGES,
              'want["total_force"], 0.01,', 'want["total_force"], 0.1,', _boundary("lab07_01", "metrics_force")),
    Reapplied("judge.pose_position", "pre-grasp check dropped", LAB_JUDGES,
              '(("grasp", grasp, want_grasp), ("pre-grasp", pre, want_pre))', '(("grasp", grasp, want_grasp),)',
              _boundary("lab07_01", "pose_position")),
    Reapplied("judge.pick_table", "50 steps of finger-table contact allowed", LAB_JUDGES,
              "if outcome.finger_table_steps:", "if outcome.finger_table_steps > 50:",
              _boundary("lab07_01", "pick_table")),
    Reapplied("quality.round_half", "floor(2x + 0.5) -> floor(2x)", "autograder/engine/quality.py",
              "math.floor(value * 2.0 + 0.5)", "math.floor(value * 2.0)", _plain(oracles.check_round_half)),
    Reapplied("quality.deductions", "extra > 0 -> extra > 1", "autograder/engine/quality.py",
              "if extra > 0:", "if extra > 1:", _plain(check_one_line_past_the_free_lines_costs_a_point)),
    Reapplied("assemble.assemble", "the first duplicate graded, not the last", "autograder/engine/assemble.py",
              "answer = {k: js[-1]", "answer = {k: js[0]", _plain(check_last_copy_is_graded)),
    Reapplied("assemble.global_reads", "only the first nested scope walked", "autograder/engine/assemble.py",
              "    stack = list(table.get_children())\n", "    stack = list(table.get_children())[:1]\n",
              _plain(check_every_nested_scope_is_read)),
    Reapplied("assemble.global_reads", "no nested scope walked", "autograder/engine/assemble.py",
              "    stack = list(table.get_children())\n", "    stack = []\n", _plain(check_every_nested_scope_is_read)),
    Reapplied("intake.discover", "dot-files no longer skipped", "autograder/engine/intake.py",
              'if path.name.startswith("."):', "if False:", lambda mod, tmp: check_dot_files_are_skipped(mod, tmp)),
    Reapplied("intake.STUDENT_ID", "maximum length 64 -> 16", "autograder/engine/intake.py",
              "{0,63}", "{0,15}", _plain(check_student_ids_up_to_64_characters)),
    Reapplied("export.group_cells", "multi-tag check > 1 -> > 2", "source/grasplab/export.py",
              "if len(modules) > 1:", "if len(modules) > 2:", _plain(check_two_module_tags_are_refused)),
    Reapplied("export.import_block", "grasplab-first order dropped", "source/grasplab/export.py",
              'return line.split()[1].split(".")[0] != "grasplab", line.startswith("from "), line',
              'return False, line.startswith("from "), line', _plain(check_grasplab_is_imported_first)),
)
REAL = {"autograder/assignments/lab07_01/judges.py": boundaries.lab_judges, "autograder/engine/quality.py": quality,
        "autograder/engine/assemble.py": assemble, "autograder/engine/intake.py": intake,
        "source/grasplab/export.py": export}


@contextlib.contextmanager
def mutated(path: str, old: str, new: str, folder: Path):
    """A copy of the module at ``path`` with ``old`` (which must occur once) replaced by ``new``."""
    source = (REPO / path).read_text(encoding="utf-8")
    assert source.count(old) == 1, f"{path}: {old!r} occurs {source.count(old)} times"
    name = f"mutant_{Path(path).stem}_{uuid.uuid4().hex[:8]}"
    file = folder / f"{name}.py"
    file.write_text(source.replace(old, new), encoding="utf-8")
    spec = importlib.util.spec_from_file_location(name, file)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up while the class is made
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.modules.pop(name, None)


def test_the_table_holds_the_twelve_bugs():
    """Are all twelve planted bugs in the table, each a real change of a file the table knows?"""
    assert len(TABLE) == 12
    assert all(row.old != row.new and row.path in REAL for row in TABLE)


@pytest.mark.parametrize("row", TABLE, ids=[f"{r.function}: {r.mutation}" for r in TABLE])
def test_the_real_code_passes_the_check(row, tmp_path):
    """Does the unchanged module pass the check that is to catch this bug?"""
    row.check(REAL[row.path], tmp_path / "check")


@pytest.mark.parametrize("row", TABLE, ids=[f"{r.function}: {r.mutation}" for r in TABLE])
def test_the_planted_bug_is_caught(row, tmp_path):
    """With this bug planted in a copy of its module, does the check fail?"""
    with mutated(row.path, row.old, row.new, tmp_path) as module:
        with pytest.raises(AssertionError):
            row.check(module, tmp_path / "check")


@pytest.fixture(autouse=True)
def _check_folder(tmp_path):
    (tmp_path / "check").mkdir()
