"""The versions that a grade was computed with: grades are physics, and physics depends on them.

Every result, the stored autograded notebook, ``grades.csv``'s sidecar, the feedback page and the
course bundle a cluster worker must match carry :func:`grading_versions`. The range of MuJoCo the
course is tested on is :data:`MUJOCO_RANGE` (``environment.txt``, the wheel and the releases name the
same range; ``environment.lock`` holds its oldest end, ``environment.range.lock`` its newest).
"""

from __future__ import annotations

import platform
from functools import cache

MUJOCO_RANGE = ">=4.1,<4.3"  # environment.lock holds 4.1.0, environment.range.lock 4.2.0 (scripts/range.sh)


@cache
def grading_versions() -> dict[str, str]:
    """{'python': ..., 'mujoco': ..., 'numpy': ...}: the versions this process grades with."""
    import mujoco
    import numpy

    return {"python": platform.python_version(), "mujoco": mujoco.__version__, "numpy": numpy.__version__}


def describe(versions: dict[str, str]) -> str:
    """``versions`` as one line people read, e.g. 'Python 3.11.7, MuJoCo 4.1.0, NumPy 2.4.6'."""
    names = {"python": "Python", "mujoco": "MuJoCo", "numpy": "NumPy"}
    return ", ".join(f"{names.get(k, k)} {v}" for k, v in versions.items())
