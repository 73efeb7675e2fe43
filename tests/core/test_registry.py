"""autograder.core.registry and the declarations: what the engine knows of assignments, and from where."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from autograder.core import registry
from helpers import REPO

ENGINE_SIDE = sorted([*(REPO / "autograder" / "engine").glob("*.py"), *(REPO / "autograder" / "core").glob("*.py")])


def _imported_modules(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names |= {f"{node.module}.{alias.name}" for alias in node.names}
    return names


def test_the_engine_and_core_are_all_there():
    """Are the engine's and the core's modules where the layout puts them?"""
    names = {p.stem for p in ENGINE_SIDE}
    assert {"assemble", "batch", "course", "feedback", "gradebook", "intake", "nbgrader_grade", "quality", "report",
            "runner", "sandbox", "worker"} <= names
    core = {"assignment", "registry", "secret", "recording", "kernel", "replay", "picks", "verdict", "mutation"}
    assert core <= names


@pytest.mark.parametrize("path", ENGINE_SIDE, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_no_engine_module_imports_an_assignment(path):
    """Does this engine or core module import no assignment package (only the registry's container)?"""
    imported = _imported_modules(path)
    offending = sorted(n for n in imported if n.startswith("autograder.assignments."))
    assert not offending, offending
    for assignment_id in registry.ids():
        assert assignment_id not in path.read_text(encoding="utf-8"), f"{path.name} names {assignment_id}"


def test_the_import_check_catches_an_assignment_import(tmp_path):
    """Would the import check above see a module that imports an assignment's judges?"""
    bad = tmp_path / "bad.py"
    bad.write_text("from autograder.assignments.lab07_01 import judges\n")
    assert "autograder.assignments.lab07_01.judges" in _imported_modules(bad)


def test_both_assignments_are_declared():
    """Does the registry find the main lab and the extensions, each declared with its own id?"""
    assert registry.ids() == ["lab07_01", "lab07_01_extensions"]
    for assignment in registry.all_assignments():
        assert assignment.source.is_file() and assignment.release.is_file()


def test_an_unknown_assignment_names_the_known_ones():
    """Does asking for an assignment nobody declared say which ones exist?"""
    with pytest.raises(registry.UnknownAssignment, match="lab07_01_extensions"):
        registry.get("lab99")


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_declared_cells_are_the_notebooks_graded_cells(assignment):
    """Does the declaration list exactly the notebook's autograded cells, and do their points add up per criterion?"""
    points = assignment.cell_points()
    assert sorted(points) == sorted(c.grade_id for c in assignment.cells)
    for criterion in assignment.auto_criteria:
        assert sum(p for g, p in points.items() if g.startswith(criterion.prefix)) == criterion.points


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_every_recorder_and_function_exists(assignment):
    """Does every declared cell name a recorder of the assignment's recorders module, and a function (or class) that
    a stub of the release asks the student for?"""
    import importlib

    import nbformat

    recorders = importlib.import_module(assignment.recorders)
    release = nbformat.read(assignment.release, as_version=4)
    asked = {node.name for cell in release.cells if cell.cell_type == "code"
             and cell.metadata.get("nbgrader", {}).get("solution")
             for node in ast.parse(cell.source).body if isinstance(node, (ast.FunctionDef, ast.ClassDef))}
    for cell in assignment.cells:
        assert callable(getattr(recorders, cell.recorder)), cell.grade_id
        assert cell.function in asked, (cell.grade_id, cell.function, sorted(asked))
