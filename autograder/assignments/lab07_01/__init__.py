"""Lab 07-01, Basic Grasping in Simulation: the assignment's declaration.

Content lives beside it: ``reference`` (the solutions), ``cases`` (hidden inputs), ``recorders``
(what the kernel records), ``judges`` (how it is scored), ``mutants`` and ``demo/``.
"""

from __future__ import annotations

import ast
from pathlib import Path

from autograder.assignments.lab07_01 import judges, mutants
from autograder.assignments.lab07_01.cases import make_cases
from autograder.assignments.lab07_01.recorders import CONTROLLER_FILE
from autograder.core.assignment import Assignment, Criterion, GradedCell, LateFile, judged_cell

HERE = Path(__file__).resolve().parent


def controller_source(cases: dict | None = None) -> bytes:
    """The course's GripperController alone, with its imports: what a pick test may hand the student's pick."""
    module = (HERE / "reference.py").read_text(encoding="utf-8")
    node = next(n for n in ast.parse(module).body if isinstance(n, ast.ClassDef) and n.name == "GripperController")
    header = "import mujoco\nimport numpy as np\n\nfrom grasplab.kinematics import arm_targets, quat_angle\n\n\n"
    return (header + ast.get_source_segment(module, node) + "\n").encode()


def _cell(*args, **options) -> GradedCell:
    return judged_cell(judges, *args, **options)


_PICK = {"stage": (CONTROLLER_FILE,), "extra": ("GripperController",)}
CONTROL_CELLS = ("control_reach", "control_width", "control_force")
COURSE_CONTROLLER = LateFile(
    controller_source, unless_passed=CONTROL_CELLS,
    note_staged="Your pick was graded with the course's GripperController, because not every Gripper Control "
                "check passed; nothing that run printed is kept.",
    note_withheld="Your pick was graded with your own GripperController, since every Gripper Control check passed.")

ASSIGNMENT = Assignment(
    id="lab07_01",
    notebook="lab07_01_basic_grasping.ipynb",
    title="Lab 07-01",
    criteria=(
        Criterion("pose", "Grasp Pose Generation", 20),
        Criterion("control", "Gripper Control", 25),
        Criterion("pick", "Pick Execution", 25),
        Criterion("metrics", "Quality Evaluation", 20),
        Criterion("quality", "Code Quality", 10, manual=True),
    ),
    cells=(
        _cell("pose_position", "pre-grasp and grasp positions", "generate_top_grasp", "record_pose", "pose"),
        _cell("pose_orientation", "both poses point straight down", "generate_top_grasp", "record_pose", "pose"),
        _cell("pose_width", "the open jaw clears the box by 5 mm a side", "generate_top_grasp", "record_pose", "pose"),
        _cell("control_reach", "move_to_pose reaches poses and reports truthfully", "GripperController",
              "record_control_reach"),
        _cell("control_width", "set_gripper_width and get_width", "GripperController", "record_control_width"),
        _cell("control_force", "grip force within 10 % of the command", "GripperController", "record_control_force"),
        _cell("pick_lift", "lifts the object 5 cm and says so", "execute_pick", "record_pick", "pick", **_PICK),
        _cell("pick_hold", "still held 1 s later", "execute_pick", "record_pick", "pick", **_PICK),
        _cell("pick_contacts", "held between both fingers", "execute_pick", "record_pick", "pick", **_PICK),
        _cell("pick_table", "fingers never touch the table", "execute_pick", "record_pick", "pick", **_PICK),
        _cell("metrics_contacts", "counts and locates only grasp contacts", "evaluate_grasp_quality",
              "record_metrics", "metrics"),
        _cell("metrics_force", "total_force", "evaluate_grasp_quality", "record_metrics", "metrics"),
        _cell("metrics_span", "contact_span", "evaluate_grasp_quality", "record_metrics", "metrics"),
        _cell("metrics_score", "quality_score", "evaluate_grasp_quality", "record_metrics", "metrics"),
    ),
    package=__name__,
    make_cases=make_cases,
    record_budget_s=65.0,  # about 10x: the slowest honest pick cell of the honest-variation table logs 6.5 s (4 picks)
    late_files={CONTROLLER_FILE: COURSE_CONTROLLER},
    skipped=("scene_render", "pose_render", "control_selfcheck", "pick_selfcheck", "pick_forceplot", "pick_heightplot",
             "pick_animation", "pick_timeline", "metrics_selfcheck", "side_selfcheck", "side_filmstrip",
             "side_compare",
             "handout_controller_run", "handout_squeeze_run", "handout_guess_run", "handout_metric_run", "slip_check",
             "contacts_experiment", "table_experiment"),
    frame_cells=("pose_render", "pick_filmstrip", "side_filmstrip"),
    force_cells=("pick_forceplot",),
    quality_cell="quality_code",
    mutants=mutants.MUTANTS,
    demo_class=mutants.DEMO_CLASS,
    demo_dir=HERE / "demo" / "submissions",
)
