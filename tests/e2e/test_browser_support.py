"""The browser tests' own machinery, without a browser: the missing-Chromium message, waits, teardown, prompts."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import pytest

import browser_support
from browser_support import BrowserMissing, Timeout, descendants, require_chromium, stop_process, wait_for


def test_missing_chromium_names_the_setup_script(monkeypatch, tmp_path):
    """Without Debian's Chromium, does the check fail with a message that says to run scripts/setup.sh?"""
    monkeypatch.setattr(browser_support, "CHROMIUM", tmp_path / "no-chromium")
    with pytest.raises(BrowserMissing, match="run scripts/setup.sh") as caught:
        require_chromium()
    assert str(tmp_path / "no-chromium") in str(caught.value)


def test_wait_for_returns_the_value_or_names_what_it_waited_for():
    """Does wait_for hand back the first truthy value, and on timeout say what never happened?"""
    calls = iter([None, 0, "ready"])
    assert wait_for(lambda: next(calls), timeout=5, what="x", poll=0.01) == "ready"
    with pytest.raises(Timeout, match="the page to say hello"):
        wait_for(lambda: None, timeout=0.05, what="the page to say hello", poll=0.01)


def test_stop_process_leaves_no_child_behind():
    """Does stopping a process also end the children it started, even ones that ignore SIGTERM?"""
    script = "trap '' TERM; sleep 300 & sleep 300 & wait"
    proc = subprocess.Popen(["sh", "-c", script], start_new_session=True)
    children = wait_for(lambda: len(descendants(proc.pid)) == 2 and descendants(proc.pid), timeout=10,
                        what="both sleeps to start")
    stop_process(proc, grace=0.5)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(pid) for pid in children):
        time.sleep(0.05)
    assert proc.poll() is not None and not [pid for pid in children if _alive(pid)]


def _alive(pid: int) -> bool:
    """Is ``pid`` a running process (not gone, not a zombie waiting for its parent)?"""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_a_warning_on_stderr_is_not_an_exception():
    """Does a cell count as having raised only for an exception's last line, not for a warning on stderr?"""
    from lab_page import CellState

    warned = CellState(True, "[3]:", 0, ("/x.py:1: UserWarning: careful\n  warn()",), "")
    raised = CellState(True, "[4]:", 0, ("----\nNotImplementedError      Traceback\n\nNotImplementedError: ",), "")
    assert not warned.raised and raised.raised
    assert (warned.count, CellState(True, "[*]:", 0, (), "").count, CellState(True, "[ ]:", 0, (), "").count) == \
        (3, None, None)
