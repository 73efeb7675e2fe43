"""Running notebooks in a kernel for the tests."""

from __future__ import annotations

import ast
import os
import tempfile
from pathlib import Path

import nbformat
from nbclient import NotebookClient

REPO = Path(__file__).resolve().parents[2]


def execute(
    nb: nbformat.NotebookNode, cwd: Path, *, timeout: int = 600, env: dict | None = None
) -> nbformat.NotebookNode:
    """Execute ``nb`` in a fresh python3 kernel in ``cwd``, keeping going past errors."""
    kernel_env = dict(os.environ, MUJOCO_GL="osmesa", PYTHONPATH=str(REPO), **(env or {}))
    client = NotebookClient(nb, timeout=timeout, kernel_name="python3", allow_errors=True,
                            resources={"metadata": {"path": str(cwd)}})
    client.execute(env=kernel_env)
    return nb


def fresh_release(assignment, work: Path) -> Path:
    """The release folder of ``assignment`` as ``nbgrader generate_assignment`` makes it today, under ``work``.

    The course's gradebook goes to ``work/course``; the repository's own ``release/`` is not touched.
    """
    from autograder.engine import course

    root, release = work / "course", work / "release"
    root.mkdir(parents=True, exist_ok=True)
    course.nbgrader(root, "generate_assignment", assignment.id, "--force",
                    f"--CourseDirectory.release_directory={release}")
    return release / assignment.id


def errors(nb: nbformat.NotebookNode) -> dict[str, str]:
    """grade_id (or cell index) -> error text, for every cell that raised."""
    out = {}
    for i, cell in enumerate(nb.cells):
        for o in cell.get("outputs", []):
            if o.output_type == "error":
                out[cell.metadata.get("nbgrader", {}).get("grade_id", str(i))] = f"{o.ename}: {o.evalue}"
    return out


def stderr(nb: nbformat.NotebookNode) -> dict[str, str]:
    """grade_id (or cell index) -> what the cell wrote to stderr."""
    out = {}
    for i, cell in enumerate(nb.cells):
        text = "".join(o.text for o in cell.get("outputs", []) if o.output_type == "stream" and o.name == "stderr")
        if text:
            out[cell.metadata.get("nbgrader", {}).get("grade_id", str(i))] = text
    return out


def images(nb: nbformat.NotebookNode) -> int:
    """How many PNG images the notebook's outputs hold."""
    return sum("image/png" in o.get("data", {}) for c in nb.cells for o in c.get("outputs", []))


def definitions(source: str) -> dict[str, str]:
    """name -> AST dump of each top-level function, class and single-name assignment in ``source``."""
    out = {}
    for node in ast.parse(source).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out[node.name] = ast.dump(node)
        elif isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name):
            out[node.targets[0].id] = ast.dump(node)
    return out


def open_folder() -> Path:
    """A new folder under /tmp that every user can read (pytest's own folders are root's only)."""
    folder = Path(tempfile.mkdtemp(prefix="grasplab-open-", dir="/tmp"))
    folder.chmod(0o755)
    return folder


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` by its relative path, with its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def submit_older_version(root: Path, assignment, student: str = "ann") -> None:
    """Make the gradebook of ``root`` (with ``assignment`` registered) hold ``student``'s submission of a version of
    it that had one more graded cell, ``retired_cell``: nbgrader then refuses to change the assignment's cells."""
    import warnings

    from nbgrader.api import Gradebook
    from sqlalchemy.exc import SAWarning

    with warnings.catch_warnings(), Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        warnings.simplefilter("ignore", SAWarning)  # nbgrader's own relationship warnings
        gb.add_grade_cell("retired_cell", assignment.notebook_id, assignment.id, max_score=5, cell_type="code")
        gb.add_student(student)
        gb.add_submission(assignment.id, student)
        gb.db.commit()
