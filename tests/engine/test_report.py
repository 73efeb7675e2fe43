"""python -m autograder report: the class's per-criterion histogram, as text and as a PNG."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from autograder.core import registry
from autograder.engine import report
from autograder.engine.course import StudentScores
from helpers import REPO

LAB = registry.get("lab07_01")
EXT = registry.get("lab07_01_extensions")

HEADER = "student_id,pose,control,pick,metrics,quality,total,status,message\n"
ROWS = [  # pose, control, pick, metrics, quality, total
    "ann,20,25,25,20,,90,ok,",
    "ben,20,0,0,0,,20,ok,",
    "cat,13,15,25,20,,73,ok,",
    "dan,4,25,0,15,,44,ok,",
    "eve,0,0,0,0,,0,error,the notebook is not JSON",
]
# Bins of 5 equal widths; a bin holds its lower edge, the last one full marks too.
EXPECTED = {
    "pose": [1, 1, 0, 1, 2],  # 0 | 4 | - | 13 | 20 20
    "control": [2, 0, 0, 1, 2],  # 0 0 | - | - | 15 | 25 25
    "pick": [3, 0, 0, 0, 2],
    "metrics": [2, 0, 0, 1, 2],  # 0 0 | - | - | 15 | 20 20
    "total": [1, 1, 1, 0, 2],  # 0 | 20 | 44 | - | 73 90
}


def _grades(folder: Path, rows: list[str] = ROWS) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "grades.csv").write_text(HEADER + "\n".join(rows) + "\n", encoding="utf-8")
    return folder


def test_counts_per_bin_with_edges_and_full_marks(tmp_path):
    """Does each score land in its bin (4 of 20 in 4-8, 0 in the first, full marks in the last), with Code Quality
    left out while nobody has a score?"""
    assignment, rows = report.read_grades(_grades(tmp_path) / "grades.csv")
    assert assignment is LAB and len(rows) == 5
    hists = report.histograms(assignment, rows)
    assert {h.criterion: h.counts.tolist() for h in hists} == EXPECTED
    pose = hists[0]
    assert np.array_equal(pose.edges, [0, 4, 8, 12, 16, 20]) and pose.labels()[1] == "4-8"
    assert hists[-1].maximum == 90 and all(h.blank == 0 for h in hists)


def test_graded_code_quality_gets_its_own_histogram_and_blanks_are_counted(tmp_path):
    """Once some students have a Code Quality score, is it a histogram of its own (max 10, blanks counted as not
    graded) and does the total's maximum become 100?"""
    rows = [r.replace(",,", ",8,", 1) if r.startswith(("ann", "cat")) else r for r in ROWS]
    hists = {h.criterion: h for h in report.histograms(*report.read_grades(_grades(tmp_path, rows) / "grades.csv"))}
    assert hists["quality"].counts.tolist() == [0, 0, 0, 0, 2] and hists["quality"].blank == 3
    assert hists["quality"].maximum == 10 and hists["total"].maximum == 100
    assert "quality (max 10), 3 not graded" in report.histogram_text(list(hists.values()), n_students=5)


def test_text_histogram_draws_bars_in_proportion(tmp_path):
    """Is the text one block per criterion, with a bar of '#' as long as its count allows and the count after it?"""
    text, _ = report.class_report(_grades(tmp_path))
    lines = text.splitlines()
    assert lines[0].startswith("points per criterion, 5 students")
    block = lines[lines.index("pick (max 25)") + 1:][:5]
    assert [line.split("|")[0].strip() for line in block] == ["0-5", "5-10", "10-15", "15-20", "20-25"]
    assert block[0].split("|")[1].split() == ["#" * report.BAR_WIDTH, "3"]  # the largest count has the full bar
    assert block[4].split("|")[1].split() == ["#" * round(report.BAR_WIDTH * 2 / 3), "2"]
    assert block[1].split("|")[1].split() == ["0"]


def test_png_is_a_real_png_of_the_expected_size(tmp_path):
    """Is histogram.png written into OUT, a PNG that Pillow reads, 3 charts wide and 2 high at 100 dpi?"""
    _, png = report.class_report(_grades(tmp_path))
    assert png == tmp_path / "histogram.png" and png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(png) as image:
        assert image.format == "PNG" and image.size == (1200, 640)


def test_command_prints_the_histogram_and_the_png_path(tmp_path):
    """Does `python -m autograder report OUT` print the histogram and where the PNG is, and exit 0?"""
    out = _grades(tmp_path / "out")
    run = subprocess.run([sys.executable, "-m", "autograder", "report", str(out), "--bins", "2"], cwd=REPO,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    pose = lines.index("pose (max 20)")
    assert [line.split("|")[0].strip() for line in lines[pose + 1:pose + 4]] == ["0-10", "10-20", ""]
    assert lines[-1] == f"histogram: {out / 'histogram.png'}"
    assert (out / "histogram.png").is_file()


def test_missing_or_foreign_grades_are_refused_with_what_to_run(tmp_path):
    """Without grades.csv, or with a CSV that lacks the criteria, does the command exit 2 and say what to do?"""
    run = subprocess.run([sys.executable, "-m", "autograder", "report", str(tmp_path / "empty")], cwd=REPO,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and "no grades file at" in run.stderr and "python -m autograder grade" in run.stderr
    (tmp_path / "grades.csv").write_text("name,score\nann,3\n", encoding="utf-8")
    with pytest.raises(report.GradesUnreadable, match=r"has the columns \['name', 'score'\], which match no "
                       r"assignment's \{'lab07_01': \['student_id', 'pose', 'control', 'pick', 'metrics', 'total'\], "
                       r"'lab07_01_extensions': \['student_id', 'synthesis'"):
        report.class_report(tmp_path)
    _grades(tmp_path, ["ann,twenty,25,25,20,,90,ok,"])
    with pytest.raises(report.GradesUnreadable, match="ann/pose: 'twenty' is not a number of points"):
        report.class_report(tmp_path)


# -- what the report takes from the assignment's declaration ---------------------------------


def _scores(assignment, quality: float | None) -> list[StudentScores]:
    """Two students of ``assignment``, one with full marks and one with none, each with Code Quality ``quality``."""
    full = {c.name: c.points for c in assignment.auto_criteria}
    return [StudentScores("ann", full, quality), StudentScores("ben", dict.fromkeys(full, 0.0), quality)]


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_columns_and_maxima_come_from_the_declaration(assignment):
    """Are each assignment's report columns the student, its declared criteria, quality and total, and is its
    table's (max) row its rubric, with a quality number only where the rubric has hand-graded points?"""
    names = [c.name for c in assignment.auto_criteria]
    assert report.columns(assignment) == ("student_id", *names, "quality", "total")
    lines = report.table(assignment, _scores(assignment, None)).splitlines()
    assert lines[0].split() == list(report.columns(assignment))
    manual = [f"{c.points:g}" for c in assignment.manual_criteria]
    top = ["(max)", *(f"{c.points:g}" for c in assignment.auto_criteria), *manual, f"{assignment.total_points:g}"]
    assert lines[1].split() == top
    assert lines[2].split() == ["ann", *top[1:len(names) + 1], f"{assignment.auto_points:g}"]


def test_the_extensions_have_no_quality_number_and_a_total_of_100():
    """Is the extensions' (max) row 25 per criterion, nothing under quality, and 100 in total, while the lab's
    (max) row gives Code Quality its 10?"""
    table = report.table(EXT, _scores(EXT, None)).splitlines()
    assert table[0].split() == ["student_id", "synthesis", "perception", "closure", "reactive", "quality", "total"]
    assert table[1].split() == ["(max)", "25", "25", "25", "25", "100"]
    assert report.table(LAB, _scores(LAB, None)).splitlines()[1].split() == ["(max)", "20", "25", "25", "20", "10",
                                                                             "100"]


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_a_written_csv_is_read_back_as_its_own_assignment(tmp_path, assignment):
    """Is a grades CSV written for each assignment read back as that assignment, with a histogram per declared
    criterion (full marks in the last bin) and the total out of the autograded points?"""
    quality = 8.0 if assignment.manual_criteria else None
    path = report.write_csv(assignment, _scores(assignment, quality), tmp_path / "grades.csv")
    header = path.read_text(encoding="utf-8").splitlines()[0]
    assert header == ",".join(report.columns(assignment))
    read, rows = report.read_grades(path)
    assert read is assignment and [r["student_id"] for r in rows] == ["ann", "ben"]
    hists = {h.criterion: h for h in report.histograms(read, rows)}
    graded = ["quality"] if assignment.manual_criteria else []
    assert list(hists) == [*(c.name for c in assignment.auto_criteria), *graded, "total"]
    for c in assignment.auto_criteria:
        assert hists[c.name].maximum == c.points and hists[c.name].counts.tolist() == [1, 0, 0, 0, 1], c.name
    assert hists["total"].maximum == assignment.total_points
    assert rows[0]["total"] == f"{assignment.auto_points + (quality or 0):g}"
    assert rows[0]["quality"] == ("" if quality is None else f"{quality:g}")
