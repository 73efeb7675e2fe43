"""The instructor notebook, its release, and the notebooks in git."""

from __future__ import annotations

import hashlib
import json
import subprocess
import zipfile
from pathlib import Path

import nbformat
import pytest

from autograder.core import registry
from autograder.engine import inkernel
from helpers import REPO, errors, execute, fresh_release, images, stderr

LAB = registry.get("lab07_01")
NOTEBOOK, RELEASE, SOURCE = LAB.notebook, LAB.release, LAB.source


def _tracked_notebooks() -> list[Path]:
    out = subprocess.run(["git", "ls-files", "*.ipynb"], cwd=REPO, capture_output=True, text=True, check=True)
    return [REPO / p for p in out.stdout.split()]


def test_notebooks_in_git_have_no_outputs():
    """Is every committed notebook free of outputs and execution counts?"""
    paths = _tracked_notebooks()
    assert SOURCE in paths and RELEASE in paths
    for path in paths:
        nb = json.loads(path.read_text(encoding="utf-8"))
        for cell in nb["cells"]:
            if cell["cell_type"] == "code":
                assert cell["outputs"] == [] and cell["execution_count"] is None, f"{path} has outputs"


def test_rubric_points_add_up():
    """Do the grade cells' points add up per prefix to 20/25/25/20/10, and is every id prefixed?"""
    nb = nbformat.read(SOURCE, as_version=4)
    totals: dict[str, float] = {}
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade") or meta.get("task"):
            prefix = LAB.criterion_of(meta["grade_id"]).prefix
            totals[prefix] = totals.get(prefix, 0) + meta["points"]
    assert totals == {"pose_": 20, "control_": 25, "pick_": 25, "metrics_": 20, "quality_": 10}
    assert totals == {c.prefix: c.points for c in LAB.criteria}, "the declared rubric should match the notebook"


def test_every_graded_cell_has_hidden_tests_and_no_numeric_ending():
    """Does each autograded cell hold its tests in a hidden block, ending on its own in-kernel check call,
    not a number, and is every graded cell declared?"""
    nb = nbformat.read(SOURCE, as_version=4)
    graded = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade")]
    assert len(graded) == 14
    assert [c.metadata["nbgrader"]["grade_id"] for c in graded] == [c.grade_id for c in LAB.cells]
    for cell in graded:
        assert "### BEGIN HIDDEN TESTS" in cell.source and "### END HIDDEN TESTS" in cell.source
        last = [ln for ln in cell.source.splitlines() if ln.strip() and not ln.startswith("#")][-1]
        gid = cell.metadata["nbgrader"]["grade_id"]
        assert last == f'inkernel.check("lab07_01", "{gid}", {LAB.cell(gid).function})', last


@pytest.mark.slow
def test_release_is_in_sync_with_the_source(tmp_path):
    """Is release/lab07_01 what nbgrader generate_assignment makes from notebooks/ today?"""
    fresh = fresh_release(LAB, tmp_path)
    committed = RELEASE.parent
    names = sorted(p.name for p in fresh.iterdir())
    assert sorted(p.name for p in committed.iterdir() if p.suffix != ".whl") == names
    for name in names:
        assert (fresh / name).read_bytes() == (committed / name).read_bytes(), (
            f"release/lab07_01/{name} is stale: run scripts/release.sh")
    # The wheel carries today's grasplab and scene.
    wheel = next(committed.glob("grasplab-*.whl"))
    with zipfile.ZipFile(wheel) as zf:
        for name in zf.namelist():
            if name.startswith("grasplab/assets/"):
                src = REPO / "assets" / name.removeprefix("grasplab/assets/")
            elif name.startswith("grasplab/"):
                src = REPO / "source" / name
            else:
                continue
            assert hashlib.sha256(zf.read(name)).digest() == hashlib.sha256(src.read_bytes()).digest(), (
                f"{wheel.name} holds a stale {name}: run scripts/release.sh")
        shipped = {n for n in zf.namelist() if n.startswith("grasplab/") and n.endswith((".py", ".xml"))}
    library = REPO / "source" / "grasplab"
    expected = {f"grasplab/{p.relative_to(library)}" for p in library.rglob("*.py")}
    assert expected <= shipped and "grasplab/assets/mujoco/gripper-table.xml" in shipped


def test_release_holds_no_solutions_or_hidden_tests():
    """Does the committed release hold neither solution code nor hidden tests nor the oracle?"""
    text = RELEASE.read_text(encoding="utf-8")
    for marker in ("BEGIN SOLUTION", "HIDDEN TESTS", "from autograder", "kp_finger * "):
        assert marker not in text
    assert text.count("raise NotImplementedError()") >= 10


@pytest.mark.slow
def test_instructor_notebook_runs_top_to_bottom(tmp_path):
    """Does the instructor notebook run with no error (its hidden tests passing), silent stderr, and at least
    4 frames?

    The hidden cells run their checks in this plain kernel, which is debugging the course by design:
    hence GRASPLAB_IN_KERNEL_CHECKS=1."""
    nb = nbformat.read(SOURCE, as_version=4)
    executed = execute(nb, SOURCE.parent, env={inkernel.FLAG: "1"})
    assert errors(executed) == {}
    assert stderr(executed) == {}
    assert images(executed) >= 4
    nbformat.write(executed, tmp_path / NOTEBOOK)


@pytest.mark.slow
def test_blank_release_fails_every_self_check_with_its_message(tmp_path):
    """Run untouched, does the release fail in the student's cells and self-checks, not in the setup?"""
    executed = execute(nbformat.read(RELEASE, as_version=4), RELEASE.parent)
    failed = errors(executed)
    assert "setup_imports" not in failed and "setup_scene" not in failed
    for self_check in ("pose_selfcheck", "control_selfcheck", "pick_selfcheck", "metrics_selfcheck", "side_selfcheck",
                       "slip_check"):
        assert self_check in failed and "NotImplementedError" in failed[self_check], self_check
    assert not any(gid.startswith(("pose_p", "pose_o", "pose_w")) for gid in failed), \
        "graded cells of the release hold no visible code to fail"

