"""Reference solutions of the extensions assignment, as its instructor notebook's solution cells hold them.

Instructor-only. ``### BEGIN/END SOLUTION`` mark what ``nbgrader generate_assignment`` removes
from the student release; ``tests/assignments/lab07_01_extensions/test_ext_notebook.py`` checks
that the notebook's cells and this module say the same. The hidden tests never run these functions
on a student's behalf: they use the oracles of :mod:`autograder.assignments.lab07_01_extensions.oracles`
(``synthesis``, ``perception``, ``closure`` and ``reactive``), and the main lab's reference
controller.
"""

import mujoco
import numpy as np
from scipy.spatial import ConvexHull, QhullError

from grasplab.camera import camera_intrinsics, depth_to_points
from grasplab.grasps import Closure, Contact, Grasp
from grasplab.kinematics import R_DOWN, arm_joint_ids, arm_targets, mat_to_quat, quat_to_mat

# -- Part 0: tools from the main lab ------------------------------------------------------------


def execute_grasp(controller, grasp, lift_height=0.15):
    """Pick with a Grasp: open to its width, approach, descend, close with 30 N, lift and hold 1 s.

    Returns:
        True if, after the hold, the object's centre is at least 5 cm above where it started.
    """
    ### BEGIN SOLUTION
    model, data = controller.model, controller.data
    object_id = model.body("target_object").id
    start_z = float(data.xpos[object_id][2])
    controller.open_gripper(width=grasp.width)
    if not controller.move_to_pose(grasp.pre_grasp, n_steps=500):
        return False
    if not controller.move_to_pose(grasp.grasp, n_steps=300):
        return False
    controller.close_gripper(force=30)
    lift_pose = np.array(grasp.grasp, dtype=float)
    lift_pose[2] += lift_height
    controller.move_to_pose(lift_pose, n_steps=500)
    mujoco.mj_step(model, data, nstep=int(round(1.0 / model.opt.timestep)))
    return float(data.xpos[object_id][2]) > start_z + 0.05
    ### END SOLUTION


# -- Part 1: grasp synthesis -------------------------------------------------------------------

TOP_YAWS = (0.0, np.pi / 4, np.pi / 2, 3 * np.pi / 4)  # rad, jaw directions relative to the object
STANDOFFS = (0.0, 0.02, 0.045)  # m, gripper_base above the object's top for top grasps
SIDES = {"+x": (1.0, 0.0), "-x": (-1.0, 0.0), "+y": (0.0, 1.0), "-y": (0.0, -1.0)}
CLEARANCE = 0.01  # m, opening beyond the object's extent across the jaw
PAD_REACH = (0.005, 0.05)  # m, the pads span this range along the gripper's +z
PAD_HALF_WIDTH = 0.012  # m


def half_extent(direction, object_size, object_yaw=0.0, shape="box"):
    """Half-extent (m) of the object along a horizontal unit ``direction`` (2,) in the world."""
    ### BEGIN SOLUTION
    u = np.asarray(direction, dtype=float)[:2]
    if shape != "box":
        return float(object_size[0])
    c, s = np.cos(object_yaw), np.sin(object_yaw)
    return float(abs(object_size[0] * (c * u[0] + s * u[1])) + abs(object_size[1] * (-s * u[0] + c * u[1])))
    ### END SOLUTION


def top_quat(jaw_yaw):
    """Quaternion (4,) of a gripper pointing down with its jaw closing along the world yaw ``jaw_yaw`` (rad)."""
    ### BEGIN SOLUTION
    c, s = np.cos(jaw_yaw), np.sin(jaw_yaw)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return mat_to_quat(rz @ R_DOWN)
    ### END SOLUTION


def side_quat(side):
    """Quaternion (4,) of a gripper on the object's ``side`` (2,) pointing back at it, jaw horizontal."""
    ### BEGIN SOLUTION
    approach = -np.array([side[0], side[1], 0.0])  # gripper +z, towards the object
    up = np.array([0.0, 0.0, 1.0])  # gripper +y
    jaw = np.cross(up, approach)  # gripper +x
    return mat_to_quat(np.column_stack([jaw, up, approach]))
    ### END SOLUTION


def generate_candidates(object_pos, object_size, object_yaw=0.0, shape="box"):
    """Candidate grasps of an object standing on the table.

    Args:
        object_pos: (3,) centre, m.
        object_size: (3,) half-extents of its bounding box in its own frame, m.
        object_yaw: rad, its turn about the vertical.
        shape: 'box', 'cylinder' or 'capsule'.

    Returns:
        list of Grasp: top grasps at the four jaw directions of TOP_YAWS (relative to the object)
        and the stand-offs of STANDOFFS, then one side grasp from each of +x, -x, +y and -y.
    """
    ### BEGIN SOLUTION
    pos = np.asarray(object_pos, dtype=float)
    size = np.asarray(object_size, dtype=float)
    top = pos[2] + size[2]
    candidates = []
    for relative in TOP_YAWS:
        jaw_yaw = (object_yaw + relative + np.pi / 2) % np.pi - np.pi / 2  # the jaw is symmetric
        jaw = np.array([np.cos(jaw_yaw), np.sin(jaw_yaw)])
        width = 2 * half_extent(jaw, size, object_yaw, shape) + CLEARANCE
        quat = top_quat(jaw_yaw)
        for standoff in STANDOFFS:
            pre = np.concatenate([[pos[0], pos[1], top + 0.1], quat])
            grasp = np.concatenate([[pos[0], pos[1], top + standoff], quat])
            candidates.append(Grasp(pre, grasp, float(width), "top"))
    for name, side in SIDES.items():
        u = np.array([side[0], side[1], 0.0])
        face = half_extent(side, size, object_yaw, shape)
        jaw = np.cross([0.0, 0.0, 1.0], -u)[:2]
        width = 2 * half_extent(jaw, size, object_yaw, shape) + CLEARANCE
        quat = side_quat(side)
        pre = np.concatenate([pos + u * (face + 0.1), quat])
        grasp = np.concatenate([pos + u * (face + 0.02), quat])
        candidates.append(Grasp(pre, grasp, float(width), name))
    return candidates
    ### END SOLUTION


def jaw_limit(model):
    """The widest opening (m) of the jaw: the sum of the two finger joints' upper limits."""
    ### BEGIN SOLUTION
    fingers = [model.joint("finger_left_joint").id, model.joint("finger_right_joint").id]
    return float(model.jnt_range[fingers, 1].sum())
    ### END SOLUTION


def touches_table(model, pose, width):
    """Whether any gripper geom would touch the table with gripper_base at ``pose`` (7,), jaw open ``width`` m."""
    ### BEGIN SOLUTION
    data = mujoco.MjData(model)
    targets = arm_targets(model, pose)
    data.qpos[model.jnt_qposadr[arm_joint_ids(model)]] = targets.q
    for name in ("finger_left_joint", "finger_right_joint"):
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = width / 2
    mujoco.mj_forward(model, data)
    table = model.geom("table_top").id
    gripper = model.body("gripper_base").id
    for i in range(data.ncon):
        g1, g2 = data.contact.geom1[i], data.contact.geom2[i]
        other = g2 if g1 == table else g1 if g2 == table else None
        if other is None:
            continue
        body = model.geom_bodyid[other]
        while body > 0 and body != gripper:
            body = model.body_parentid[body]
        if body == gripper:
            return True
    return False
    ### END SOLUTION


def is_feasible(model, grasp):
    """Whether the gantry can reach both poses, the jaw opens wide enough, and no gripper geom hits the table."""
    ### BEGIN SOLUTION
    if not 0.0 < grasp.width <= jaw_limit(model):
        return False
    for pose in (grasp.pre_grasp, grasp.grasp):
        targets = arm_targets(model, np.asarray(pose, dtype=float))
        if not targets.in_range or targets.roll_residual > 1e-6:
            return False
    return not touches_table(model, np.asarray(grasp.grasp, dtype=float), grasp.width)
    ### END SOLUTION


def score_grasp(model, grasp, object_pos, object_size, object_yaw=0.0, shape="box"):
    """A grasp's score (higher is better): the pads' estimated contact area, m^2.

    The pads (4.5 cm long, 2.4 cm wide) press on the two faces across the jaw. The area is the
    pads' overlap with the object along the gripper's approach axis times their overlap across
    it; a box grasped off its faces (the jaw not along one of its axes) touches only on edges
    and scores 0, and a round object touches along a line, so it scores a quarter.
    """
    ### BEGIN SOLUTION
    pos = np.asarray(object_pos, dtype=float)
    size = np.asarray(object_size, dtype=float)
    g = np.asarray(grasp.grasp, dtype=float)
    if grasp.approach == "top":
        low, high = g[2] - PAD_REACH[1], g[2] - PAD_REACH[0]
        reach = max(0.0, min(high, pos[2] + size[2]) - max(low, pos[2] - size[2]))
        if shape == "capsule":  # below the cap the sides are straight
            reach = max(0.0, min(high, pos[2] + size[2] - size[0]) - max(low, pos[2] - size[2] + size[0]))
        across = 2 * PAD_HALF_WIDTH
    else:
        reach = PAD_REACH[1] - 0.02  # the grasp stands 2 cm off the face
        across = min(2 * PAD_HALF_WIDTH, 2 * size[2]) / 2  # the object's weight pulls along the pads' width
    if shape == "box":
        jaw = quat_to_mat(g[3:])[:, 0]  # the gripper's x axis: the direction the jaw closes along
        jaw_yaw = np.arctan2(jaw[1], jaw[0])
        off_axis = abs(((jaw_yaw - object_yaw) + np.pi / 4) % (np.pi / 2) - np.pi / 4)
        if off_axis > 0.05:
            return 0.0
        return float(reach * across)
    return float(reach * across / 4)
    ### END SOLUTION


def rank_grasps(model, candidates, object_pos, object_size, object_yaw=0.0, shape="box"):
    """The feasible candidates, best first by score_grasp (list of Grasp)."""
    ### BEGIN SOLUTION
    feasible = [g for g in candidates if is_feasible(model, g)]
    return sorted(feasible, key=lambda g: -score_grasp(model, g, object_pos, object_size, object_yaw, shape))
    ### END SOLUTION


# -- Part 4: reactive grasping -----------------------------------------------------------------

SLIP_SPEED = 0.01  # m/s of the object relative to the gripper that counts as slipping
GRIP_START = 30.0  # N per finger, the main lab's squeeze
GRIP_STEP = 8.0  # N added each time the object slips
GRIP_MAX = 56.0  # N, below the finger servos' 60 N force limit


def slip_speed(model, data, object_body_id):
    """Speed (m/s) of the object relative to gripper_base: the norm of the difference of their frames'
    linear velocities in world coordinates (``mujoco.mj_objectVelocity``, flg_local=0)."""
    ### BEGIN SOLUTION
    velocity = np.zeros(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, object_body_id, velocity, 0)
    object_v = velocity[3:].copy()
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, model.body("gripper_base").id, velocity, 0)
    return float(np.linalg.norm(object_v - velocity[3:]))
    ### END SOLUTION


def reactive_pick(controller, pre_grasp, grasp, lift_height=0.15):
    """Pick like execute_pick, but lift slowly and squeeze harder whenever the object slips.

    The lift glides to ``lift_height`` over 1.5 s in chunks of ``controller.chunk`` steps. After
    each chunk, if the object moves relative to the gripper faster than SLIP_SPEED, or has sunk
    2 mm in the jaw since the squeeze, the lift pauses and the grip rises by GRIP_STEP, up to
    GRIP_MAX. An object that never slips is held with GRIP_START only.

    Returns:
        True if, 1 s after the lift, the object's centre is at least 5 cm above where it started.
    """
    ### BEGIN SOLUTION
    model, data = controller.model, controller.data
    object_id = model.body("target_object").id
    gripper_id = model.body("gripper_base").id
    start_z = float(data.xpos[object_id][2])
    controller.open_gripper(width=0.1)
    if not controller.move_to_pose(pre_grasp, n_steps=500):
        return False
    if not controller.move_to_pose(grasp, n_steps=300):
        return False
    force = GRIP_START
    controller.close_gripper(force=force)
    in_jaw = data.xpos[gripper_id][2] - data.xpos[object_id][2]  # how deep the object sits in the jaw
    lift_pose = np.array(grasp, dtype=float)
    lift_pose[2] += lift_height
    start = data.ctrl[controller.arm_actuator_ids].copy()
    goal = arm_targets(model, lift_pose).q
    n_chunks = int(round(1.5 / model.opt.timestep)) // controller.chunk
    k = 0
    while k < n_chunks:
        s = (k + 1) / n_chunks
        data.ctrl[controller.arm_actuator_ids] = start + s * s * (3 - 2 * s) * (goal - start)
        mujoco.mj_step(model, data, nstep=controller.chunk)
        sunk = data.xpos[gripper_id][2] - data.xpos[object_id][2] - in_jaw
        if (slip_speed(model, data, object_id) > SLIP_SPEED or sunk > 0.002) and force < GRIP_MAX:
            force = min(GRIP_MAX, force + GRIP_STEP)
            controller.close_gripper(force=force)
            in_jaw = data.xpos[gripper_id][2] - data.xpos[object_id][2]
            continue  # the lift waits while the grip tightens
        k += 1
    mujoco.mj_step(model, data, nstep=int(round(1.0 / model.opt.timestep)))
    return float(data.xpos[object_id][2]) > start_z + 0.05
    ### END SOLUTION


# -- Part 2: perception ------------------------------------------------------------------------

TOP_FACE_BAND = 0.002  # m: points this close below the highest one belong to the top face


def min_area_rectangle(xy):
    """Centre (2,), angle (rad, in (-pi/2, pi/2]) and half-extents (2,) of the smallest rectangle around (N, 2)."""
    ### BEGIN SOLUTION
    hull = xy[ConvexHull(xy).vertices]
    best = None
    for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True):
        angle = float(np.arctan2(*(b - a)[::-1]))
        rot = np.array([[np.cos(angle), np.sin(angle)], [-np.sin(angle), np.cos(angle)]])  # world -> rectangle
        local = hull @ rot.T
        low, high = local.min(axis=0), local.max(axis=0)
        area = float(np.prod(high - low))
        if best is None or area < best[0]:
            best = (area, angle, rot.T @ ((low + high) / 2), (high - low) / 2)
    _, angle, centre, half = best
    angle = (angle + np.pi / 2) % np.pi - np.pi / 2  # the rectangle is the same turned by pi
    return centre, float(angle if angle > -np.pi / 2 else angle + np.pi), half
    ### END SOLUTION


def estimate_object_pose(model, data, depth, segmentation, camera, geom_id):
    """The box seen as ``geom_id`` in ``segmentation`` (H, W), with ``depth`` (H, W) in m, from ``camera``.

    The object's pixels become world points; the highest of them form the top face. Its height
    above the table gives the half-height, and the smallest rectangle around it the centre, the
    yaw and the half-sizes along x and y, each grown by half a pixel's footprint (the outermost
    pixel centres lie half a pixel inside the true edge).

    Returns:
        position (3,) m, yaw rad, half_size (3,) m along the box's own x, y and z.
    """
    ### BEGIN SOLUTION
    mask = segmentation == geom_id
    if mask.sum() < 10:
        raise ValueError(f"the camera {camera!r} sees only {int(mask.sum())} pixels of geom {geom_id}; "
                         "move the gripper out of its view or use another camera")
    points = depth_to_points(model, data, camera, depth)[mask]
    top_z = float(points[:, 2].max())
    on_top = points[:, 2] > top_z - TOP_FACE_BAND
    k = camera_intrinsics(model, camera, depth.shape[1], depth.shape[0])
    pixel_m = float(np.median(depth[mask][on_top])) / k.fy  # one pixel's footprint on the top face
    centre, yaw, half_xy = min_area_rectangle(points[on_top][:, :2])
    half_xy = half_xy + pixel_m / 2
    table = model.geom("table_top").id
    table_z = float(data.geom_xpos[table, 2] + model.geom_size[table, 2])
    half_z = (top_z - table_z) / 2
    return np.array([centre[0], centre[1], top_z - half_z]), yaw, np.array([half_xy[0], half_xy[1], half_z])
    ### END SOLUTION


# -- Part 3: force closure ---------------------------------------------------------------------

RANK_TOL = 1e-9  # singular values below this (relative) do not count as a dimension


def grasp_contacts(model, data, object_body_id):
    """The object's contacts with any body that is not fixed to the world (the table is), as Contacts.

    Each normal points into the object; ``mu`` is the contact's sliding friction.
    """
    ### BEGIN SOLUTION
    contacts = []
    for i in range(data.ncon):
        con = data.contact[i]
        b1, b2 = model.geom_bodyid[con.geom1], model.geom_bodyid[con.geom2]
        if object_body_id not in (b1, b2):
            continue
        other = b2 if b1 == object_body_id else b1
        if model.body_weldid[other] == 0:  # the table and anything else welded to the world
            continue
        normal = np.array(con.frame[:3])  # points from geom1 to geom2
        if b1 == object_body_id:
            normal = -normal
        contacts.append(Contact(np.array(con.pos), normal, float(con.friction[0])))
    return contacts
    ### END SOLUTION


def friction_cone(normal, mu, m=8):
    """The ``m`` edge forces (m, 3) of the friction cone about the unit ``normal``: n + mu (cos a t1 + sin a t2)."""
    ### BEGIN SOLUTION
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    angles = 2 * np.pi * np.arange(m) / m
    return n + mu * (np.cos(angles)[:, None] * t1 + np.sin(angles)[:, None] * t2)
    ### END SOLUTION


def contact_wrenches(contacts, center, m=8, length=0.05):
    """Edge wrenches (len(contacts) * m, 6) ``[f, (p - center) x f / length]``, contact by contact."""
    ### BEGIN SOLUTION
    if length <= 0:
        raise ValueError(f"length={length} must be a positive characteristic length in metres, e.g. the object's size")
    rows = []
    for contact in contacts:
        edges = friction_cone(contact.normal, contact.mu, m)
        arm = np.asarray(contact.position, dtype=float) - np.asarray(center, dtype=float)
        rows.append(np.hstack([edges, np.cross(arm, edges) / length]))
    return np.vstack(rows) if rows else np.zeros((0, 6))
    ### END SOLUTION


def closure(wrenches):
    """Force closure and the Ferrari-Canny epsilon of edge wrenches (k, 6), as a Closure.

    Degenerate sets (no contacts, fewer than 6 independent wrench directions, a flat hull, the
    origin outside or on the hull) are not force closure: epsilon 0 and a reason, never an error.
    """
    ### BEGIN SOLUTION
    w = np.asarray(wrenches, dtype=float).reshape(-1, 6)
    if len(w) == 0:
        return Closure(False, 0.0, 0, "there are no contacts")
    singular = np.linalg.svd(w, compute_uv=False)
    rank = int(np.sum(singular > RANK_TOL * max(1.0, singular[0])))
    if rank < 6:
        return Closure(False, 0.0, rank,
                       f"the contact wrenches span only {rank} of the 6 wrench dimensions, so some wrench "
                       "(e.g. a torque about the line through two point contacts) cannot be resisted")
    try:
        hull = ConvexHull(w)
    except QhullError:
        return Closure(False, 0.0, rank, "the contact wrenches are too nearly flat to enclose the origin")
    offsets = hull.equations[:, -1]  # facet: normal . x + offset <= 0 inside, with unit normals
    if np.any(offsets >= -1e-12):
        return Closure(False, 0.0, rank, "the origin is not strictly inside the hull of the contact wrenches")
    return Closure(True, float(np.min(-offsets)), rank, "")
    ### END SOLUTION
