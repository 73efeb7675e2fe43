"""Honest but unusual notebooks earn full marks: each variation is the reference handed in another way.

Every variation is built from ``ASSIGNMENT.submission(None)`` (the reference, as a student hands it
in), written and read back as a file would be, and graded end to end in the sandbox. The fast checks
of the same variations (what assembly makes of them) are in ``tests/test_assemble.py``.
"""

from __future__ import annotations

import ast
import copy
import textwrap

import nbformat
import pytest

from autograder.core import registry
from autograder.engine.sandbox import Limits
from autograder.engine.worker import grade_notebook

LAB = registry.get("lab07_01")
EXT = registry.get("lab07_01_extensions")


def gid_of(cell) -> str | None:
    """The nbgrader grade id of ``cell``, None without one."""
    return cell.get("metadata", {}).get("nbgrader", {}).get("grade_id")


def index_of(nb, gid: str) -> int:
    """The index of the (first) cell of ``nb`` with the grade id ``gid``."""
    return next(k for k, c in enumerate(nb.cells) if gid_of(c) == gid)


def replaced(text: str, old: str, new: str) -> str:
    """``text`` with ``old`` replaced by ``new``; ``old`` must be there (a variation must not silently not vary)."""
    assert old in text, old
    return text.replace(old, new)


def added(source: str) -> nbformat.NotebookNode:
    """A code cell the student added in JupyterLab: no nbgrader metadata, an id of its own."""
    return nbformat.v4.new_code_cell(source)


def file_round_trip(nb) -> nbformat.NotebookNode:
    """``nb`` as written to disk and read back (it must be a valid notebook of its own nbformat)."""
    return nbformat.reads(nbformat.writes(nb), as_version=4)


def strip_like_colab(nb) -> nbformat.NotebookNode:
    """Every cell's nbgrader metadata and cell id gone, as after a round trip through Google Colab."""
    nb.nbformat_minor = 0
    nb.metadata = {"colab": {"provenance": []}, "kernelspec": {"name": "python3", "display_name": "Python 3"},
                   "language_info": {"name": "python"}}
    for k, cell in enumerate(nb.cells):
        cell.pop("id", None)
        cell.metadata = {"id": f"c0lab{k:03d}"}
    return nb


# -- the variations --------------------------------------------------------------------------------

LIFT_OLD = "    lift_pose = np.array(grasp, dtype=float)\n    lift_pose[2] += lift_height\n"
LIFT_HELPER = '''def lift_target(grasp, lift_height):
    """The grasp pose raised by lift_height m."""
    pose = np.array(grasp, dtype=float)
    pose[2] += lift_height
    return pose
'''


def helper_cell(nb):
    """The pick calls a helper function defined in a cell of its own, between the control tests and Step 4."""
    pick = nb.cells[index_of(nb, "pick_solution")]
    pick.source = replaced(pick.source, LIFT_OLD, "    lift_pose = lift_target(grasp, lift_height)\n")
    nb.cells.insert(index_of(nb, "control_force") + 1, added(LIFT_HELPER))
    return nb


def import_cell(nb):
    """The metrics use a name imported in a cell of its own, right after the course's imports."""
    metrics = nb.cells[index_of(nb, "metrics_solution")]
    metrics.source = replaced(metrics.source, "np.linalg.norm(", "norm(")
    nb.cells.insert(index_of(nb, "setup_imports") + 1, added("from numpy.linalg import norm\n"))
    return nb


def split_answer(nb):
    """The controller's last method is written in the next cell, an added one, and attached to the class."""
    control = nb.cells[index_of(nb, "control_solution")]
    tree = ast.parse(control.source)
    method = next(n for n in tree.body[0].body if isinstance(n, ast.FunctionDef) and n.name == "move_to_pose")
    lines = control.source.split("\n")
    start = method.lineno - 1 - len(method.decorator_list)
    body = "\n".join(lines[start:method.end_lineno])
    control.source = "\n".join(lines[:start] + lines[method.end_lineno:]).rstrip() + "\n"
    second = textwrap.dedent(body) + "\n\n\nGripperController.move_to_pose = move_to_pose\n"
    nb.cells.insert(index_of(nb, "control_solution") + 1, added(second))
    return nb


def split_by_command(nb):
    """As ``split_answer``, but split with JupyterLab's split-cell command: both halves keep the answer's metadata."""
    nb = split_answer(nb)
    k = index_of(nb, "control_solution")
    nb.cells[k + 1].metadata = copy.deepcopy(nb.cells[k].metadata)
    return nb


def colab(nb):
    """Saved by Google Colab: all nbgrader metadata gone, cell ids gone (nbformat 4.0)."""
    return strip_like_colab(nb)


def recreated_cell(nb):
    """The pick's answer cell was re-created by hand: the same code in a new cell without metadata."""
    k = index_of(nb, "pick_solution")
    nb.cells[k] = added(nb.cells[k].source)
    return nb


def broken_then_fixed(nb):
    """A broken first attempt at the poses (width 1 cm too narrow), with the corrected copy pasted below it."""
    k = index_of(nb, "pose_solution")
    fixed = copy.deepcopy(nb.cells[k])
    fixed["id"] = "pasted-copy"
    nb.cells[k].source = replaced(nb.cells[k].source, "2.0 * object_size[0] + 0.01", "2.0 * object_size[0] - 0.01")
    nb.cells.insert(k + 1, fixed)
    return nb


def jupyterlab3(nb):
    """Saved by JupyterLab 3: nbformat 4.4, so no cell ids."""
    nb.nbformat_minor = 4
    for cell in nb.cells:
        cell.pop("id", None)
    return nb


def jupyterlab4(nb):
    """Saved by JupyterLab 4: nbformat 4.5 with the release's cell ids (the default)."""
    assert (nb.nbformat, nb.nbformat_minor) == (4, 5) and all(c.get("id") for c in nb.cells)
    return nb


def vscode(nb):
    """Saved by VS Code after a run: metadata.vscode, execution counts and outputs on every code cell."""
    nb.metadata["vscode"] = {"interpreter": {"hash": "0123456789abcdef"}}
    count = 0
    for cell in nb.cells:
        cell.metadata["vscode"] = {"languageId": "python" if cell.cell_type == "code" else "markdown"}
        if cell.cell_type == "code":
            count += 1
            cell.execution_count = count
            cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text=f"ran {count}\n")]
    return nb


def ext_helper_cell(nb):
    """The perception's helper function is moved out of its answer cell into a cell of its own, just above it."""
    k = index_of(nb, "perception_solution")
    answer = nb.cells[k]
    tree = ast.parse(answer.source)
    helper = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "min_area_rectangle")
    lines = answer.source.split("\n")
    answer.source = "\n".join(lines[:helper.lineno - 1] + lines[helper.end_lineno:])
    nb.cells.insert(k, added("\n".join(lines[helper.lineno - 1:helper.end_lineno]) + "\n"))
    return nb


VARIATIONS = {  # kind -> (assignment, how the reference is handed in)
    "helper_cell": (LAB, helper_cell),
    "import_cell": (LAB, import_cell),
    "split_answer": (LAB, split_answer),
    "split_by_command": (LAB, split_by_command),
    "colab": (LAB, colab),
    "recreated_cell": (LAB, recreated_cell),
    "broken_then_fixed": (LAB, broken_then_fixed),
    "jupyterlab3": (LAB, jupyterlab3),
    "jupyterlab4": (LAB, jupyterlab4),
    "vscode": (LAB, vscode),
    "ext_colab": (EXT, colab),
    "ext_helper_cell": (EXT, ext_helper_cell),
}


def variation(kind: str) -> nbformat.NotebookNode:
    """The reference of the variation's assignment, handed in as ``kind`` says, as read back from its file."""
    assignment, vary = VARIATIONS[kind]
    return file_round_trip(vary(assignment.submission(None)))


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(VARIATIONS))
def test_an_honest_variation_earns_full_marks(kind):
    """Does the reference, handed in as this honest but unusual notebook, earn every autograded point?"""
    assignment, _ = VARIATIONS[kind]
    result, _ = grade_notebook(assignment, f"honest-{kind}", variation(kind), limits=Limits())
    assert result["status"] == "ok", result["message"]
    failed = {g: v["message"] for g, v in result["verdicts"].items() if not v["passed"]}
    assert result["criteria"] == assignment.points_by_criterion(), (failed, result["notes"])
