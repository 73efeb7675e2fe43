"""autograder.engine.intake: every shape of submission is read or explained, never fatal."""

from __future__ import annotations

import io
import zipfile

import nbformat
import pytest

from autograder.core import registry
from autograder.core.assignment import Assignment
from autograder.engine import intake

LAB = registry.get("lab07_01")
NOTEBOOK = LAB.notebook


def discover(directory, assignment: Assignment = LAB) -> list[intake.Entry]:
    """The entries intake finds in ``directory`` for ``assignment`` (the lab unless told)."""
    return intake.discover(directory, assignment.notebook, assignment.id)


def _good(assignment: Assignment) -> bytes:
    return nbformat.writes(assignment.submission(None)).encode()


@pytest.fixture
def good_bytes() -> bytes:
    return _good(LAB)


def _zip(files: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as zf:
        for name, data in files.items():
            zf.writestr(name, data)
    return buffer.getvalue()


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_the_three_accepted_layouts(tmp_path, assignment):
    """Are <id>/notebook, <id>/<assignment>/notebook, <id>.ipynb and <id>.zip all read, with each assignment's own
    notebook name and id?"""
    good_bytes, notebook = _good(assignment), assignment.notebook
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / notebook).write_bytes(good_bytes)
    (tmp_path / "b" / assignment.id).mkdir(parents=True)
    (tmp_path / "b" / assignment.id / notebook).write_bytes(good_bytes)
    (tmp_path / "c.ipynb").write_bytes(good_bytes)
    (tmp_path / "d.zip").write_bytes(_zip({f"d/{notebook}": good_bytes}))
    (tmp_path / "e.zip").write_bytes(_zip({notebook: good_bytes}))
    entries = discover(tmp_path, assignment)
    assert [e.student_id for e in entries] == ["a", "b", "c", "d", "e"]
    assert all(e.valid for e in entries), [e.message for e in entries]


BAD = {
    "corrupt_json": (lambda good: good[: len(good) // 2], "not valid notebook JSON"),
    "empty_file": (lambda good: b"", "is empty"),
    "whitespace_only": (lambda good: b"  \n", "is empty"),
    "non_utf8": (lambda good: b"\xff\xfe" + good, "not UTF-8"),
    "json_not_notebook": (lambda good: b'{"hello": 1}', "not a notebook"),
    "bad_nbformat": (lambda good: b'{"cells": [{"cell_type": "nonsense"}], "nbformat": 4, "nbformat_minor": 5, '
                                  b'"metadata": {}}', "not a valid notebook"),
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_unreadable_files_get_a_message(tmp_path, good_bytes, kind):
    """Does each kind of damaged file become an invalid entry that says what is wrong?"""
    make, message = BAD[kind]
    (tmp_path / "s.ipynb").write_bytes(make(good_bytes))
    (entry,) = discover(tmp_path)
    assert not entry.valid and message in entry.message


@pytest.mark.parametrize(("files", "message"), [
    ({"inner.zip": b"PK"}, "holds another zip"),
    ({"notes.txt": b"hi"}, "holds no"),
    ({"s/other.ipynb": b"{}"}, "it holds ['s/other.ipynb']"),
    ({f"a/{NOTEBOOK}": b"{}", f"b/{NOTEBOOK}": b"{}"}, "holds 2 copies"),
])
def test_zip_problems_get_a_message(tmp_path, files, message):
    """Are nested zips, zips without the notebook and zips with two copies explained?"""
    (tmp_path / "s.zip").write_bytes(_zip(files))
    (entry,) = discover(tmp_path)
    assert not entry.valid and message in entry.message


def test_not_a_zip_at_all(tmp_path):
    """Is a .zip that is not a zip file explained?"""
    (tmp_path / "s.zip").write_bytes(b"not a zip")
    (entry,) = discover(tmp_path)
    assert "not a readable zip" in entry.message


def test_wrong_notebook_name_says_what_to_rename(tmp_path, good_bytes):
    """Does a folder with a differently named notebook get told the expected name?"""
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "my_lab.ipynb").write_bytes(good_bytes)
    (entry,) = discover(tmp_path)
    assert not entry.valid and "my_lab.ipynb" in entry.message and f"rename it to {NOTEBOOK}" in entry.message


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_another_assignments_notebook_is_not_taken(tmp_path, assignment):
    """Is a folder holding some other assignment's notebook refused, with this assignment's notebook name to use?"""
    other = next(a for a in registry.all_assignments() if a.notebook != assignment.notebook)
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / other.notebook).write_bytes(_good(other))
    (entry,) = discover(tmp_path, assignment)
    assert not entry.valid and other.notebook in entry.message
    assert f"rename it to {assignment.notebook}" in entry.message


def test_duplicates_and_bad_ids_and_strays(tmp_path, good_bytes):
    """Are a student with two submissions, an unusable id and a stray file each explained?"""
    (tmp_path / "s.ipynb").write_bytes(good_bytes)
    (tmp_path / "s.zip").write_bytes(_zip({NOTEBOOK: good_bytes}))
    (tmp_path / "bad id!.ipynb").write_bytes(good_bytes)
    (tmp_path / "t.pdf").write_bytes(b"%PDF")
    entries = {e.student_id: e for e in discover(tmp_path)}
    assert "two submissions" in entries["s"].message
    assert any("not a usable student id" in e.message for e in entries.values())
    assert "neither a notebook" in entries["t"].message


def test_oversized_notebooks_are_refused_with_a_fix(tmp_path, monkeypatch, good_bytes):
    """Is a notebook past the size limit refused with advice to clear its outputs?"""
    monkeypatch.setattr(intake, "MAX_NOTEBOOK_BYTES", 1000)
    (tmp_path / "s.ipynb").write_bytes(good_bytes)
    (entry,) = discover(tmp_path)
    assert "Clear Outputs" in entry.message
