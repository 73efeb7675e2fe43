"""Hidden tests of Lab 07-01, one function per graded cell.

Each check draws its cases from the course secret (see :mod:`autograder.cases`), runs the
student's code on them, and raises ``AssertionError`` with what was measured and what is
allowed. A check prints nothing to stderr when it passes, because nbgrader gives a cell that
wrote to stderr no points.

The criteria are isolated: the pick checks hand the student's ``execute_pick`` the reference
controller and reference poses, and the metric checks use states the reference made, so a
mistake costs points in its own criterion only.
"""

from __future__ import annotations

import contextlib
import copy
import io
from dataclasses import dataclass

import mujoco
import numpy as np

from autograder import reference
from autograder.cases import case_rng
from autograder.tracing import PickTrace, StepTracer
from grasplab.kinematics import quat_angle
from grasplab.scene import scene_ids
from grasplab.variants import SceneVariant, build_variant, sample_variant

ASSIGNMENT = "lab07_01"
POS_TOL = 1e-3  # m, pose and width answers
ANGLE_TOL = 0.01  # rad, orientation answers
REACH_POS_TOL = 0.005  # m, move_to_pose must converge within this
REACH_ANGLE_TOL = 0.02  # rad
WIDTH_TOL = 0.002  # m, set_gripper_width
FORCE_REL_TOL = 0.10  # grip force within 10 % of the command
LIFT_MIN = 0.05  # m above the object's start height
HOLD_S = 1.0  # s the object must stay lifted after the pick returns
# Pointing down with the jaw along world x; the jaw is symmetric, so yawing by 180 deg is the same grasp.
QUAT_FROM_PLUS_Y = np.array([1.0, 1.0, 0.0, 0.0]) / np.sqrt(2.0)  # facing -Y
DOWN_QUATS = (np.array([0.0, 1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0, 0.0]))


def _quiet(fn, *args, **kwargs):
    """Call student code with its stdout kept (returned) and stderr silenced into stdout."""
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(buffer):
        result = fn(*args, **kwargs)
    return result, buffer.getvalue()


def _vector(value, length: int, what: str) -> np.ndarray:
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise AssertionError(f"{what} must be {length} numbers; got {type(value).__name__}") from exc
    if array.shape != (length,) or not np.all(np.isfinite(array)):
        raise AssertionError(f"{what} must be {length} finite numbers; got shape {array.shape}")
    return array


def _number(value, what: str) -> float:
    try:
        number = float(np.asarray(value, dtype=float).reshape(()))
    except (TypeError, ValueError) as exc:
        raise AssertionError(f"{what} must be a number; got {type(value).__name__}") from exc
    if not np.isfinite(number):
        raise AssertionError(f"{what} must be finite; got {number}")
    return number


# -- Grasp Pose Generation -------------------------------------------------------------------


@dataclass(frozen=True)
class PoseCase:
    """One hidden input of ``generate_top_grasp``."""

    position: np.ndarray
    half_size: np.ndarray
    gripper_height: float


def pose_cases(n: int = 6) -> list[PoseCase]:
    """The hidden inputs of the pose checks."""
    rng = case_rng(ASSIGNMENT, "pose")
    cases = []
    for _ in range(n):
        variant = sample_variant(rng)
        cases.append(PoseCase(variant.position, np.array(variant.half_size), float(rng.uniform(0.05, 0.2))))
    return cases


def _top_grasp(generate_top_grasp, case: PoseCase):
    result, _ = _quiet(generate_top_grasp, case.position.copy(), case.half_size.copy(), case.gripper_height)
    try:
        pre, grasp, width = result
    except (TypeError, ValueError) as exc:
        raise AssertionError("generate_top_grasp must return (pre_grasp_pose, grasp_pose, gripper_width)") from exc
    return (_vector(pre, 7, "pre_grasp_pose"), _vector(grasp, 7, "grasp_pose"), _number(width, "gripper_width"))


def _describe(case: PoseCase) -> str:
    return (f"box at {np.round(case.position, 4).tolist()} m with half-sizes "
            f"{np.round(case.half_size, 4).tolist()} m, gripper_height {case.gripper_height:.3f} m")


def check_pose_position(generate_top_grasp) -> None:
    """Are the pre-grasp and grasp positions right on hidden boxes?"""
    for case in pose_cases():
        pre, grasp, _ = _top_grasp(generate_top_grasp, case)
        want_pre, want_grasp, _ = reference.generate_top_grasp(case.position, case.half_size, case.gripper_height)
        for name, got, want in (("grasp", grasp, want_grasp), ("pre-grasp", pre, want_pre)):
            err = np.linalg.norm(got[:3] - want[:3])
            assert err <= POS_TOL, (
                f"{name} position is {err * 1000:.1f} mm from where it should be for a {_describe(case)} "
                f"(allowed {POS_TOL * 1000:.0f} mm). The grasp puts gripper_base 2 cm above the box top; "
                "the pre-grasp is gripper_height above the box top, straight above the grasp."
            )


def check_pose_orientation(generate_top_grasp) -> None:
    """Do both poses point the gripper straight down (q and -q alike)?"""
    for case in pose_cases():
        for name, pose in zip(("pre_grasp_pose", "grasp_pose"), _top_grasp(generate_top_grasp, case)[:2], strict=True):
            norm = np.linalg.norm(pose[3:])
            assert abs(norm - 1.0) <= 1e-3, f"{name} quaternion has norm {norm:.4f}; it must be a unit quaternion"
            angle = min(quat_angle(pose[3:], q) for q in DOWN_QUATS)
            assert angle <= ANGLE_TOL, (
                f"{name} orientation is {np.degrees(angle):.1f} deg from pointing straight down with the jaw "
                f"closing along x (allowed {np.degrees(ANGLE_TOL):.1f} deg), for a {_describe(case)}"
            )


def check_pose_width(generate_top_grasp) -> None:
    """Is the opening the box's x-extent plus 1 cm of clearance?"""
    for case in pose_cases():
        _, _, width = _top_grasp(generate_top_grasp, case)
        want = reference.generate_top_grasp(case.position, case.half_size, case.gripper_height)[2]
        assert abs(width - want) <= POS_TOL, (
            f"gripper_width is {width * 1000:.1f} mm for a {_describe(case)}; it is "
            f"{(width - want) * 1000:+.1f} mm off (allowed {POS_TOL * 1000:.0f} mm)"
        )


# -- Gripper Control -------------------------------------------------------------------------


def _free_scene(rng: np.random.Generator):
    """A scene with the box pushed to a table corner, out of the gripper's way."""
    variant = sample_variant(rng)
    variant = SceneVariant((0.16, 0.34), variant.half_size, variant.mass, variant.friction)
    model = build_variant(variant)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _new_controller(cls, model, data):
    controller, _ = _quiet(cls, model, data)
    return controller


def reach_targets(rng: np.random.Generator) -> list[np.ndarray]:
    """Three reachable poses: two pointing down at random yaw, one facing -Y."""
    poses = []
    for yaw in rng.uniform(-np.pi / 2, np.pi / 2, size=2):
        quat = np.array([0.0, np.cos(yaw / 2), np.sin(yaw / 2), 0.0])  # yaw about world z, then down
        poses.append(np.concatenate([[rng.uniform(0.3, 0.7), rng.uniform(-0.2, 0.2), rng.uniform(0.6, 0.85)], quat]))
    poses.append(np.concatenate([[rng.uniform(0.4, 0.6), rng.uniform(0.1, 0.2), rng.uniform(0.6, 0.8)],
                                 QUAT_FROM_PLUS_Y]))
    return poses


def check_control_reach(controller_cls) -> None:
    """Does move_to_pose reach hidden poses, report it truthfully, and refuse unreachable ones?"""
    rng = case_rng(ASSIGNMENT, "control_reach")
    model, data = _free_scene(rng)
    controller = _new_controller(controller_cls, model, data)
    gripper = model.body("gripper_base").id
    for pose in reach_targets(rng):
        returned, _ = _quiet(controller.move_to_pose, pose.copy(), n_steps=800)
        pos_err = np.linalg.norm(data.xpos[gripper] - pose[:3])
        ang_err = quat_angle(data.xquat[gripper], pose[3:])
        assert pos_err <= REACH_POS_TOL and ang_err <= REACH_ANGLE_TOL, (
            f"after move_to_pose({np.round(pose, 3).tolist()}, n_steps=800) gripper_base is "
            f"{pos_err * 1000:.1f} mm and {np.degrees(ang_err):.2f} deg from the target "
            f"(allowed {REACH_POS_TOL * 1000:.0f} mm and {np.degrees(REACH_ANGLE_TOL):.1f} deg)"
        )
        assert returned is True or returned is np.True_, (
            f"move_to_pose reached {np.round(pose[:3], 3).tolist()} but returned {returned!r}; "
            "it must return True once converged"
        )
    far = np.array([1.6, 0.0, 0.7, 0.0, 1.0, 0.0, 0.0])
    returned, _ = _quiet(controller.move_to_pose, far, n_steps=300)
    assert returned is False or returned is np.False_, (
        f"move_to_pose returned {returned!r} for x = 1.6 m, which the gantry cannot reach "
        "(its x range is 0.15 m to 0.85 m); it must return False when it does not converge"
    )


def _width(model, data) -> float:
    ids = [model.joint("finger_left_joint").id, model.joint("finger_right_joint").id]
    return float(data.qpos[model.jnt_qposadr[ids]].sum())


def check_control_width(controller_cls) -> None:
    """Does set_gripper_width (and open_gripper) give the commanded opening, and is it readable?"""
    rng = case_rng(ASSIGNMENT, "control_width")
    model, data = _free_scene(rng)
    controller = _new_controller(controller_cls, model, data)
    commands = [("set_gripper_width", float(w)) for w in rng.uniform(0.02, 0.11, size=3)]
    commands.insert(1, ("open_gripper", float(rng.uniform(0.06, 0.1))))
    for method, width in commands:
        _quiet(getattr(controller, method), width)
        mujoco.mj_step(model, data, nstep=250)  # 0.5 s for a command that only sets targets
        measured = _width(model, data)
        assert abs(measured - width) <= WIDTH_TOL, (
            f"after {method}({width:.4f}) and 0.5 s the jaw is {measured:.4f} m open "
            f"(allowed ±{WIDTH_TOL * 1000:.0f} mm)"
        )
        reported = _number(_quiet(controller.get_width)[0], "get_width()")
        assert abs(reported - measured) <= 1e-3, (
            f"get_width() says {reported:.4f} m but the jaw is {measured:.4f} m open "
            "(allowed ±1 mm); read the two finger joints"
        )


def pad_normal_forces(model, data) -> np.ndarray:
    """Normal force (2,) in N that each finger pad presses on the object with."""
    ids = scene_ids(model)
    forces = np.zeros(2)
    wrench = np.zeros(6)
    for i in range(data.ncon):
        pair = (data.contact.geom1[i], data.contact.geom2[i])
        if ids.object_geom not in pair:
            continue
        for k, pad in enumerate(ids.finger_pad_geoms):
            if pad in pair:
                mujoco.mj_contactForce(model, data, i, wrench)
                forces[k] += wrench[0]
    return forces


def _gripper_around_box(rng: np.random.Generator):
    """A variant scene with the reference controller holding an open jaw around the box."""
    variant = sample_variant(rng)
    model = build_variant(variant)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    oracle = reference.GripperController(model, data)
    pre, grasp, _ = reference.generate_top_grasp(variant.position, np.array(variant.half_size))
    oracle.open_gripper(0.1)
    oracle.move_to_pose(pre, 500)
    oracle.move_to_pose(grasp, 300)
    return model, data


def check_control_force(controller_cls) -> None:
    """Does close_gripper squeeze with the commanded force, within 10 %?"""
    rng = case_rng(ASSIGNMENT, "control_force")
    for force in (rng.uniform(10.0, 15.0), rng.uniform(30.0, 40.0)):
        model, data = _gripper_around_box(rng)
        controller = _new_controller(controller_cls, model, data)
        _quiet(controller.close_gripper, force=float(force))
        mujoco.mj_step(model, data, nstep=300)  # 0.6 s to settle
        measured = pad_normal_forces(model, data)
        worst = np.max(np.abs(measured - force)) / force
        assert worst <= FORCE_REL_TOL, (
            f"close_gripper(force={force:.1f}) gives pad normal forces {np.round(measured, 2).tolist()} N "
            f"after 0.6 s; each must be within {FORCE_REL_TOL:.0%} of {force:.1f} N"
        )


# -- Pick Execution --------------------------------------------------------------------------


@dataclass(frozen=True)
class PickResult:
    """What one hidden pick did.

    Attributes:
        variant: the scene.
        returned: what execute_pick returned.
        start_z: object height before the pick, m.
        end_z: object height when execute_pick returned, m.
        min_hold_z: lowest object height during the 1 s hold after it returned, m.
        both_pads: both pads touch the object at the end of the hold.
        trace: every step of the pick and the hold.
        error: the exception execute_pick raised, if any.
    """

    variant: SceneVariant
    returned: object
    start_z: float
    end_z: float
    min_hold_z: float
    both_pads: bool
    trace: PickTrace
    error: str | None

    @property
    def lifted(self) -> bool:
        return self.error is None and self.end_z >= self.start_z + LIFT_MIN


_PICK_CACHE: dict[int, list[PickResult]] = {}


def run_pick(execute_pick, variant: SceneVariant) -> PickResult:
    """Run the student's execute_pick with the reference controller and poses on ``variant``."""
    model = build_variant(variant)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    ids = scene_ids(model)
    start_z = float(data.xpos[ids.object_body, 2])
    controller = reference.GripperController(model, data)
    pre, grasp, _ = reference.generate_top_grasp(variant.position, np.array(variant.half_size))
    error = None
    returned = None
    with StepTracer(model, ids.object_body, ids.finger_pad_geoms, ids.table_geom) as tracer:
        try:
            returned, _ = _quiet(execute_pick, controller, pre.copy(), grasp.copy())
        except Exception as exc:  # the student's code failed: record it, the checks report it
            error = f"{type(exc).__name__}: {exc}"
        end_z = float(data.xpos[ids.object_body, 2])
        n_before = tracer.trace.n_steps
        mujoco.mj_step(model, data, nstep=int(round(HOLD_S / model.opt.timestep)))
    hold_z = tracer.trace.object_z[n_before:]
    return PickResult(
        variant=variant,
        returned=returned,
        start_z=start_z,
        end_z=end_z,
        min_hold_z=float(min(hold_z)),
        both_pads=bool(np.all(pad_normal_forces(model, data) > 0.1)),
        trace=tracer.trace,
        error=error,
    )


def pick_results(execute_pick, n: int = 2) -> list[PickResult]:
    """The hidden picks of this execute_pick, run once and shared by the pick checks."""
    key = id(execute_pick)
    if key not in _PICK_CACHE:
        rng = case_rng(ASSIGNMENT, "pick")
        _PICK_CACHE[key] = [run_pick(execute_pick, sample_variant(rng)) for _ in range(n)]
    return _PICK_CACHE[key]


def _require_lift(result: PickResult) -> None:
    if result.error is not None:
        raise AssertionError(f"execute_pick raised {result.error}")
    assert result.lifted, (
        f"the object ended {100 * (result.end_z - result.start_z):.1f} cm above its start height; "
        f"a pick must lift it at least {100 * LIFT_MIN:.0f} cm (box half-sizes "
        f"{np.round(result.variant.half_size, 3).tolist()} m, mass {result.variant.mass:.2f} kg)"
    )


def check_pick_lift(execute_pick) -> None:
    """Does execute_pick lift the object 5 cm above its start, and say so?"""
    for result in pick_results(execute_pick):
        _require_lift(result)
        assert result.returned is True or result.returned is np.True_, (
            f"the object was lifted but execute_pick returned {result.returned!r}; it must return True"
        )


def check_pick_hold(execute_pick) -> None:
    """Is the object still held 5 cm up for 1 s after execute_pick returns?"""
    for result in pick_results(execute_pick):
        _require_lift(result)
        drop = result.min_hold_z - result.start_z
        assert drop >= LIFT_MIN, (
            f"during the {HOLD_S:.0f} s hold the object sank to {100 * drop:.1f} cm above its start "
            f"(it must stay at least {100 * LIFT_MIN:.0f} cm up)"
        )


def check_pick_contacts(execute_pick) -> None:
    """Is the lifted object held between both fingers?"""
    for result in pick_results(execute_pick):
        _require_lift(result)
        assert result.both_pads, "the lifted object is not touched by both finger pads at the end of the hold"


def check_pick_table(execute_pick) -> None:
    """Does the pick lift the object without the fingers ever touching the table?"""
    for result in pick_results(execute_pick):
        _require_lift(result)
        steps = result.trace.finger_table_steps
        assert steps == 0, (
            f"a finger pad touched the table in {steps} of {result.trace.n_steps} steps "
            f"({steps * 2} ms of simulated time); it must never touch it"
        )


# -- Quality Evaluation ----------------------------------------------------------------------


@dataclass(frozen=True)
class MetricState:
    """A known contact state made by the reference code."""

    name: str
    model: mujoco.MjModel
    data: mujoco.MjData
    expected: dict


_METRIC_STATES: list[MetricState] = []


def metric_states() -> list[MetricState]:
    """Three states: the box held in the air, squeezed on the table, and resting alone."""
    if _METRIC_STATES:
        return _METRIC_STATES
    rng = case_rng(ASSIGNMENT, "metrics")
    states = []
    # Held in the air.
    variant = sample_variant(rng)
    model = build_variant(variant)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    controller = reference.GripperController(model, data)
    pre, grasp, _ = reference.generate_top_grasp(variant.position, np.array(variant.half_size))
    _quiet(reference.execute_pick, controller, pre, grasp)
    states.append(("held in the air", model, data))
    # Squeezed while resting on the table: table contacts must not count.
    model, data = _gripper_around_box(rng)
    reference.GripperController(model, data).close_gripper(force=float(rng.uniform(15, 35)))
    mujoco.mj_step(model, data, nstep=100)
    states.append(("squeezed on the table", model, data))
    # Resting alone.
    model, data = _free_scene(rng)
    mujoco.mj_step(model, data, nstep=50)
    states.append(("resting on the table", model, data))
    for name, model, data in states:
        mujoco.mj_forward(model, data)
        expected = reference.evaluate_grasp_quality(model, data, scene_ids(model).object_body)
        _METRIC_STATES.append(MetricState(name, model, data, expected))
    return _METRIC_STATES


def _student_metrics(evaluate_grasp_quality, state: MetricState) -> dict:
    data = copy.copy(state.data)
    result, _ = _quiet(evaluate_grasp_quality, state.model, data, scene_ids(state.model).object_body)
    if not isinstance(result, dict):
        raise AssertionError(f"evaluate_grasp_quality must return a dict; got {type(result).__name__}")
    missing = {"n_contacts", "total_force", "contact_points", "contact_span", "quality_score"} - set(result)
    assert not missing, f"evaluate_grasp_quality's dict lacks the keys {sorted(missing)}"
    return result


def _close(got: float, want: float, rel: float, what: str, state: MetricState) -> None:
    allowed = max(1e-6, rel * abs(want))
    assert abs(got - want) <= allowed, (
        f"{what} is {got:.6g} for the box {state.name}; it is {got - want:+.3g} off "
        f"(allowed ±{allowed:.2g})"
    )


def check_metrics_contacts(evaluate_grasp_quality) -> None:
    """Are exactly the gripper's contacts with the object counted and located?"""
    for state in metric_states():
        got = _student_metrics(evaluate_grasp_quality, state)
        n = int(_number(got["n_contacts"], "n_contacts"))
        want_n = state.expected["n_contacts"]
        assert n == want_n, (
            f"n_contacts is {n} for the box {state.name}, but {want_n} of its "
            f"{state.data.ncon} contacts are between the object and the gripper (only those count)"
        )
        try:
            points = np.array(got["contact_points"], dtype=float).reshape(-1, 3)
        except (TypeError, ValueError) as exc:
            raise AssertionError("contact_points must be a list of (3,) positions") from exc
        want = np.array(state.expected["contact_points"]).reshape(-1, 3)
        assert points.shape == want.shape, f"contact_points holds {len(points)} points; n_contacts says {want_n}"
        got_sorted = points[np.lexsort(points.T)]
        want_sorted = want[np.lexsort(want.T)]
        err = float(np.max(np.abs(got_sorted - want_sorted))) if len(want) else 0.0
        assert err <= 1e-6, f"contact_points differ from the contacts' positions by up to {err:.2g} m"


def check_metrics_force(evaluate_grasp_quality) -> None:
    """Is total_force the summed contact force of the grasp contacts?"""
    for state in metric_states():
        got = _student_metrics(evaluate_grasp_quality, state)
        got_value = _number(got["total_force"], "total_force")
        _close(got_value, state.expected["total_force"], 0.01, "total_force (N)", state)


def check_metrics_span(evaluate_grasp_quality) -> None:
    """Is contact_span the diagonal of the box around the grasp contacts?"""
    for state in metric_states():
        got = _student_metrics(evaluate_grasp_quality, state)
        got_value = _number(got["contact_span"], "contact_span")
        _close(got_value, state.expected["contact_span"], 1e-4, "contact_span (m)", state)


def check_metrics_score(evaluate_grasp_quality) -> None:
    """Is quality_score computed from the grasp contacts as the handout defines it?"""
    for state in metric_states():
        got = _student_metrics(evaluate_grasp_quality, state)
        got_value = _number(got["quality_score"], "quality_score")
        _close(got_value, state.expected["quality_score"], 1e-4, "quality_score", state)
