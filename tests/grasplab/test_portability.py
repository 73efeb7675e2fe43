"""The students' own tools (python -m grasplab validate/export) and the rendering setup run on Windows too."""

from __future__ import annotations

import ast

import pytest

from helpers import REPO

STUDENT_TOOLS = ("__main__.py", "validate.py", "export.py", "_gl.py", "viewer.py", "timeline.py")
POSIX_MODULES = {"fcntl", "resource", "pwd", "grp", "termios", "pty", "tty", "posix"}
POSIX_CALLS = {"fork", "forkpty", "killpg", "setsid", "setpgrp", "getuid", "geteuid", "getpgid", "nice",
               "SIGKILL", "SIGHUP", "SIGQUIT", "SIGALRM", "alarm", "symlink", "chown", "uname"}
POSIX_KEYWORDS = {"preexec_fn", "start_new_session", "pass_fds"}


def _posix_only(path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom):
            names = [a.name for a in node.names] + ([node.module] if isinstance(node, ast.ImportFrom) else [])
            found += [f"import {n}" for n in names if n and n.split(".")[0] in POSIX_MODULES]
        elif isinstance(node, ast.Attribute) and node.attr in POSIX_CALLS:
            found.append(f"{ast.unparse(node)} (line {node.lineno})")
        elif isinstance(node, ast.keyword) and node.arg in POSIX_KEYWORDS:
            found.append(f"{node.arg}= (line {node.value.lineno})")
        elif isinstance(node, ast.Constant) and str(node.value).startswith(("/tmp", "/bin/")):
            found.append(f"{node.value!r} (line {node.lineno})")
    return found


@pytest.mark.parametrize("name", STUDENT_TOOLS)
def test_student_tools_use_no_posix_only_calls(name):
    """Does each module a student's tools run use only calls that exist on Windows too (no fork, process
    groups, POSIX signals or Unix-only paths)?"""
    assert _posix_only(REPO / "source" / "grasplab" / name) == []


def test_the_check_sees_posix_calls(tmp_path):
    """Would the check notice a fork, a POSIX signal, a new session and a /tmp path?"""
    probe = tmp_path / "probe.py"
    probe.write_text("import os, signal, subprocess, fcntl\nos.fork()\nos.kill(1, signal.SIGKILL)\n"
                     "subprocess.Popen(['x'], start_new_session=True)\nopen('/tmp/x')\n", encoding="utf-8")
    assert len(_posix_only(probe)) == 5
