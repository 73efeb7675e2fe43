"""autograder.engine.course: an nbgrader course in a folder of its own (the nbgrader commands it runs, where it puts
submissions and finds feedback, and the per-criterion scores it reads from the gradebook).

The commands are checked with a stand-in for the subprocess, and one real nbgrader call; whole autograde runs are in
tests/engine/test_nbgrader_grade.py and tests/e2e/test_contract.py.
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import nbgrader.api as nbgrader_api
import pytest
from nbgrader.api import Gradebook
from sqlalchemy.exc import SAWarning

from autograder.core.assignment import Assignment, Criterion, GradedCell
from autograder.engine import course
from helpers import REPO, submit_older_version, tree


def _no_judge(cases, evidence):
    return {}


TOY = Assignment(
    id="toy", notebook="toy_lab.ipynb", title="Toy",
    criteria=(Criterion("pose", "Pose", 20), Criterion("pick", "Pick", 5),
              Criterion("quality", "Code Quality", 10, manual=True)),
    cells=tuple(GradedCell(g, "?", "f", "record", _no_judge) for g in ("pose_a", "pose_b", "pick_c")),
    package="autograder.assignments.toy", make_cases=lambda student: {})


def test_autograded_points_are_the_sum_over_criteria():
    """Are a student's autograded points the sum of their criteria's points (Code Quality apart)?"""
    assert course.StudentScores("ann", {"pose": 20.0, "pick": 2.5}, 7.0).autograded == 22.5
    assert course.StudentScores("bob", {}, None).autograded == 0


# --- the nbgrader command ----------------------------------------------------------------------------------------


@pytest.fixture
def runs(monkeypatch):
    """The subprocess.run calls of course.nbgrader, each answered by the next (returncode, stdout, stderr)."""
    calls, answers = [], []

    def run(args, **kwargs):
        calls.append((args, kwargs))
        code, out, err = answers.pop(0) if answers else (0, "", "")
        return subprocess.CompletedProcess(args, code, out, err)

    monkeypatch.setattr(course.subprocess, "run", run)
    return calls, answers


def test_nbgrader_runs_in_the_repository_for_the_course_in_root(runs, tmp_path):
    """Does nbgrader() run 'python -m nbgrader <args>' from the repository with GRASPLAB_COURSE_ROOT set to the
    course, the extra environment added to the rest, and return stdout then stderr?"""
    calls, answers = runs
    answers.append((0, "made\n", "warned\n"))
    assert course.nbgrader(tmp_path, "autograde", "toy", env={"HOME": "/nowhere"}) == "made\nwarned\n"
    ((args, kwargs),) = calls
    assert args == [sys.executable, "-m", "nbgrader", "autograde", "toy"]
    assert kwargs["cwd"] == REPO and kwargs["capture_output"] is True and kwargs["text"] is True
    assert kwargs["env"] == dict(os.environ, GRASPLAB_COURSE_ROOT=str(tmp_path), HOME="/nowhere")


def test_a_failed_nbgrader_command_raises_with_its_output(runs, tmp_path):
    """Does a command that exits non-zero raise NbgraderFailed giving the command, its exit code and its output?"""
    runs[1].append((2, "partial\n", "Traceback ...\n"))
    with pytest.raises(course.NbgraderFailed) as info:
        course.nbgrader(tmp_path, "autograde", "toy")
    assert str(info.value) == "nbgrader autograde toy exited 2:\npartial\n\nTraceback ...\n"


def test_prepare_generates_the_release_into_a_scratch_folder(monkeypatch, tmp_path):
    """Does prepare() make the course folder and run generate_assignment with the release going to a scratch folder
    that exists during the command, lies outside the repository, and is gone afterwards?"""
    seen = []

    def nbgrader(root, *args, env=None):
        scratch = Path(args[-1].removeprefix("--CourseDirectory.release_directory="))
        seen.append((root, args[:-1], scratch, scratch.is_dir(), root.is_dir()))
        return ""

    monkeypatch.setattr(course, "nbgrader", nbgrader)
    root = tmp_path / "a" / "course"
    assert course.prepare(root, TOY) == root
    ((called_root, args, scratch, existed, root_made),) = seen
    assert (called_root, args, existed, root_made) == (root, ("generate_assignment", "toy", "--force"), True, True)
    assert not scratch.is_relative_to(REPO) and not scratch.exists()


def test_autograde_then_writes_feedback_unless_told_not_to(monkeypatch, tmp_path):
    """Does autograde() run 'autograde <id> --create --force' and then 'generate_feedback <id> --force', both with the
    environment given, returning both outputs; and with feedback=False only the first?"""
    calls = []

    def nbgrader(root, *args, env=None):
        calls.append((root, args, env))
        return f"[{args[0]}]"

    monkeypatch.setattr(course, "nbgrader", nbgrader)
    assert course.autograde(tmp_path, TOY, env={"HOME": "/h"}) == "[autograde][generate_feedback]"
    assert calls == [(tmp_path, ("autograde", "toy", "--create", "--force"), {"HOME": "/h"}),
                     (tmp_path, ("generate_feedback", "toy", "--force"), {"HOME": "/h"})]
    calls.clear()
    assert course.autograde(tmp_path, TOY, feedback=False) == "[autograde]"
    assert calls == [(tmp_path, ("autograde", "toy", "--create", "--force"), None)]


# --- where files go ------------------------------------------------------------------------------------------------


def test_a_submission_goes_where_nbgrader_looks_for_it(tmp_path):
    """Is a notebook submitted as submitted/<student>/<assignment>/<notebook> of the course, a copy of its bytes?"""
    notebook = tmp_path / "handed_in.ipynb"
    notebook.write_bytes(b'{"cells": []}')
    dest = course.submit(tmp_path / "course", "ann", notebook, TOY)
    assert dest == tmp_path / "course" / "submitted" / "ann" / "toy" / "toy_lab.ipynb"
    assert dest.read_bytes() == b'{"cells": []}'


def test_the_feedback_page_is_nbgraders():
    """Is a student's feedback feedback/<student>/<assignment>/<notebook id>.html of the course?"""
    assert course.feedback_path(Path("/c"), "ann", TOY) == Path("/c/feedback/ann/toy/toy_lab.html")


# --- scores from the gradebook ---------------------------------------------------------------------------------------


def _gradebook(root: Path, monkeypatch) -> None:
    """A gradebook with the toy's cells; bob and ann submitted (ann's scores set), cat never did.

    A new gradebook is stamped with the version of nbgrader's database migrations, which nbgrader reads from its
    migration scripts in about 3 s; only course.scores reads this one, so a stand-in stamp does.
    """
    monkeypatch.setattr(nbgrader_api, "get_alembic_version", lambda: "stand-in")
    root.mkdir(parents=True)
    with warnings.catch_warnings(), Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        warnings.simplefilter("ignore", SAWarning)  # nbgrader's own, as autograder.engine.gradebook ignores them
        gb.add_assignment("toy")
        gb.add_notebook("toy_lab", "toy")
        for name, points in (("pose_a", 3), ("pose_b", 2.5), ("pick_c", 5)):
            gb.add_grade_cell(name, "toy_lab", "toy", max_score=points, cell_type="code")
        gb.add_grade_cell("quality_code", "toy_lab", "toy", max_score=10, cell_type="markdown")
        for student in ("bob", "ann", "cat"):
            gb.add_student(student)
        gb.add_submission("toy", "bob")
        gb.add_submission("toy", "ann")
        scored = {"pose_a": ("auto_score", 3.0), "pose_b": ("manual_score", 2.0), "pick_c": ("auto_score", 4.5),
                  "quality_code": ("manual_score", 7.0)}
        for cell, (kind, value) in scored.items():
            setattr(gb.find_grade(cell, "toy_lab", "toy", "ann"), kind, value)
        gb.db.commit()


def test_scores_add_each_criterions_cells_and_read_code_quality_by_hand(tmp_path, monkeypatch):
    """Are the scores, by student id, each autograded criterion's cell scores added (a score set by hand counting),
    Code Quality the manual score (None while unset), and a student without a submission left out?"""
    _gradebook(tmp_path / "course", monkeypatch)
    scores = course.scores(tmp_path / "course", TOY)
    assert list(scores) == ["ann", "bob"]
    assert scores["ann"] == course.StudentScores("ann", {"pose": 5.0, "pick": 4.5}, 7.0)
    assert scores["bob"] == course.StudentScores("bob", {"pose": 0.0, "pick": 0.0}, None)


@pytest.mark.slow
def test_a_real_nbgrader_command_acts_on_the_course_in_root(tmp_path):
    """Does a real nbgrader command run by nbgrader() (adding a student) write to the gradebook of the course folder
    it was given, not to the repository's?"""
    root = tmp_path / "course"
    root.mkdir()
    course.nbgrader(root, "db", "student", "add", "ann", "--first-name=Ann")
    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        assert [(s.id, s.first_name) for s in gb.students] == [("ann", "Ann")]


# --- setting up the course -----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def registered(tmp_path_factory):
    """A course folder that ``python -m autograder setup-course`` set up from nothing: (root, its output, the
    repository's release/ before the command)."""
    root = tmp_path_factory.mktemp("setup") / "course"
    release = tree(REPO / "release")
    proc = subprocess.run([sys.executable, "-m", "autograder", "setup-course", "--course", str(root)], cwd=REPO,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return root, proc.stdout, release


@pytest.mark.slow
def test_setup_course_registers_every_assignment_and_leaves_the_release_alone(registered):
    """Does setup-course put each declared assignment into a new course's gradebook with exactly its declared graded
    cells and Code Quality task, say so per assignment, and leave the committed release/ byte for byte as it was?"""
    from autograder.core import registry

    root, out, release = registered
    for assignment_id in registry.ids():
        assignment = registry.get(assignment_id)
        done = course._registered(root, assignment)
        assert done is not None, f"{assignment_id} is not in the gradebook"
        cells, submissions = done
        declared = {c.grade_id for c in assignment.cells} | ({assignment.quality_cell} - {None})
        assert set(cells) == declared and submissions == 0
        assert sum(cells.values()) == sum(c.points for c in assignment.criteria)
        assert f"{assignment_id}: registered, {len(declared)} graded cells" in out
    assert tree(REPO / "release") == release


@pytest.mark.slow
def test_setup_course_again_changes_nothing_and_keeps_submissions_and_grades(registered):
    """Run again on a course that has a graded submission, does setup-course report every assignment unchanged and
    keep the submission and its score?"""
    from autograder.core import registry

    root, _, _ = registered
    lab = registry.get("lab07_01")
    grade_id = lab.cells[0].grade_id
    with warnings.catch_warnings(), Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        warnings.simplefilter("ignore", SAWarning)
        gb.add_student("ann")
        gb.add_submission(lab.id, "ann")
        gb.find_grade(grade_id, lab.notebook_id, lab.id, "ann").auto_score = 3.0
        gb.db.commit()
    out = subprocess.run([sys.executable, "-m", "autograder", "setup-course", "--course", str(root)], cwd=REPO,
                         capture_output=True, text=True, check=True).stdout
    assert out.count(": unchanged,") == len(registry.ids()), out
    assert "lab07_01: unchanged, " in out and "1 submission(s) kept" in out
    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        assert gb.find_grade(grade_id, lab.notebook_id, lab.id, "ann").auto_score == 3.0


@pytest.mark.slow
def test_setup_course_refuses_cells_that_differ_from_a_submitted_version_and_says_what_to_do(tmp_path):
    """When the gradebook holds a submission of a version with another graded cell, does register() raise a
    CourseSetupError that names the assignment, the submissions and both ways out, leaving the gradebook's cells and
    the submission as they were?"""
    from autograder.core import registry

    lab = registry.get("lab07_01")
    root = tmp_path / "course"
    course.register(root, lab)
    submit_older_version(root, lab)
    before = course._registered(root, lab)
    with pytest.raises(course.CourseSetupError) as info:
        course.register(root, lab)
    message = str(info.value)
    assert message.startswith("lab07_01: the gradebook ") and "holds 1 submission(s) of an earlier version" in message
    assert "Grade those submissions with the version they were made for" in message
    assert "python -m autograder setup-course --course NEW_FOLDER" in message
    assert course._registered(root, lab) == before and "retired_cell" in before[0]


@pytest.mark.slow
def test_nbgrader_autograde_needs_the_setup_and_then_grades(tmp_path):
    """Is nbgrader autograde refused with nbgrader's 'No assignment with ID' in a course nobody set up, and does it
    grade a submission (the blank release: 0 of 90) once register() has run, with release/ untouched?"""
    from autograder.core import registry

    lab = registry.get("lab07_01")
    root = tmp_path / "course"
    root.mkdir()
    course.submit(root, "ann", lab.release, lab)
    with pytest.raises(course.NbgraderFailed, match="No assignment with ID 'lab07_01' exists"):
        course.nbgrader(root, "autograde", lab.id)
    release = tree(REPO / "release")
    course.register(root, lab)
    course.nbgrader(root, "autograde", lab.id, "--create")
    assert course.scores(root, lab)["ann"].autograded == 0
    assert (root / "autograded" / "ann" / lab.id / lab.notebook).is_file()
    assert tree(REPO / "release") == release
