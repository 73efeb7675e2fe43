"""autograder.checks: the hidden tests pass the reference and fail wrong answers.

Every check is run on the reference (it must pass) and on at least one wrong implementation
(it must raise AssertionError with a message that says what was measured).
"""

from __future__ import annotations

import numpy as np
import pytest

from autograder import checks, reference


def test_reference_passes_every_check():
    """Does the reference solution pass all fourteen hidden checks?"""
    impl = {"pose": reference.generate_top_grasp, "control": reference.GripperController,
            "pick": reference.execute_pick, "metrics": reference.evaluate_grasp_quality}
    names = [n for n in dir(checks) if n.startswith("check_")]
    assert len(names) == 14
    for name in names:
        getattr(checks, name)(impl[name.split("_")[1]])


def negated_quaternions(*args, **kwargs):
    pre, grasp, width = reference.generate_top_grasp(*args, **kwargs)
    pre[3:] *= -1
    grasp[3:] = [0.0, 0.0, -1.0, 0.0]  # yawed by 180 deg: the same jaw, mirrored
    return pre, grasp, width


def test_q_and_minus_q_and_the_mirrored_jaw_all_pass():
    """Are -q, and the jaw turned by 180 deg about its approach axis, accepted as the same grasp?"""
    checks.check_pose_orientation(negated_quaternions)
    checks.check_pose_position(negated_quaternions)


def handout_top_grasp(object_pos, object_size, gripper_height=0.1):
    return reference.generate_top_grasp(object_pos, object_size, gripper_height)


def hard_coded_top_grasp(object_pos, object_size, gripper_height=0.1):
    """The default box's answer, whatever the box."""
    return (np.array([0.5, 0, 0.56, 0, 1, 0, 0]), np.array([0.5, 0, 0.48, 0, 1, 0, 0]), 0.05)


def unnormalised(*args, **kwargs):
    pre, grasp, width = reference.generate_top_grasp(*args, **kwargs)
    return pre, np.concatenate([grasp[:3], [0.0, 0.707, 0.0, 0.0]]), width


@pytest.mark.parametrize(("check", "wrong", "message"), [
    (checks.check_pose_position, hard_coded_top_grasp, "mm from where it should be"),
    (checks.check_pose_width, hard_coded_top_grasp, "gripper_width"),
    (checks.check_pose_orientation, unnormalised, "unit quaternion"),
    (checks.check_pose_orientation, lambda *a: (np.zeros(7), np.zeros(7), 0.05), "norm"),
    (checks.check_pose_position, lambda *a: (1, 2), "must return"),
    (checks.check_pose_position, lambda *a: ([1, 2, 3], np.zeros(7), 0.05), "7 finite numbers"),
])
def test_wrong_poses_fail_with_a_measurement(check, wrong, message):
    """Does each pose check reject a wrong or hard-coded answer, saying what it measured?"""
    with pytest.raises(AssertionError, match=message):
        check(wrong)


class NoForce(reference.GripperController):
    def close_gripper(self, force=20):
        super().close_gripper(force=20)


class HandoutClose(reference.GripperController):
    def close_gripper(self, force=20):
        self.data.ctrl[self.finger_actuator_ids] = -force


class Lying(reference.GripperController):
    def move_to_pose(self, target_pose, n_steps=500):
        return True


class Pessimist(reference.GripperController):
    def move_to_pose(self, target_pose, n_steps=500):
        super().move_to_pose(target_pose, n_steps)
        return False


class WholeWidthPerFinger(reference.GripperController):
    def set_gripper_width(self, target_width, force_limit=20):
        super().set_gripper_width(2 * target_width, force_limit)


class WrongReader(reference.GripperController):
    def get_width(self):
        return float(self.data.qpos[self.finger_qpos_adr[0]])


@pytest.mark.parametrize(("check", "wrong", "message"), [
    (checks.check_control_force, NoForce, "within 10%"),
    (checks.check_control_force, HandoutClose, "within 10%"),
    (checks.check_control_reach, Lying, "from the target"),
    (checks.check_control_reach, Pessimist, "returned False"),
    (checks.check_control_width, WholeWidthPerFinger, "open"),
    (checks.check_control_width, WrongReader, "get_width"),
])
def test_wrong_controllers_fail_with_a_measurement(check, wrong, message):
    """Does each control check reject a controller that is wrong in its one respect?"""
    with pytest.raises(AssertionError, match=message):
        check(wrong)


def pick_without_closing(controller, pre_grasp, grasp, lift_height=0.15):
    controller.open_gripper(0.1)
    controller.move_to_pose(pre_grasp, 500)
    controller.move_to_pose(grasp, 300)
    lift = grasp.copy()
    lift[2] += lift_height
    controller.move_to_pose(lift, 500)
    return True


def pick_then_let_go(controller, pre_grasp, grasp, lift_height=0.15):
    reference.execute_pick(controller, pre_grasp, grasp, lift_height)
    controller.data.ctrl[controller.finger_actuator_ids] = 0.06  # lets go as soon as it returns
    return True


def pick_that_scrapes_the_table(controller, pre_grasp, grasp, lift_height=0.15):
    beside = pre_grasp.copy()
    beside[0] -= 0.15  # well clear of the box ...
    controller.open_gripper(0.1)
    controller.move_to_pose(beside, 500)
    down = beside.copy()
    down[2] = 0.44  # ... with the fingertips pressed 1 cm into the table top
    controller.move_to_pose(down, 300)
    controller.move_to_pose(beside, 300)
    return reference.execute_pick(controller, pre_grasp, grasp, lift_height)


def pick_that_lies(controller, pre_grasp, grasp, lift_height=0.15):
    reference.execute_pick(controller, pre_grasp, grasp, lift_height)
    return False


def pick_that_raises(controller, pre_grasp, grasp, lift_height=0.15):
    raise RuntimeError("boom")


def one_finger_pick(controller, pre_grasp, grasp, lift_height=0.15):
    return reference.execute_pick(controller, pre_grasp, grasp, lift_height)


@pytest.mark.parametrize(("check", "wrong", "message"), [
    (checks.check_pick_lift, pick_without_closing, "at least 5 cm"),
    (checks.check_pick_lift, pick_that_lies, "returned False"),
    (checks.check_pick_lift, pick_that_raises, "RuntimeError: boom"),
    (checks.check_pick_hold, pick_then_let_go, "sank"),
    (checks.check_pick_table, pick_that_scrapes_the_table, "touched the table"),
    (checks.check_pick_contacts, pick_without_closing, "at least 5 cm"),
])
def test_wrong_picks_fail_with_a_measurement(check, wrong, message):
    """Does each pick check reject a pick that fails in its respect?"""
    with pytest.raises(AssertionError, match=message):
        check(wrong)


def test_pick_contacts_needs_both_fingers(monkeypatch):
    """If only one pad touched the lifted object, would check_pick_contacts fail?"""
    from autograder import judge

    monkeypatch.setattr(judge, "pad_normal_forces", lambda model, data: np.array([30.0, 0.0]))
    with pytest.raises(AssertionError, match="both finger pads"):
        checks.check_pick_contacts(one_finger_pick)


def handout_metrics(model, data, object_body_id):
    """The handout's version: every contact of the object counts, the table's too."""
    out = {"n_contacts": 0, "total_force": 0.0, "contact_points": []}
    force = np.zeros(6)
    import mujoco

    for i in range(data.ncon):
        c = data.contact[i]
        if object_body_id in (model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]):
            out["n_contacts"] += 1
            out["contact_points"].append(c.pos.copy())
            mujoco.mj_contactForce(model, data, i, force)
            out["total_force"] += np.linalg.norm(force[:3])
    pts = np.array(out["contact_points"]).reshape(-1, 3)
    out["contact_span"] = float(np.linalg.norm(pts.max(0) - pts.min(0))) if len(pts) >= 2 else 0
    n, f = out["n_contacts"], out["total_force"]
    out["quality_score"] = min(1.0, f / 50) * min(1.0, n / 4) if n >= 2 and f > 5 else 0
    return out


def _tweak(key, fn):
    def metrics(model, data, object_body_id):
        out = reference.evaluate_grasp_quality(model, data, object_body_id)
        out[key] = fn(out[key])
        return out
    return metrics


@pytest.mark.parametrize(("check", "wrong", "message"), [
    (checks.check_metrics_contacts, handout_metrics, "only those count"),
    (checks.check_metrics_force, handout_metrics, "total_force"),
    (checks.check_metrics_force, _tweak("total_force", lambda f: 0.5 * f), "total_force"),
    (checks.check_metrics_span, _tweak("contact_span", lambda s: s + 0.01), "contact_span"),
    (checks.check_metrics_score, _tweak("quality_score", lambda s: 1.0), "quality_score"),
    (checks.check_metrics_contacts, _tweak("contact_points", lambda p: [x + 0.001 for x in p]), "differ"),
    (checks.check_metrics_contacts, lambda *a: [1, 2], "must return a dict"),
    (checks.check_metrics_contacts, lambda *a: {"n_contacts": 0}, "lacks the keys"),
])
def test_wrong_metrics_fail_with_a_measurement(check, wrong, message):
    """Does each metric check reject a metric that is wrong in its respect?"""
    with pytest.raises(AssertionError, match=message):
        check(wrong)


def test_checks_write_nothing_to_stderr(capfd):
    """Do passing checks stay silent on stderr, even when the student's code prints there?"""
    import sys

    def noisy(*args, **kwargs):
        print("debug", file=sys.stderr)
        return reference.generate_top_grasp(*args, **kwargs)

    checks.check_pose_position(noisy)
    checks.check_pick_lift(reference.execute_pick)
    assert capfd.readouterr().err == ""
