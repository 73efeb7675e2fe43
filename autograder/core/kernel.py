"""The one function a graded cell calls inside the sandboxed kernel.

An assembled graded cell is the single line ``record(grade_id, student_function)``. What to
record is data the trusted side wrote into the harness folder (``plan.json``): for each graded
cell, the recorder of the assignment's ``recorders`` module, the run it belongs to (cells that
share a run record it once), and its options. The evidence goes to
``$GRASPLAB_EVIDENCE_DIR/<grade_id>.json``, which the runner reads and keeps as soon as the cell
ends.
"""

from __future__ import annotations

import importlib
import json
import os
from pathlib import Path

from autograder.core.recording import Inputs

_DONE: dict[str, dict] = {}


def run_recorder(plan: dict, grade_id: str, fn, inputs: Inputs, done: dict[str, dict], *extra) -> dict:
    """The evidence of ``grade_id`` for the student's ``fn`` (and ``extra`` names), recorded once per run into
    ``done``."""
    cell = plan["cells"][grade_id]
    run = cell.get("run") or grade_id
    if run not in done:
        recorders = importlib.import_module(plan["recorders"])
        done[run] = getattr(recorders, cell["recorder"])(fn, inputs, *extra, **cell.get("options", {}))
    return done[run]


def record(grade_id: str, fn, *extra) -> None:
    """Record the evidence of one graded cell, from the plan and inputs in ``$GRASPLAB_HARNESS_DIR``."""
    base = Path(os.environ["GRASPLAB_HARNESS_DIR"])
    plan = json.loads((base / "plan.json").read_text(encoding="utf-8"))
    evidence = run_recorder(plan, grade_id, fn, Inputs.from_folder(base), _DONE, *extra)
    out = Path(os.environ["GRASPLAB_EVIDENCE_DIR"]) / f"{grade_id}.json"
    out.write_text(json.dumps(evidence), encoding="utf-8")
