"""Wrong submissions of Lab 07-01, each a plausible mistake that must lose exactly its criterion's points,
and the bundled demo class."""

from __future__ import annotations

from autograder.core.mutation import Mutant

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
