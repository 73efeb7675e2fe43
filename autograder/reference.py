"""Reference solutions of Lab 07-01: the code the instructor notebook's solution cells hold.

Instructor-only. The hidden tests use these as oracles (for the inputs they give a student's
code) and so that each rubric criterion is graded in isolation from the others.
"""

from __future__ import annotations

import mujoco
import numpy as np

from grasplab.kinematics import arm_targets, quat_angle

QUAT_DOWN = np.array([0.0, 1.0, 0.0, 0.0])
# Side grasps: the approach axis (gripper +z) points at the object, the jaw closes across it.
QUAT_SIDE_X = np.array([0.5, 0.5, -0.5, -0.5])  # from +X: approach -X, jaw along Y
QUAT_SIDE_Y = np.array([0.7071067811865476, 0.7071067811865476, 0.0, 0.0])  # from +Y: approach -Y, jaw along X


def generate_top_grasp(object_pos, object_size, gripper_height=0.1):
    """Top-down grasp of a box.

    Args:
        object_pos: (3,) box centre, m.
        object_size: (3,) box half-sizes [sx, sy, sz], m.
        gripper_height: m, how far above the grasp the pre-grasp waits.

    Returns:
        (pre_grasp_pose (7,), grasp_pose (7,), gripper_width float m); poses are
        [x, y, z, qw, qx, qy, qz] of gripper_base, pointing down, closing along world x.
    """
    object_pos = np.asarray(object_pos, dtype=float)
    object_size = np.asarray(object_size, dtype=float)
    top = object_pos[2] + object_size[2]
    grasp_pos = np.array([object_pos[0], object_pos[1], top + 0.02])
    pre_grasp_pos = np.array([object_pos[0], object_pos[1], top + gripper_height])
    gripper_width = 2.0 * object_size[0] + 0.01
    return (
        np.concatenate([pre_grasp_pos, QUAT_DOWN]),
        np.concatenate([grasp_pos, QUAT_DOWN]),
        float(gripper_width),
    )


class GripperController:
    """Position control of the gantry and force control of the jaw, stepping in C.

    The arm actuators are position servos: they are given joint targets, never gains times
    errors. The simulation advances ``chunk`` steps at a time with ``mj_step(..., nstep=chunk)``
    and Python only looks at the state between chunks.
    """

    def __init__(self, model, data, *, chunk=10):
        self.model = model
        self.data = data
        self.chunk = int(chunk)
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(model.nu)]
        self.finger_actuator_ids = np.array([i for i, n in enumerate(names) if "finger" in n.lower()])
        self.arm_actuator_ids = np.array([i for i, n in enumerate(names) if "finger" not in n.lower()])
        finger_joints = model.actuator_trnid[self.finger_actuator_ids, 0]
        self._finger_qadr = model.jnt_qposadr[finger_joints]
        self._finger_dadr = model.jnt_dofadr[finger_joints]
        self._finger_ctrl_range = model.actuator_ctrlrange[self.finger_actuator_ids]
        self.kp_finger = float(model.actuator_gainprm[self.finger_actuator_ids[0], 0])
        self.gripper_body_id = model.body("gripper_base").id

    # -- jaw ---------------------------------------------------------------------------------
    def get_width(self):
        """Current opening between the pads, m (the sum of the two finger joints)."""
        return float(self.data.qpos[self._finger_qadr].sum())

    def _finger_q(self):
        return self.data.qpos[self._finger_qadr]

    def _settle_fingers(self, targets_fn, max_steps):
        """Step until the fingers stop, re-aiming them with ``targets_fn`` between chunks."""
        still = 0
        for _ in range(max(1, max_steps // self.chunk)):
            ctrl = np.clip(targets_fn(self._finger_q()), *self._finger_ctrl_range.T)
            self.data.ctrl[self.finger_actuator_ids] = ctrl
            mujoco.mj_step(self.model, self.data, nstep=self.chunk)
            speed = np.abs(self.data.qvel[self._finger_dadr]).max()
            still = still + 1 if speed < 2e-3 else 0
            if still >= 3:
                break
        self.data.ctrl[self.finger_actuator_ids] = np.clip(
            targets_fn(self._finger_q()), *self._finger_ctrl_range.T
        )

    def set_gripper_width(self, target_width, force_limit=20):
        """Open or close the jaw to ``target_width`` m, pushing with at most ``force_limit`` N.

        Each finger's target stays within ``force_limit / kp`` of where it is, so a finger that
        meets an object squeezes it with no more than ``force_limit``.
        """
        half = float(np.clip(target_width / 2.0, 0.0, 0.06))
        lead = force_limit / self.kp_finger
        self._settle_fingers(lambda q: q + np.clip(half - q, -lead, lead), max_steps=400)

    def open_gripper(self, width=0.1):
        """Open the jaw to ``width`` m."""
        self.set_gripper_width(width)

    def close_gripper(self, force=20):
        """Close the jaw until the pads stop, then squeeze with ``force`` N per finger.

        The finger servos have stiffness kp, so a target ``force / kp`` beyond where a pad
        rests makes the servo push with ``force``.
        """
        offset = force / self.kp_finger
        self._settle_fingers(lambda q: q - offset, max_steps=600)

    # -- arm ---------------------------------------------------------------------------------
    def pose_error(self, target_pose):
        """(position error m, orientation error rad) of gripper_base from ``target_pose``."""
        pos_err = np.linalg.norm(self.data.xpos[self.gripper_body_id] - target_pose[:3])
        return float(pos_err), quat_angle(self.data.xquat[self.gripper_body_id], target_pose[3:])

    def move_to_pose(self, target_pose, n_steps=500):
        """Move gripper_base to ``target_pose`` along a smooth straight line.

        The arm targets glide from where they are to the goal over the first 60 % of
        ``n_steps``; then the arm settles. Returns True once within 5 mm and 0.02 rad.
        """
        target_pose = np.asarray(target_pose, dtype=float)
        goal = arm_targets(self.model, target_pose)
        if not goal.in_range:
            return False
        start = self.data.ctrl[self.arm_actuator_ids].copy()
        n_chunks = max(1, n_steps // self.chunk)
        n_move = max(1, int(0.6 * n_chunks))
        for k in range(n_chunks):
            s = min(1.0, (k + 1) / n_move)
            s = s * s * (3.0 - 2.0 * s)  # smoothstep: zero speed at both ends
            self.data.ctrl[self.arm_actuator_ids] = start + s * (goal.q - start)
            mujoco.mj_step(self.model, self.data, nstep=self.chunk)
            if k + 1 >= n_move:
                pos_err, ang_err = self.pose_error(target_pose)
                if pos_err < 0.005 and ang_err < 0.02:
                    return True
        return False


def execute_pick(controller, pre_grasp, grasp, lift_height=0.15):
    """Open, approach, descend, close, lift and hold; True if the object is lifted and held.

    Lifted means the object's centre rose at least 5 cm above its own height at the start,
    and is still there after a 1 s hold.
    """
    model, data = controller.model, controller.data
    object_id = model.body("target_object").id
    start_z = float(data.xpos[object_id][2])

    controller.open_gripper(width=0.1)
    if not controller.move_to_pose(pre_grasp, n_steps=500):
        print("  could not reach the pre-grasp pose")
        return False
    if not controller.move_to_pose(grasp, n_steps=300):
        print("  could not reach the grasp pose")
        return False
    controller.close_gripper(force=30)
    lift_pose = np.array(grasp, dtype=float)
    lift_pose[2] += lift_height
    controller.move_to_pose(lift_pose, n_steps=500)
    mujoco.mj_step(model, data, nstep=int(round(1.0 / model.opt.timestep)))  # hold for 1 s
    lifted = data.xpos[object_id][2] > start_z + 0.05
    print(f"  object at z = {data.xpos[object_id][2]:.3f} m (start {start_z:.3f} m)")
    return bool(lifted)


def gripper_body_ids(model):
    """Ids of gripper_base and every body below it (palm and fingers)."""
    root = model.body("gripper_base").id
    ids = set()
    for body in range(model.nbody):
        b = body
        while b > 0 and b != root:
            b = model.body_parentid[b]
        if b == root:
            ids.add(body)
    return ids


def evaluate_grasp_quality(model, data, object_body_id):
    """Contact metrics of the current grasp.

    Only contacts between the object and the gripper count (its palm and fingers). Contacts
    of the object with the table, or with anything else, are support, not grasp.

    Returns:
        dict with 'n_contacts' (int), 'total_force' (N, sum over grasp contacts of the norm of
        the normal and friction force), 'contact_points' (list of (3,) world positions, m),
        'contact_span' (m, diagonal of the box bounding the contact points; 0 for fewer than
        two) and 'quality_score' (0..1).
    """
    gripper = gripper_body_ids(model)
    contact_points = []
    total_force = 0.0
    force = np.zeros(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        b1 = model.geom_bodyid[contact.geom1]
        b2 = model.geom_bodyid[contact.geom2]
        if not ((b1 == object_body_id and b2 in gripper) or (b2 == object_body_id and b1 in gripper)):
            continue
        mujoco.mj_contactForce(model, data, i, force)
        total_force += float(np.linalg.norm(force[:3]))
        contact_points.append(contact.pos.copy())
    n_contacts = len(contact_points)
    if n_contacts >= 2:
        points = np.array(contact_points)
        contact_span = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
    else:
        contact_span = 0.0
    if n_contacts >= 2 and total_force > 5:
        quality_score = min(1.0, total_force / 50) * min(1.0, n_contacts / 4)
    else:
        quality_score = 0.0
    return {
        "n_contacts": n_contacts,
        "total_force": total_force,
        "contact_points": contact_points,
        "contact_span": contact_span,
        "quality_score": float(quality_score),
    }


def generate_side_grasp(object_pos, object_size, approach_axis="x"):
    """Side grasp of a box, approaching horizontally from +X or +Y.

    The approach axis (gripper +z) points at the box and the jaw closes across the other
    horizontal axis. The grasp keeps the same 2 cm stand-off from the face as the top grasp;
    the pre-grasp waits 10 cm out. Any other axis falls back to the top grasp.

    Returns:
        (pre_grasp_pose (7,), grasp_pose (7,), gripper_width float m).
    """
    object_pos = np.asarray(object_pos, dtype=float)
    object_size = np.asarray(object_size, dtype=float)
    if approach_axis == "x":
        quat, direction, jaw_half = QUAT_SIDE_X, np.array([1.0, 0.0, 0.0]), object_size[1]
        face = object_size[0]
    elif approach_axis == "y":
        quat, direction, jaw_half = QUAT_SIDE_Y, np.array([0.0, 1.0, 0.0]), object_size[0]
        face = object_size[1]
    else:
        return generate_top_grasp(object_pos, object_size)
    pre_grasp_pos = object_pos + direction * (face + 0.1)
    grasp_pos = object_pos + direction * (face + 0.02)
    return (
        np.concatenate([pre_grasp_pos, quat]),
        np.concatenate([grasp_pos, quat]),
        float(2.0 * jaw_half + 0.01),
    )


def test_multiple_grasps(model, data, object_body_id, n_trials=3, *, seed=0):
    """Try the top, +X and +Y grasps, ``n_trials`` times each, from a reset scene.

    After the first trial of each approach the box is shifted by up to 1 cm in x and y
    (seeded), so repeated trials test robustness rather than repeat one simulation.

    Returns:
        list of dicts with keys 'approach', 'trial', 'success', 'quality'.
    """
    rng = np.random.default_rng(seed)
    geom_id = model.body_geomadr[object_body_id]
    size = model.geom_size[geom_id].copy()
    qadr = model.jnt_qposadr[model.body_jntadr[object_body_id]]
    results = []
    for approach in ("top", "x", "y"):
        for trial in range(n_trials):
            mujoco.mj_resetData(model, data)
            if trial > 0:
                data.qpos[qadr : qadr + 2] += rng.uniform(-0.01, 0.01, size=2)
            mujoco.mj_forward(model, data)
            controller = GripperController(model, data)
            pos = data.xpos[object_body_id].copy()
            if approach == "top":
                pre, grasp, _ = generate_top_grasp(pos, size)
            else:
                pre, grasp, _ = generate_side_grasp(pos, size, approach)
            success = execute_pick(controller, pre, grasp)
            quality = evaluate_grasp_quality(model, data, object_body_id)["quality_score"]
            results.append({"approach": approach, "trial": trial, "success": success, "quality": quality})
    return results
