"""The batch grader's progress: a bar redrawn in place on a terminal, plain lines in logs."""

from __future__ import annotations

import io

from autograder.engine.batch import Progress, bar_line, plain_line


class FakeTerminal(io.StringIO):
    """A text stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def test_plain_line_reads_well_in_a_log():
    """Is a log line one readable sentence with the count, the percentage, the time and the student?"""
    assert plain_line(3, 5, "alice: 90/90 ok", elapsed_s=12.4) == "3/5 graded (60 %, 12 s): alice: 90/90 ok"
    assert plain_line(0, 0, "", elapsed_s=0) == "0/0 graded (0 %, 0 s): "


def test_bar_redraws_in_place_with_time_left():
    """Does the bar start with a carriage return, fill in proportion, show elapsed and remaining time, and clear
    the rest of the line?"""
    line = bar_line(3, 5, "alice: 90/90 ok", elapsed_s=12.0, columns=200, width=10)
    assert line == "\r[######....] 3/5 60% 0:12 left 0:08 alice: 90/90 ok\x1b[K"
    done = bar_line(5, 5, "eve: 0/90 error", elapsed_s=3725.0, columns=200, width=10)
    assert done.startswith("\r[##########] 5/5 100% 1:02:05 eve") and "left" not in done


def test_bar_fits_a_narrow_terminal():
    """On a 60-column terminal, is the student's text shortened with '...' so the line never wraps?"""
    line = bar_line(1, 40, "a_student_with_a_very_long_identifier: 45/90 timeout", elapsed_s=30.0, columns=60)
    visible = line.removeprefix("\r").removesuffix("\x1b[K")
    assert len(visible) <= 60 and visible.endswith("...") and visible.startswith("[" + "." * 10 + "]")
    assert bar_line(1, 40, "text", elapsed_s=30.0, columns=20).count("text") == 0, "no room: the bar alone"


def test_progress_on_a_terminal_is_one_line_redrawn():
    """On a terminal, is each step drawn over the last on one line (ending in a newline only at close)?"""
    stream = FakeTerminal()
    progress = Progress(2, stream=stream)
    progress.step("alice: 90/90 ok")
    progress.step("bob: 20/90 ok")
    assert "\n" not in stream.getvalue()
    progress.close()
    text = stream.getvalue()
    assert text.count("\r") == 3 and text.endswith("\x1b[K\n")  # the empty bar, two steps, then the newline
    assert "2/2 100%" in text.split("\r")[-1]


def test_progress_in_a_log_is_plain_lines():
    """Written to a file or pipe, is each step one plain line, without carriage returns or escape codes?"""
    stream = io.StringIO()
    progress = Progress(2, stream=stream)
    progress.step("alice: 90/90 ok")
    progress.step("bob: 20/90 ok")
    progress.close()
    lines = stream.getvalue().splitlines()
    assert [line.split(": ", 1)[1] for line in lines] == ["alice: 90/90 ok", "bob: 20/90 ok"]
    assert lines[0].startswith("1/2 graded (50 %, ")
    assert "\r" not in stream.getvalue() and "\x1b" not in stream.getvalue()
