"""Instructor commands of Lab 07-01.

    python -m autograder demo [--out DIR]     grade the bundled demo class with nbgrader
    python -m autograder build-demo           rewrite the demo submissions from the reference
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from autograder import course, mutants, report
from autograder.demo import SUBMISSIONS


def demo(out: Path) -> int:
    """Grade the demo class in a fresh course under ``out``; print the table and feedback paths."""
    if out.exists():
        shutil.rmtree(out)
    root = course.prepare(out / "course")
    notebooks = sorted(SUBMISSIONS.glob("*.ipynb"))
    if not notebooks:
        print(f"no demo submissions in {SUBMISSIONS}; run 'python -m autograder build-demo'", file=sys.stderr)
        return 2
    for nb in notebooks:
        course.submit(root, nb.stem, nb)
    print(f"autograding {len(notebooks)} demo submissions with nbgrader ...", flush=True)
    course.autograde(root)
    scores = course.scores(root)
    print()
    print(report.table(scores.values()))
    csv_path = report.write_csv(scores.values(), out / "grades.csv")
    print(f"\ngrades: {csv_path}")
    print("feedback:")
    for student in scores:
        print(f"  {course.feedback_path(root, student)}")
    return 0


def build_demo() -> int:
    """Write each demo student's notebook into ``autograder/demo/submissions``."""
    SUBMISSIONS.mkdir(parents=True, exist_ok=True)
    for old in SUBMISSIONS.glob("*.ipynb"):
        old.unlink()
    for student in mutants.DEMO_CLASS:
        path = mutants.write_submission(student, SUBMISSIONS / f"{student.name}.ipynb")
        print(f"{path.relative_to(mutants.REPO)}: {student.description}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m autograder", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p_demo = sub.add_parser("demo", help="grade the bundled demo class and print the per-criterion table")
    p_demo.add_argument("--out", type=Path, default=Path("out/demo"), help="where the course, grades and feedback go")
    sub.add_parser("build-demo", help="rewrite the demo submissions from the reference")
    args = parser.parse_args(argv)
    if args.command == "demo":
        return demo(args.out.resolve())
    return build_demo()


if __name__ == "__main__":
    sys.exit(main())
