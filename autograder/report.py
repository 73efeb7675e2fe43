"""Per-criterion tables and CSV files of a graded class."""

from __future__ import annotations

import csv
from collections.abc import Iterable
from pathlib import Path

from autograder.course import StudentScores
from autograder.mutants import CRITERIA

COLUMNS = ("student_id", *CRITERIA, "quality", "total")


def _fmt(value: float | None) -> str:
    return "" if value is None else f"{value:g}"


def rows(scores: Iterable[StudentScores]) -> list[dict[str, str]]:
    """One row per student: criteria, quality (empty until graded by hand) and total."""
    out = []
    for s in scores:
        total = s.autograded + (s.quality or 0.0)
        out.append({"student_id": s.student, **{c: _fmt(getattr(s, c)) for c in CRITERIA},
                    "quality": _fmt(s.quality), "total": _fmt(total)})
    return out


def table(scores: Iterable[StudentScores]) -> str:
    """A fixed-width text table of ``rows(scores)`` with the rubric maxima on top."""
    body = rows(scores)
    maxima = {"student_id": "(max)", **{c: str(p) for c, p in CRITERIA.items()}, "quality": "10", "total": "100"}
    widths = {c: max(len(c), *(len(r[c]) for r in [maxima, *body])) for c in COLUMNS}
    line = lambda r: "  ".join(r[c].ljust(widths[c]) if c == "student_id" else r[c].rjust(widths[c]) for c in COLUMNS)  # noqa: E731
    return "\n".join([line({c: c for c in COLUMNS}), line(maxima), *map(line, body)])


def write_csv(scores: Iterable[StudentScores], path: Path) -> Path:
    """Write ``rows(scores)`` to ``path`` as CSV."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows(scores))
    return path
