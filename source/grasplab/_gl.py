"""Choose the offscreen OpenGL backend before mujoco is first imported."""

import os
import sys

if "mujoco" not in sys.modules:
    os.environ.setdefault("MUJOCO_GL", "osmesa")
    if os.environ["MUJOCO_GL"] == "osmesa":
        os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

OSMESA_HELP = (
    "Offscreen rendering needs OSMesa. On Debian or Ubuntu install it with "
    "'sudo apt-get install libosmesa6' and restart the kernel. Everything else in the lab "
    "(simulation, grading, metrics) runs without it; only the frames are missing."
)
