"""benchmarks/bench.py in its reduced mode: it runs, and its JSON holds every key with sane values.

The speed goals themselves are not tested here (they depend on the machine); they come from a
full run, reported with min, median and max.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from helpers import REPO

pytestmark = [pytest.mark.slow, pytest.mark.timeout(1500)]  # the bench itself is bounded at 1200 s below

KEYS = {
    "pick": {"raw_step_us", "trial_us_per_step", "overhead_ratio"},
    "render": {"osmesa_ms_per_frame_640x480", "egl_ms_per_frame_640x480"},
    "grading": {"plain_nbgrader_s_per_submission", "sandboxed_nbgrader_s_per_submission", "ours_s_per_submission",
                "speedup", "speedup_vs_sandboxed_nbgrader", "identical_scores", "dask_s_per_submission",
                "dask_overhead", "physics_ratio"},
    "grading_extensions": {"plain_nbgrader_s_per_submission", "sandboxed_nbgrader_s_per_submission",
                           "ours_s_per_submission", "speedup", "speedup_vs_sandboxed_nbgrader", "identical_scores",
                           "physics_ratio"},
    "sweep": {"trials", "trials_per_s"},
    "notebook": {"reference_exec_s", "import_s"},
}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    proc = subprocess.run([sys.executable, "benchmarks/bench.py", "--quick", "--out", str(out)], cwd=REPO,
                          capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(out.read_text()), proc.stdout


def test_every_key_is_there(report):
    """Does the JSON hold every section and key the benchmark promises?"""
    data, _ = report
    for section, keys in KEYS.items():
        assert keys <= set(data[section]), (section, keys - set(data[section]))


def test_values_are_sane(report):
    """Are the numbers positive, the ratios consistent with their parts, and the scores identical?"""
    data, table = report
    pick = data["pick"]
    assert pick["raw_step_us"] > 0 and pick["trial_us_per_step"] > 0
    assert pick["overhead_ratio"] == pytest.approx(pick["trial_us_per_step"] / pick["raw_step_us"], rel=1e-9)
    assert pick["handout_loop_ratio"] > 1.0, "one Python iteration per step cannot beat steps run in C"
    render = data["render"]
    assert render["osmesa_ms_per_frame_640x480"] > 0
    assert render["egl_ms_per_frame_640x480"] is None or render["egl_ms_per_frame_640x480"] > 0
    for section in ("grading", "grading_extensions"):
        grading = data[section]
        assert grading["identical_scores"] is True and grading["submissions"] == 1, section
        assert grading["plain_nbgrader_in_kernel"] is True, "the baseline must be nbgrader's own in-kernel execution"
        assert grading["sandboxed_nbgrader_in_kernel"] is False, "nbgrader autograde should grade in the sandbox"
        assert grading["speedup"] == pytest.approx(
            grading["plain_nbgrader_s_per_submission"] / grading["ours_s_per_submission"], rel=1e-9)
        assert grading["speedup_vs_sandboxed_nbgrader"] == pytest.approx(
            grading["sandboxed_nbgrader_s_per_submission"] / grading["ours_s_per_submission"], rel=1e-9)
        assert math.isfinite(grading["physics_ratio"]) and grading["physics_ratio"] > 0, section
        assert grading["physics_ratio"] == pytest.approx(
            grading["ours_s_per_submission"] / grading["raw_physics_s_per_submission"], rel=1e-9)
        assert grading["logged_steps_per_submission"] > 0 and grading["replayed_steps_per_submission"] > 0, section
    sweep = data["sweep"]
    assert sweep["trials"] == 8 and sweep["trials_per_s"] > 0 and sweep["success_rate"] >= 0.75
    notebook = data["notebook"]
    assert notebook["reference_exec_s"] > notebook["import_s"] > 0 and notebook["frames"] >= 4
    assert "grading.speedup " in table and "grading.speedup_vs_sandboxed_nbgrader " in table
    assert data["grading"]["dask_overhead"] == pytest.approx(
        data["grading"]["dask_s_per_submission"] / data["grading"]["ours_s_per_submission"], rel=1e-9)
    assert "grading.dask_overhead " in table
    assert "grading_extensions.speedup " in table
    assert "grading.physics_ratio " in table and "grading_extensions.physics_ratio " in table
    assert "written to" in table
