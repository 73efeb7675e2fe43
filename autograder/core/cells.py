"""nbgrader's metadata of a notebook cell, read without trusting its shape.

nbgrader keeps what it knows of a cell under ``cell.metadata.nbgrader``: the ``grade_id`` that
names it, whether it is a ``solution`` cell (an answer the student writes) and whether it is a
``grade`` cell (a test or task cell with ``points``). A submitted notebook is the student's to
write, so any of it may be missing or of the wrong type: each reader here takes a notebook node or
a plain mapping and answers as if the metadata were absent, never raises.
"""

from __future__ import annotations

from collections.abc import Mapping


def nbgrader_meta(cell: Mapping) -> Mapping:
    """The cell's nbgrader metadata; empty when the cell has none or it is not a mapping."""
    meta = cell.get("metadata")
    meta = meta.get("nbgrader") if isinstance(meta, Mapping) else None
    return meta if isinstance(meta, Mapping) else {}


def grade_id(cell: Mapping) -> str | None:
    """The cell's nbgrader grade id; None unless it is a non-empty string."""
    gid = nbgrader_meta(cell).get("grade_id")
    return gid if isinstance(gid, str) and gid else None


def is_solution(cell: Mapping) -> bool:
    """Whether nbgrader marks the cell as a solution (answer) cell: its ``solution`` is ``true`` (nbgrader writes a
    JSON boolean; a string such as ``"false"`` reads as absent)."""
    return nbgrader_meta(cell).get("solution") is True


def is_graded(cell: Mapping) -> bool:
    """Whether nbgrader marks the cell as graded (a test cell, or a task cell), i.e. it carries points: its ``grade``
    is ``true`` (a string such as ``"false"`` reads as absent)."""
    return nbgrader_meta(cell).get("grade") is True


def points(cell: Mapping) -> float:
    """The points nbgrader gives the cell; 0 when it names no number."""
    value = nbgrader_meta(cell).get("points")
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else 0.0


def answer_ids(nb: Mapping) -> tuple[str, ...]:
    """The grade ids of the notebook's solution (answer) cells, in the notebook's order."""
    cells = nb.get("cells")
    cells = [c for c in cells if isinstance(c, Mapping)] if isinstance(cells, list) else []
    return tuple(gid for cell in cells if is_solution(cell) and (gid := grade_id(cell)))
