"""autograder.engine.intake: every shape of submission is read or explained, never fatal."""

from __future__ import annotations

import errno
import io
import os
import pathlib
import re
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


LIMIT_MB = intake.MAX_NOTEBOOK_BYTES // 2**20
CLEAR_OUTPUTS = "clear the outputs (Edit > Clear Outputs of All Cells) and hand it in again"


@pytest.mark.parametrize("shape", ["plain", "zip"])
def test_the_size_limit_is_inclusive(tmp_path, monkeypatch, good_bytes, shape):
    """Is a notebook of exactly MAX_NOTEBOOK_BYTES accepted and one of a byte more refused, as a plain file and as a
    zip member?"""
    limit = len(good_bytes) + 100
    monkeypatch.setattr(intake, "MAX_NOTEBOOK_BYTES", limit)
    for student, size in (("at", limit), ("over", limit + 1)):
        padded = good_bytes + b" " * (size - len(good_bytes))
        if shape == "plain":
            (tmp_path / f"{student}.ipynb").write_bytes(padded)
        else:
            (tmp_path / f"{student}.zip").write_bytes(_zip({f"{student}/{NOTEBOOK}": padded}))
    at, over = sorted(discover(tmp_path), key=lambda e: e.student_id != "at")
    assert at.valid and at.message == "", at.message
    where = "over.ipynb" if shape == "plain" else f"over/{NOTEBOOK} in over.zip"
    assert not over.valid and over.message.startswith(f"{where} is 0 MB (limit 0 MB)")


def test_an_oversized_notebook_says_its_size_the_limit_and_what_to_do(tmp_path):
    """Is a notebook over the size limit refused with its size in MB, the limit and advice to clear its outputs?"""
    (tmp_path / "s.ipynb").write_bytes(b"x" * ((LIMIT_MB + 10) * 2**20))
    (entry,) = discover(tmp_path)
    assert entry == intake.Entry("s", None, f"s.ipynb is {LIMIT_MB + 10} MB (limit {LIMIT_MB} MB); {CLEAR_OUTPUTS}")


def test_an_oversized_zip_member_says_which_member_its_size_and_the_limit(tmp_path):
    """Is a notebook inside a zip that is over the size limit refused with its name in the zip, its size and the
    limit?"""
    (tmp_path / "s.zip").write_bytes(_zip({f"s/{NOTEBOOK}": b"x" * ((LIMIT_MB + 10) * 2**20)}))
    (entry,) = discover(tmp_path)
    assert entry == intake.Entry("s", None, f"s/{NOTEBOOK} in s.zip is {LIMIT_MB + 10} MB (limit {LIMIT_MB} MB)")


DAMAGED = {
    "empty": (b"", "is empty; save the notebook in JupyterLab and hand it in again"),
    "not_utf8": (b'{"cells": ["\xff"]}', "is not UTF-8 text (byte 12); it is not a saved notebook"),
    "bad_json": (b'{"cells": [', "is not valid notebook JSON (line 1, column 12: Expecting value); it was damaged. "
                                 "Download it again from JupyterLab (File > Download)"),
    "not_a_notebook": (b'{"cells": 1}', "is JSON but not a notebook (it has no list of cells)"),
    "bad_nbformat": (b'{"cells": [{"cell_type": "nonsense"}], "nbformat": 4, "nbformat_minor": 5, "metadata": {}}',
                     "is not a valid notebook: ValidationError"),
}


@pytest.mark.parametrize("kind", sorted(DAMAGED))
def test_damaged_notebooks_get_the_exact_message(tmp_path, kind):
    """Does each kind of damaged notebook get the message that names the file, says what is wrong with it (with the
    exception's type name where nbformat refuses it) and what to do?"""
    raw, message = DAMAGED[kind]
    (tmp_path / "s.ipynb").write_bytes(raw)
    (entry,) = discover(tmp_path)
    assert entry == intake.Entry("s", None, f"s.ipynb {message}")


@pytest.mark.parametrize(("layout", "where"), [
    ("s.ipynb", "s.ipynb"),
    (f"s/{NOTEBOOK}", f"s/{NOTEBOOK}"),
    (f"s/{LAB.id}/{NOTEBOOK}", f"s/{LAB.id}/{NOTEBOOK}"),
    (f"s.zip:{NOTEBOOK}", f"{NOTEBOOK} in s.zip"),
    (f"s.zip:a/b/{NOTEBOOK}", f"a/b/{NOTEBOOK} in s.zip"),
])
def test_a_damaged_notebook_is_named_where_it_was_found(tmp_path, layout, where):
    """Does the message about a damaged notebook name it as the student handed it in: the file, the path in the
    folder, or the member in the zip (like `x.ipynb in sub.zip`)?"""
    if ".zip:" in layout:
        archive, member = layout.split(":")
        (tmp_path / archive).write_bytes(_zip({member: b""}))
    else:
        (tmp_path / layout).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / layout).write_bytes(b"")
    (entry,) = discover(tmp_path)
    assert entry == intake.Entry("s", None, f"{where} {DAMAGED['empty'][1]}")


def test_a_zip_ignores_directories_and_macos_metadata(tmp_path, good_bytes):
    """Are a zip's directory entries and its __MACOSX/ entries (even one named like the notebook) ignored?"""
    (tmp_path / "s.zip").write_bytes(_zip({
        "s/": b"", "__MACOSX/": b"", "__MACOSX/s/": b"",
        f"__MACOSX/s/{NOTEBOOK}": b"\x00\x05\x16\x07", f"__MACOSX/s/._{NOTEBOOK}": b"\x00\x05\x16\x07",
        "__MACOSX/s/._old.zip": b"\x00\x05\x16\x07",
        f"s/{NOTEBOOK}": good_bytes,
    }))
    (entry,) = discover(tmp_path)
    assert entry.valid and entry.message == "", entry.message


def test_a_zip_notebook_is_found_by_its_last_path_part_only(tmp_path, good_bytes):
    """Is a notebook deep in a zip's folders found by its own name, and a file whose name only ends like it not?"""
    (tmp_path / "s.zip").write_bytes(_zip({f"a/b/{NOTEBOOK}": good_bytes, f"a/b/my_{NOTEBOOK}": good_bytes,
                                           f"a/my_{NOTEBOOK}": good_bytes}))
    (tmp_path / "t.zip").write_bytes(_zip({f"t/my_{NOTEBOOK}": good_bytes}))
    s, t = discover(tmp_path)
    assert s.valid and s.message == "", s.message
    assert t == intake.Entry("t", None, f"t.zip holds no {NOTEBOOK} (it holds ['t/my_{NOTEBOOK}'])")


def test_a_zip_without_any_notebook_says_only_what_is_missing(tmp_path):
    """Does a zip holding no notebook at all say which notebook is missing, and list nothing it holds?"""
    (tmp_path / "s.zip").write_bytes(_zip({"s/notes.txt": b"hi"}))
    (entry,) = discover(tmp_path)
    assert entry == intake.Entry("s", None, f"s.zip holds no {NOTEBOOK}")


def test_a_folder_without_the_notebook_says_what_to_rename(tmp_path, good_bytes):
    """Does a folder without the notebook say which is missing, with `found ... instead: rename it to` only when it
    holds other notebooks?"""
    (tmp_path / "s" / "sub").mkdir(parents=True)
    (tmp_path / "s" / "my_lab.ipynb").write_bytes(good_bytes)
    (tmp_path / "s" / "sub" / "x.ipynb").write_bytes(good_bytes)
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "notes.txt").write_text("hi")
    s, t = discover(tmp_path)
    assert s == intake.Entry("s", None, f"no {NOTEBOOK} in s/; found ['my_lab.ipynb', 'sub/x.ipynb'] instead: "
                                        f"rename it to {NOTEBOOK}")
    assert t == intake.Entry("t", None, f"no {NOTEBOOK} in t/")


@pytest.mark.parametrize("what", ["missing", "file"])
def test_submissions_that_are_not_a_folder_are_refused(tmp_path, what):
    """Is a --submissions path that is missing or a file refused with `--submissions X is not a folder`?"""
    path = tmp_path / "submissions"
    if what == "file":
        path.write_text("")
    with pytest.raises(FileNotFoundError, match=f"^{re.escape(f'--submissions {path} is not a folder')}$"):
        discover(path)


def test_a_folder_keeps_its_whole_name_as_student_id(tmp_path, good_bytes):
    """Is a folder named like `jane.doe` read as student `jane.doe`, while a file loses only its suffix?"""
    (tmp_path / "jane.doe").mkdir()
    (tmp_path / "jane.doe" / NOTEBOOK).write_bytes(good_bytes)
    (tmp_path / "john.roe.ipynb").write_bytes(good_bytes)
    entries = discover(tmp_path)
    assert [(e.student_id, e.valid) for e in entries] == [("jane.doe", True), ("john.roe", True)]


def test_unusable_ids_get_numbered_placeholders(tmp_path, good_bytes):
    """Does each unusable student id get its own `invalid-name-N` placeholder and a message quoting the name?"""
    for name in ("-x.ipynb", "a.ipynb", "bad id!.ipynb"):
        (tmp_path / name).write_bytes(good_bytes)
    rule = "is not a usable student id (letters, digits, '_', '.', '@', '-'); rename it"
    a, first, second = discover(tmp_path)
    assert a.student_id == "a" and a.valid
    assert first == intake.Entry("invalid-name-0", None, f"'-x.ipynb' {rule}")
    assert second == intake.Entry("invalid-name-2", None, f"'bad id!.ipynb' {rule}")


def test_two_submissions_for_one_student_say_keep_one(tmp_path, good_bytes):
    """Does a student with both a notebook and a zip get told which two were found and to keep one?"""
    (tmp_path / "s.ipynb").write_bytes(good_bytes)
    (tmp_path / "s.zip").write_bytes(_zip({NOTEBOOK: good_bytes}))
    (entry,) = discover(tmp_path)
    assert entry == intake.Entry("s", None, "two submissions for s (s.zip and another); keep one")


@pytest.mark.parametrize(("name", "notebook_path"), [("s.ipynb", "s.ipynb"), ("s", f"s/{NOTEBOOK}")])
def test_a_file_that_cannot_be_read_gets_an_entry_with_the_reason(tmp_path, monkeypatch, good_bytes, name,
                                                                   notebook_path):
    """Does a submission whose file raises OSError become an invalid entry saying `could not be read (<strerror>)`,
    while the rest of the class is still read?"""
    (tmp_path / notebook_path).parent.mkdir(parents=True, exist_ok=True)
    (tmp_path / notebook_path).write_bytes(good_bytes)
    (tmp_path / "t.ipynb").write_bytes(good_bytes)
    read_bytes = pathlib.Path.read_bytes

    def refusing(self):
        if self == tmp_path / notebook_path:
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(self))
        return read_bytes(self)

    monkeypatch.setattr(pathlib.Path, "read_bytes", refusing)
    s, t = discover(tmp_path)
    assert s == intake.Entry("s", None, f"{name} could not be read ({os.strerror(errno.EACCES)})")
    assert t.student_id == "t" and t.valid


def test_a_broken_symlink_gets_an_entry_with_the_reason(tmp_path):
    """Is a submission that is a dangling symlink s.ipynb filed under student s, as `could not be read (No such file
    or directory)`?"""
    (tmp_path / "s.ipynb").symlink_to(tmp_path / "gone.ipynb")
    (entry,) = discover(tmp_path)
    assert entry.student_id == "s"
    assert not entry.valid and entry.message == f"s.ipynb could not be read ({os.strerror(errno.ENOENT)})"


def test_a_folder_whose_notebook_is_a_broken_symlink_is_not_told_to_rename_it(tmp_path):
    """Is a folder holding the notebook as a dangling symlink told that it could not be read, not to rename the
    file to the name it already has?"""
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / NOTEBOOK).symlink_to(tmp_path / "gone.ipynb")
    (entry,) = discover(tmp_path)
    assert not entry.valid and entry.message == f"s could not be read ({os.strerror(errno.ENOENT)})"


def _damaged_zip(good: bytes) -> bytes:
    """A zip of the notebook, stored uncompressed, with one byte of the member's data flipped (its CRC fails)."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_STORED) as zf:
        zf.writestr(NOTEBOOK, good)
    raw = bytearray(buffer.getvalue())
    at = raw.index(good[:40]) + 20  # inside the member's data, past its local header
    raw[at] ^= 0xFF
    return bytes(raw)


def test_a_zip_with_a_damaged_member_gets_a_message_and_the_class_goes_on(tmp_path, good_bytes):
    """Does a zip whose notebook fails its CRC get its own entry saying it cannot be unpacked and what to do, while
    the other students of the class are still read?"""
    (tmp_path / "bad.zip").write_bytes(_damaged_zip(good_bytes))
    (tmp_path / "good.ipynb").write_bytes(good_bytes)
    bad, good = discover(tmp_path)
    assert good.student_id == "good" and good.valid
    assert bad.student_id == "bad" and not bad.valid
    assert bad.message == (f"{NOTEBOOK} in bad.zip cannot be unpacked (BadZipFile: the zip is damaged, encrypted or "
                           "compressed in a way Python cannot read); zip the notebook again without a password, or "
                           "hand in the .ipynb itself")
