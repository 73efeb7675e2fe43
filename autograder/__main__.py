"""Instructor commands of Lab 07-01.

    python -m autograder grade lab07_01 --submissions DIR --out OUT [--workers N] [--force] [--unsafe]
                                              [--timeout S] [--cell-timeout S]
                                              sandboxed, parallel, resumable grading of a class
    python -m autograder demo [--out DIR] [--plain]
                                              grade the bundled demo class (sandboxed, or plain nbgrader)
    python -m autograder build-demo           rewrite the demo submissions from the reference
    python -m autograder report OUT [--bins N]
                                              per-criterion histogram of OUT/grades.csv, printed and saved as PNG
    python -m autograder suggest-quality lab07_01 [--course DIR]
                                              suggest Code Quality in the gradebook after nbgrader autograde
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path

from autograder import mutants
from autograder.demo import SUBMISSIONS
from autograder.sandbox import Limits


def demo(out: Path, *, plain: bool = False) -> int:
    """Grade the demo class in a fresh course under ``out``; print the table and feedback paths.

    By default the students first run their notebooks (so that they hand in their frames, as a
    real class does), then the sandboxed batch grader grades them; with ``plain``, nbgrader's own
    autograde grades the notebooks as they are.
    """
    if out.exists():
        shutil.rmtree(out)
    if not plain:
        import nbformat

        from autograder import batch

        handed_in = out / "handed-in"
        handed_in.mkdir(parents=True)
        print("the demo students run their notebooks and hand them in ...", file=sys.stderr, flush=True)
        for path in sorted(SUBMISSIONS.glob("*.ipynb")):
            nbformat.write(run_like_a_student(nbformat.read(path, as_version=4)), handed_in / path.name)
        return batch.grade(handed_in, out, course_root=out / "course", workers=os.cpu_count() or 1,
                           force=True, unsafe=False)
    from autograder import course, report  # nbgrader: imported only where it is used

    root = course.prepare(out / "course")
    notebooks = sorted(SUBMISSIONS.glob("*.ipynb"))
    if not notebooks:
        print(f"no demo submissions in {SUBMISSIONS}; run 'python -m autograder build-demo'", file=sys.stderr)
        return 2
    for nb in notebooks:
        course.submit(root, nb.stem, nb)
    print(f"autograding {len(notebooks)} demo submissions with nbgrader ...", flush=True)
    course.autograde(root, feedback=False)
    suggest_quality(root)  # before the feedback, so that it shows the Code Quality comment
    course.nbgrader(root, "generate_feedback", course.ASSIGNMENT, "--force")
    scores = course.scores(root)
    print()
    print(report.table(scores.values()))
    csv_path = report.write_csv(scores.values(), out / "grades.csv")
    print(f"\ngrades: {csv_path}")
    print("feedback:")
    for student in scores:
        print(f"  {course.feedback_path(root, student)}")
    return 0


def suggest_quality(root: Path) -> int:
    """Offer a Code Quality score to every submission in the gradebook of ``root``; print them."""
    from autograder import gradebook  # nbgrader: imported only where it is used

    for student, grade in gradebook.suggest_quality(root).items():
        kept = f" (kept the instructor's {grade.points:g})" if grade.kept else ""
        print(f"{student}: Code Quality suggested {grade.suggested:g} / 10{kept}")
    return 0


def run_like_a_student(nb, *, scale: str = "0.5"):
    """``nb`` executed top to bottom in a plain kernel, errors kept, as a student hands it in.

    Frames are drawn at ``scale`` of their size to keep the bundled notebooks small.
    """
    from nbclient import NotebookClient

    env = dict(os.environ, MUJOCO_GL="osmesa", GRASPLAB_RENDER_SCALE=scale)
    env.pop("PYTHONPATH", None)  # a student's kernel has grasplab, never the autograder
    client = NotebookClient(nb, timeout=600, kernel_name="python3", allow_errors=True,
                            resources={"metadata": {"path": str(mutants.RELEASE.parent)}})
    client.execute(env=env)
    return nb


def build_demo() -> int:
    """Write each demo student's notebook (without outputs) into ``autograder/demo/submissions``."""
    SUBMISSIONS.mkdir(parents=True, exist_ok=True)
    for old in SUBMISSIONS.glob("*.ipynb"):
        old.unlink()
    for student in mutants.DEMO_CLASS:
        path = mutants.write_submission(student, SUBMISSIONS / f"{student.name}.ipynb")
        print(f"{path.relative_to(mutants.REPO)}: {student.description}")
    return 0


def report_command(out: Path, *, bins: int) -> int:
    """Print the class's per-criterion histogram and save it as ``out/histogram.png``; 2 without grades."""
    from autograder import report

    try:
        text, png = report.class_report(out, bins=bins)
    except (report.GradesUnreadable, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(text)
    print(f"\nhistogram: {png}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m autograder", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p_demo = sub.add_parser("demo", help="grade the bundled demo class and print the per-criterion table")
    p_demo.add_argument("--out", type=Path, default=Path("out/demo"), help="where the course, grades and feedback go")
    p_demo.add_argument("--plain", action="store_true", help="grade with plain nbgrader autograde, unsandboxed")
    sub.add_parser("build-demo", help="rewrite the demo submissions from the reference")
    p_grade = sub.add_parser("grade", help="sandboxed, parallel, resumable grading of a class")
    p_grade.add_argument("assignment", choices=["lab07_01"])
    p_grade.add_argument("--submissions", type=Path, required=True,
                         help="one entry per student: <id>/notebook, <id>.ipynb or <id>.zip")
    p_grade.add_argument("--out", type=Path, required=True, help="grades.csv, feedback/ and results/ go here")
    p_grade.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p_grade.add_argument("--course", type=Path, default=Path(os.environ.get("GRASPLAB_COURSE_ROOT", mutants.REPO)),
                         help="the nbgrader course whose gradebook is updated (default: this repository)")
    p_grade.add_argument("--force", action="store_true", help="regrade students that already have a result")
    p_grade.add_argument("--unsafe", action="store_true", help="run student code without a sandbox (trusted code only)")
    p_grade.add_argument("--timeout", type=float, default=Limits.wall_s, metavar="S",
                         help="wall-clock seconds for one whole notebook (default: %(default)g)")
    p_grade.add_argument("--cell-timeout", type=float, default=Limits.cell_timeout_s, metavar="S",
                         help="wall-clock seconds for one cell (default: %(default)g)")
    p_quality = sub.add_parser("suggest-quality", help="suggest Code Quality scores in the gradebook (after autograde)")
    p_quality.add_argument("assignment", choices=["lab07_01"])
    p_quality.add_argument("--course", type=Path, default=Path(os.environ.get("GRASPLAB_COURSE_ROOT", mutants.REPO)),
                           help="the nbgrader course whose gradebook is updated (default: this repository)")
    p_report = sub.add_parser("report", help="per-criterion histogram of a graded class, as text and PNG")
    p_report.add_argument("out", type=Path, help="the --out folder of 'grade' or 'demo' (it holds grades.csv)")
    p_report.add_argument("--bins", type=int, default=5, help="equal-width bins per criterion (default: %(default)s)")
    args = parser.parse_args(argv)
    if args.command == "suggest-quality":
        return suggest_quality(args.course.resolve())
    if args.command == "report":
        return report_command(args.out.resolve(), bins=args.bins)
    if args.command == "demo":
        return demo(args.out.resolve(), plain=args.plain)
    if args.command == "grade":
        from autograder import batch

        return batch.grade(args.submissions.resolve(), args.out.resolve(), course_root=args.course.resolve(),
                           workers=args.workers, force=args.force, unsafe=args.unsafe,
                           limits=Limits(wall_s=args.timeout, cell_timeout_s=args.cell_timeout))
    return build_demo()


if __name__ == "__main__":
    sys.exit(main())
