"""autograder.engine.logs: where the grader's diagnostics go, on the command line (--log-level) and inside nbgrader."""

from __future__ import annotations

import io
import logging
import os

import pytest

from autograder.__main__ import main
from autograder.engine import gradebook, logs


@pytest.fixture(autouse=True)
def _logger_restored():
    """The ``autograder`` logger as it was before each test (configure sets it up for the whole process)."""
    logger = logging.getLogger(logs.ROOT)
    saved = logger.handlers[:], logger.level, logger.propagate
    yield
    logger.handlers[:], logger.propagate = saved[0], saved[2]
    logger.setLevel(saved[1])


def test_each_level_reads_as_the_command_line_has_always_written_it(capsys):
    """Configured for the command line, is an error written 'error: ...', a warning 'WARNING: ...', news as it is and
    a debugging detail with its module, one line each on stderr, even when configured twice?"""
    logs.configure("debug")
    logs.configure("DEBUG")
    log = logging.getLogger("autograder.engine.batch")
    log.error("no result for %s", ["ann"])
    log.warning("--unsafe: student code runs WITHOUT a sandbox")
    log.info("grading 1 of 1 submissions")
    log.debug("a detail")
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.splitlines() == ["error: no result for ['ann']", "WARNING: --unsafe: student code runs WITHOUT "
                                         "a sandbox", "grading 1 of 1 submissions",
                                         "debug: [autograder.engine.batch] a detail"]


def test_inside_another_application_its_handlers_decide(capsys):
    """Handed to another application's logger (as nbgrader's), does a record reach it only when one of its handlers
    shows that level, nothing of it reach the command line's stderr, and the logger return to what it was after?"""
    app = logging.getLogger("tests.an_application")
    app.propagate, app.level = False, logging.DEBUG
    stream = io.StringIO()
    handler = logging.StreamHandler(stream)
    handler.setLevel(logging.INFO)
    app.handlers[:] = [handler]
    before = logging.getLogger(logs.ROOT).level
    log = logging.getLogger("autograder.engine.runner")
    with logs.to_logger(logging.LoggerAdapter(app, {})):
        log.info("shown")
        log.debug("hidden")
    log.warning("after the block")
    assert stream.getvalue().splitlines() == ["shown"]
    assert logging.getLogger(logs.ROOT).level == before
    assert "shown" not in capsys.readouterr().err


def test_log_level_shows_or_hides_the_graders_diagnostics(tmp_path, capsys, monkeypatch):
    """Does --log-level decide which diagnostics reach stderr: at the default (INFO) the --unsafe warning and the line
    that says how many submissions are graded, at WARNING the warning alone, at ERROR neither, with the same table on
    stdout at every level?"""
    monkeypatch.setenv("PATH", os.environ.get("PATH", ""))  # the command puts its own scripts folder on it
    monkeypatch.setattr(gradebook, "ensure_assignment", lambda *_: None)  # nbgrader's course: not what is asked here
    (tmp_path / "class").mkdir()
    said, tables = {}, set()
    for level in ("", "WARNING", "ERROR"):
        argv = ["grade", "lab07_01", "--submissions", str(tmp_path / "class"), "--out", str(tmp_path / f"out{level}"),
                "--unsafe", "--workers", "1", *(["--log-level", level] if level else [])]
        assert main(argv) == 0
        captured = capsys.readouterr()
        said[level or "INFO"] = captured.err.splitlines()
        tables.add(captured.out.split("\n\n")[0])
    assert said["INFO"] == ["WARNING: --unsafe: student code runs WITHOUT a sandbox, with your permissions, network "
                            "and files. Use this only for code you trust.",
                            "grading 0 of 0 submissions with 1 workers (0 already graded)"]
    assert said["WARNING"] == said["INFO"][:1] and said["ERROR"] == []
    assert len(tables) == 1
