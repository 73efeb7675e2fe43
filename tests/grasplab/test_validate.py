"""python -m grasplab validate: a validate whose exit status says whether the self-checks pass."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from autograder.core import registry
from grasplab.validate import CellFailure, Validation, failures_of

LAB = registry.get("lab07_01")
NARROW = next(m for m in LAB.mutants if m.name == "narrow_width")
SELF_CHECKS = ("pose_selfcheck", "control_selfcheck", "pick_selfcheck", "metrics_selfcheck", "side_selfcheck")


def _student_env() -> dict[str, str]:
    """A student's environment: grasplab installed, no autograder on the path, no frames (for speed)."""
    env = dict(os.environ, MUJOCO_GL="osmesa", GRASPLAB_RENDERING="off")
    env.pop("PYTHONPATH", None)
    return env


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, env=_student_env(), capture_output=True,
                          text=True, timeout=600)


def _code_cells(path: Path) -> int:
    return sum(c.cell_type == "code" for c in nbformat.read(path, as_version=4).cells)


def _copy_release(tmp_path: Path) -> Path:
    path = tmp_path / LAB.notebook
    shutil.copy(LAB.release, path)
    return path


@pytest.mark.slow
def test_blank_release_passes_nbgrader_validate_but_fails_ours(tmp_path):
    """On the untouched release, does nbgrader validate exit 0 (claiming success) while ours exits 1 and names
    every failing self-check with its exception, without a traceback?"""
    notebook = _copy_release(tmp_path)
    theirs = _run("nbgrader", "validate", notebook.name, cwd=tmp_path)
    assert theirs.returncode == 0 and "Success! Your notebook passes all the tests." in theirs.stdout
    ours = _run("grasplab", "validate", notebook.name, cwd=tmp_path)
    assert ours.returncode == 1, ours.stderr
    lines = ours.stdout.splitlines()
    failed = [line.split(":")[0].strip() for line in lines[1:] if line.startswith("  ")]
    assert lines[0] == f"{notebook.name}: {len(failed)} of {_code_cells(notebook)} code cells failed:"
    assert set(SELF_CHECKS) <= set(failed), failed
    assert not any(label.startswith(("setup_", "pose_p", "pose_o", "pose_w")) for label in failed), failed
    for self_check in SELF_CHECKS:
        assert f"  {self_check}: NotImplementedError (a `raise NotImplementedError()` stub" in ours.stdout
    assert "Traceback" not in ours.stdout + ours.stderr and "\x1b[" not in ours.stdout


@pytest.mark.slow
def test_solved_copy_passes_and_a_mutant_shows_its_assertion(tmp_path):
    """Does the solved copy exit 0, and a copy whose opening is 1 cm too narrow exit 1 with the pose self-check's
    own message, and the pick self-checks that open the jaw to that width failing too?"""
    solved = tmp_path / "solved.ipynb"
    nbformat.write(LAB.submission(None), solved)
    ours = _run("grasplab", "validate", solved.name, cwd=tmp_path)
    assert ours.returncode == 0, ours.stdout + ours.stderr
    assert ours.stdout.strip() == f"solved.ipynb: all {_code_cells(solved)} code cells ran; every self-check passed."
    narrow = tmp_path / "narrow.ipynb"
    nbformat.write(LAB.submission(NARROW), narrow)
    ours = _run("grasplab", "validate", narrow.name, cwd=tmp_path)
    assert ours.returncode == 1
    expected = ("  pose_selfcheck: AssertionError: the open jaw would clear each side of the box by -5.0 mm; "
                "it should clear it by 5 mm")
    assert expected in ours.stdout
    # the pick now opens to the planned width, so a plan 1 cm too narrow also fails the picks that use it
    failed = {line.split(":")[0].strip() for line in ours.stdout.splitlines() if ": AssertionError" in line}
    assert failed == {"pose_selfcheck", "pick_selfcheck", "side_selfcheck"}, ours.stdout


def test_a_file_that_is_not_a_notebook_exits_2_with_a_reason(tmp_path):
    """Is a file that is not a notebook refused with exit status 2 and a sentence saying so?"""
    path = tmp_path / "notes.ipynb"
    path.write_text("these are not JSON", encoding="utf-8")
    run = _run("grasplab", "validate", path.name, cwd=tmp_path)
    assert run.returncode == 2
    assert "error: " in run.stderr and "is not a readable Jupyter notebook" in run.stderr


def test_failures_are_read_from_error_outputs_with_colour_codes_removed():
    """From an executed notebook, are only the cells that raised failures, labelled by grade_id, without ANSI codes,
    and are stderr-only cells listed apart?"""
    nb = nbformat.v4.new_notebook()
    ok, bad, noisy = (nbformat.v4.new_code_cell("x") for _ in range(3))
    bad.metadata["nbgrader"] = {"grade_id": "pose_selfcheck"}
    bad.outputs = [nbformat.v4.new_output("error", ename="AssertionError", evalue="\x1b[0;31mgrasp z is off\x1b[0m",
                                          traceback=["long", "traceback"])]
    noisy.outputs = [nbformat.v4.new_output("stream", name="stderr", text="a warning")]
    nb.cells = [nbformat.v4.new_markdown_cell("# title"), ok, bad, noisy]
    failures, stderr_cells = failures_of(nb)
    assert failures == (CellFailure(2, "pose_selfcheck", "AssertionError", "grasp z is off"),)
    assert stderr_cells == ("cell 4",)
    report = Validation(Path("lab.ipynb"), 3, failures, stderr_cells).report()
    assert report.splitlines()[:2] == ["lab.ipynb: 1 of 3 code cells failed:",
                                       "  pose_selfcheck: AssertionError: grasp z is off"]


def test_a_name_error_after_a_failure_points_back_to_it():
    """Does a NameError after an earlier failure say that the earlier cell is the likely cause, and a bare
    NotImplementedError that a stub is left?"""
    missing = CellFailure(5, "pose_render", "NameError", "name 'pre_grasp' is not defined")
    assert "an earlier cell failed" in missing.describe(after_failure=True)
    assert "earlier" not in missing.describe(after_failure=False)
    assert "stub is still in the code" in CellFailure(3, "pose_selfcheck", "NotImplementedError", "").describe()


def _requires(package: str) -> set[str]:
    """Names of the packages ``package`` needs (extras left out), from its installed metadata."""
    from importlib.metadata import requires

    names = set()
    for spec in requires(package) or []:
        if "extra ==" not in spec:
            names.add(re.split(r"[\s<>=!~;\[(]", spec, maxsplit=1)[0].lower().replace("_", "-"))
    return names


def test_student_requirements_bring_what_validate_runs_with():
    """Do the student's requirements (JupyterLab, ipykernel) bring nbclient and nbformat, which validate needs, so
    that grasplab itself need not depend on them?"""
    wanted = (LAB.release.parent / "requirements.txt").read_text(encoding="utf-8").split()
    assert "ipykernel" in wanted and "jupyterlab>=4" in wanted
    assert "jupyter-server" in _requires("jupyterlab") and "nbconvert" in _requires("jupyter-server")
    assert {"nbclient", "nbformat"} <= _requires("nbconvert")
