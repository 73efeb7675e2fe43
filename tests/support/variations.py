"""The honest but unusual notebooks: each the reference handed in another way, built from
``ASSIGNMENT.submission(None)`` and written and read back as a file would be.

Graded end to end in ``tests/e2e/test_honest_variations.py``; what assembly makes of them is checked in
``tests/engine/test_assemble.py``.
"""

from __future__ import annotations

import ast
import copy
import textwrap

import nbformat

from autograder.core import registry

LAB = registry.get("lab07_01")
EXT = registry.get("lab07_01_extensions")


def gid_of(cell) -> str | None:
    """The nbgrader grade id of ``cell``, None without one."""
    return cell.get("metadata", {}).get("nbgrader", {}).get("grade_id")


def index_of(nb, gid: str) -> int:
    """The index of the (first) cell of ``nb`` with the grade id ``gid``."""
    return next(k for k, c in enumerate(nb.cells) if gid_of(c) == gid)


def replaced(text: str, old: str, new: str) -> str:
    """``text`` with ``old`` replaced by ``new``; ``old`` must be there (a variation must not silently not vary)."""
    assert old in text, old
    return text.replace(old, new)


def added(source: str) -> nbformat.NotebookNode:
    """A code cell the student added in JupyterLab: no nbgrader metadata, an id of its own."""
    return nbformat.v4.new_code_cell(source)


def file_round_trip(nb) -> nbformat.NotebookNode:
    """``nb`` as written to disk and read back (it must be a valid notebook of its own nbformat)."""
    return nbformat.reads(nbformat.writes(nb), as_version=4)


def strip_like_colab(nb) -> nbformat.NotebookNode:
    """Every cell's nbgrader metadata and cell id gone, as after a round trip through Google Colab."""
    nb.nbformat_minor = 0
    nb.metadata = {"colab": {"provenance": []}, "kernelspec": {"name": "python3", "display_name": "Python 3"},
                   "language_info": {"name": "python"}}
    for k, cell in enumerate(nb.cells):
        cell.pop("id", None)
        cell.metadata = {"id": f"c0lab{k:03d}"}
    return nb


# -- the variations --------------------------------------------------------------------------------

LIFT_OLD = "    lift_pose = np.array(grasp, dtype=float)\n    lift_pose[2] += lift_height\n"
LIFT_HELPER = '''def lift_target(grasp, lift_height):
    """The grasp pose raised by lift_height m."""
    pose = np.array(grasp, dtype=float)
    pose[2] += lift_height
    return pose
'''


def helper_cell(nb):
    """The pick calls a helper function defined in a cell of its own, between the control tests and Step 4."""
    pick = nb.cells[index_of(nb, "pick_solution")]
    pick.source = replaced(pick.source, LIFT_OLD, "    lift_pose = lift_target(grasp, lift_height)\n")
    nb.cells.insert(index_of(nb, "control_force") + 1, added(LIFT_HELPER))
    return nb


def import_cell(nb):
    """The metrics use a name imported in a cell of its own, right after the course's imports."""
    metrics = nb.cells[index_of(nb, "metrics_solution")]
    metrics.source = replaced(metrics.source, "np.linalg.norm(", "norm(")
    nb.cells.insert(index_of(nb, "setup_imports") + 1, added("from numpy.linalg import norm\n"))
    return nb


def split_answer(nb):
    """The controller's last method is written in the next cell, an added one, and attached to the class."""
    control = nb.cells[index_of(nb, "control_solution")]
    tree = ast.parse(control.source)
    method = next(n for n in tree.body[0].body if isinstance(n, ast.FunctionDef) and n.name == "move_to_pose")
    lines = control.source.split("\n")
    start = method.lineno - 1 - len(method.decorator_list)
    body = "\n".join(lines[start:method.end_lineno])
    control.source = "\n".join(lines[:start] + lines[method.end_lineno:]).rstrip() + "\n"
    second = textwrap.dedent(body) + "\n\n\nGripperController.move_to_pose = move_to_pose\n"
    nb.cells.insert(index_of(nb, "control_solution") + 1, added(second))
    return nb


def split_by_command(nb):
    """As ``split_answer``, but split with JupyterLab's split-cell command: both halves keep the answer's metadata."""
    nb = split_answer(nb)
    k = index_of(nb, "control_solution")
    nb.cells[k + 1].metadata = copy.deepcopy(nb.cells[k].metadata)
    return nb


def colab(nb):
    """Saved by Google Colab: all nbgrader metadata gone, cell ids gone (nbformat 4.0)."""
    return strip_like_colab(nb)


def recreated_cell(nb):
    """The pick's answer cell was re-created by hand: the same code in a new cell without metadata."""
    k = index_of(nb, "pick_solution")
    nb.cells[k] = added(nb.cells[k].source)
    return nb


def broken_then_fixed(nb):
    """A broken first attempt at the poses (width 1 cm too narrow), with the corrected copy pasted below it."""
    k = index_of(nb, "pose_solution")
    fixed = copy.deepcopy(nb.cells[k])
    fixed["id"] = "pasted-copy"
    nb.cells[k].source = replaced(nb.cells[k].source, "2.0 * object_size[0] + 0.01", "2.0 * object_size[0] - 0.01")
    nb.cells.insert(k + 1, fixed)
    return nb


def jupyterlab3(nb):
    """Saved by JupyterLab 3: nbformat 4.4, so no cell ids."""
    nb.nbformat_minor = 4
    for cell in nb.cells:
        cell.pop("id", None)
    return nb


def jupyterlab4(nb):
    """Saved by JupyterLab 4: nbformat 4.5 with the release's cell ids (the default)."""
    assert (nb.nbformat, nb.nbformat_minor) == (4, 5) and all(c.get("id") for c in nb.cells)
    return nb


def vscode(nb):
    """Saved by VS Code after a run: metadata.vscode, execution counts and outputs on every code cell."""
    nb.metadata["vscode"] = {"interpreter": {"hash": "0123456789abcdef"}}
    count = 0
    for cell in nb.cells:
        cell.metadata["vscode"] = {"languageId": "python" if cell.cell_type == "code" else "markdown"}
        if cell.cell_type == "code":
            count += 1
            cell.execution_count = count
            cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text=f"ran {count}\n")]
    return nb


def ext_helper_cell(nb):
    """The perception's helper function is moved out of its answer cell into a cell of its own, just above it."""
    k = index_of(nb, "perception_solution")
    answer = nb.cells[k]
    tree = ast.parse(answer.source)
    helper = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "min_area_rectangle")
    lines = answer.source.split("\n")
    answer.source = "\n".join(lines[:helper.lineno - 1] + lines[helper.end_lineno:])
    nb.cells.insert(k, added("\n".join(lines[helper.lineno - 1:helper.end_lineno]) + "\n"))
    return nb


VARIATIONS = {  # kind -> (assignment, how the reference is handed in)
    "helper_cell": (LAB, helper_cell),
    "import_cell": (LAB, import_cell),
    "split_answer": (LAB, split_answer),
    "split_by_command": (LAB, split_by_command),
    "colab": (LAB, colab),
    "recreated_cell": (LAB, recreated_cell),
    "broken_then_fixed": (LAB, broken_then_fixed),
    "jupyterlab3": (LAB, jupyterlab3),
    "jupyterlab4": (LAB, jupyterlab4),
    "vscode": (LAB, vscode),
    "ext_colab": (EXT, colab),
    "ext_helper_cell": (EXT, ext_helper_cell),
}


# -- honest but unusual answers: the reference's answer cells rewritten, as correct as before --------


def replaced_once(text: str, old: str, new: str) -> str:
    """``text`` with ``old`` replaced by ``new``; ``old`` must be there exactly once (an edit must hit its mark)."""
    assert text.count(old) == 1, (text.count(old), old)
    return text.replace(old, new)


def edit(nb, gid: str, old: str, new: str) -> None:
    """Rewrite the answer cell ``gid`` of ``nb``: its one ``old`` becomes ``new``."""
    cell = nb.cells[index_of(nb, gid)]
    cell.source = replaced_once(cell.source, old, new)


POSE_RETURN = "    return pre_grasp_pose, grasp_pose, float(gripper_width)\n"
QUAT_DOWN = "    quat_down = np.array([0.0, 1.0, 0.0, 0.0])  # 180 deg about x: gripper +z points down\n"
POSE_CONCAT = ("    pre_grasp_pose = np.concatenate([pre_grasp_pos, quat_down])\n"
               "    grasp_pose = np.concatenate([grasp_pos, quat_down])\n")


def float32_poses(nb):
    """generate_top_grasp returns float32 arrays for the poses and a numpy float32 width."""
    edit(nb, "pose_solution", POSE_RETURN,
         "    return pre_grasp_pose.astype(np.float32), grasp_pose.astype(np.float32), np.float32(gripper_width)\n")
    return nb


def list_poses(nb):
    """generate_top_grasp returns plain Python lists of floats for the poses (and a float width)."""
    edit(nb, "pose_solution", POSE_CONCAT,
         "    pre_grasp_pose = [float(v) for v in pre_grasp_pos] + [float(v) for v in quat_down]\n"
         "    grasp_pose = [float(v) for v in grasp_pos] + [float(v) for v in quat_down]\n")
    return nb


def negated_quaternion(nb):
    """Both poses carry -q, the same rotation: [0, -1, 0, 0]."""
    edit(nb, "pose_solution", QUAT_DOWN,
         "    quat_down = np.array([0.0, -1.0, 0.0, 0.0])  # -q of the half turn about x: the same rotation\n")
    return nb


def turned_about_approach(nb):
    """Both poses are turned 180 deg about the approach axis, [0, 0, 1, 0]: the jaw is symmetric."""
    edit(nb, "pose_solution", QUAT_DOWN,
         "    quat_down = np.array([0.0, 0.0, 1.0, 0.0])  # half turn about y: +z down, the jaw along x reversed\n")
    return nb


MOVE_LOOP = """        n_chunks = max(1, n_steps // self.chunk)
        n_glide = max(1, int(0.6 * n_chunks))
        for k in range(n_chunks):
            s = min(1.0, (k + 1) / n_glide)
            s = s * s * (3.0 - 2.0 * s)  # smoothstep: starts and ends at zero speed
            self.data.ctrl[self.arm_actuator_ids] = start + s * (goal.q - start)
            mujoco.mj_step(self.model, self.data, nstep=self.chunk)
            if k + 1 >= n_glide:
"""
MOVE_BODY = MOVE_LOOP + """                position_error, angle_error = self.pose_error(target_pose)
                if position_error < 0.005 and angle_error < 0.02:
                    return True
        return False
"""
FINGER_STEP = """            self.data.ctrl[self.finger_actuator_ids] = np.clip(targets, *self.finger_ctrl_range.T)
            mujoco.mj_step(self.model, self.data, nstep=self.chunk)
"""


def half_ramp(nb):
    """move_to_pose glides over half as many steps (30 % of n_steps), in chunks of 5 steps, checking after each."""
    edit(nb, "control_solution", MOVE_LOOP, """        n_chunks = max(1, n_steps // 5)
        n_glide = max(1, int(0.3 * n_chunks))
        for k in range(n_chunks):
            s = min(1.0, (k + 1) / n_glide)
            s = s * s * (3.0 - 2.0 * s)  # smoothstep: starts and ends at zero speed
            self.data.ctrl[self.arm_actuator_ids] = start + s * (goal.q - start)
            mujoco.mj_step(self.model, self.data, nstep=5)
            if k + 1 >= n_glide:
""")
    return nb


def single_steps(nb):
    """move_to_pose steps one mj_step at a time, its ramp re-aimed at every step, and checks after every step."""
    edit(nb, "control_solution", MOVE_LOOP, """        n_chunks = max(1, n_steps)
        n_glide = max(1, int(0.6 * n_chunks))
        for k in range(n_chunks):
            s = min(1.0, (k + 1) / n_glide)
            s = s * s * (3.0 - 2.0 * s)  # smoothstep: starts and ends at zero speed
            self.data.ctrl[self.arm_actuator_ids] = start + s * (goal.q - start)
            mujoco.mj_step(self.model, self.data)
            if k + 1 >= n_glide:
""")
    return nb


def split_steps(nb):
    """Both stepping loops of the controller step with mj_step1, then set ctrl, then mj_step2, instead of mj_step."""
    edit(nb, "control_solution", MOVE_LOOP, """        n_chunks = max(1, n_steps // self.chunk)
        n_glide = max(1, int(0.6 * n_chunks))
        for k in range(n_chunks):
            s = min(1.0, (k + 1) / n_glide)
            s = s * s * (3.0 - 2.0 * s)  # smoothstep: starts and ends at zero speed
            for _ in range(self.chunk):
                mujoco.mj_step1(self.model, self.data)
                self.data.ctrl[self.arm_actuator_ids] = start + s * (goal.q - start)
                mujoco.mj_step2(self.model, self.data)
            if k + 1 >= n_glide:
""")
    edit(nb, "control_solution", FINGER_STEP, """            for _ in range(self.chunk):
                mujoco.mj_step1(self.model, self.data)
                self.data.ctrl[self.finger_actuator_ids] = np.clip(targets, *self.finger_ctrl_range.T)
                mujoco.mj_step2(self.model, self.data)
""")
    return nb


def control_callback(nb):
    """move_to_pose's ramp is a control callback of its own (set_mjcb_control), cleared when the move ends."""
    edit(nb, "control_solution", MOVE_BODY, """        n_chunks = max(1, n_steps // self.chunk)
        n_glide = max(1, int(0.6 * n_chunks))
        t0, glide_steps = self.data.time, n_glide * self.chunk

        def drive(model, data):
            # MuJoCo's control callback: the arm's targets on the ramp at this step
            s = min(1.0, (round((data.time - t0) / model.opt.timestep) + 1) / glide_steps)
            s = s * s * (3.0 - 2.0 * s)  # smoothstep: starts and ends at zero speed
            data.ctrl[self.arm_actuator_ids] = start + s * (goal.q - start)

        mujoco.set_mjcb_control(drive)
        try:
            for k in range(n_chunks):
                mujoco.mj_step(self.model, self.data, nstep=self.chunk)
                if k + 1 >= n_glide:
                    position_error, angle_error = self.pose_error(target_pose)
                    if position_error < 0.005 and angle_error < 0.02:
                        return True
            return False
        finally:
            mujoco.set_mjcb_control(None)
""")
    return nb


def rollout_steps(nb):
    """move_to_pose steps each chunk of its ramp with mujoco.rollout from the data's own state: two rollouts side by
    side (the command held as it was, then the new one), of which the last, the new command, leaves the data at its
    end."""
    edit(nb, "control_solution", MOVE_LOOP, """        n_chunks = max(1, n_steps // self.chunk)
        n_glide = max(1, int(0.6 * n_chunks))
        from mujoco import rollout
        full = mujoco.mjtState.mjSTATE_FULLPHYSICS
        now = np.empty(mujoco.mj_stateSize(self.model, full))
        for k in range(n_chunks):
            s = min(1.0, (k + 1) / n_glide)
            s = s * s * (3.0 - 2.0 * s)  # smoothstep: starts and ends at zero speed
            held = np.tile(self.data.ctrl, (self.chunk, 1))
            self.data.ctrl[self.arm_actuator_ids] = start + s * (goal.q - start)
            mujoco.mj_getState(self.model, self.data, now, full)
            new = np.tile(self.data.ctrl, (self.chunk, 1))
            rollout.rollout(self.model, self.data, np.stack([now, now]), np.stack([held, new]))
            if k + 1 >= n_glide:
""")
    return nb


LIFT_METHOD = """        return False

    def lift(self, pose, height, n_steps=500):
        \"\"\"Raise gripper_base ``height`` m straight up from ``pose`` (7,); True once there (see move_to_pose).\"\"\"
        raised = np.array(pose, dtype=float)
        raised[2] += height
        return self.move_to_pose(raised, n_steps=n_steps)
        ### END SOLUTION"""


def controller_helper(nb):
    """The student adds a lift method to their GripperController, and their execute_pick calls it."""
    edit(nb, "control_solution", "        return False\n        ### END SOLUTION", LIFT_METHOD)
    edit(nb, "pick_solution", LIFT_OLD + "    controller.move_to_pose(lift_pose, n_steps=500)\n",
         "    controller.lift(grasp, lift_height, n_steps=500)\n")
    return nb


ANSWERS = {  # kind -> how the reference's answer cells of Lab 07-01 are rewritten, each as correct as before
    "float32_poses": float32_poses,
    "list_poses": list_poses,
    "negated_quaternion": negated_quaternion,
    "turned_about_approach": turned_about_approach,
    "half_ramp": half_ramp,
    "single_steps": single_steps,
    "split_steps": split_steps,
    "control_callback": control_callback,
    "rollout_steps": rollout_steps,
    "controller_helper": controller_helper,
}


def answer(kind: str) -> nbformat.NotebookNode:
    """The reference of Lab 07-01 with its answer cells rewritten as ``kind`` says, as read back from its file."""
    return file_round_trip(ANSWERS[kind](LAB.submission(None)))


def variation(kind: str) -> nbformat.NotebookNode:
    """The reference of the variation's assignment, handed in as ``kind`` says, as read back from its file."""
    assignment, vary = VARIATIONS[kind]
    return file_round_trip(vary(assignment.submission(None)))
