"""The extensions assignment's instructor notebook, its release, and their agreement with the reference."""

from __future__ import annotations

import inspect
import zipfile

import nbformat
import pytest

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.core import registry
from autograder.engine import inkernel
from helpers import definitions, errors, execute, fresh_release, images, stderr

EXT = registry.get("lab07_01_extensions")
RELEASE, SOURCE = EXT.release, EXT.source

PARTS = {"synthesis_": 25, "perception_": 25, "closure_": 25, "reactive_": 25}
SELF_CHECKS = ("tools_selfcheck", "synthesis_selfcheck", "perception_selfcheck", "closure_selfcheck",
               "reactive_selfcheck")


def _cells(nb, **flags) -> list:
    return [c for c in nb.cells if all(c.metadata.get("nbgrader", {}).get(k) == v for k, v in flags.items())]


def test_solution_cells_are_the_reference_modules():
    """Is every definition in the solution cells identical to reference_ext (or the main lab's controller)?"""
    module = definitions(inspect.getsource(reference_ext))
    module["GripperController"] = definitions(inspect.getsource(reference))["GripperController"]
    seen = set()
    for cell in _cells(nbformat.read(SOURCE, as_version=4), solution=True):
        for name, dump in definitions(cell.source).items():
            where = cell.metadata["nbgrader"]["grade_id"]
            assert dump == module.get(name), f"cell {where} defines {name} unlike the reference"
            seen.add(name)
    assert seen == set(module), f"defined in only one of the two: {sorted(set(module) ^ seen)}"


def test_parts_are_worth_25_points_each_and_every_grade_id_is_prefixed():
    """Do the graded cells' points add up to 25 per part, with each grade id carrying its part's prefix?"""
    totals: dict[str, float] = {}
    for cell in _cells(nbformat.read(SOURCE, as_version=4), grade=True):
        meta = cell.metadata["nbgrader"]
        prefix = next(p for p in PARTS if meta["grade_id"].startswith(p))
        totals[prefix] = totals.get(prefix, 0) + meta["points"]
    assert totals == PARTS
    assert {c.prefix: c.points for c in EXT.criteria} == PARTS


def test_graded_cells_hide_their_tests_and_end_on_a_check_call():
    """Does each graded cell hold its test in a hidden block, ending on its own in-kernel check call rather than
    a number, and is every graded cell declared?"""
    graded = _cells(nbformat.read(SOURCE, as_version=4), grade=True)
    assert len(graded) == 14
    assert [c.metadata["nbgrader"]["grade_id"] for c in graded] == [c.grade_id for c in EXT.cells]
    for cell in graded:
        assert "### BEGIN HIDDEN TESTS" in cell.source and "### END HIDDEN TESTS" in cell.source
        last = [ln for ln in cell.source.splitlines() if ln.strip() and not ln.startswith("#")][-1]
        gid = cell.metadata["nbgrader"]["grade_id"]
        assert last == f'inkernel.check("{EXT.id}", "{gid}", {EXT.cell(gid).function})', last


def test_release_holds_no_solution_and_no_grading_code():
    """Is the committed release free of solutions, hidden tests and autograder imports?"""
    text = RELEASE.read_text(encoding="utf-8")
    for marker in ("BEGIN SOLUTION", "HIDDEN TESTS", "autograder", "np.min(-offsets)", "GRIP_STEP)"):
        assert marker not in text, marker
    assert text.count("raise NotImplementedError()") >= 20


@pytest.mark.slow
def test_release_is_in_sync_with_the_source(tmp_path):
    """Is release/lab07_01_extensions what nbgrader generate_assignment makes today, with the lab's wheel?"""
    fresh = fresh_release(EXT, tmp_path)
    committed = RELEASE.parent
    names = sorted(p.name for p in fresh.iterdir())
    assert sorted(p.name for p in committed.iterdir() if p.suffix != ".whl") == names
    for name in names:
        stale = f"{name} is stale: run scripts/release.sh"
        assert (fresh / name).read_bytes() == (committed / name).read_bytes(), stale
    (wheel,) = committed.glob("grasplab-*.whl")
    (main_wheel,) = (committed.parent / "lab07_01").glob("grasplab-*.whl")
    assert wheel.read_bytes() == main_wheel.read_bytes(), "the releases ship different wheels: run scripts/release.sh"
    with zipfile.ZipFile(wheel) as zf:
        assert {"grasplab/grasps.py", "grasplab/sweep.py"} <= set(zf.namelist())


@pytest.mark.slow
def test_instructor_notebook_runs_with_the_sweep_plotted(tmp_path):
    """Does the instructor notebook run clean top to bottom (its hidden tests passing), run the 1008-trial sweep
    and draw its plot?

    The hidden cells run their checks in this plain kernel, which is debugging the course by design:
    hence GRASPLAB_IN_KERNEL_CHECKS=1."""
    executed = execute(nbformat.read(SOURCE, as_version=4), SOURCE.parent,
                       env={"GRASPLAB_SWEEP": "on", inkernel.FLAG: "1"})
    nbformat.write(executed, tmp_path / "executed.ipynb")
    assert errors(executed) == {}
    assert stderr(executed) == {}
    (study,) = [c for c in executed.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "sweep_study"]
    text = "".join(o.get("text", "") for o in study.outputs)
    assert "1008/1008 trials" in text and "synthesized:" in text, text[-2000:]
    assert any("image/png" in o.get("data", {}) for o in study.outputs), "the sweep's plot is missing"
    assert images(executed) >= 3


@pytest.mark.slow
def test_blank_release_fails_in_the_self_checks_not_the_setup():
    """Run untouched, does the release fail in each part's self-check, with the sweep skipped while grading?"""
    executed = execute(nbformat.read(RELEASE, as_version=4), RELEASE.parent, env={"NBGRADER_EXECUTION": "validate"})
    failed = errors(executed)
    assert "setup_imports" not in failed and "sweep_study" not in failed
    for self_check in SELF_CHECKS:
        assert "NotImplementedError" in failed.get(self_check, ""), (self_check, failed.get(self_check))
