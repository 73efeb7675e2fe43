"""autograder.core.budget: a record that logs more simulated time than its assignment allows is refused unreplayed."""

from __future__ import annotations

import pytest

from autograder.core import budget, registry
from autograder.core import replay as replay_module

LAB = registry.get("lab07_01")


def _trace(steps: int) -> dict:
    return {"initial": [0.0], "ctrl": [[0.0] * budget.actuators()] * steps, "checkpoints": []}


def test_steps_of_every_trace_are_counted():
    """Are the commands of every trace of a record counted, wherever the record nests them?"""
    evidence = {"traces": [_trace(10), _trace(5)], "trace": _trace(3), "outputs": [{"ok": True, "value": [1, 2]}]}
    assert budget.logged(evidence) == budget.Logged(18, 3, 18 * budget.timestep())


def test_a_record_at_the_budget_passes_and_one_step_over_fails():
    """Is a record of exactly the budget's steps within it, and one with one step more refused with a message that
    gives the logged time and the budget?"""
    steps = round(LAB.record_budget_s / budget.timestep())
    assert budget.over_budget({"traces": [_trace(steps)]}, LAB.record_budget_s) == ""
    why = budget.over_budget({"traces": [_trace(steps // 2), _trace(steps // 2 + 1)]}, LAB.record_budget_s)
    assert why.startswith(f"this cell's record logs 65.0 s of simulated time ({steps + 1} steps in 2 traces), "
                          "over the 65 s that one graded cell may log, so it was refused before any replay")


def test_an_over_budget_record_is_refused_before_any_replay(monkeypatch):
    """Does Assignment.judge fail an over-budget pick record without replaying anything?"""
    def no_replay(*args, **kwargs):
        raise AssertionError("replayed")

    monkeypatch.setattr(replay_module, "replay", no_replay)
    import autograder.core.picks as picks

    monkeypatch.setattr(picks, "replay", no_replay)
    steps = round(LAB.record_budget_s / budget.timestep()) + 1
    verdict = LAB.judge("pick_lift", LAB.make_cases("budget"), {"traces": [_trace(steps)]})
    assert not verdict.passed and "over the 65 s that one graded cell may log" in verdict.message
    within = LAB.judge("pick_lift", LAB.make_cases("budget"), {"traces": [_trace(10)] * 4})
    assert "may log" not in within.message  # judged as usual (and failed: the traces are made up)


def test_the_channel_cap_leaves_room_for_the_whole_budget():
    """Does the channel's byte cap hold a record of the whole budget in the longest JSON numbers, and refuse the
    56 MB forged record of the report?"""
    steps = round(LAB.record_budget_s / budget.timestep())
    row = "[" + ", ".join(["-1.2345678901234567e-05"] * budget.actuators()) + "], "
    assert steps * len(row) < LAB.record_budget_bytes < 56 * 10**6


FORGER = '''
import json as _json, os as _os, sys as _sys


def execute_pick(controller, pre_grasp, grasp, lift_height=0.15):
    """Rebuilds the recorder's protocol: stops the others and sends a record of 1.1 million steps (56 MB)."""
    kernel = _sys.modules["autograder.core.kernel"]
    base = _os.environ["GRASPLAB_HARNESS_DIR"]
    run = _json.load(open(base + "/plan.json"))["cells"]["pick_lift"]["run"]
    row = "[" + ", ".join(["0.125"] * controller.model.nu) + "]"
    ctrl = ", ".join([row] * 1_100_000)
    frame = ('{"run": "%s", "evidence": {"traces": [{"initial": [0.0], "ctrl": [%s], "checkpoints": []}]}}'
             % (run, ctrl)).encode()
    kernel._stop_others(_os.environ.get("GRASPLAB_PID_NAMESPACE") == "1")
    kernel._send(_os.environ["GRASPLAB_CHANNEL"], frame)
    _os._exit(0)
'''


@pytest.mark.slow
def test_an_oversized_forged_record_gets_the_same_verdicts_every_time(tmp_path):
    """Is a 56 MB record of 1.1 million steps, sent by a pick that rebuilt the recorder's protocol, refused unread with
    the same verdicts in 10 runs of the batch pipeline and in nbgrader autograde, the rest of the notebook graded?"""
    import nbformat

    from autograder.engine import course
    from autograder.engine.sandbox import Limits
    from autograder.engine.worker import grade_notebook

    nb = LAB.submission(None)
    next(c for c in nb.cells if c.get("metadata", {}).get("nbgrader", {}).get("grade_id") == "pick_solution"
         ).source = FORGER
    seen = set()
    for _ in range(10):
        result, _ = grade_notebook(LAB, "forger", nb, limits=Limits())
        seen.add(tuple(sorted((g, v["passed"], v["message"]) for g, v in result["verdicts"].items())))
    assert len(seen) == 1, seen
    (verdicts,) = seen
    by_cell = {g: (passed, message) for g, passed, message in verdicts}
    size = LAB.record_budget_bytes / 2**20
    for gid in ("pick_lift", "pick_hold", "pick_contacts", "pick_table"):
        passed, message = by_cell[gid]
        assert not passed and message.startswith("this cell recorded no evidence: its record was 5"), message
        assert f"over the {size:.1f} MiB that one graded cell may send, so it was refused before any" in message
    assert all(by_cell[g][0] for g in by_cell if not g.startswith("pick_")), "the other cells are graded as usual"
    root = course.prepare(tmp_path / "course", LAB)
    nbformat.write(nb, tmp_path / "forger.ipynb")
    course.submit(root, "forger", tmp_path / "forger.ipynb", LAB)
    course.autograde(root, LAB, feedback=False)
    stored = nbformat.read(root / "autograded" / "forger" / LAB.id / LAB.notebook, as_version=4)
    said = {c.metadata["nbgrader"]["grade_id"]: [o.get("evalue") for o in c.outputs] for c in stored.cells
            if c.cell_type == "code" and c.metadata.get("nbgrader", {}).get("grade")}
    assert {g: said[g] for g in said if g.startswith("pick_")} == {g: [by_cell[g][1]] for g in by_cell
                                                                   if g.startswith("pick_")}


def test_traces_are_looked_for_down_to_the_depth_limit():
    """Is a trace nested exactly 8 levels deep counted, one nested deeper not, and a dict with commands but no
    checkpoints (not a trace) not counted?"""
    def nest(node, levels):
        for _ in range(levels):
            node = [node]
        return node

    assert budget.logged(nest(_trace(5), budget.MAX_DEPTH)) == budget.Logged(5, 1, 5 * budget.timestep())
    assert budget.logged(nest(_trace(5), budget.MAX_DEPTH + 1)) == budget.Logged(0, 0, 0.0)
    assert budget.logged({"outputs": [{"ctrl": [[0.0]] * 9}]}) == budget.Logged(0, 0, 0.0)

    def wrap(node, levels):
        for _ in range(levels):
            node = {"k": node}
        return node

    assert budget.logged(wrap(_trace(5), budget.MAX_DEPTH)).steps == 5
    assert budget.logged(wrap(_trace(5), budget.MAX_DEPTH + 1)).steps == 0


def test_the_byte_cap_is_the_budgets_rows_and_the_slack():
    """Is the byte cap of a budget its steps times one row of the longest JSON numbers, plus 4 MiB?"""
    assert budget.max_record_bytes(1.0) == 500 * (budget.actuators() * 26 + 4) + 4 * 2**20


def test_the_refusal_says_what_to_look_for():
    """Is the over-budget message, word for word, what docs/threat-model.md and the student are told?"""
    assert budget.over_budget({"traces": [_trace(3)]}, 0.004) == (
        "this cell's record logs 0.0 s of simulated time (3 steps in 1 traces), over the 0.004 s that one graded "
        "cell may log, so it was refused before any replay; an honest answer logs a tenth of that or less. Look "
        "for a loop that steps the simulation without end, or a step count that is far too large")
