"""autograder.engine.channel: which records the grader accepts from a sandbox, and which it refuses.

Each test starts a small "kernel" process (the channel's root, as in an unsandboxed run) that
forks a sender; the sender uses the kernel side's own functions (``autograder.core.kernel``) to
stop the others and hand a record over, or breaks one rule on purpose.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from autograder.engine.channel import MAX_RECORD_BYTES, Channel
from helpers import REPO

KERNEL = textwrap.dedent('''
    import json, os, signal, sys, threading, time
    from autograder.core import kernel
    path, mode = sys.argv[1], sys.argv[2]
    sys.stdin.readline()  # the test attaches the channel first
    run = "other" if mode == "wrong_run" else "pick"
    pid = os.fork()
    if pid == 0:
        stopped = [] if mode == "awake" else kernel._stop_others(False)
        if mode == "threads":
            threading.Thread(target=threading.Event().wait, daemon=True).start()  # alive until the exit
        evidence = {"marker": mode} if mode != "huge" else {"x": "y" * (@MAX@ + 10)}
        frame = json.dumps({"run": run, "evidence": evidence}).encode()
        try:
            accepted = kernel._send(path, frame)
        except OSError:
            accepted = False
        for p in stopped:
            os.kill(p, signal.SIGCONT)
        os.write(1, b"accepted\\n" if accepted else b"refused\\n")
        os._exit(0)
    os.waitpid(pid, 0)
''').replace("@MAX@", str(MAX_RECORD_BYTES))


def _send(tmp_path, mode: str, *, window: set[str] | None = None, attach_to_sender: bool = True,
          channel: Channel | None = None) -> tuple[str, Channel]:
    """Run one sender in ``mode``; its answer ('accepted' or 'refused') and the channel."""
    channel = channel or Channel(tmp_path / "records", sandboxed=False)
    proc = subprocess.Popen([sys.executable, "-c", KERNEL, str(channel.path), mode], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, cwd=REPO)  # -c imports autograder from the cwd
    stranger = None if attach_to_sender else subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
    channel.attach(proc.pid if stranger is None else stranger.pid)
    channel.open({"pick"} if window is None else window)
    try:
        out, _ = proc.communicate("go\n", timeout=600)  # a bound for a hang: a loaded machine takes seconds
    finally:
        if stranger is not None:
            stranger.kill()
            stranger.wait()
    channel.close()
    return out.strip(), channel


@pytest.fixture
def channel(tmp_path):
    with Channel(tmp_path / "records", sandboxed=False) as chan:
        yield chan


def test_a_sender_alone_awake_is_accepted(tmp_path, channel):
    """Is the record of a one-thread child that stopped the rest of the kernel accepted and sealed?"""
    answer, _ = _send(tmp_path, "alone", channel=channel)
    assert answer == "accepted"
    assert channel.sealed == {"pick": {"marker": "alone"}}


def test_a_sender_while_the_kernel_is_awake_is_refused(tmp_path, channel):
    """Is a record sent while another process of the kernel runs (a thread's race, say) refused?"""
    answer, _ = _send(tmp_path, "awake", channel=channel)
    assert answer == "refused" and channel.sealed == {}
    assert any("awake" in why for why in channel.refused)


def test_a_sender_with_other_threads_is_refused(tmp_path, channel):
    """Is a record refused when the sending process itself has another thread running?"""
    answer, _ = _send(tmp_path, "threads", channel=channel)
    assert answer == "refused" and channel.sealed == {}
    assert any("other threads" in why for why in channel.refused)


def test_a_record_outside_its_cells_window_is_refused(tmp_path, channel):
    """Is a record refused when no cell of its run is running (before or after the graded cell)?"""
    answer, _ = _send(tmp_path, "alone", window=set(), channel=channel)
    assert answer == "refused" and channel.sealed == {}
    answer, _ = _send(tmp_path, "wrong_run", channel=channel)
    assert answer == "refused" and channel.sealed == {}


def test_a_sealed_run_is_never_replaced(tmp_path, channel):
    """Once a run is sealed, is a second record of it refused and the first one kept?"""
    _send(tmp_path, "alone", channel=channel)
    answer, _ = _send(tmp_path, "second", channel=channel)
    assert answer == "refused"
    assert channel.sealed == {"pick": {"marker": "alone"}}


def test_a_process_outside_the_sandbox_is_refused(tmp_path, channel):
    """Is a record refused from a process that is not below the kernel the channel belongs to?"""
    answer, _ = _send(tmp_path, "alone", attach_to_sender=False, channel=channel)
    assert answer == "refused" and channel.sealed == {}
    assert any("not one of the sandbox's" in why for why in channel.refused)


def test_an_oversized_record_is_refused(tmp_path, channel):
    """Is a record over the size limit refused without being kept?"""
    answer, _ = _send(tmp_path, "huge", channel=channel)
    assert answer == "refused" and channel.sealed == {}


def test_waking_resumes_what_a_refused_sender_stopped(tmp_path, channel):
    """When the grader wakes the sandbox (as it does before refusing a record), are stopped processes running
    again?"""
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
    try:
        channel.attach(proc.pid)
        os.kill(proc.pid, signal.SIGSTOP)
        assert _state_becomes(proc.pid, {"T"}), "SIGSTOP did not stop the process"
        channel.wake()
        assert _state_becomes(proc.pid, {"S", "R"}), f"the process is still {_state(proc.pid)!r} after the wake"
    finally:
        proc.kill()
        proc.wait()


def _state(pid: int) -> str:
    """The process's state letter from /proc: 'R', 'S', 'T' (stopped), ..."""
    with open(f"/proc/{pid}/stat") as f:
        return f.read().rsplit(")", 1)[1].split()[0]


def _state_becomes(pid: int, states: set[str], timeout: float = 60.0) -> bool:
    """Does the process reach one of ``states`` within ``timeout`` s (a bound for a hang on a loaded machine)?"""
    deadline = time.monotonic() + timeout
    while _state(pid) not in states:
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True
