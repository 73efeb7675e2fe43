"""Choose MuJoCo's OpenGL backend for this platform before mujoco is first imported.

MuJoCo reads ``MUJOCO_GL`` once, when it is imported, and refuses to import at all for a value it
does not know on this platform. So the choice is made here, from ``platform.system()`` and the
environment, and never overrides a value the user set:

======================  =====================================================================
``MUJOCO_GL`` set        kept as it is; a value MuJoCo refuses here leaves rendering off (the
                         rest of the lab runs) and the message names the values it accepts
Linux, no display        ``osmesa`` (software rendering; ``MUJOCO_GL=egl`` for a GPU, if asked)
Linux with a display     left unset: MuJoCo's default, GLFW
macOS                    left unset: MuJoCo's default, CGL (else GLFW)
Windows                  left unset: MuJoCo's default, GLFW (WGL)
======================  =====================================================================

:data:`CHOICE` holds what was chosen, and :func:`rendering_help` the fix to show when frames
cannot be drawn, for the student's own platform.
"""

from __future__ import annotations

import os
import platform
import sys
import warnings
from collections.abc import Mapping, MutableMapping
from typing import NamedTuple

# MuJoCo's own table (mujoco/rendering/classic/gl_context.py); tests/grasplab/test_gl.py compares them.
ENABLE_WORDS = ("enable", "enabled", "on", "true", "1", "")
DISABLE_WORDS = ("disable", "disabled", "off", "false", "0")
BACKENDS: dict[str, tuple[str, ...]] = {
    "Linux": ("glfw", "glx", "egl", "osmesa"),
    "Darwin": ("glfw", "cgl"),
    "Windows": ("glfw", "wgl"),
}
PLATFORM_NAMES = {"Linux": "Linux", "Darwin": "macOS", "Windows": "Windows"}
DEFAULT_LABEL = {"Linux": "GLFW", "Darwin": "CGL, else GLFW", "Windows": "GLFW"}


class GLChoice(NamedTuple):
    """The OpenGL backend chosen for MuJoCo on one platform.

    Attributes:
        system: ``platform.system()``: ``"Linux"``, ``"Darwin"``, ``"Windows"``, ...
        requested: ``MUJOCO_GL`` as the user set it, or None when it was unset.
        backend: the value ``MUJOCO_GL`` gets, lower case; ``""`` leaves it unset (MuJoCo's default).
        valid: whether MuJoCo accepts that value on this platform (it refuses to import otherwise).
    """

    system: str
    requested: str | None
    backend: str
    valid: bool

    @property
    def platform_name(self) -> str:
        return PLATFORM_NAMES.get(self.system, self.system or "this platform")

    @property
    def disabled(self) -> bool:
        """Did the user switch MuJoCo's rendering off (``MUJOCO_GL=off`` and the like)?"""
        return self.backend in DISABLE_WORDS

    @property
    def label(self) -> str:
        """The backend in words, e.g. ``"OSMesa"`` or ``"MuJoCo's default (CGL, else GLFW)"``."""
        if self.backend in ENABLE_WORDS:
            return f"MuJoCo's default ({DEFAULT_LABEL.get(self.system, 'GLFW')})"
        return {"osmesa": "OSMesa", "egl": "EGL"}.get(self.backend, self.backend.upper())


def accepted_values(system: str) -> tuple[str, ...]:
    """Every ``MUJOCO_GL`` value MuJoCo imports with on ``system`` (lower case; ``""`` is unset)."""
    return ENABLE_WORDS + BACKENDS.get(system, ("glfw",)) + DISABLE_WORDS


def has_display(system: str, environ: Mapping[str, str]) -> bool:
    """Whether a desktop session is there to open GL windows on: always on macOS and Windows,
    on Linux when ``DISPLAY`` (X11) or ``WAYLAND_DISPLAY`` is set."""
    if system != "Linux":
        return True
    return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"))


def choose_backend(system: str, environ: Mapping[str, str]) -> GLChoice:
    """The backend for ``system`` given the environment ``environ`` (nothing is changed here)."""
    requested = environ.get("MUJOCO_GL")
    if requested is not None:
        backend = requested.strip().lower()
        return GLChoice(system, requested, backend, backend in accepted_values(system))
    if system == "Linux" and not has_display(system, environ):
        return GLChoice(system, None, "osmesa", True)
    return GLChoice(system, None, "", True)


def invalid_message(choice: GLChoice) -> str:
    """Why ``MUJOCO_GL`` cannot be used on this platform, and the values that can."""
    names = ", ".join(BACKENDS.get(choice.system, ("glfw",)))
    default = DEFAULT_LABEL.get(choice.system, "GLFW")
    return (f"MUJOCO_GL={choice.requested!r} is not a value MuJoCo accepts on {choice.platform_name}; "
            f"it accepts {names}, or no MUJOCO_GL at all (MuJoCo then picks {default}). "
            "Unset MUJOCO_GL (or set one of those), then restart Jupyter and the kernel. "
            "Until then no frames are drawn; everything else in the lab runs.")


def rendering_help(choice: GLChoice) -> str:
    """What a student on ``choice.system`` does when MuJoCo cannot draw frames with ``choice``."""
    rest = " Everything else in the lab (simulation, grading, metrics) runs without it; only the frames are missing."
    if not choice.valid:
        return invalid_message(choice)
    if choice.disabled:
        return (f"MUJOCO_GL={choice.requested!r} switches MuJoCo's rendering off. Unset it and restart the kernel "
                "to get frames." + rest)
    if choice.system == "Darwin":
        return ("MuJoCo could not open an OpenGL context on macOS (CGL, then GLFW). Run Jupyter from a Terminal of "
                "your own desktop session (not over SSH), unset MUJOCO_GL, and reinstall the wheels with "
                "'python -m pip install --force-reinstall mujoco glfw', then restart the kernel." + rest)
    if choice.system == "Windows":
        return ("MuJoCo could not open an OpenGL context on Windows (GLFW/WGL needs OpenGL 1.5 or newer). Install "
                "the graphics driver from your GPU's maker (Windows' basic display driver, Remote Desktop and many "
                "virtual machines have no OpenGL; in a VM, turn 3D acceleration on), unset MUJOCO_GL, then restart "
                "the kernel." + rest)
    if choice.backend == "osmesa":
        return ("Offscreen rendering needs OSMesa. On Debian or Ubuntu install it with "
                "'sudo apt-get install libosmesa6' (Fedora: 'sudo dnf install mesa-libOSMesa') and restart the "
                "kernel." + rest)
    if choice.backend == "egl":
        return ("MUJOCO_GL=egl needs a GPU driver with EGL (on Debian or Ubuntu 'sudo apt-get install libegl1'). "
                "Without one, unset MUJOCO_GL: with no display the lab then uses OSMesa "
                "('sudo apt-get install libosmesa6'). Restart the kernel after either." + rest)
    return ("MuJoCo could not open an OpenGL window on this Linux display (GLFW). Check that the desktop has "
            "OpenGL (on Debian or Ubuntu 'sudo apt-get install libgl1 libglx-mesa0'), or render offscreen "
            "instead: 'sudo apt-get install libosmesa6' and start Jupyter with MUJOCO_GL=osmesa. Restart the "
            "kernel after either." + rest)


def apply(choice: GLChoice, environ: MutableMapping[str, str]) -> None:
    """Write ``choice`` into ``environ``: set ``MUJOCO_GL`` if it was unset (and PyOpenGL's platform for OSMesa)."""
    if choice.requested is None and choice.backend:
        environ["MUJOCO_GL"] = choice.backend
    if choice.system == "Linux" and choice.backend == "osmesa":
        environ.setdefault("PYOPENGL_PLATFORM", "osmesa")


def _import_mujoco_without_rendering() -> None:
    """Import mujoco with its rendering off, the user's own ``MUJOCO_GL`` left in place afterwards."""
    saved = os.environ["MUJOCO_GL"]
    os.environ["MUJOCO_GL"] = "disable"
    try:
        import mujoco  # noqa: F401
    finally:
        os.environ["MUJOCO_GL"] = saved


def _setup() -> GLChoice:
    choice = choose_backend(platform.system(), os.environ)
    if "mujoco" in sys.modules:  # too late to choose: report what MuJoCo was imported with
        return choice
    apply(choice, os.environ)
    if not choice.valid:
        warnings.warn(invalid_message(choice), RuntimeWarning, stacklevel=3)
        _import_mujoco_without_rendering()
    return choice


CHOICE = _setup()
RENDER_HELP = rendering_help(CHOICE)
OSMESA_HELP = RENDER_HELP  # the name render.py reads; the text is for this platform's backend
