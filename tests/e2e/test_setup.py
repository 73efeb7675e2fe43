"""scripts/setup.sh on a stock system Python, and the course run by an ordinary user.

A copy of the course (its tracked files, readable by everyone) is set up the way a new user does
it, with a Python that refuses ``pip install`` (PEP 668): Debian's ``/usr/bin/python3``. Its
``.venv`` then grades the demo class as an ordinary user and as root, and runs the sandbox's own
tests as that user.
"""

from __future__ import annotations

import os
import pwd
import re
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

import pytest
from wheelhouse import offline

from autograder.core import registry
from helpers import REPO

# The module's fixture runs setup.sh (up to 1500 s) and a test grades the class twice (up to 900 s each): the limit
# of each test is above what it may spend, so that a slow step fails with its own message, not pytest-timeout's.
pytestmark = [pytest.mark.slow, pytest.mark.timeout(3600)]

LAB = registry.get("lab07_01")
STOCK_PYTHON = Path("/usr/bin/python3")
USER = "grasplab-student"


def _externally_managed(python: Path) -> bool:
    stdlib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('stdlib'))"],
                            capture_output=True, text=True, check=True).stdout.strip()
    return (Path(stdlib) / "EXTERNALLY-MANAGED").is_file()


def _ordinary_user() -> tuple[int, int, str]:
    """(uid, gid, name) of a user without root: this one if it is not root, else a system user made for the test."""
    if os.geteuid() != 0:
        entry = pwd.getpwuid(os.geteuid())
        return entry.pw_uid, entry.pw_gid, entry.pw_name
    try:
        entry = pwd.getpwnam(USER)
    except KeyError:
        subprocess.run(["/usr/sbin/useradd", "--system", "--no-create-home", "--shell", "/usr/sbin/nologin", USER],
                       check=True)
        entry = pwd.getpwnam(USER)
    return entry.pw_uid, entry.pw_gid, entry.pw_name


def _user_with_home(folder: Path) -> tuple[str, Path]:
    """The ordinary user's name, and a home for them in ``folder`` (which they then own)."""
    uid, gid, name = _ordinary_user()
    home = folder / "home"
    home.mkdir()
    os.chown(folder, uid, gid)
    os.chown(home, uid, gid)
    return name, home


def _as_user(user: str, argv: list[str], timeout: float, **kwargs) -> subprocess.CompletedProcess:
    """Run ``argv`` as ``user`` in a session of its own; past ``timeout`` s the whole session is killed (a JupyterLab
    or Chromium it started included) and subprocess.TimeoutExpired raised with what it printed."""
    entry = pwd.getpwnam(user)
    prefix = (["/usr/bin/setpriv", f"--reuid={entry.pw_uid}", f"--regid={entry.pw_gid}", "--clear-groups", "--"]
              if os.geteuid() == 0 else [])
    with subprocess.Popen([*prefix, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          start_new_session=True, **kwargs) as proc:
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
            raise subprocess.TimeoutExpired(proc.args, timeout, out, err) from None
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


@pytest.fixture(scope="module")
def course():
    """A copy of the course set up by scripts/setup.sh with Debian's own Python, pip reading the run's wheelhouse:
    (folder, setup run)."""
    assert STOCK_PYTHON.exists(), "this test needs Debian's or Ubuntu's own /usr/bin/python3"
    base = Path(tempfile.mkdtemp(prefix="grasplab-stock-", dir="/tmp"))  # pytest's own folders are root's only
    base.chmod(0o755)
    copy = base / "course"
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO, capture_output=True,
                           text=True, check=True).stdout.split("\n")
    for name in filter(None, files):
        source = REPO / name
        if source.is_file():
            (copy / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, copy / name)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("VIRTUAL_ENV", "PYTHON"))}
    env["PATH"] = f"{STOCK_PYTHON.parent}:/usr/sbin:/sbin:/bin"  # python3 is the stock one
    setup = subprocess.run(["./scripts/setup.sh"], cwd=copy, env=offline(env), capture_output=True, text=True,
                           timeout=1500)
    subprocess.run(["chmod", "-R", "a+rX", str(copy)], check=True)
    yield copy, setup
    shutil.rmtree(base, ignore_errors=True)


@pytest.fixture
def open_tmp():
    """A folder under /tmp that an ordinary user can reach (pytest's tmp_path is root's only)."""
    path = Path(tempfile.mkdtemp(prefix="grasplab-user-", dir="/tmp"))
    path.chmod(0o755)
    yield path
    shutil.rmtree(path, ignore_errors=True)


def test_setup_makes_a_venv_on_an_externally_managed_python(course):
    """With a Python that refuses pip install (an EXTERNALLY-MANAGED stdlib), does setup.sh pass, and does .venv then
    import grasplab from the course?"""
    copy, setup = course
    assert _externally_managed(STOCK_PYTHON)
    refused = subprocess.run([str(STOCK_PYTHON), "-m", "pip", "install", "--dry-run", "wheel"],
                             capture_output=True, text=True)
    assert refused.returncode != 0 and "externally-managed-environment" in refused.stderr
    assert setup.returncode == 0, setup.stderr[-3000:]
    found = subprocess.run([str(copy / ".venv/bin/python"), "-c",
                            "import grasplab, sys; print(grasplab.__file__); print(sys.prefix)"],
                           capture_output=True, text=True, check=True).stdout.split()
    assert Path(found[0]).is_relative_to(copy / "source") and Path(found[1]) == copy / ".venv"
    assert (copy / ".setup-done").exists()


def test_the_venv_imports_nbformat_without_building_a_grammar(course):
    """Does the .venv that setup.sh made import nbformat without rfc3987-syntax (whose Lark grammar, built on import,
    cost every nbgrader command and grading worker 2.3 s of CPU), as environment.txt's jsonschema pin intends?"""
    copy, setup = course
    assert setup.returncode == 0, setup.stderr[-3000:]
    found = subprocess.run([str(copy / ".venv/bin/python"), "-c",
                            "import sys, nbformat, jsonschema; print('rfc3987_syntax' in sys.modules, 'lark' in "
                            "sys.modules)"], capture_output=True, text=True, check=True).stdout.split()
    assert found == ["False", "False"]


def _grade(copy: Path, out: Path, user: str | None) -> bytes:
    argv = [str(copy / ".venv/bin/python"), "-m", "autograder", "grade", "lab07_01", "--submissions",
            str(copy / "autograder/assignments/lab07_01/demo/submissions"), "--out", str(out), "--workers", "2"]
    env = {"PATH": "/usr/bin:/bin", "HOME": str(out.parent / "home"), "MUJOCO_GL": "osmesa", "LANG": "C.UTF-8"}
    proc = _as_user(user, argv, cwd=copy, env=env, timeout=900) if user else \
        subprocess.run(argv, cwd=copy, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return (out / "grades.csv").read_bytes()


def test_an_ordinary_user_grades_the_demo_as_root_does(course, open_tmp):
    """Graded in the sandbox by an ordinary user, does the demo class get the very grades.csv it gets from root?"""
    copy, setup = course
    assert setup.returncode == 0, setup.stderr[-3000:]
    uid, gid, name = _ordinary_user()
    mine = open_tmp / "user"
    (mine / "home").mkdir(parents=True)
    os.chown(mine, uid, gid)
    os.chown(mine / "home", uid, gid)
    theirs = _grade(copy, mine / "out", name)
    (open_tmp / "root" / "home").mkdir(parents=True)
    ours = _grade(copy, open_tmp / "root" / "out", None)
    assert theirs == ours
    assert ours.count(b"\n") == 6  # the header and the five demo students


def test_an_ordinary_user_runs_the_demo(course, open_tmp):
    """Does ``python -m autograder demo`` (the README's main job, what ``make demo`` runs), run by an ordinary user
    from the stock Python's .venv, print the class table with each demo student's expected total and the feedback
    folder, and write each student's page with the frames of their own run?"""
    copy, setup = course
    assert setup.returncode == 0, setup.stderr[-3000:]
    name, home = _user_with_home(open_tmp)
    env = {"PATH": "/usr/bin:/bin", "HOME": str(home), "MUJOCO_GL": "osmesa", "LANG": "C.UTF-8"}
    proc = _as_user(name, [str(copy / ".venv/bin/python"), "-m", "autograder", "demo", "--out",
                           str(open_tmp / "demo")], cwd=copy, env=env, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = {line.split()[0]: line.split() for line in proc.stdout.splitlines() if line.strip()}
    for student in LAB.demo_class:
        assert float(lines[student.name][5]) == sum(LAB.expected_scores(student).values()), lines[student.name]
    feedback = open_tmp / "demo" / "feedback"
    assert f"feedback: {feedback}/" in proc.stdout
    assert sorted(p.stem for p in feedback.glob("*.html")) == sorted(s.name for s in LAB.demo_class)
    frames = {p.stem: p.read_text().count("data:image/png;base64,iVBORw0KGgo") for p in feedback.glob("*.html")}
    assert min(frames.values()) >= 1 and frames["alice_perfect"] >= 4, frames  # their own, from their own run
    assert (open_tmp / "demo" / "grades.csv").read_text().count("\n") == 6


def test_the_sandbox_holds_for_an_ordinary_user(course, open_tmp):
    """Run by an ordinary user, do the sandbox's own tests (no network, no view of the course or its secret, memory
    and process caps, rlimits) pass?"""
    copy, setup = course
    assert setup.returncode == 0, setup.stderr[-3000:]
    name, home = _user_with_home(open_tmp)
    env = {"PATH": "/usr/bin:/bin", "HOME": str(home), "MUJOCO_GL": "osmesa", "LANG": "C.UTF-8",
           "TMPDIR": str(open_tmp)}
    tests = "network or out_of_sight or writable or environment or rlimits or memory_bomb or fork_bomb or unprivileged"
    proc = _as_user(name, [str(copy / ".venv/bin/python"), "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "tests/engine/test_sandbox.py", "-k", tests], cwd=copy, env=env, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    summary = proc.stdout.strip().splitlines()[-1]
    assert re.fullmatch(r"=* ?\d+ passed(, \d+ deselected)? in .*", summary), summary


# The student's side of the browser tests: JupyterLab and Chromium started by the user, with the user's HOME and
# TMPDIR. The instructor's side (formgrader, feedback pages) runs as root in make test's own browser run.
STUDENT_BROWSER_TESTS = [
    "tests/e2e/test_browser.py::test_solved_notebook_runs_in_jupyterlab_with_frames_and_passing_self_checks",
    "tests/e2e/test_browser.py::test_blank_release_shows_each_self_check_failing_with_a_short_message",
]


STUDENT_BROWSER_TIMEOUT = 3000  # s for both: each may take up to test_browser's own limits on a loaded machine


@pytest.mark.timeout(STUDENT_BROWSER_TIMEOUT + 600)  # above the inner run's: a slow inner run says what it printed
def test_the_student_browser_tests_pass_for_an_ordinary_user(course, open_tmp):
    """Run by an ordinary user from the stock Python's .venv, do the student's browser tests (JupyterLab and
    Chromium started by that user: the solved notebook with its frames, the blank release) pass?"""
    copy, setup = course
    assert setup.returncode == 0, setup.stderr[-3000:]
    name, home = _user_with_home(open_tmp)
    env = {"PATH": f"{copy / '.venv/bin'}:/usr/bin:/bin", "HOME": str(home), "MUJOCO_GL": "osmesa",
           "LANG": "C.UTF-8", "TMPDIR": str(open_tmp)}
    try:
        proc = _as_user(name, [str(copy / ".venv/bin/python"), "-m", "pytest", "-q", "-p", "no:cacheprovider",
                               *STUDENT_BROWSER_TESTS], cwd=copy, env=env, timeout=STUDENT_BROWSER_TIMEOUT)
    except subprocess.TimeoutExpired as late:
        printed = [(text.decode() if isinstance(text, bytes) else text or "") for text in (late.stdout, late.stderr)]
        pytest.fail(f"the ordinary user's browser tests did not finish in {STUDENT_BROWSER_TIMEOUT} s; they printed:\n"
                    f"{printed[0][-3000:]}\n{printed[1][-2000:]}")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    summary = proc.stdout.strip().splitlines()[-1]
    assert re.fullmatch(rf"=* ?{len(STUDENT_BROWSER_TESTS)} passed in .*", summary), summary  # none skipped or failed


def test_stock_python_is_left_as_it_was(course):
    """Did setup install nothing into the stock Python (grasplab is not importable from it)?"""
    probe = subprocess.run([str(STOCK_PYTHON), "-c", "import grasplab"], capture_output=True, text=True,
                           cwd="/", env={"PATH": "/usr/bin:/bin"})
    assert probe.returncode != 0 and "No module named 'grasplab'" in probe.stderr
