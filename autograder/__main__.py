"""Instructor commands of the course.

    python -m autograder grade ASSIGNMENT --submissions DIR --out OUT [--course DIR] [--workers N] [--force]
                                          [--unsafe] [--timeout S] [--cell-timeout S]
                                          [--scheduler tcp://HOST:8786 | --cluster slurm]
                                              sandboxed, parallel, resumable grading of a class
    python -m autograder demo [--out DIR] [--nbgrader]
                                              grade the bundled demo class (batch grader, or nbgrader autograde)
    python -m autograder build-demo           rewrite the demo submissions from the reference
    python -m autograder report OUT [--bins N]
                                              per-criterion histogram of OUT/grades.csv, printed and saved as PNG
    python -m autograder export OUT --format canvas|moodle|csv [--roster FILE] [--to FILE]
                                              grades.csv as an LMS gradebook import file
    python -m autograder setup-course [--course DIR]
                                              register every assignment in the course's gradebook (safe to repeat)
    python -m autograder suggest-quality ASSIGNMENT [--course DIR]
                                              suggest Code Quality in the gradebook after nbgrader autograde

Every command takes --log-level DEBUG|INFO|WARNING|ERROR|CRITICAL (default INFO): the grader's
diagnostics from that level up go to stderr (see autograder/engine/logs.py); what a command answers
is printed at every level.

ASSIGNMENT is one of the assignments declared under autograder/assignments/. ``grade`` keeps the
nbgrader course (gradebook, autograded notebooks) in OUT/course unless --course names another.
"""

from __future__ import annotations

import argparse
import logging
import os
import shutil
import sys
import tempfile
from pathlib import Path

from autograder.core import registry
from autograder.core.assignment import REPO, Assignment
from autograder.engine import lms, logs
from autograder.engine.sandbox import Limits, ipc_connection

log = logging.getLogger("autograder.__main__")  # by its module's name: run with -m, __name__ is "__main__"


def demo_assignment() -> Assignment:
    """The first declared assignment that bundles a demo class."""
    with_demo = [a for a in registry.all_assignments() if a.demo_class and a.demo_dir is not None]
    if not with_demo:
        raise SystemExit("error: no declared assignment bundles a demo class")
    return with_demo[0]


def demo(out: Path, *, through_nbgrader: bool = False) -> int:
    """Grade the demo class in a fresh course under ``out``; print the table and feedback paths.

    The students first run their notebooks (so that they hand in their frames, as a real class
    does). By default the batch grader grades them; with ``through_nbgrader``, ``nbgrader
    autograde`` does, through the same sandboxed pipeline, and Code Quality is suggested after.
    """
    import nbformat

    assignment = demo_assignment()
    if out.exists():
        shutil.rmtree(out)
    notebooks = sorted(assignment.demo_dir.glob("*.ipynb"))
    if not notebooks:
        log.error("no demo submissions in %s; run 'python -m autograder build-demo'", assignment.demo_dir)
        return 2
    handed_in = out / "handed-in"
    handed_in.mkdir(parents=True)
    log.info("the demo students run their notebooks and hand them in ...")
    for path in notebooks:
        nbformat.write(run_like_a_student(assignment, nbformat.read(path, as_version=4)), handed_in / path.name)
    if not through_nbgrader:
        from autograder.engine import batch

        return batch.grade(assignment, handed_in, out, course_root=out / "course", workers=os.cpu_count() or 1,
                           force=True, unsafe=False)
    from autograder.engine import course, report  # nbgrader: imported only where it is used

    root = course.prepare(out / "course", assignment)
    for nb in sorted(handed_in.glob("*.ipynb")):
        course.submit(root, nb.stem, nb, assignment)
    log.info("autograding %d demo submissions with nbgrader autograde ...", len(notebooks))
    course.autograde(root, assignment, feedback=False)
    suggest_quality(assignment, root)  # before the feedback, so that it shows the Code Quality comment
    course.nbgrader(root, "generate_feedback", assignment.id, "--force")
    scores = course.scores(root, assignment)
    print()
    print(report.table(assignment, scores.values()))
    csv_path = report.write_csv(assignment, scores.values(), out / "grades.csv")
    print(f"\ngrades: {csv_path}")
    print("feedback:")
    for student in scores:
        print(f"  {course.feedback_path(root, student, assignment)}")
    return 0


def suggest_quality(assignment: Assignment, root: Path) -> int:
    """Offer a Code Quality score to every submission of ``assignment`` in the gradebook of ``root``; print them."""
    from autograder.engine import gradebook  # nbgrader: imported only where it is used

    if assignment.quality_cell is None:
        log.error("%s has no hand-graded Code Quality cell to suggest a score for", assignment.id)
        return 2
    out_of = sum(c.points for c in assignment.manual_criteria)
    for student, grade in gradebook.suggest_quality(root, assignment).items():
        kept = f" (kept the instructor's {grade.points:g})" if grade.kept else ""
        print(f"{student}: Code Quality suggested {grade.suggested:g} / {out_of:g}{kept}")
    return 0


def setup_course(root: Path) -> int:
    """Register every declared assignment in the gradebook of ``root`` (nothing else changes); print what was done.

    Safe to repeat. The committed release is never regenerated (:func:`autograder.engine.course.register`).
    Returns 1 if an assignment could not be registered (the others still are), else 0.
    """
    from autograder.engine import course  # nbgrader: imported only where it is used

    status = 0
    for assignment_id in registry.ids():
        try:
            done = course.register(root, registry.get(assignment_id))
        except (course.CourseSetupError, course.NbgraderFailed) as exc:
            log.error("%s", exc)
            status = 1
            continue
        print(f"{done.assignment}: {done.status}, {len(done.grade_cells)} graded cells worth {done.points:g} points, "
              f"{done.submissions} submission(s) kept")
    print(f"gradebook: {root / 'gradebook.db'} (release/ not regenerated: make release does that)")
    return status


def run_like_a_student(assignment: Assignment, nb, *, scale: str = "0.5"):
    """``nb`` executed top to bottom in a plain kernel, errors kept, as a student hands it in.

    Frames are drawn at ``scale`` of their size to keep the bundled notebooks small. The kernel talks to this
    process over unix sockets in a folder of its own (:func:`~autograder.engine.sandbox.ipc_connection`).
    """
    from nbclient import NotebookClient
    from traitlets.config import Config

    env = dict(os.environ, MUJOCO_GL="osmesa", GRASPLAB_RENDER_SCALE=scale)
    env.pop("PYTHONPATH", None)  # a student's kernel has grasplab, never the autograder
    with tempfile.TemporaryDirectory(prefix="grasplab-student-") as sockets:
        # Over unix sockets, as the grader's own kernels run: no TCP port, nothing in plain text to warn about.
        config = Config({"KernelManager": ipc_connection(Path(sockets))})
        client = NotebookClient(nb, timeout=600, kernel_name="python3", allow_errors=True, config=config,
                                resources={"metadata": {"path": str(assignment.release.parent)}})
        client.execute(env=env)
    return nb


def build_demo() -> int:
    """Write each demo student's notebook (without outputs) beside the declaration of every assignment with one."""
    for assignment in registry.all_assignments():
        if assignment.demo_dir is None:
            continue
        assignment.demo_dir.mkdir(parents=True, exist_ok=True)
        for old in assignment.demo_dir.glob("*.ipynb"):
            old.unlink()
        for student in assignment.demo_class:
            path = assignment.write_submission(student, assignment.demo_dir / f"{student.name}.ipynb")
            print(f"{path.relative_to(REPO)}: {student.description}")
    return 0


def report_command(out: Path, *, bins: int) -> int:
    """Print the class's per-criterion histogram and save it as ``out/histogram.png``; 2 without grades."""
    from autograder.engine import report

    try:
        text, png = report.class_report(out, bins=bins)
    except (report.GradesUnreadable, ValueError) as exc:
        log.error("%s", exc)
        return 2
    print(text)
    print(f"\nhistogram: {png}")
    return 0


def export_command(out: Path, fmt: str, roster: Path | None, target: Path | None) -> int:
    """Write the LMS import file; say where, and anything the instructor must know; 2 on a bad roster."""
    try:
        path, told = lms.export(out, fmt, roster, target)
    except (lms.ExportError, OSError) as exc:
        print(f"export: {exc}", file=sys.stderr)
        return 2
    for line in told:
        print(f"export: {line}", file=sys.stderr)
    print(f"{fmt} import file: {path}")
    return 0


def _default_course() -> Path | None:
    value = os.environ.get("GRASPLAB_COURSE_ROOT")
    return Path(value) if value else None


def _tools_on_path() -> None:
    """Put this Python's own scripts folder first on PATH, so that a course run as ``.venv/bin/python -m autograder``
    without activating the environment still finds the commands nbgrader calls (``alembic``)."""
    scripts = str(Path(sys.executable).parent)
    if scripts not in os.environ.get("PATH", "").split(os.pathsep):
        os.environ["PATH"] = os.pathsep.join([scripts, os.environ.get("PATH", "")])


def _parser() -> argparse.ArgumentParser:
    """The command line: one subcommand per instructor command, each with ``--log-level``."""
    parser = argparse.ArgumentParser(prog="python -m autograder", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    known = registry.ids()
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--log-level", type=str.upper, choices=logs.LEVELS, default="INFO",
                        help="show the grader's diagnostics from this level up on stderr (default: %(default)s)")

    def command(name: str, **kwargs) -> argparse.ArgumentParser:
        return sub.add_parser(name, parents=[common], **kwargs)

    p_demo = command("demo", help="grade the bundled demo class and print the per-criterion table")
    p_demo.add_argument("--out", type=Path, default=Path("out/demo"), help="where the course, grades and feedback go")
    p_demo.add_argument("--nbgrader", action="store_true",
                        help="grade with nbgrader autograde (the same sandboxed pipeline) instead of the batch grader")
    command("build-demo", help="rewrite the demo submissions from the reference")
    p_grade = command("grade", help="sandboxed, parallel, resumable grading of a class")
    p_grade.add_argument("assignment", choices=known)
    p_grade.add_argument("--submissions", type=Path, required=True,
                         help="one entry per student: <id>/notebook, <id>.ipynb or <id>.zip")
    p_grade.add_argument("--out", type=Path, required=True, help="grades.csv, feedback/ and results/ go here")
    p_grade.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p_grade.add_argument("--course", type=Path, default=_default_course(),
                         help="the nbgrader course whose gradebook is updated (default: $GRASPLAB_COURSE_ROOT, "
                              "else OUT/course)")
    p_grade.add_argument("--force", action="store_true", help="regrade students that already have a result")
    p_grade.add_argument("--unsafe", action="store_true", help="run student code without a sandbox (trusted code only)")
    p_grade.add_argument("--timeout", type=float, default=Limits.wall_s, metavar="S",
                         help="wall-clock seconds for one whole notebook (default: %(default)g)")
    p_grade.add_argument("--cell-timeout", type=float, default=Limits.cell_timeout_s, metavar="S",
                         help="wall-clock seconds for one cell (default: %(default)g)")
    p_grade.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786",
                         help="grade on this Dask cluster instead of local processes (see the README)")
    p_grade.add_argument("--cluster", choices=("slurm",), default=None,
                         help="start Dask workers through dask-jobqueue (--workers of them)")
    p_setup = command("setup-course", help="register every assignment in the course's gradebook (safe to repeat)")
    p_setup.add_argument("--course", type=Path, default=_default_course() or REPO,
                         help="the nbgrader course folder (default: $GRASPLAB_COURSE_ROOT, else this folder, where "
                              "nbgrader autograde keeps its gradebook)")
    p_quality = command("suggest-quality", help="suggest Code Quality scores in the gradebook (after autograde)")
    p_quality.add_argument("assignment", choices=known)
    p_quality.add_argument("--course", type=Path, default=_default_course() or REPO,
                           help="the nbgrader course whose gradebook is updated (default: $GRASPLAB_COURSE_ROOT, "
                                "else this folder, where nbgrader autograde keeps it)")
    p_export = command("export", help="grades.csv as the import file of Canvas's or Moodle's gradebook")
    p_export.add_argument("out", type=Path, help="the --out folder of a grade run")
    p_export.add_argument("--format", choices=lms.FORMATS, required=True)
    p_export.add_argument("--roster", type=Path, default=None,
                          help="CSV with a student_id column and the LMS's fields (see autograder/engine/lms.py)")
    p_export.add_argument("--to", type=Path, default=None, help="where to write it (default OUT/grades-FORMAT.csv)")
    p_report = command("report", help="per-criterion histogram of a graded class, as text and PNG")
    p_report.add_argument("out", type=Path, help="the --out folder of 'grade' or 'demo' (it holds grades.csv)")
    p_report.add_argument("--bins", type=int, default=5, help="equal-width bins per criterion (default: %(default)s)")
    return parser


def main(argv: list[str] | None = None) -> int:
    _tools_on_path()
    args = _parser().parse_args(argv)
    logs.configure(args.log_level)
    if args.command == "setup-course":
        return setup_course(args.course.resolve())
    if args.command == "suggest-quality":
        return suggest_quality(registry.get(args.assignment), args.course.resolve())
    if args.command == "export":
        return export_command(args.out.resolve(), args.format, args.roster, args.to)
    if args.command == "report":
        return report_command(args.out.resolve(), bins=args.bins)
    if args.command == "demo":
        return demo(args.out.resolve(), through_nbgrader=args.nbgrader)
    if args.command == "grade":
        from autograder.engine import batch

        out = args.out.resolve()
        course_root = (args.course or out / "course").resolve()
        return batch.grade(registry.get(args.assignment), args.submissions.resolve(), out, course_root=course_root,
                           workers=args.workers, force=args.force, unsafe=args.unsafe,
                           limits=Limits(wall_s=args.timeout, cell_timeout_s=args.cell_timeout),
                           scheduler=args.scheduler, cluster=args.cluster)
    return build_demo()


if __name__ == "__main__":
    sys.exit(main())
