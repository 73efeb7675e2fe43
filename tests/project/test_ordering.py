"""The order the test files run in under pytest-xdist: the long ones first (conftest.LONG_FILES)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from helpers import REPO
from tests import conftest


def test_every_long_file_exists():
    """Does every file conftest starts first exist once under tests/, so that a renamed one is not silently left to
    the end?"""
    missing = [name for name in conftest.LONG_FILES if len(list((REPO / "tests").rglob(name))) != 1]
    assert not missing, f"conftest.LONG_FILES names files that are not in tests/: {missing}"


def test_long_files_come_first_and_the_rest_keep_their_order():
    """Are the long files' tests moved to the front, longest file first, with every file's tests and every other
    file kept in their collected order?"""
    first, second = conftest.LONG_FILES[0], conftest.LONG_FILES[1]
    names = ["test_a.py", second, "test_a.py", first, "test_b.py", second]
    items = [SimpleNamespace(path=Path("tests") / name, n=i) for i, name in enumerate(names)]
    conftest.pytest_collection_modifyitems(items)
    assert [(item.path.name, item.n) for item in items] == [
        (first, 3), (second, 1), (second, 5), ("test_a.py", 0), ("test_a.py", 2), ("test_b.py", 4)]
