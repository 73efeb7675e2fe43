"""Hidden test cases: seeded from the course secret, the student and the assignment.

The seed of every randomized hidden case is ``HMAC-SHA256(secret, assignment | student | purpose)``.
A regrade draws the same cases, two students draw different ones, and without the secret the
cases cannot be predicted.

Where the secret comes from, first match wins:
1. the environment variable ``GRASPLAB_COURSE_SECRET``;
2. the file named by ``GRASPLAB_SECRET_FILE``, or ``~/.config/grasplab/course_secret``;
3. the development secret ``DEV_SECRET`` below, which is public and only fit for trying the
   course out (``nbgrader_config.py`` warns when it is in use).
"""

from __future__ import annotations

import hashlib
import hmac
import os
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

import numpy as np

DEV_SECRET = "grasplab-development-secret"
DEFAULT_SECRET_FILE = Path("~/.config/grasplab/course_secret").expanduser()


def secret_source() -> str:
    """Which of the three sources the secret comes from: 'env', 'file' or 'development'."""
    if os.environ.get("GRASPLAB_COURSE_SECRET"):
        return "env"
    if _secret_file().is_file():
        return "file"
    return "development"


def _secret_file() -> Path:
    return Path(os.environ.get("GRASPLAB_SECRET_FILE", str(DEFAULT_SECRET_FILE))).expanduser()


def course_secret() -> bytes:
    """The course secret as bytes, from the first source that has one."""
    source = secret_source()
    if source == "env":
        return os.environ["GRASPLAB_COURSE_SECRET"].encode()
    if source == "file":
        return _secret_file().read_text(encoding="utf-8").strip().encode()
    return DEV_SECRET.encode()


def student_id(cwd: Path | None = None) -> str:
    """The student whose notebook runs here, from nbgrader's ``autograded/<student>/<assignment>``.

    ``GRASPLAB_STUDENT_ID`` overrides it; outside a graded run it is ``"instructor"``.
    """
    if os.environ.get("GRASPLAB_STUDENT_ID"):
        return os.environ["GRASPLAB_STUDENT_ID"]
    parts = (cwd or Path.cwd()).resolve().parts
    if len(parts) >= 3 and parts[-3] in {"autograded", "submitted"}:
        return parts[-2]
    return "instructor"


def case_seed(assignment: str, purpose: str, *, student: str | None = None) -> int:
    """A 64-bit seed for one purpose (e.g. 'pose') of one student's hidden cases."""
    student = student_id() if student is None else student
    message = f"{assignment}|{student}|{purpose}".encode()
    digest = hmac.new(course_secret(), message, hashlib.sha256).digest()
    return int.from_bytes(digest[:8], "little")


def case_rng(assignment: str, purpose: str, *, student: str | None = None) -> np.random.Generator:
    """A random generator for one purpose of one student's hidden cases."""
    return np.random.default_rng(case_seed(assignment, purpose, student=student))


def cached_cases(assignment: str, draw: Callable[[Callable[[str], np.random.Generator]], dict], *,
                 maxsize: int) -> Callable[[str | None], dict]:
    """An assignment's ``make_cases(student=None)``: ``draw(rng)`` for the student, kept for the ``maxsize`` latest
    (student, secret) pairs, so that cases asked for again (by each judge of a grading) are drawn only once.

    ``draw`` gets ``rng(purpose)``, the student's generator (:func:`case_rng`) for each purpose it draws; the student
    is the current one (:func:`student_id`) when ``make_cases`` is called with None.
    """

    @lru_cache(maxsize=maxsize)
    def drawn(student: str, secret: bytes) -> dict:
        return draw(lambda purpose: case_rng(assignment, purpose, student=student))

    def make_cases(student: str | None = None) -> dict:
        """All hidden inputs of ``student`` (the current one, from the working directory, if None)."""
        return drawn(student_id() if student is None else student, course_secret())

    return make_cases
