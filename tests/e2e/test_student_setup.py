"""A student with only release/lab07_01 and its install can run the whole notebook."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap

import nbformat
import pytest
from wheelhouse import offline

from autograder.core import registry

# A venv, the release's requirements and the whole notebook (up to 600 s a cell): more than pytest's default limit
# on a loaded machine.
pytestmark = [pytest.mark.slow, pytest.mark.timeout(3600)]

LAB = registry.get("lab07_01")
NOTEBOOK, RELEASE = LAB.notebook, LAB.release
VIEWER_LINE = "# ./grasplab-0.1.0-py3-none-any.whl[viewer]"
# After the notebook: a pick recorded in the student's venv, shown on the timeline (and in 3D with the extra).
VIEWS = """
import mujoco
from grasplab.plots import PickRecorder
from grasplab.timeline import PickTimeline
from grasplab.viewer import ESM, viewer_available
model, data = grasplab.load_scene()
with PickRecorder(model, data) as recording:
    mujoco.mj_step(model, data, nstep=50)
line = PickTimeline(model, recording, steps=10, width=64, height=48)
views = {"viewer": viewer_available()[0], "view3d": line.view is not None, "bundle": ESM.is_file(),
         "frame": bool(line.image.value)}
"""


def _venv_python(venv) -> str:
    """The venv's interpreter: Scripts\\python.exe on Windows, bin/python elsewhere."""
    return str(venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python"))


@pytest.mark.parametrize("viewer", [False, True], ids=["without-viewer", "with-viewer"])
def test_release_alone_runs_the_solved_notebook(tmp_path, viewer):
    """In a fresh venv with only the release's requirements (with the 3D view's line switched on, or not),
    does a solved copy run every cell, render its frames, show the timeline (in 3D only with the extra),
    and leave the instructor package out of reach?"""
    student = tmp_path / "student"
    shutil.copytree(RELEASE.parent, student)
    nbformat.write(LAB.submission(None), student / NOTEBOOK)
    requirements = (student / "requirements.txt").read_text(encoding="utf-8")
    assert VIEWER_LINE in requirements, "requirements.txt should offer the 3D view as a commented line"
    if viewer:
        requirements = requirements.replace(VIEWER_LINE, VIEWER_LINE.removeprefix("# "))
        (student / "requirements.txt").write_text(requirements, encoding="utf-8")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = _venv_python(venv)
    env = {k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "GRASPLAB_COURSE_SECRET"}}
    subprocess.run([py, "-m", "pip", "install", "-q", "-r", "requirements.txt", "nbclient"],
                   cwd=student, env=offline(env), check=True)  # the lock's files: what a student's pip would pick
    script = textwrap.dedent(f"""
        import json, nbformat
        from nbclient import NotebookClient
        nb = nbformat.read({NOTEBOOK!r}, as_version=4)
        NotebookClient(nb, kernel_name="python3", timeout=600, allow_errors=True).execute()
        errors = [o["evalue"] for c in nb.cells for o in c.get("outputs", []) if o["output_type"] == "error"]
        images = sum("image/png" in o.get("data", {{}}) for c in nb.cells for o in c.get("outputs", []))
        import grasplab, importlib.util
    """) + VIEWS + textwrap.dedent("""
        print(json.dumps({"errors": errors, "images": images, "scene": str(grasplab.scene_path()),
                          "autograder": importlib.util.find_spec("autograder") is not None, **views}))
    """)
    out = subprocess.run([py, "-c", script], cwd=student, env=dict(env, MUJOCO_GL="osmesa"),
                         capture_output=True, text=True, check=True)
    import json

    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["errors"] == []
    assert result["images"] >= 4
    assert str(venv) in result["scene"], "grasplab's scene must come from the installed wheel"
    assert result["autograder"] is False
    assert result["frame"] and result["bundle"]
    assert result["viewer"] is viewer and result["view3d"] is viewer
