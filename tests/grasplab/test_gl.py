"""The OpenGL backend chosen per platform, the messages when it fails, and MuJoCo's own table."""

from __future__ import annotations

import ast
import importlib.util
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from autograder.core import registry
from autograder.engine import inkernel
from grasplab import _gl
from grasplab._gl import GLChoice, accepted_values, choose_backend, rendering_help
from helpers import REPO, errors, images

SYSTEMS = ("Linux", "Darwin", "Windows")
APT = "apt-get"


def _gl_context_source() -> Path:
    spec = importlib.util.find_spec("mujoco")
    return Path(spec.origin).parent / "rendering" / "classic" / "gl_context.py"


def _mujoco_table() -> dict[str, tuple[str, ...]]:
    """MuJoCo's accepted MUJOCO_GL values per platform, read from the installed gl_context.py.

    'disable' lists the words that skip the check; 'base' those accepted everywhere.
    """
    tree = ast.parse(_gl_context_source().read_text(encoding="utf-8"))
    table: dict[str, tuple[str, ...]] = {}
    for node in ast.walk(tree):
        if (isinstance(node, ast.If) and isinstance(node.test, ast.Compare)
                and isinstance(node.test.left, ast.Name)):
            name, right = node.test.left.id, node.test.comparators[0]
            if name == "_MUJOCO_GL" and isinstance(node.test.ops[0], ast.NotIn) and isinstance(right, ast.Tuple):
                table.setdefault("disable", tuple(ast.literal_eval(right)))
            if name == "_SYSTEM" and isinstance(right, ast.Constant):
                for stmt in node.body:
                    if isinstance(stmt, ast.AugAssign) and getattr(stmt.target, "id", "") == "_VALID_MUJOCO_GL":
                        table[right.value] = tuple(ast.literal_eval(stmt.value))
        if isinstance(node, ast.Assign) and [getattr(t, "id", "") for t in node.targets] == ["_VALID_MUJOCO_GL"]:
            table["base"] = tuple(ast.literal_eval(node.value))
    missing = {"base", "disable", *SYSTEMS} - table.keys()
    assert not missing, f"{_gl_context_source()} no longer has the table the lab reads ({sorted(missing)} not found)"
    return table


@pytest.mark.parametrize(("system", "environ", "backend"), [
    ("Darwin", {}, ""),
    ("Windows", {}, ""),
    ("Linux", {}, "osmesa"),
    ("Linux", {"DISPLAY": ":0"}, ""),
    ("Linux", {"WAYLAND_DISPLAY": "wayland-0"}, ""),
    ("Linux", {"MUJOCO_GL": "egl"}, "egl"),
    ("Linux", {"MUJOCO_GL": "GLFW", "DISPLAY": ""}, "glfw"),
    ("Darwin", {"MUJOCO_GL": "cgl"}, "cgl"),
    ("Windows", {"MUJOCO_GL": "wgl"}, "wgl"),
])
def test_backend_per_platform(system, environ, backend):
    """Which backend does each platform get: OSMesa only on Linux without a display, MuJoCo's default
    elsewhere, and the user's own MUJOCO_GL whenever it is set?"""
    choice = choose_backend(system, environ)
    assert choice.backend == backend and choice.valid
    assert choice.requested == environ.get("MUJOCO_GL")


@pytest.mark.parametrize("system", SYSTEMS)
def test_user_choice_is_never_overridden(system):
    """When the user set MUJOCO_GL, even to a value MuJoCo refuses here, is it left exactly as it was?"""
    for value in ("osmesa", "wgl", "cgl", "Egl ", "off"):
        environ = {"MUJOCO_GL": value}
        _gl.apply(choose_backend(system, environ), environ)
        assert environ["MUJOCO_GL"] == value


def test_unset_is_filled_only_on_headless_linux():
    """Is MUJOCO_GL written only for headless Linux (osmesa, with PyOpenGL's platform), and left unset elsewhere?"""
    for system, environ in (("Darwin", {}), ("Windows", {}), ("Linux", {"DISPLAY": ":1"})):
        _gl.apply(choose_backend(system, environ), environ)
        assert "MUJOCO_GL" not in environ and "PYOPENGL_PLATFORM" not in environ
    environ: dict[str, str] = {}
    _gl.apply(choose_backend("Linux", environ), environ)
    assert environ == {"MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"}


def test_accepted_values_are_mujocos():
    """Does the lab accept per platform exactly the MUJOCO_GL values that the installed MuJoCo's table does?"""
    table = _mujoco_table()
    for system in SYSTEMS:
        assert set(accepted_values(system)) == {*table["base"], *table[system], *table["disable"]}, system
        assert set(_gl.BACKENDS[system]) == {*table[system], "glfw"}, system
    assert set(_gl.DISABLE_WORDS) == set(table["disable"])


@pytest.mark.parametrize("system", SYSTEMS)
def test_mujoco_imports_with_exactly_the_accepted_values(system):
    """With the platform mocked, does MuJoCo's own check accept every value the lab accepts there, and refuse
    the other platforms' backends?"""
    others = sorted({v for vs in _gl.BACKENDS.values() for v in vs} - set(accepted_values(system)))
    script = textwrap.dedent(f"""
        import importlib, json, os, platform
        os.environ["MUJOCO_GL"] = "disable"
        import mujoco
        from mujoco.rendering.classic import gl_context
        platform.system = lambda: {system!r}
        verdict = {{}}
        for value in {list(accepted_values(system)) + others!r}:
            os.environ["MUJOCO_GL"] = value
            try:
                importlib.reload(gl_context)
                verdict[value] = True
            except RuntimeError as exc:
                verdict[value] = "invalid value" not in str(exc)
            except Exception:  # a backend MuJoCo accepts but cannot load on this machine
                verdict[value] = True
        print(json.dumps(verdict))
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=120)
    verdict = json.loads(out.stdout.strip().splitlines()[-1])
    assert verdict == {**{v: True for v in accepted_values(system)}, **{v: False for v in others}}


@pytest.mark.parametrize(("system", "value"), [("Darwin", "osmesa"), ("Darwin", "egl"), ("Windows", "osmesa"),
                                              ("Windows", "cgl"), ("Linux", "wgl")])
def test_invalid_value_names_the_platforms_values(system, value):
    """Does a MUJOCO_GL that MuJoCo refuses on this platform get a message naming the values it accepts
    there (and no other platform's), and how to fix it?"""
    choice = choose_backend(system, {"MUJOCO_GL": value})
    assert not choice.valid
    message = rendering_help(choice)
    for accepted in _gl.BACKENDS[system]:
        assert accepted in message
    foreign = {v for s, vs in _gl.BACKENDS.items() if s != system for v in vs} - set(_gl.BACKENDS[system])
    assert not [v for v in foreign - {value} if f" {v}," in message or f" {v} " in message]
    assert "Unset MUJOCO_GL" in message and choice.platform_name in message


@pytest.mark.parametrize(("choice", "must", "must_not"), [
    (GLChoice("Darwin", None, "", True), ("macOS", "pip install"), (APT, "osmesa")),
    (GLChoice("Darwin", "glfw", "glfw", True), ("macOS",), (APT,)),
    (GLChoice("Windows", None, "", True), ("Windows", "driver"), (APT, "sudo")),
    (GLChoice("Linux", None, "osmesa", True), ("apt-get install libosmesa6",), ()),
    (GLChoice("Linux", "egl", "egl", True), ("EGL", "libegl1", "libosmesa6"), ()),
    (GLChoice("Linux", None, "", True), ("display", "MUJOCO_GL=osmesa"), ()),
    (GLChoice("Darwin", "off", "off", True), ("switches MuJoCo's rendering off", "Unset"), (APT,)),
])
def test_failure_message_fits_the_platform(choice, must, must_not):
    """When frames cannot be drawn, does the message give the fix for the student's own platform
    (never an apt command on a Mac or on Windows) and say the rest of the lab still runs?"""
    message = rendering_help(choice)
    assert all(word in message for word in must), message
    assert not any(word in message for word in must_not), message
    assert "runs" in message


IMPORT_SCRIPT = """
import json, os, platform, warnings
platform.system = lambda: {system!r}
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    import grasplab
    from grasplab import _gl, render
    ok, why = render.rendering_available()
print(json.dumps({{"choice": list(_gl.CHOICE), "env": os.environ.get("MUJOCO_GL"), "ok": ok, "why": why,
                  "warned": [str(w.message) for w in caught if w.category is RuntimeWarning],
                  "scene": grasplab.load_scene()[0].nbody}}))
"""


@pytest.mark.parametrize(("system", "environ", "renders"), [
    ("Darwin", {}, False),
    ("Windows", {}, False),
    ("Linux", {}, True),
    ("Linux", {"DISPLAY": ":99"}, False),
    ("Darwin", {"MUJOCO_GL": "osmesa"}, False),
    ("Windows", {"MUJOCO_GL": "egl"}, False),
    ("Linux", {"MUJOCO_GL": "osmesa"}, True),
    ("Linux", {"MUJOCO_GL": "wgl"}, False),
])
def test_import_succeeds_on_every_platform(system, environ, renders):
    """With the platform mocked in a fresh interpreter, does import grasplab succeed and the scene load, with
    the user's MUJOCO_GL untouched, and rendering either working or saying why not?

    (This machine has no macOS or Windows OpenGL and no X display, so only headless Linux draws frames.)"""
    env = {k: v for k, v in os.environ.items() if k not in {"MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY",
                                                            "PYOPENGL_PLATFORM", "GRASPLAB_RENDERING"}}
    env.update(environ, PYTHONPATH=str(REPO))
    out = subprocess.run([sys.executable, "-c", IMPORT_SCRIPT.format(system=system)], env=env, cwd=REPO,
                         capture_output=True, text=True, timeout=180)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    choice = GLChoice(*result["choice"])
    assert choice == choose_backend(system, environ)
    assert result["env"] == environ.get("MUJOCO_GL", choice.backend or None)
    assert result["scene"] > 1
    assert result["ok"] is renders, result["why"]
    if not renders:
        assert result["why"].startswith(rendering_help(choice)[:60])
    assert bool(result["warned"]) is not choice.valid


DARWIN_SITE = """
import platform
platform.system = lambda: "Darwin"  # the kernel sees a Mac: grasplab and MuJoCo choose as they would there
"""


@pytest.mark.slow
def test_lab_notebook_runs_with_the_mac_choice(tmp_path):
    """Does the lab notebook run every cell in a kernel that chooses its backend as on macOS (MUJOCO_GL
    unset), with rendering off?"""
    lab = registry.get("lab07_01")
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(DARWIN_SITE, encoding="utf-8")
    nb = nbformat.read(lab.source, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(
        "import platform, grasplab._gl\nprint('CHOICE', platform.system(), repr(grasplab._gl.CHOICE.backend))"))
    env = {k: v for k, v in os.environ.items() if k not in {"MUJOCO_GL", "DISPLAY", "PYOPENGL_PLATFORM"}}
    env.update({"PYTHONPATH": os.pathsep.join([str(site), str(REPO)]), "GRASPLAB_RENDERING": "off",
                inkernel.FLAG: "1"})  # the hidden tests run in this kernel, as in the instructor notebook's test
    client = NotebookClient(nb, timeout=900, kernel_name="python3", allow_errors=True,
                            resources={"metadata": {"path": str(lab.source.parent)}})
    client.execute(env=env)
    assert errors(nb) == {}
    assert images(nb) == 0
    last = "".join(o.get("text", "") for o in nb.cells[-1].outputs)
    assert "CHOICE Darwin ''" in last
