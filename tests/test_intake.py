"""autograder.intake: every shape of submission is read or explained, never fatal."""

from __future__ import annotations

import io
import zipfile

import nbformat
import pytest

from autograder import mutants
from autograder.intake import NOTEBOOK, discover


@pytest.fixture
def good_bytes() -> bytes:
    return nbformat.writes(mutants.make_submission(None)).encode()


def _zip(files: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as zf:
        for name, data in files.items():
            zf.writestr(name, data)
    return buffer.getvalue()


def test_the_three_accepted_layouts(tmp_path, good_bytes):
    """Are <id>/notebook, <id>/lab07_01/notebook, <id>.ipynb and <id>.zip all read?"""
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / NOTEBOOK).write_bytes(good_bytes)
    (tmp_path / "b" / "lab07_01").mkdir(parents=True)
    (tmp_path / "b" / "lab07_01" / NOTEBOOK).write_bytes(good_bytes)
    (tmp_path / "c.ipynb").write_bytes(good_bytes)
    (tmp_path / "d.zip").write_bytes(_zip({f"d/{NOTEBOOK}": good_bytes}))
    (tmp_path / "e.zip").write_bytes(_zip({NOTEBOOK: good_bytes}))
    entries = discover(tmp_path)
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
    from autograder import intake

    monkeypatch.setattr(intake, "MAX_NOTEBOOK_BYTES", 1000)
    (tmp_path / "s.ipynb").write_bytes(good_bytes)
    (entry,) = discover(tmp_path)
    assert "Clear Outputs" in entry.message
