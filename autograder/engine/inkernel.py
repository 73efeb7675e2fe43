"""Hidden checks run inside the kernel that runs them: only for debugging the course itself.

Graded runs never come here: ``nbgrader autograde`` and ``python -m autograder grade`` record in
a sandbox and judge outside it (:mod:`autograder.engine.worker`). A hidden test cell of an
instructor notebook calls :func:`check`; in an instructor's own kernel that needs the explicit
flag ``GRASPLAB_IN_KERNEL_CHECKS=1``, and the first check says on stdout that it is on. Without
the flag a check refuses, with a message that says how to grade instead.
"""

from __future__ import annotations

import json
import os

from autograder.core import kernel, registry
from autograder.core.recording import Inputs
from autograder.core.secret import course_secret, student_id

FLAG = "GRASPLAB_IN_KERNEL_CHECKS"
# keyed by (assignment, student, secret) and the student's function itself, which keeps it alive
_RECORDED: dict[tuple[str, str, bytes, object], dict] = {}
_INPUTS: dict[tuple[str, str, bytes], Inputs] = {}
_ANNOUNCED: list[bool] = []


class InKernelChecksOff(RuntimeError):
    """A hidden check was run in a kernel without the debugging flag; the message says what to do instead."""


def enabled() -> bool:
    """Whether hidden checks may run in this kernel."""
    return os.environ.get(FLAG) == "1"


def check(assignment_id: str, grade_id: str, fn) -> None:
    """Record ``fn`` on the hidden cases and judge it here; AssertionError with the judge's message if it fails."""
    if not enabled():
        raise InKernelChecksOff(
            f"hidden test {grade_id} runs in this kernel only when {FLAG}=1 is set, for debugging the course. "
            f"Grade with 'nbgrader autograde {assignment_id}' or 'python -m autograder grade {assignment_id}', "
            "which record in a sandbox and judge outside it.")
    if not _ANNOUNCED:
        _ANNOUNCED.append(True)
        print(f"{FLAG}=1: hidden checks run in this kernel, unsandboxed (for debugging the course only)")
    assignment = registry.get(assignment_id)
    student = student_id()
    cases = assignment.make_cases(student)
    key = (assignment_id, student, course_secret())  # the cases depend on all three
    if key not in _INPUTS:
        files = assignment.kernel_inputs(cases)
        files.update({name: late.make(cases) for name, late in assignment.late_files.items()})
        _INPUTS[key] = Inputs(json.loads(files["cases.json"]), files=files)
    done = _RECORDED.setdefault((*key, fn), {})
    evidence = kernel.run_recorder(assignment.plan(), grade_id, fn, _INPUTS[key], done)
    verdict = assignment.judge(grade_id, cases, evidence)
    if not verdict.passed:
        raise AssertionError(verdict.message)
