"""The assignments the engine can grade: every package under ``autograder/assignments`` that declares one.

A package declares its assignment as ``ASSIGNMENT`` (an :class:`~autograder.core.assignment.Assignment`)
in its ``__init__``. Adding an assignment is adding a package; no engine module changes.
"""

from __future__ import annotations

import importlib
import pkgutil
from functools import cache

from autograder import assignments as _package
from autograder.core.assignment import Assignment


class UnknownAssignment(KeyError):
    """An assignment id that no package declares; the message lists those that exist."""

    def __str__(self) -> str:
        return str(self.args[0])


def ids() -> list[str]:
    """The ids of the declared assignments, sorted (their package names, without importing them)."""
    return sorted(m.name for m in pkgutil.iter_modules(_package.__path__) if m.ispkg)


@cache
def get(assignment_id: str) -> Assignment:
    """The declared assignment ``assignment_id``; UnknownAssignment naming the known ones if there is none."""
    if assignment_id not in ids():
        raise UnknownAssignment(f"no assignment {assignment_id!r}: the course declares {ids()} "
                                "(one package each under autograder/assignments/)")
    module = importlib.import_module(f"{_package.__name__}.{assignment_id}")
    declared = getattr(module, "ASSIGNMENT", None)
    if not isinstance(declared, Assignment) or declared.id != assignment_id:
        raise UnknownAssignment(f"autograder/assignments/{assignment_id}/__init__.py must define ASSIGNMENT, "
                                f"an Assignment whose id is {assignment_id!r}")
    return declared


def all_assignments() -> list[Assignment]:
    """Every declared assignment, by id."""
    return [get(i) for i in ids()]
