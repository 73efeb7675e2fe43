"""Per-criterion tables, CSV files and histograms of a graded class.

``python -m autograder report OUT`` reads ``OUT/grades.csv`` (as ``python -m autograder grade``
or ``demo`` write it), prints a text histogram per criterion and saves the same as
``OUT/histogram.png``.
"""

from __future__ import annotations

import csv
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from autograder.core import registry
from autograder.core.assignment import Assignment

if TYPE_CHECKING:  # nbgrader, behind autograder.engine.course, loads only where scores are read from a gradebook
    from autograder.engine.course import StudentScores


def columns(assignment: Assignment) -> tuple[str, ...]:
    """The report's columns: the student, each autograded criterion, quality (the hand-graded points) and total."""
    return ("student_id", *(c.name for c in assignment.auto_criteria), "quality", "total")


def _fmt(value: float | None) -> str:
    return "" if value is None else f"{value:g}"


def rows(assignment: Assignment, scores: Iterable[StudentScores]) -> list[dict[str, str]]:
    """One row per student: criteria, quality (empty until graded by hand) and total."""
    out = []
    for s in scores:
        total = s.autograded + (s.quality or 0.0)
        out.append({"student_id": s.student, **{c.name: _fmt(s.criteria[c.name]) for c in assignment.auto_criteria},
                    "quality": _fmt(s.quality), "total": _fmt(total)})
    return out


def maxima(assignment: Assignment) -> dict[str, str]:
    """The rubric's maximum of each column."""
    manual = sum(c.points for c in assignment.manual_criteria)
    return {"student_id": "(max)", **{c.name: f"{c.points:g}" for c in assignment.auto_criteria},
            "quality": f"{manual:g}" if manual else "", "total": f"{assignment.total_points:g}"}


def table(assignment: Assignment, scores: Iterable[StudentScores]) -> str:
    """A fixed-width text table of ``rows(assignment, scores)`` with the rubric maxima on top."""
    body, cols = rows(assignment, scores), columns(assignment)
    top = maxima(assignment)
    widths = {c: max(len(c), *(len(r[c]) for r in [top, *body])) for c in cols}
    line = lambda r: "  ".join(r[c].ljust(widths[c]) if c == "student_id" else r[c].rjust(widths[c]) for c in cols)  # noqa: E731
    return "\n".join([line({c: c for c in cols}), line(top), *map(line, body)])


def write_csv(assignment: Assignment, scores: Iterable[StudentScores], path: Path) -> Path:
    """Write ``rows(assignment, scores)`` to ``path`` as CSV."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=columns(assignment), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows(assignment, scores))
    return path


BAR_WIDTH = 30  # characters of the longest bar in the text histogram
PNG_NAME = "histogram.png"
PNG_COLUMNS = 3  # charts per row of the PNG
BIN_RULE = "a bin a-b holds a <= points < b; the last, full marks too"


class Histogram(NamedTuple):
    """How a class's points on one criterion spread over equal-width bins.

    Attributes:
        criterion: the column of grades.csv, e.g. ``pose`` or ``total``.
        maximum: the criterion's points.
        edges: (bins + 1,) bin edges in points, from 0 to ``maximum``; each bin holds its lower edge,
            the last one its upper edge too.
        counts: (bins,) students per bin.
        blank: students with no value (e.g. Code Quality not graded yet).
    """

    criterion: str
    maximum: float
    edges: np.ndarray
    counts: np.ndarray
    blank: int

    def labels(self) -> list[str]:
        """One label per bin, e.g. ``16-20``."""
        return [f"{lo:g}-{hi:g}" for lo, hi in zip(self.edges[:-1], self.edges[1:], strict=True)]


class GradesUnreadable(ValueError):
    """grades.csv is missing or lacks the columns a report needs; the message says what to run."""


def assignment_of(fieldnames: Sequence[str], where: Path) -> Assignment:
    """The declared assignment whose criteria are the columns of a grades.csv; GradesUnreadable if none is."""
    for assignment in registry.all_assignments():
        if {"student_id", *(c.name for c in assignment.auto_criteria), "total"} <= set(fieldnames):
            return assignment
    expected = {a.id: ["student_id", *(c.name for c in a.auto_criteria), "total"]
                for a in registry.all_assignments()}
    raise GradesUnreadable(f"{where} has the columns {list(fieldnames)}, which match no assignment's {expected}; "
                           "is it a grades.csv of 'python -m autograder grade'?")


def read_grades(path: Path) -> tuple[Assignment, list[dict[str, str]]]:
    """The assignment and rows of a grades.csv; GradesUnreadable if the file or its criterion columns are missing."""
    if not path.is_file():
        example = f"python -m autograder grade {registry.ids()[0]} --submissions DIR --out {path.parent}"
        raise GradesUnreadable(f"no grades file at {path}; grade the class first, e.g. '{example}'")
    with path.open(newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        return assignment_of(reader.fieldnames or [], path), list(reader)


def _value(raw: str | None, where: str) -> float | None:
    if raw is None or not raw.strip():
        return None
    try:
        return float(raw)
    except ValueError as exc:
        raise GradesUnreadable(f"{where}: {raw!r} is not a number of points") from exc


def histograms(assignment: Assignment, rows: Sequence[dict[str, str]], *, bins: int = 5) -> list[Histogram]:
    """One histogram per criterion, then the hand-graded points (if anyone has a score) and the total."""
    if bins < 1:
        raise ValueError(f"bins must be at least 1, not {bins}")
    tops = assignment.points_by_criterion()
    manual = sum(c.points for c in assignment.manual_criteria)
    graded_quality = manual > 0 and any((r.get("quality") or "").strip() for r in rows)
    if graded_quality:
        tops["quality"] = manual
    tops["total"] = assignment.auto_points + (manual if graded_quality else 0)
    out = []
    for criterion, maximum in tops.items():
        values = [_value(r.get(criterion), f"{r.get('student_id')}/{criterion}") for r in rows]
        points = np.array([v for v in values if v is not None], dtype=float)
        edges = np.linspace(0.0, float(maximum), bins + 1)
        counts, _ = np.histogram(np.clip(points, 0.0, maximum), bins=edges)
        out.append(Histogram(criterion, float(maximum), edges, counts, sum(v is None for v in values)))
    return out


def histogram_text(hists: Sequence[Histogram], *, n_students: int) -> str:
    """The histograms as text: a block per criterion, a bar of ``#`` and a count per bin."""
    most = max([1, *(int(h.counts.max(initial=0)) for h in hists)])
    label_width = max(len(label) for h in hists for label in h.labels())
    lines = [f"points per criterion, {n_students} students ({BIN_RULE})"]
    for h in hists:
        title = "total" if h.criterion == "total" else h.criterion
        lines.append(f"\n{title} (max {h.maximum:g})" + (f", {h.blank} not graded" if h.blank else ""))
        for label, count in zip(h.labels(), h.counts, strict=True):
            bar = "#" * int(round(BAR_WIDTH * count / most))
            lines.append(f"  {label:>{label_width}} | {bar:<{BAR_WIDTH}} {count}")
    return "\n".join(lines)


def histogram_png(hists: Sequence[Histogram], path: Path, *, n_students: int) -> Path:
    """Save the histograms as one PNG (a bar chart per criterion, three to a row, 100 dpi); return its path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    ncols = min(PNG_COLUMNS, len(hists))
    nrows = -(-len(hists) // ncols)
    fig = Figure(figsize=(4.0 * ncols, 3.2 * nrows), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax, h in zip(axes, hists, strict=False):
        bars = ax.bar(range(len(h.counts)), h.counts, color="tab:blue")
        ax.bar_label(bars, fontsize=8)
        ax.set_xticks(range(len(h.counts)), h.labels(), fontsize=8)
        ax.set_title(f"{h.criterion} (max {h.maximum:g})" + (f", {h.blank} not graded" if h.blank else ""))
        ax.set_xlabel("points")
        ax.set_ylabel("students")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylim(0, max(1, int(h.counts.max(initial=0))) * 1.15)
    for ax in axes[len(hists):]:
        ax.set_visible(False)
    fig.suptitle(f"points per criterion, {n_students} students ({BIN_RULE})", fontsize=10)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    return path


def class_report(out: Path, *, bins: int = 5) -> tuple[str, Path]:
    """(the text histogram, the path of the PNG) of ``out/grades.csv``; the PNG is written into ``out``."""
    assignment, rows = read_grades(out / "grades.csv")
    if not rows:
        raise GradesUnreadable(f"{out / 'grades.csv'} has no students in it")
    hists = histograms(assignment, rows, bins=bins)
    return histogram_text(hists, n_students=len(rows)), histogram_png(hists, out / PNG_NAME, n_students=len(rows))
