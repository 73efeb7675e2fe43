"""Student submissions made from the reference: solved copies, mutants and the demo class.

A submission starts from the student release and fills its solution cells (matched by nbgrader
``grade_id``) with the reference solution, or with an edited copy of it. Each edit must match
the reference text exactly once, so a mutant cannot silently become the reference.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

REPO = Path(__file__).resolve().parent.parent
NOTEBOOK = "lab07_01_basic_grasping.ipynb"
SOURCE = REPO / "notebooks" / "lab07_01" / NOTEBOOK
RELEASE = REPO / "release" / "lab07_01" / NOTEBOOK
CRITERIA = {"pose": 20, "control": 25, "pick": 25, "metrics": 20}


@dataclass(frozen=True)
class Mutant:
    """A submission that differs from the reference by a few text edits.

    Attributes:
        name: a short id, used as the student id.
        description: what the student got wrong.
        loses: criterion -> points this submission must lose there (all others are kept).
        edits: (solution grade_id, old text, new text) applied to the reference cells.
        blank: solution grade_ids left as the release's stub (not attempted).
    """

    name: str
    description: str
    loses: dict[str, float]
    edits: tuple[tuple[str, str, str], ...] = ()
    blank: tuple[str, ...] = field(default=())


MUTANTS = (
    Mutant("wrong_quaternion", "the top grasp points up, not down", {"pose": 7},
           (("pose_solution", "np.array([0.0, 1.0, 0.0, 0.0])  #", "np.array([1.0, 0.0, 0.0, 0.0])  #"),)),
    Mutant("narrow_width", "opens 1 cm narrower than the box", {"pose": 6},
           (("pose_solution", "2.0 * object_size[0] + 0.01", "2.0 * object_size[0] - 0.01"),)),
    Mutant("pregrasp_offset", "the pre-grasp is 5 cm off to the side", {"pose": 7},
           (("pose_solution", "np.array([object_pos[0], object_pos[1], top + gripper_height])",
             "np.array([object_pos[0] + 0.05, object_pos[1], top + gripper_height])"),)),
    Mutant("force_ignored", "close_gripper always squeezes with 20 N", {"control": 7},
           (("control_solution", "offset = force / self.kp_finger", "offset = 20 / self.kp_finger"),)),
    Mutant("move_lies", "move_to_pose returns True without moving", {"control": 10},
           (("control_solution", "        target_pose = np.asarray(target_pose, dtype=float)\n        goal",
             "        return True\n        target_pose = np.asarray(target_pose, dtype=float)\n        goal"),)),
    Mutant("width_doubled", "each finger is sent the whole width", {"control": 8},
           (("control_solution", "half = float(np.clip(target_width / 2.0, 0.0, 0.06))",
             "half = float(np.clip(target_width, 0.0, 0.06))"),)),
    Mutant("never_closes", "the pick forgets to close the jaw", {"pick": 25},
           (("pick_solution", "    controller.close_gripper(force=30)\n", ""),)),
    Mutant("lifts_before_closing", "the pick lifts, then closes", {"pick": 25},
           (("pick_solution", "    controller.close_gripper(force=30)\n", ""),
            ("pick_solution", "    controller.move_to_pose(lift_pose, n_steps=500)\n",
             "    controller.move_to_pose(lift_pose, n_steps=500)\n    controller.close_gripper(force=30)\n"))),
    Mutant("table_counted", "the metrics count the table's contacts too", {"metrics": 20},
           (("metrics_solution", "        if b == gripper_root:\n            gripper_bodies.add(body)",
             "        gripper_bodies.add(body)"),)),
    Mutant("span_wrong", "contact_span measures from the world origin", {"metrics": 5},
           (("metrics_solution", "points.max(axis=0) - points.min(axis=0)", "points.max(axis=0)"),)),
)

DEMO_CLASS = (
    Mutant("alice_perfect", "everything right", {}),
    Mutant("bob_top_grasp_only", "only the top grasp is done", {"control": 25, "pick": 25, "metrics": 20},
           blank=("control_solution", "pick_solution", "metrics_solution", "side_solution")),
    Mutant("carol_never_converges",
           "the handout's P control: kp * error into the position servos, and the wrist never turns",
           {"control": 10},
           (("control_solution", "            self.data.ctrl[self.arm_actuator_ids] = start + s * (goal.q - start)\n",
             "            error = target_pose[:3] - self.data.xpos[self.gripper_body_id]\n"
             "            self.data.ctrl[self.arm_actuator_ids[:3]] = 500 * error\n"),)),
    Mutant("dave_closes_early", "the pick closes the jaw before descending", {"pick": 25},
           (("pick_solution", "    controller.close_gripper(force=30)\n", ""),
            ("pick_solution", "    if not controller.move_to_pose(grasp, n_steps=300):",
             "    controller.close_gripper(force=30)\n    if not controller.move_to_pose(grasp, n_steps=300):"))),
    Mutant("erin_counts_table", "the metrics count the table's contacts too", {"metrics": 20},
           MUTANTS[8].edits),
)


def _cells_by_id(nb) -> dict[str, nbformat.NotebookNode]:
    return {c.metadata["nbgrader"]["grade_id"]: c for c in nb.cells if "nbgrader" in c.metadata}


def apply_edits(source: str, old: str, new: str, where: str) -> str:
    """``source`` with ``old`` replaced by ``new``; ``old`` must occur exactly once."""
    count = source.count(old)
    if count != 1:
        raise ValueError(f"edit for {where} matches {count} times (needs exactly 1): {old!r}")
    return source.replace(old, new)


def make_submission(mutant: Mutant | None = None, *, source: Path = SOURCE,
                    release: Path = RELEASE) -> nbformat.NotebookNode:
    """The ``release`` notebook with its solution cells filled in from ``source`` as ``mutant`` says."""
    release = nbformat.read(release, as_version=4)
    reference = _cells_by_id(nbformat.read(source, as_version=4))
    submission = copy.deepcopy(release)
    for grade_id, cell in _cells_by_id(submission).items():
        if not cell.metadata["nbgrader"].get("solution"):
            continue
        if mutant is not None and grade_id in mutant.blank:
            continue
        source = reference[grade_id].source
        for target, old, new in (mutant.edits if mutant else ()):
            if target == grade_id:
                source = apply_edits(source, old, new, f"{mutant.name}/{grade_id}")
        cell.source = source
    return submission


def write_submission(mutant: Mutant | None, path: Path, **notebooks: Path) -> Path:
    """Write ``make_submission(mutant, **notebooks)`` to ``path`` and return it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(make_submission(mutant, **notebooks), path)
    return path


def expected_scores(mutant: Mutant, criteria: dict[str, int] = CRITERIA) -> dict[str, float]:
    """Per-criterion autograded points that ``mutant`` must earn."""
    return {name: points - mutant.loses.get(name, 0.0) for name, points in criteria.items()}
