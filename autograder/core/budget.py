"""The simulated time a graded call may log: checked before anything is replayed.

Replaying costs the grader about as much as the student's own simulation did, so a record that
logs far more than any honest answer (a forged record of a million steps, say) would cost minutes
of a worker's time before it scored 0. Each assignment declares how much simulated time one graded
cell's record may log (``Assignment.record_budget_s``, about 10 times its slowest honest answer);
a record over it is refused before any replay, with a message that says so, the same way every time.
"""

from __future__ import annotations

from functools import cache
from typing import NamedTuple

from grasplab.scene import load_scene

MAX_DEPTH = 8  # how deep in a record traces are looked for (evidence nests them at depth 2 or 3)


class Logged(NamedTuple):
    """What a record logged: ``steps`` simulation steps in ``traces`` traces, ``seconds`` of simulated time."""

    steps: int
    traces: int
    seconds: float


@cache
def _model():
    return load_scene()[0]


def timestep() -> float:
    """The scene's timestep, s (every case of every assignment steps at it)."""
    return float(_model().opt.timestep)


def _count(node, depth: int) -> tuple[int, int]:
    if depth > MAX_DEPTH:
        return 0, 0
    if isinstance(node, dict):
        if isinstance(node.get("ctrl"), list) and "checkpoints" in node:
            return len(node["ctrl"]), 1
        found = [_count(v, depth + 1) for v in node.values()]
    elif isinstance(node, list):
        found = [_count(v, depth + 1) for v in node if isinstance(v, (dict, list))]
    else:
        return 0, 0
    return sum(f[0] for f in found), sum(f[1] for f in found)


def actuators() -> int:
    """The scene's number of actuators (the length of one logged row of commands)."""
    return int(_model().nu)


ROW_BYTES = 26  # the most one logged command takes in JSON: '-1.2345678901234567e-05, '
SLACK_BYTES = 4 * 2**20  # checkpoints, call records and outputs beside the commands


def max_record_bytes(budget_s: float) -> int:
    """The largest record (bytes of JSON) that can hold ``budget_s`` s of commands: larger ones are refused unread."""
    return int(round(budget_s / timestep())) * (actuators() * ROW_BYTES + 4) + SLACK_BYTES


def logged(evidence) -> Logged:
    """The steps and simulated time that the traces of ``evidence`` (one graded cell's record) logged."""
    steps, traces = _count(evidence, 0)
    return Logged(steps, traces, steps * timestep())


def over_budget(evidence, budget_s: float) -> str:
    """'' if ``evidence`` logs at most ``budget_s`` s of simulated time, else the message the student sees."""
    spent = logged(evidence)
    if spent.seconds <= budget_s:
        return ""
    return (f"this cell's record logs {spent.seconds:.1f} s of simulated time ({spent.steps} steps in "
            f"{spent.traces} traces), over the {budget_s:g} s that one graded cell may log, so it was refused "
            "before any replay; an honest answer logs a tenth of that or less. Look for a loop that steps "
            "the simulation without end, or a step count that is far too large")
