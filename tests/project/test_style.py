"""The code is ruff-clean, and every module, object and repository path its text names exists."""

from __future__ import annotations

import ast
import importlib
import inspect
import io
import re
import subprocess
import sys
import tokenize
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import NamedTuple

from helpers import REPO

SCANNED = ("autograder", "source/grasplab", "benchmarks", "scripts", "tests")  # folders of Python files
ROLE = re.compile(r":(?:mod|func|class|meth|attr|exc|data):`~?([\w.]+)`")  # Sphinx cross-references
DOTTED = re.compile(r"``((?:autograder|grasplab)(?:\.\w+)+)``")  # a module or object named in double backticks
REPO_PATH = re.compile(r"(?<![\w/.~$-])((?:tests|autograder|docs|scripts|benchmarks|source|notebooks|release|assets)"
                       r"/[\w./-]*)")
PLACEHOLDERS = ("<", "{", "*", "$")  # a path going on with one of these is a pattern (test_<module>.py), not a file


class Reference(NamedTuple):
    """A name or path in a file's text, where it stands (line 1-based)."""

    where: str
    line: int
    name: str

    def __str__(self) -> str:
        return f"{self.where}:{self.line}: {self.name}"


@dataclass(frozen=True)
class Source:
    """A Python file as its references are resolved: its module (None outside the packages) and its names."""

    rel: str
    module: str | None
    is_package: bool
    imports: dict[str, str]  # a name the file's imports bind -> the dotted name it stands for
    members: dict[str, frozenset[str]]  # class defined in the file -> names defined in its body (self.x too)
    defined: frozenset[str]  # every name the file defines anywhere: functions, classes, assignments, attributes

    @property
    def package(self) -> str:
        """The package a relative name (``.oracles.synthesis``) starts from."""
        return self.module if self.is_package else self.module.rpartition(".")[0]


def _module_of(rel: Path) -> str | None:
    """The dotted module name of a file of the packages ``autograder`` and ``grasplab``; None for any other."""
    parts = rel.with_suffix("").parts
    if parts[0] == "source":
        parts = parts[1:]
    if parts[0] not in ("autograder", "grasplab"):
        return None
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _names_in(nodes) -> set[str]:
    """Names that ``nodes`` define: functions, classes, assigned and annotated names, ``self.x`` attributes."""
    names = set()
    for node in nodes:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            names.add(node.attr)
    return names


def _imports(tree: ast.Module, module: str | None, is_package: bool) -> dict[str, str]:
    bound = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                bound[alias.asname or alias.name.partition(".")[0]] = alias.name if alias.asname else \
                    alias.name.partition(".")[0]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level and module:
                package = module if is_package else module.rpartition(".")[0]
                for _ in range(node.level - 1):
                    package = package.rpartition(".")[0]
                base = f"{package}.{base}".rstrip(".")
            bound.update((alias.asname or alias.name, f"{base}.{alias.name}") for alias in node.names)
    return bound


def source_of(path: Path, tree: ast.Module) -> Source:
    """What resolving the references of the file at ``path`` (parsed as ``tree``) needs to know of it."""
    rel = path.relative_to(REPO)
    module, is_package = _module_of(rel), path.name == "__init__.py"
    members = {node.name: frozenset(_names_in(ast.walk(node))) for node in ast.walk(tree)
               if isinstance(node, ast.ClassDef)}
    return Source(str(rel), module, is_package, _imports(tree, module, is_package), members,
                  frozenset(_names_in(ast.walk(tree))))


def _texts(tree: ast.Module, text: str) -> Iterator[tuple[int, str, bool]]:
    """(first line, text, is a docstring) of each docstring and comment of a file."""
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
                    and isinstance(first.value.value, str):
                yield first.value.lineno, first.value.value, True
    for token in tokenize.generate_tokens(io.StringIO(text).readline):
        if token.type == tokenize.COMMENT:
            yield token.start[0], token.string, False


def _found(pattern: re.Pattern, where: str, line: int, text: str) -> Iterator[Reference]:
    """Each match of ``pattern`` in ``text``, a chunk of file ``where`` that starts at line ``line``."""
    for match in pattern.finditer(text):
        yield Reference(where, line + text.count("\n", 0, match.start()), match.group(1))


def _paths(where: str, line: int, text: str) -> Iterator[Reference]:
    """The repository paths that ``text`` names (less a sentence's last dot); patterns such as
    ``tests/test_<module>.py`` are left out."""
    for match in REPO_PATH.finditer(text):
        if text[match.end():match.end() + 1] not in PLACEHOLDERS:
            yield Reference(where, line + text.count("\n", 0, match.start()), match.group(1).rstrip("."))


def _declares(cls: type, name: str) -> bool:
    """Whether class ``cls`` has the field or instance attribute ``name`` that getattr on the class cannot see."""
    if any(name in getattr(base, "__annotations__", {}) for base in cls.__mro__):
        return True
    try:
        return re.search(rf"\bself\.{name}\s*[:=]", inspect.getsource(cls)) is not None
    except (OSError, TypeError):
        return False


def importable(dotted: str) -> bool:
    """Whether ``dotted`` is a module, or an object reached from one by attributes (a class's fields count)."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except Exception:  # noqa: BLE001 - not a module (or one that cannot be imported): try a shorter prefix
            continue
        for k, attr in enumerate(parts[cut:], start=cut):
            if not hasattr(obj, attr):
                return k == len(parts) - 1 and isinstance(obj, type) and _declares(obj, attr)
            obj = getattr(obj, attr)
        return True
    return False


def resolves(name: str, source: Source) -> bool:
    """Whether a cross-reference ``name`` in ``source`` names something that exists, as Sphinx would look it up:
    absolute, relative to the file's package (a leading dot), through the file's imports, or in the file itself."""
    if name.startswith("."):
        return source.module is not None and importable(source.package + name)
    head, _, rest = name.partition(".")
    candidates = [name]
    if head in source.imports:
        candidates.append(f"{source.imports[head]}.{rest}".rstrip("."))
    if source.module is not None:
        candidates += [f"{source.module}.{name}", *(f"{source.module}.{cls}.{name}" for cls in source.members)]
    if any(importable(candidate) for candidate in candidates):
        return True
    if not rest:
        return name in source.defined
    return head in source.members and rest in source.members[head]


def python_files() -> list[Path]:
    """The Python files of the scanned folders."""
    return sorted(p for top in SCANNED for p in (REPO / top).rglob("*.py") if "__pycache__" not in p.parts)


def unresolved(paths: list[Path]) -> tuple[list[Reference], list[Reference]]:
    """(names, repository paths) named in the docstrings (names and paths) and comments (paths) of ``paths`` that
    exist nowhere."""
    names, missing = [], []
    for path in paths:
        text = path.read_text(encoding="utf-8")
        tree = ast.parse(text)
        source = source_of(path, tree)
        for line, chunk, is_docstring in _texts(tree, text):
            if is_docstring:
                names += [r for pattern in (ROLE, DOTTED) for r in _found(pattern, source.rel, line, chunk)
                          if not resolves(r.name, source)]
            missing += [r for r in _paths(source.rel, line, chunk) if not (REPO / r.name).exists()]
    return names, missing


@cache
def _scanned() -> tuple[tuple[Reference, ...], tuple[Reference, ...]]:
    """:func:`unresolved` of every scanned Python file, found once for both tests."""
    names, paths = unresolved(python_files())
    return tuple(names), tuple(paths)


def missing_paths_in(path: Path) -> list[Reference]:
    """The repository paths that the text file ``path`` names and that do not exist."""
    rel = str(path.relative_to(REPO))
    return [r for r in _paths(rel, 1, path.read_text(encoding="utf-8")) if not (REPO / r.name).exists()]


def _listed(what: str, refs: list[Reference]) -> str:
    return f"{len(refs)} {what} that do not exist:\n" + "\n".join(map(str, refs))


def test_ruff_finds_nothing():
    """Does ruff report no finding in the library, the autograder, the tests and the config?"""
    proc = subprocess.run([sys.executable, "-m", "ruff", "check", "."], cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_every_module_and_object_a_docstring_names_exists():
    """Does every target of ``:mod:``, ``:func:``, ``:class:`` (or ``:meth:``, ``:attr:``), and every dotted name of
    ``autograder`` or ``grasplab`` in double backticks, in the docstrings of the code, the benchmarks, the scripts
    and the tests, import (a module) or resolve (an object)?"""
    names, _ = _scanned()
    assert not names, _listed("names in docstrings", names)


def test_every_repository_path_the_text_names_exists():
    """Does every repository path (a test file, a module, a document, a script: a path under tests, autograder,
    docs, scripts and the other top folders) named in a docstring or a comment, in README.md or in a shell script
    exist, as written?"""
    paths = list(_scanned()[1])
    for text in (REPO / "README.md", *sorted((REPO / "scripts").glob("*.sh"))):
        paths += missing_paths_in(text)
    assert not paths, _listed("repository paths", paths)


def test_the_check_names_each_unresolved_reference_with_its_file_and_line(tmp_path, monkeypatch):
    """Does the check report a module, a function and a path that do not exist, each at its file and line, and
    pass what does exist?"""
    monkeypatch.setattr(sys.modules[__name__], "REPO", tmp_path)
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "real.md").write_text("")
    file = tmp_path / "scripts" / "probe.py"
    file.parent.mkdir()
    file.write_text('"""See :mod:`autograder.core.nowhere` and :func:`autograder.core.cells.grade_id`.\n\n'
                    'Also ``grasplab.no_such_module``, :func:`helper` and docs/real.md.\n"""\n\n\n'
                    'def helper():\n    """Calls :func:`missing`."""\n    # as tests/nowhere/test_gone.py says\n')
    names, paths = unresolved([file])
    assert [str(r) for r in names] == ["scripts/probe.py:1: autograder.core.nowhere",
                                       "scripts/probe.py:3: grasplab.no_such_module", "scripts/probe.py:8: missing"]
    assert [str(r) for r in paths] == ["scripts/probe.py:9: tests/nowhere/test_gone.py"]
