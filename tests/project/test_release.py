"""scripts/release.sh (make release): the releases regenerated without reading or changing the course's gradebook, and
a release replaced only by a successor nbgrader made whole."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from autograder.core import registry
from autograder.engine import course
from helpers import REPO, submit_older_version, tree


def _checkout(tmp_path: Path) -> Path:
    """A copy of the repository's tracked files (what a clone holds), without the wheels' build leftovers."""
    copy = tmp_path / "repo"
    names = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout.split(b"\0")
    for name in filter(None, (n.decode() for n in names)):
        if (REPO / name).is_file():
            (copy / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, copy / name)
    return copy


def _release(copy: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "GRASPLAB_COURSE_ROOT"}
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return subprocess.run(["bash", "scripts/release.sh"], cwd=copy, env=env, capture_output=True, text=True)


def _released_files(folder: Path) -> dict[str, bytes]:
    """The release's files but its wheel (whose bytes depend on the copy's file dates)."""
    return {name: data for name, data in tree(folder).items() if not name.endswith(".whl")}


@pytest.mark.slow
def test_release_ignores_a_gradebook_that_nbgrader_would_refuse_to_update(tmp_path):
    """With a course gradebook at the repository's root holding a submission of a version with another graded cell
    (nbgrader then refuses to regenerate into that gradebook, and removes its own output), does make release still
    write both releases as committed, each with its wheel, and leave the gradebook byte for byte as it was?"""
    copy = _checkout(tmp_path)
    lab = registry.get("lab07_01")
    course.register(copy, lab)
    submit_older_version(copy, lab)
    gradebook = (copy / "gradebook.db").read_bytes()
    proc = _release(copy)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (copy / "gradebook.db").read_bytes() == gradebook
    for assignment_id in registry.ids():
        released = copy / "release" / assignment_id
        assert _released_files(released) == _released_files(REPO / "release" / assignment_id)
        assert len(list(released.glob("grasplab-*.whl"))) == 1
    assert sorted(p.name for p in (copy / "release").iterdir()) == sorted(registry.ids())  # no half-made folder
    assert not (copy / "build").exists()


@pytest.mark.slow
def test_a_failed_release_leaves_the_committed_one_and_makes_no_gradebook(tmp_path):
    """When nbgrader cannot generate a release (its source notebook is not JSON), does make release exit non-zero
    with nbgrader's reason, leave that assignment's committed release whole, and write no gradebook.db in the
    repository?"""
    copy = _checkout(tmp_path)
    lab = registry.get("lab07_01")
    before = tree(copy / "release" / lab.id)
    (copy / "notebooks" / lab.id / lab.notebook).write_text("{ not a notebook", encoding="utf-8")
    proc = _release(copy)
    assert proc.returncode != 0
    assert lab.notebook in proc.stdout + proc.stderr
    assert tree(copy / "release" / lab.id) == before
    assert not (copy / "gradebook.db").exists()
