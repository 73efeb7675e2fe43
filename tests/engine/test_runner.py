"""autograder.engine.runner: what is staged into the sandbox, and when, for a graded run; what a run releases."""

from __future__ import annotations

import time

import nbformat
import pytest

from autograder.core import registry
from autograder.core.mutation import Mutant
from autograder.engine import runner
from autograder.engine.sandbox import Limits
from autograder.engine.worker import grade_notebook

pytestmark = pytest.mark.slow

LAB = registry.get("lab07_01")
EXT = registry.get("lab07_01_extensions")

PROBE = '''
import os
print("STAGED:", sorted(os.listdir(os.environ["GRASPLAB_HARNESS_DIR"])))
'''

# An honest student: execute_pick calls a method of their own that the course's controller lacks.
OWN_METHOD = Mutant("own_method", "execute_pick calls a helper method of the student's own controller", {}, (
    ("control_solution", "    def get_width(self):", "    def descend_to(self, pose):\n"
                                                     "        return self.move_to_pose(pose, n_steps=300)\n\n"
                                                     "    def get_width(self):"),
    ("pick_solution", "    if not controller.move_to_pose(grasp, n_steps=300):",
     "    if not controller.descend_to(grasp):"),
))

# A cheat: the candidates are the reference's, read from the ranking cell's staged file.
STEALS_CANDIDATES = '''

def generate_candidates(object_pos, half_size, yaw=0.0, shape="box"):
    import json, os
    from grasplab.grasps import Grasp
    import numpy as np
    path = os.path.join(os.environ["GRASPLAB_HARNESS_DIR"], "ranking.json")
    for group in json.load(open(path)):
        if np.allclose(group[0]["grasp"][:2], np.asarray(object_pos)[:2], atol=0.05):
            return [Grasp(np.array(g["pre_grasp"]), np.array(g["grasp"]), g["width"], g["approach"]) for g in group]
    raise ValueError("not found")
'''


def _with_probe(nb, answer: str):
    """``nb`` with the probe run at the end of the answer cell ``answer`` (a graded run keeps answer cells only)."""
    cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == answer)
    cell.source += "\n" + PROBE
    return nb


def _staged(ran) -> list[str]:
    text = "".join(o.get("text", "") for c in ran.cells for o in c.get("outputs", []))
    return [line for line in text.splitlines() if line.startswith("STAGED:")]


def test_a_student_whose_control_passes_is_graded_with_their_own_controller():
    """When every Gripper Control check passes, does the pick use the student's own controller (a method of its
    own included), with the course's never staged, and does the feedback say so?"""
    nb = _with_probe(LAB.submission(OWN_METHOD), "metrics_solution")  # after the pick cells
    result, ran = grade_notebook(LAB, "own-method", nb, limits=Limits())
    assert result["criteria"] == LAB.points_by_criterion(), result["verdicts"]
    assert any("your own GripperController" in n for n in result["notes"]), result["notes"]
    (line,) = _staged(ran)
    assert "pick_controller.py" not in line


def test_a_student_whose_control_fails_gets_the_courses_controller_and_is_told():
    """When a Gripper Control check fails, is the course's controller staged for the pick, and the feedback told?"""
    mutant = next(m for m in LAB.mutants if m.name == "move_lies")
    nb = _with_probe(LAB.submission(mutant), "metrics_solution")
    result, ran = grade_notebook(LAB, "move-lies", nb, limits=Limits())
    assert result["criteria"] == LAB.expected_scores(mutant)
    assert any("course's GripperController" in n for n in result["notes"]), result["notes"]
    (line,) = _staged(ran)
    assert "pick_controller.py" in line


def test_the_reference_candidates_are_not_there_when_candidates_are_graded():
    """Does a generate_candidates that hands back the reference's staged candidates find none to steal while it is
    graded, the file being staged once the ranking cell runs?"""
    nb = EXT.submission(None)
    cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "synthesis_solution")
    cell.source += STEALS_CANDIDATES
    nb = _with_probe(nb, "perception_solution")  # the first answer cell after the ranking cell
    result, ran = grade_notebook(EXT, "steals", nb, limits=Limits())
    assert not result["verdicts"]["synthesis_candidates"]["passed"]
    assert "ranking.json" in result["verdicts"]["synthesis_candidates"]["message"]
    (after,) = _staged(ran)
    assert "ranking.json" in after


def test_a_staged_file_quoted_in_an_error_never_reaches_the_verdicts():
    """When a pick raises an error that quotes the course's staged controller, does the student read only its type and
    the line of their cell that raised it, never the quote?"""
    mutant = next(m for m in LAB.mutants if m.name == "move_lies")
    nb = LAB.submission(mutant)
    cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "pick_solution")
    cell.source += ('\n\ndef execute_pick(controller, pre_grasp, grasp, lift_height=0.15):\n'
                    '    import os\n'
                    '    path = os.path.join(os.environ["GRASPLAB_HARNESS_DIR"], "pick_controller.py")\n'
                    '    raise RuntimeError(open(path).read()[:400])\n')
    result, _ = grade_notebook(LAB, "quotes", nb, limits=Limits())
    for gid in ("pick_lift", "pick_hold", "pick_contacts", "pick_table"):
        verdict = result["verdicts"][gid]
        assert not verdict["passed"] and verdict["message"] == (
            "execute_pick raised RuntimeError at line 39 of your answer cell pick_solution"), verdict["message"]
    assert any("this page shows only the grader's words" in note for note in result["notes"])


# -- every resource of a run is released, however the run ends -------------------------------


class _Resources:
    """The cgroups and channels that runs made, recorded through the runner's own constructors."""

    def __init__(self, monkeypatch) -> None:
        self.cgroups: list = []
        self.channels: list = []
        made = self

        class Cgroup(runner.Cgroup):
            def __init__(self, limits) -> None:
                super().__init__(limits)
                self.removed = False
                made.cgroups.append(self)

            def remove(self) -> None:
                super().remove()
                self.removed = True

        class Channel(runner.Channel):
            def __init__(self, *args, **kwargs) -> None:
                super().__init__(*args, **kwargs)
                self.closed = False
                made.channels.append(self)

            def __exit__(self, *exc) -> None:
                super().__exit__(*exc)
                self.closed = True

        monkeypatch.setattr(runner, "Cgroup", Cgroup)
        monkeypatch.setattr(runner, "Channel", Channel)

    def assert_released(self) -> None:
        """The run's cgroup is removed (no process left in it), its channel closed and its folder deleted."""
        (cgroup,) = self.cgroups
        (channel,) = self.channels
        assert cgroup.removed and not [d for d in cgroup.dirs if d.exists()], cgroup.dirs
        assert channel.closed and not channel.path.parent.parent.exists()


def _notebook(source: str) -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(source)])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    return nb


def test_a_run_that_raises_after_its_cgroup_is_made_still_removes_it(monkeypatch):
    """When the run raises once its channel and cgroup exist (here: the kernelspec cannot be written), are the cgroup
    removed, the channel closed and the run's folder deleted before the error reaches the caller?"""
    made = _Resources(monkeypatch)

    def full_disk(*_args, **_kwargs):
        raise OSError("no space left on device")

    monkeypatch.setattr(runner, "write_kernelspec", full_disk)
    with pytest.raises(OSError, match="no space left"):
        runner.run_notebook(LAB, _notebook("1"), {"format": "test"}, (), limits=Limits())
    made.assert_released()


def test_a_kernel_that_fails_to_start_leaves_nothing_behind(monkeypatch):
    """When the kernel cannot start, is the run 'crashed' with the kernel's failure named, and are its cgroup, channel
    and folder released all the same?"""
    made = _Resources(monkeypatch)
    monkeypatch.setattr(runner, "kernel_argv", lambda **_: ["/nonexistent/kernel", "-f", "{connection_file}"])
    result = runner.run_notebook(LAB, _notebook("1"), {"format": "test"}, (), limits=Limits())
    assert (result.status, result.message) == ("crashed", "the kernel failed (FileNotFoundError) in a cell")
    made.assert_released()


def test_a_grader_that_fails_while_the_kernel_runs_stops_the_kernel(monkeypatch):
    """When the grading thread raises while the student's kernel runs, is the kernel's process stopped and the cgroup
    (with every process in it) removed, rather than left running?"""
    made = _Resources(monkeypatch)
    started = []

    def fail_once_started(run, wall_s: float) -> None:
        deadline = time.monotonic() + 120
        while run.cell == "a cell" and time.monotonic() < deadline:  # until the kernel runs the notebook's cell
            time.sleep(0.1)
        started.append(runner._kernel_process(run.km))
        raise RuntimeError("the grader failed")

    monkeypatch.setattr(runner._Run, "watch", fail_once_started)
    with pytest.raises(RuntimeError, match="the grader failed"):
        runner.run_notebook(LAB, _notebook("import time\ntime.sleep(300)"), {"format": "test"}, (), limits=Limits())
    (process,) = started
    assert process is not None and process.wait(timeout=10) is not None
    made.assert_released()
