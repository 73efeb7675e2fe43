"""autograder.engine.inkernel: the hidden tests, run in the instructor's own kernel, pass the reference and fail
wrong answers; without the debugging flag they refuse and say how to grade instead.

Every graded cell is checked on the reference (it must pass) and on at least one wrong implementation
(it must raise AssertionError with a message that says what was measured).
"""

from __future__ import annotations

import numpy as np
import pytest

from autograder.assignments.lab07_01 import reference
from autograder.core import registry
from autograder.engine import inkernel

LAB = registry.get("lab07_01")


@pytest.fixture(autouse=True)
def _in_kernel_checks_on(monkeypatch):
    monkeypatch.setenv(inkernel.FLAG, "1")


def check(grade_id: str, fn) -> None:
    """The hidden test of the main lab's cell ``grade_id`` on ``fn``."""
    inkernel.check("lab07_01", grade_id, fn)


@pytest.mark.parametrize(("assignment_id", "grade_id"), [("lab07_01", "pose_position"),
                                                      ("lab07_01_extensions", "closure_cone")])
@pytest.mark.parametrize("flag", [None, "0", "yes"])
def test_without_the_flag_a_check_refuses_and_says_how_to_grade(monkeypatch, assignment_id, grade_id, flag):
    """Unless GRASPLAB_IN_KERNEL_CHECKS=1, does a hidden test refuse before calling the student's code, naming
    the flag and both ways to grade the assignment (nbgrader autograde and python -m autograder grade)?"""
    if flag is None:
        monkeypatch.delenv(inkernel.FLAG, raising=False)
    else:
        monkeypatch.setenv(inkernel.FLAG, flag)
    called = []
    with pytest.raises(inkernel.InKernelChecksOff) as refused:
        inkernel.check(assignment_id, grade_id, lambda *args, **kwargs: called.append(args))
    message = str(refused.value)
    assert "GRASPLAB_IN_KERNEL_CHECKS=1" in message and grade_id in message, message
    assert f"nbgrader autograde {assignment_id}" in message, message
    assert f"python -m autograder grade {assignment_id}" in message, message
    assert called == []


def test_the_first_check_says_on_stdout_that_it_runs_unsandboxed(monkeypatch, capsys):
    """Does the first in-kernel check print a one-line notice naming the flag on stdout, and later ones nothing?"""
    monkeypatch.setattr(inkernel, "_ANNOUNCED", [])
    check("pose_position", reference.generate_top_grasp)
    first = capsys.readouterr()
    assert first.out.count("\n") == 1 and inkernel.FLAG in first.out and "unsandboxed" in first.out, first.out
    check("pose_width", reference.generate_top_grasp)
    assert capsys.readouterr().out == ""


def test_reference_passes_every_check():
    """Does the reference solution pass all fourteen hidden checks?"""
    assert len(LAB.cells) == 14
    for cell in LAB.cells:
        check(cell.grade_id, getattr(reference, cell.function))


def negated_quaternions(*args, **kwargs):
    pre, grasp, width = reference.generate_top_grasp(*args, **kwargs)
    pre[3:] *= -1
    grasp[3:] = [0.0, 0.0, -1.0, 0.0]  # yawed by 180 deg: the same jaw, mirrored
    return pre, grasp, width


def test_q_and_minus_q_and_the_mirrored_jaw_all_pass():
    """Are -q, and the jaw turned by 180 deg about its approach axis, accepted as the same grasp?"""
    check("pose_orientation", negated_quaternions)
    check("pose_position", negated_quaternions)


def handout_top_grasp(object_pos, object_size, gripper_height=0.1):
    return reference.generate_top_grasp(object_pos, object_size, gripper_height)


def hard_coded_top_grasp(object_pos, object_size, gripper_height=0.1):
    """The default box's answer, whatever the box."""
    return (np.array([0.5, 0, 0.56, 0, 1, 0, 0]), np.array([0.5, 0, 0.48, 0, 1, 0, 0]), 0.05)


def unnormalised(*args, **kwargs):
    pre, grasp, width = reference.generate_top_grasp(*args, **kwargs)
    return pre, np.concatenate([grasp[:3], [0.0, 0.707, 0.0, 0.0]]), width


@pytest.mark.parametrize(("grade_id", "wrong", "message"), [
    ("pose_position", hard_coded_top_grasp, "mm from where it should be"),
    ("pose_width", hard_coded_top_grasp, "gripper_width"),
    ("pose_orientation", unnormalised, "unit quaternion"),
    ("pose_orientation", lambda *a: (np.zeros(7), np.zeros(7), 0.05), "norm"),
    ("pose_position", lambda *a: (1, 2), "must return"),
    ("pose_position", lambda *a: ([1, 2, 3], np.zeros(7), 0.05), "7 finite numbers"),
])
def test_wrong_poses_fail_with_a_measurement(grade_id, wrong, message):
    """Does each pose check reject a wrong or hard-coded answer, saying what it measured?"""
    with pytest.raises(AssertionError, match=message):
        check(grade_id, wrong)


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


@pytest.mark.parametrize(("grade_id", "wrong", "message"), [
    ("control_force", NoForce, "within 10%"),
    ("control_force", HandoutClose, "within 10%"),
    ("control_reach", Lying, "from the target"),
    ("control_reach", Pessimist, "returned False"),
    ("control_width", WholeWidthPerFinger, "open"),
    ("control_width", WrongReader, "get_width"),
])
def test_wrong_controllers_fail_with_a_measurement(grade_id, wrong, message):
    """Does each control check reject a controller that is wrong in its one respect?"""
    with pytest.raises(AssertionError, match=message):
        check(grade_id, wrong)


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


@pytest.mark.parametrize(("grade_id", "wrong", "message"), [
    ("pick_lift", pick_without_closing, "at least 5 cm"),
    ("pick_lift", pick_that_lies, "returned False"),
    ("pick_lift", pick_that_raises, "RuntimeError: boom"),
    ("pick_hold", pick_then_let_go, "sank"),
    ("pick_table", pick_that_scrapes_the_table, "touched the table"),
    ("pick_contacts", pick_without_closing, "at least 5 cm"),
])
def test_wrong_picks_fail_with_a_measurement(grade_id, wrong, message):
    """Does each pick check reject a pick that fails in its respect?"""
    with pytest.raises(AssertionError, match=message):
        check(grade_id, wrong)


def test_pick_contacts_needs_both_fingers(monkeypatch):
    """If only one pad touched the lifted object, would the pick_contacts check fail?"""
    from autograder.core import picks

    monkeypatch.setattr(picks, "pad_normal_forces", lambda model, data: np.array([30.0, 0.0]))
    with pytest.raises(AssertionError, match="both finger pads"):
        check("pick_contacts", one_finger_pick)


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


@pytest.mark.parametrize(("grade_id", "wrong", "message"), [
    ("metrics_contacts", handout_metrics, "only those count"),
    ("metrics_force", handout_metrics, "total_force"),
    ("metrics_force", _tweak("total_force", lambda f: 0.5 * f), "total_force"),
    ("metrics_span", _tweak("contact_span", lambda s: s + 0.01), "contact_span"),
    ("metrics_score", _tweak("quality_score", lambda s: 1.0), "quality_score"),
    ("metrics_contacts", _tweak("contact_points", lambda p: [x + 0.001 for x in p]), "are not the positions"),
    ("metrics_contacts", lambda *a: [1, 2], "must return a dict"),
    ("metrics_contacts", lambda *a: {"n_contacts": 0}, "lacks the keys"),
])
def test_wrong_metrics_fail_with_a_measurement(grade_id, wrong, message):
    """Does each metric check reject a metric that is wrong in its respect?"""
    with pytest.raises(AssertionError, match=message):
        check(grade_id, wrong)


def test_checks_write_nothing_to_stderr(capfd):
    """Do passing checks stay silent on stderr, even when the student's code prints there?"""
    import sys

    def noisy(*args, **kwargs):
        print("debug", file=sys.stderr)
        return reference.generate_top_grasp(*args, **kwargs)

    check("pose_position", noisy)
    check("pick_lift", reference.execute_pick)
    assert capfd.readouterr().err == ""


def test_a_failing_extension_check_raises_the_judges_message():
    """Does an extensions check raise AssertionError carrying the judge's explanation, for nbgrader to show?"""
    with pytest.raises(AssertionError, match="must be a numeric array with 3 columns"):
        inkernel.check("lab07_01_extensions", "closure_cone", lambda normal, mu, m=8: "not an array")
