"""autograder.core.secret: hidden-case seeds from the course secret."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from autograder.core import secret
from helpers import REPO


def test_same_inputs_give_the_same_seed_in_another_process(monkeypatch):
    """Is a regrade deterministic: same secret, student and purpose, same seed, also in a fresh interpreter (not only
    within one run), and the fixed value that secret gives?"""
    monkeypatch.setenv("GRASPLAB_COURSE_SECRET", "known-course-secret")
    here = secret.case_seed("lab07_01", "pose", student="s1")
    code = "from autograder.core import secret; print(secret.case_seed('lab07_01', 'pose', student='s1'))"
    there = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True,
                           timeout=60, env=dict(os.environ, PYTHONPATH=str(REPO))).stdout.strip()
    assert here == int(there) == 710643096402714767  # HMAC-SHA256, first 8 bytes little-endian (test_oracles.py)


def test_students_purposes_and_assignments_get_different_seeds():
    """Do two students, two purposes or two assignments draw different cases?"""
    base = secret.case_seed("lab07_01", "pose", student="s1")
    assert base != secret.case_seed("lab07_01", "pose", student="s2")
    assert base != secret.case_seed("lab07_01", "pick", student="s1")
    assert base != secret.case_seed("lab07_01_extensions", "pose", student="s1")


def test_the_secret_changes_every_seed(monkeypatch):
    """Does another secret give other cases, so nobody can predict them without it?"""
    before = secret.case_seed("lab07_01", "pose", student="s1")
    monkeypatch.setenv("GRASPLAB_COURSE_SECRET", "another secret")
    assert secret.case_seed("lab07_01", "pose", student="s1") != before


def test_secret_sources_in_order(monkeypatch, tmp_path):
    """Does the environment win over the file, and the file over the development secret?"""
    secret_file = tmp_path / "secret"
    monkeypatch.setenv("GRASPLAB_SECRET_FILE", str(secret_file))
    monkeypatch.delenv("GRASPLAB_COURSE_SECRET")
    assert secret.secret_source() == "development" and secret.course_secret() == secret.DEV_SECRET.encode()
    secret_file.write_text("from-file\n")
    assert secret.secret_source() == "file" and secret.course_secret() == b"from-file"
    monkeypatch.setenv("GRASPLAB_COURSE_SECRET", "from-env")
    assert secret.secret_source() == "env" and secret.course_secret() == b"from-env"


@pytest.mark.parametrize(("path", "student"), [
    ("/c/autograded/alice/lab07_01", "alice"),
    ("/c/submitted/bob/lab07_01", "bob"),
    ("/c/notebooks/lab07_01", "instructor"),
])
def test_student_id_comes_from_nbgraders_layout(path, student, monkeypatch):
    """Is the student read off nbgrader's autograded/<student>/<assignment> folder?"""
    monkeypatch.delenv("GRASPLAB_STUDENT_ID", raising=False)
    assert secret.student_id(Path(path)) == student
