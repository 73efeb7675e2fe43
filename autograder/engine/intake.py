"""Finding and reading the submissions of a class, whatever shape they come in.

Accepted, one entry per student, in ``DIR``:
- ``DIR/<student_id>/<notebook>`` (also ``DIR/<student_id>/<assignment>/<notebook>``, nbgrader's
  own ``submitted`` layout), with the assignment's notebook name;
- ``DIR/<student_id>.ipynb``;
- ``DIR/<student_id>.zip`` holding either of the above, as an LMS exports it.

Anything unreadable becomes an ``invalid`` entry whose message says what is wrong and what to
hand in instead; it never stops the rest of the class from being graded.
"""

from __future__ import annotations

import json
import re
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import nbformat

MAX_NOTEBOOK_BYTES = 50 * 2**20
STUDENT_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.@-]{0,63}$")


@dataclass(frozen=True)
class Entry:
    """One student's submission as found.

    Attributes:
        student_id: from the folder or file name.
        notebook: the parsed notebook, or None when it could not be read.
        message: why it is invalid, or notes about it ('' when there is nothing to say).
    """

    student_id: str
    notebook: nbformat.NotebookNode | None
    message: str = ""

    @property
    def valid(self) -> bool:
        return self.notebook is not None


class Unreadable(Exception):
    """A submission that cannot be read; the message is for the student."""


def parse_notebook(raw: bytes, where: str) -> nbformat.NotebookNode:
    """A notebook from raw bytes, or Unreadable saying exactly what is wrong with them."""
    if not raw.strip():
        raise Unreadable(f"{where} is empty; save the notebook in JupyterLab and hand it in again")
    if len(raw) > MAX_NOTEBOOK_BYTES:
        raise Unreadable(f"{where} is {len(raw) / 2**20:.0f} MB (limit {MAX_NOTEBOOK_BYTES // 2**20} MB); "
                         "clear the outputs (Edit > Clear Outputs of All Cells) and hand it in again")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise Unreadable(f"{where} is not UTF-8 text (byte {exc.start}); it is not a saved notebook") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise Unreadable(f"{where} is not valid notebook JSON (line {exc.lineno}, column {exc.colno}: {exc.msg}); "
                         "it was damaged. Download it again from JupyterLab (File > Download)") from exc
    if not isinstance(data, dict) or not isinstance(data.get("cells"), list):
        raise Unreadable(f"{where} is JSON but not a notebook (it has no list of cells)")
    try:
        nb = nbformat.reads(text, as_version=4)
    except Exception as exc:  # noqa: BLE001 - nbformat raises many kinds for bad notebooks
        raise Unreadable(f"{where} is not a valid notebook: {type(exc).__name__}") from exc
    return nb


def _from_zip(path: Path, notebook: str) -> nbformat.NotebookNode:
    try:
        archive = zipfile.ZipFile(path)
    except zipfile.BadZipFile as exc:
        raise Unreadable(f"{path.name} is not a readable zip file") from exc
    with archive:
        names = [n for n in archive.namelist() if not n.endswith("/") and "__MACOSX" not in n]
        if any(n.lower().endswith(".zip") for n in names):
            raise Unreadable(f"{path.name} holds another zip file; unzip it and hand in {notebook} itself")
        wanted = [n for n in names if n.rsplit("/", 1)[-1] == notebook]
        if not wanted:
            found = [n for n in names if n.endswith(".ipynb")]
            raise Unreadable(f"{path.name} holds no {notebook}" + (f" (it holds {found})" if found else ""))
        if len(wanted) > 1:
            raise Unreadable(f"{path.name} holds {len(wanted)} copies of {notebook}: {wanted}; hand in one")
        info = archive.getinfo(wanted[0])
        if info.file_size > MAX_NOTEBOOK_BYTES:
            raise Unreadable(f"{wanted[0]} in {path.name} is {info.file_size / 2**20:.0f} MB "
                             f"(limit {MAX_NOTEBOOK_BYTES // 2**20} MB)")
        try:
            raw = archive.read(info)
        except (zipfile.BadZipFile, zlib.error, EOFError, RuntimeError, NotImplementedError) as exc:
            raise Unreadable(f"{wanted[0]} in {path.name} cannot be unpacked ({type(exc).__name__}: the zip is "
                             "damaged, encrypted or compressed in a way Python cannot read); zip the notebook again "
                             "without a password, or hand in the .ipynb itself") from exc
        return parse_notebook(raw, f"{wanted[0]} in {path.name}")


def _from_folder(path: Path, notebook: str, assignment_id: str) -> nbformat.NotebookNode:
    for candidate in (path / notebook, path / assignment_id / notebook):
        if candidate.is_file() or candidate.is_symlink():  # a dangling link: could not be read, not "rename it"
            return parse_notebook(candidate.read_bytes(), f"{path.name}/{candidate.relative_to(path)}")
    found = sorted(str(p.relative_to(path)) for p in path.rglob("*.ipynb"))
    hint = f"; found {found} instead: rename it to {notebook}" if found else ""
    raise Unreadable(f"no {notebook} in {path.name}/{hint}")


def _read(path: Path, notebook: str, assignment_id: str) -> nbformat.NotebookNode:
    if path.is_dir():
        return _from_folder(path, notebook, assignment_id)
    if path.suffix == ".zip":
        return _from_zip(path, notebook)
    if path.suffix == ".ipynb":
        return parse_notebook(path.read_bytes(), path.name)
    raise Unreadable(f"{path.name} is neither a notebook, a folder nor a zip; hand in {notebook}")


def discover(directory: Path, notebook: str, assignment_id: str) -> list[Entry]:
    """Every submission of ``notebook`` (of ``assignment_id``) in ``directory``, sorted by student id, each read or
    explained."""
    if not directory.is_dir():
        raise FileNotFoundError(f"--submissions {directory} is not a folder")
    entries: dict[str, Entry] = {}
    for path in sorted(directory.iterdir()):
        if path.name.startswith("."):
            continue
        student = path.name if path.is_dir() else path.stem  # a dangling link s.ipynb is still student s
        if not STUDENT_ID.match(student):
            entries[f"invalid-name-{len(entries)}"] = Entry(
                f"invalid-name-{len(entries)}", None,
                f"{path.name!r} is not a usable student id (letters, digits, '_', '.', '@', '-'); rename it")
            continue
        if student in entries:
            entries[student] = Entry(student, None, f"two submissions for {student} ({path.name} and another); "
                                     "keep one")
            continue
        try:
            entries[student] = Entry(student, _read(path, notebook, assignment_id))
        except Unreadable as exc:
            entries[student] = Entry(student, None, str(exc))
        except OSError as exc:
            entries[student] = Entry(student, None, f"{path.name} could not be read ({exc.strerror})")
    return [entries[k] for k in sorted(entries)]
