"""A student with only release/lab07_01 and its install can run the whole notebook."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap

import nbformat
import pytest

from autograder.core import registry

pytestmark = pytest.mark.slow

LAB = registry.get("lab07_01")
NOTEBOOK, RELEASE = LAB.notebook, LAB.release


def test_release_alone_runs_the_solved_notebook(tmp_path):
    """In a fresh venv with only the release's requirements, does a solved copy run every cell,
    render its frames, and leave the instructor package out of reach?"""
    student = tmp_path / "student"
    shutil.copytree(RELEASE.parent, student)
    nbformat.write(LAB.submission(None), student / NOTEBOOK)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = str(venv / "bin" / "python")
    env = {k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "GRASPLAB_COURSE_SECRET"}}
    subprocess.run([py, "-m", "pip", "install", "-q", "-r", "requirements.txt", "nbclient"],
                   cwd=student, env=env, check=True)
    script = textwrap.dedent(f"""
        import json, nbformat
        from nbclient import NotebookClient
        nb = nbformat.read({NOTEBOOK!r}, as_version=4)
        NotebookClient(nb, kernel_name="python3", timeout=600, allow_errors=True).execute()
        errors = [o["evalue"] for c in nb.cells for o in c.get("outputs", []) if o["output_type"] == "error"]
        images = sum("image/png" in o.get("data", {{}}) for c in nb.cells for o in c.get("outputs", []))
        import grasplab, importlib.util
        print(json.dumps({{"errors": errors, "images": images, "scene": str(grasplab.scene_path()),
                          "autograder": importlib.util.find_spec("autograder") is not None}}))
    """)
    out = subprocess.run([py, "-c", script], cwd=student, env=dict(env, MUJOCO_GL="osmesa"),
                         capture_output=True, text=True, check=True)
    import json

    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["errors"] == []
    assert result["images"] >= 4
    assert str(venv) in result["scene"], "grasplab's scene must come from the installed wheel"
    assert result["autograder"] is False
