"""Reference solutions of Lab 07-01, exactly as the instructor notebook's solution cells hold them.

Instructor-only. ``### BEGIN/END SOLUTION`` mark what ``nbgrader generate_assignment`` removes
from the student release; ``tests/assignments/lab07_01/test_reference.py`` checks that the notebook's cells and this
module say the same. The hidden tests use these functions as oracles, so that each rubric
criterion is graded in isolation from the others.
"""

import mujoco
import numpy as np

from grasplab.kinematics import arm_targets, quat_angle


def generate_top_grasp(object_pos, object_size, gripper_height=0.1):
    """Top-down grasp of a box.

    Args:
        object_pos: (3,) box centre [x, y, z], m.
        object_size: (3,) box half-sizes [sx, sy, sz], m.
        gripper_height: m, how far above the box top the pre-grasp waits.

    Returns:
        pre_grasp_pose: (7,) [x, y, z, qw, qx, qy, qz] of gripper_base, pointing straight down,
            gripper_height above the top of the box.
        grasp_pose: (7,) the same orientation, straight below the pre-grasp, with gripper_base
            2 cm above the top of the box.
        gripper_width: float, m, an opening that clears the box by 5 mm on each side, measured
            along the direction in which the jaw closes.
    """
    ### BEGIN SOLUTION
    quat_down = np.array([0.0, 1.0, 0.0, 0.0])  # 180 deg about x: gripper +z points down
    object_pos = np.asarray(object_pos, dtype=float)
    object_size = np.asarray(object_size, dtype=float)
    top = object_pos[2] + object_size[2]
    pre_grasp_pos = np.array([object_pos[0], object_pos[1], top + gripper_height])
    grasp_pos = np.array([object_pos[0], object_pos[1], top + 0.02])
    gripper_width = 2.0 * object_size[0] + 0.01
    pre_grasp_pose = np.concatenate([pre_grasp_pos, quat_down])
    grasp_pose = np.concatenate([grasp_pos, quat_down])
    return pre_grasp_pose, grasp_pose, float(gripper_width)
    ### END SOLUTION


class GripperController:
    """Position control of the gantry and force control of the jaw.

    Every actuator of this scene is a position servo: it takes a target position (m or rad)
    as its ctrl and makes the force itself. The controller advances the simulation
    ``chunk`` steps at a time with ``mujoco.mj_step(model, data, nstep=chunk)``, which runs
    the steps in C, and looks at the state only between chunks.
    """

    def __init__(self, model, data, *, chunk=10):
        self.model = model
        self.data = data
        self.chunk = int(chunk)
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(model.nu)]
        self.finger_actuator_ids = np.array([i for i, n in enumerate(names) if "finger" in n.lower()])
        self.arm_actuator_ids = np.array([i for i, n in enumerate(names) if "finger" not in n.lower()])
        finger_joints = model.actuator_trnid[self.finger_actuator_ids, 0]
        self.finger_qpos_adr = model.jnt_qposadr[finger_joints]
        self.finger_dof_adr = model.jnt_dofadr[finger_joints]
        self.finger_ctrl_range = model.actuator_ctrlrange[self.finger_actuator_ids]
        self.kp_finger = float(model.actuator_gainprm[self.finger_actuator_ids[0], 0])  # N/m
        self.gripper_body_id = model.body("gripper_base").id

    def get_width(self):
        """Current opening between the two pads, m."""
        ### BEGIN SOLUTION
        return float(self.data.qpos[self.finger_qpos_adr].sum())
        ### END SOLUTION

    def step_fingers(self, aim, max_steps):
        """Step until both fingers stop, re-aiming them between chunks.

        Args:
            aim: function from the two finger positions (2,) m to their targets (2,) m.
            max_steps: give up after this many simulation steps.
        """
        ### BEGIN SOLUTION
        still = 0
        for _ in range(max(1, max_steps // self.chunk)):
            targets = aim(self.data.qpos[self.finger_qpos_adr])
            self.data.ctrl[self.finger_actuator_ids] = np.clip(targets, *self.finger_ctrl_range.T)
            mujoco.mj_step(self.model, self.data, nstep=self.chunk)
            speed = np.abs(self.data.qvel[self.finger_dof_adr]).max()
            still = still + 1 if speed < 2e-3 else 0
            if still >= 3:
                break
        targets = aim(self.data.qpos[self.finger_qpos_adr])
        self.data.ctrl[self.finger_actuator_ids] = np.clip(targets, *self.finger_ctrl_range.T)
        ### END SOLUTION

    def set_gripper_width(self, target_width, force_limit=20):
        """Open or close the jaw to ``target_width`` m, pushing with at most ``force_limit`` N.

        Each finger's ctrl is its half of the opening. A servo of stiffness kp pushes with
        kp * (target - position), so keeping each target within force_limit / kp of where the
        finger is caps the force on anything in the way.
        """
        ### BEGIN SOLUTION
        half = float(np.clip(target_width / 2.0, 0.0, 0.06))
        lead = force_limit / self.kp_finger
        self.step_fingers(lambda q: q + np.clip(half - q, -lead, lead), max_steps=400)
        ### END SOLUTION

    def open_gripper(self, width=0.1):
        """Open the jaw to ``width`` m."""
        ### BEGIN SOLUTION
        self.set_gripper_width(width)
        ### END SOLUTION

    def close_gripper(self, force=20):
        """Close the jaw until the pads stop, then squeeze with ``force`` N per finger.

        A target force / kp beyond where a pad rests makes its servo push with ``force``.
        """
        ### BEGIN SOLUTION
        offset = force / self.kp_finger
        self.step_fingers(lambda q: q - offset, max_steps=600)
        ### END SOLUTION

    def pose_error(self, target_pose):
        """(position error in m, orientation error in rad) of gripper_base from ``target_pose``."""
        ### BEGIN SOLUTION
        position_error = np.linalg.norm(self.data.xpos[self.gripper_body_id] - target_pose[:3])
        angle_error = quat_angle(self.data.xquat[self.gripper_body_id], target_pose[3:])
        return float(position_error), angle_error
        ### END SOLUTION

    def move_to_pose(self, target_pose, n_steps=500):
        """Move gripper_base to ``target_pose`` (7,) within ``n_steps`` simulation steps.

        Returns:
            True once gripper_base is within 5 mm and 0.02 rad of the target, else False
            (also False at once for a pose outside the gantry's reach).
        """
        ### BEGIN SOLUTION
        target_pose = np.asarray(target_pose, dtype=float)
        goal = arm_targets(self.model, target_pose)  # joint targets for the position servos
        if not goal.in_range:
            return False
        start = self.data.ctrl[self.arm_actuator_ids].copy()
        n_chunks = max(1, n_steps // self.chunk)
        n_glide = max(1, int(0.6 * n_chunks))
        for k in range(n_chunks):
            s = min(1.0, (k + 1) / n_glide)
            s = s * s * (3.0 - 2.0 * s)  # smoothstep: starts and ends at zero speed
            self.data.ctrl[self.arm_actuator_ids] = start + s * (goal.q - start)
            mujoco.mj_step(self.model, self.data, nstep=self.chunk)
            if k + 1 >= n_glide:
                position_error, angle_error = self.pose_error(target_pose)
                if position_error < 0.005 and angle_error < 0.02:
                    return True
        return False
        ### END SOLUTION


def execute_pick(controller, pre_grasp, grasp, lift_height=0.15, gripper_width=0.1):
    """Open to ``gripper_width``, approach, descend, close, lift and hold.

    Args:
        controller: a GripperController on the scene to pick in.
        pre_grasp, grasp: (7,) poses [x, y, z, qw, qx, qy, qz] of gripper_base.
        lift_height: m to rise above the grasp after closing.
        gripper_width: m, the opening your planner asked for (its third return value).

    Returns:
        True if, after a 1 s hold, the object's centre is at least 5 cm above where it
        started (its own start height, not a guess at the table's).
    """
    ### BEGIN SOLUTION
    model, data = controller.model, controller.data
    object_id = model.body("target_object").id
    start_z = float(data.xpos[object_id][2])

    controller.open_gripper(width=gripper_width)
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
    mujoco.mj_step(model, data, nstep=int(round(1.0 / model.opt.timestep)))  # hold 1 s
    object_z = float(data.xpos[object_id][2])
    print(f"  object at z = {object_z:.3f} m (it started at {start_z:.3f} m)")
    return object_z > start_z + 0.05
    ### END SOLUTION


def evaluate_grasp_quality(model, data, object_body_id):
    """Contact metrics of the current grasp.

    Only contacts between the object and the gripper (gripper_base, its palm and fingers)
    count. The object's contacts with the table hold it up; they are not part of the grasp.

    Returns:
        dict with
        'n_contacts': int, the number of grasp contacts;
        'total_force': N, over the grasp contacts, the sum of the magnitudes of each contact's
            force (its normal and friction parts together, torques left out);
        'contact_points': list of (3,) world positions of the grasp contacts, m;
        'contact_span': m, the length of the diagonal of the smallest axis-aligned box that holds
            every contact point (0 for fewer than 2 points);
        'quality_score': 0..1. It is 0 unless at least 2 grasp contacts push with more than
            5 N in all. Otherwise it is the product of a force term and a contact term, each of
            which rises in proportion to its quantity and stays at 1 once the grip reaches
            50 N or 4 contacts: 25 N on 2 contacts scores 0.25, 50 N on 4 contacts scores 1.0,
            and more force or more contacts cannot raise it further.
    """
    ### BEGIN SOLUTION
    gripper_root = model.body("gripper_base").id
    gripper_bodies = set()
    for body in range(model.nbody):
        b = body
        while b > 0 and b != gripper_root:
            b = model.body_parentid[b]
        if b == gripper_root:
            gripper_bodies.add(body)

    contact_points = []
    total_force = 0.0
    force = np.zeros(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        body1 = model.geom_bodyid[contact.geom1]
        body2 = model.geom_bodyid[contact.geom2]
        if not (
            (body1 == object_body_id and body2 in gripper_bodies)
            or (body2 == object_body_id and body1 in gripper_bodies)
        ):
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
    ### END SOLUTION


def generate_side_grasp(object_pos, object_size, approach_axis="x"):
    """Side grasp of a box from one of its four vertical faces; any other axis gives the top grasp.

    Args:
        object_pos: (3,) box centre [x, y, z], m.
        object_size: (3,) box half-sizes [sx, sy, sz], m.
        approach_axis: 'x' or 'y' comes in from the +X or +Y side, '-x' or '-y' from the -X or -Y side.

    The approach axis (gripper +z) points at the box centre, the jaw closes horizontally across
    the face, the grasp stands as far off the face as the top grasp stands off the top, and the
    pre-grasp waits 10 cm out.

    Returns:
        (pre_grasp_pose (7,), grasp_pose (7,), gripper_width float m).
    """
    ### BEGIN SOLUTION
    half = np.sqrt(0.5)
    sides = {  # side: (unit vector from the box centre out to that side, gripper quaternion [w, x, y, z])
        "x": (np.array([1.0, 0.0, 0.0]), np.array([0.5, 0.5, -0.5, -0.5])),  # +z along -X, jaw along Y
        "-x": (np.array([-1.0, 0.0, 0.0]), np.array([0.5, 0.5, 0.5, 0.5])),  # +z along +X, jaw along Y
        "y": (np.array([0.0, 1.0, 0.0]), np.array([half, half, 0.0, 0.0])),  # +z along -Y, jaw along X
        "-y": (np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, half, half])),  # +z along +Y, jaw along X
    }
    if approach_axis not in sides:
        return generate_top_grasp(object_pos, object_size)
    object_pos = np.asarray(object_pos, dtype=float)
    object_size = np.asarray(object_size, dtype=float)
    direction, quat = sides[approach_axis]
    across = int(np.argmax(np.abs(direction)))  # 0 for the x faces, 1 for the y faces
    face, jaw_half = object_size[across], object_size[1 - across]
    pre_grasp_pose = np.concatenate([object_pos + direction * (face + 0.1), quat])
    grasp_pose = np.concatenate([object_pos + direction * (face + 0.02), quat])
    return pre_grasp_pose, grasp_pose, float(2.0 * jaw_half + 0.01)
    ### END SOLUTION


def test_multiple_grasps(model, data, object_body_id, n_trials=3, *, seed=0):
    """Try the top grasp and the side grasps from +X, -X, +Y and -Y ``n_trials`` times each, each from a reset scene.

    Trials after the first shift the box by up to 1 cm in x and y (seeded), so that repeated
    trials test robustness instead of repeating one simulation.

    Returns:
        list of dicts with the keys 'approach', 'trial', 'success' and 'quality'.
    """
    rng = np.random.default_rng(seed)
    size = model.geom_size[model.body_geomadr[object_body_id]].copy()
    qpos_adr = model.jnt_qposadr[model.body_jntadr[object_body_id]]
    results = []
    for approach in ("top", "x", "-x", "y", "-y"):
        for trial in range(n_trials):
            mujoco.mj_resetData(model, data)
            if trial > 0:
                data.qpos[qpos_adr : qpos_adr + 2] += rng.uniform(-0.01, 0.01, size=2)
            mujoco.mj_forward(model, data)
            controller = GripperController(model, data)
            position = data.xpos[object_body_id].copy()
            if approach == "top":
                pre_grasp, grasp, width = generate_top_grasp(position, size)
            else:
                pre_grasp, grasp, width = generate_side_grasp(position, size, approach)
            success = execute_pick(controller, pre_grasp, grasp, gripper_width=width)
            quality = evaluate_grasp_quality(model, data, object_body_id)["quality_score"]
            results.append({"approach": approach, "trial": trial, "success": bool(success), "quality": quality})
    return results


def required_grip_force(model, object_body_id, margin=1.2):
    """Normal force per pad, N, that holds the object against gravity, times ``margin``.

    Two pads pressing with F each hold up to 2 * mu * F by friction, where mu is the sliding
    friction MuJoCo gives a pad-object contact (read from the geoms' friction and priority).
    """
    ### BEGIN SOLUTION
    pad = model.geom("finger_left_pad").id
    box = model.body_geomadr[object_body_id]
    if model.geom_priority[pad] != model.geom_priority[box]:
        mu = model.geom_friction[max((pad, box), key=lambda g: model.geom_priority[g]), 0]  # the higher one rules
    else:
        mu = max(model.geom_friction[pad, 0], model.geom_friction[box, 0])  # equal priority: the larger
    weight = model.body_subtreemass[object_body_id] * np.linalg.norm(model.opt.gravity)
    return float(margin * weight / (2.0 * mu))
    ### END SOLUTION
