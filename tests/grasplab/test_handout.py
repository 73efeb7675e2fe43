"""grasplab.handout: the handout's controller, pick and metric, and what each of their faults does."""

from __future__ import annotations

import contextlib
import io

import mujoco
import numpy as np
import pytest

from autograder.assignments.lab07_01 import reference
from autograder.core.replay import _Stepper
from grasplab import experiments, handout, load_scene, object_size, scene_ids

PLANNER = reference.generate_top_grasp


@pytest.fixture(scope="module")
def pick():
    return experiments.handout_pick(PLANNER)


def _controller(model, data):
    with contextlib.redirect_stdout(io.StringIO()):
        return handout.GripperController(model, data)


def test_handout_controller_finds_the_scene_actuators():
    """Does the handout's name rule find the five arm servos and the two finger servos, in the scene's order?"""
    model, data = load_scene()
    controller = _controller(model, data)
    assert controller.arm_actuator_ids == [0, 1, 2, 3, 4]
    assert controller.finger_actuator_ids == [5, 6]


def test_every_servo_clamps_its_ctrl():
    """Is every actuator ctrllimited, so that kp * error far past the range acts exactly as the range's end?"""
    model, data = load_scene()
    assert model.actuator_ctrllimited.all()
    z = 2
    results = []
    for ctrl in (-1.94, -0.45):
        data_k = mujoco.MjData(model)
        mujoco.mj_forward(model, data_k)
        data_k.ctrl[z] = ctrl
        mujoco.mj_step(model, data_k, nstep=50)
        results.append(data_k.qpos.copy())
    np.testing.assert_array_equal(results[0], results[1])
    assert not np.allclose(results[0], data.qpos)  # it did move


def test_kp_error_still_converges_in_the_outer_loop(pick):
    """Does the handout's move_to_pose reach the pre-grasp in 83 steps and the grasp in 27, and report success?"""
    assert pick.pre_grasp_steps == 83
    assert pick.grasp_steps == 27
    assert pick.lifted


def test_saturated_servos_lurch_at_the_slides_top_speed(pick):
    """Is the gripper's top speed on the way down 1.5 m/s, the slide's forcerange over its damping?"""
    model = load_scene()[0]
    z_joint = model.actuator_trnid[2, 0]
    top = model.actuator_forcerange[2, 1] / model.dof_damping[model.jnt_dofadr[z_joint]]
    assert top == pytest.approx(1.5)
    assert pick.peak_speed == pytest.approx(top, abs=0.01)
    assert pick.peak_speed_lift == pytest.approx(np.sqrt(2) * top, abs=0.02)  # y and z both saturated


def test_move_to_pose_ignores_the_wrist():
    """Asked for a pre-grasp turned 45 degrees, does the handout's move_to_pose return True with all 45 left?"""
    check = experiments.handout_wrist(PLANNER, yaw=np.pi / 4)
    assert check.converged and check.steps == 83
    assert np.degrees(check.orientation_error) == pytest.approx(45.0, abs=0.1)


def test_the_last_saturated_command_stays_in_ctrl(pick):
    """When move_to_pose(grasp) returns, is the z ctrl -1.94 (clamped to -0.45, the bottom), so the arm goes on down?"""
    assert pick.z_ctrl_after_grasp == pytest.approx(-1.9375, abs=1e-6)
    assert pick.z_target_after_grasp == pick.z_ctrlrange[0] == pytest.approx(-0.45)
    close = pick.phase("close")
    assert pick.series.gripper_z[close.stop - 1] < pick.series.gripper_z[close.start] - 0.02
    assert np.count_nonzero(pick.series.pads_on_table[:pick.phase("grasp").stop]) == 0
    assert pick.pads_on_table_steps == pick.table_steps_after_grasp == 178


def test_pads_on_table_count_is_what_the_grader_counts(pick):
    """Replayed through the grader's own stepper with the commands the pick left, are the 178 table steps the same,
    and is the box carried the 33 to 35 cm sideways that the notebook quotes (on either supported MuJoCo)?"""
    model, data = load_scene()
    stepper = _Stepper(model, data)
    for ctrl in pick.series.ctrl:
        data.ctrl[:] = ctrl
        stepper.step()
    assert stepper.touching == pick.pads_on_table_with_hold == 178
    assert 0.325 <= pick.object_moved_xy_hold < 0.355  # 0.327 m on MuJoCo 4.1.0, 0.350 m on 4.2.0


def test_close_gripper_squeezes_at_the_force_limit_whatever_is_asked():
    """For 5, 20, 30 and 60 N asked, is the finger target -0.05 m and each pad's normal force 60.0 N?"""
    runs = experiments.handout_squeeze(PLANNER, forces=(5.0, 20.0, 30.0, 60.0))
    model = load_scene()[0]
    for run in runs:
        np.testing.assert_allclose(run.ctrl, -run.asked)
        np.testing.assert_allclose(run.target, model.actuator_ctrlrange[5, 0])
        np.testing.assert_allclose(run.actuator_force, -60.0)
        np.testing.assert_allclose(run.pad_force, 60.0, atol=0.1)


def test_lift_check_guesses_the_start_from_the_grasp():
    """Does the handout's check call a box lifted only above grasp z - 0.05 + 0.05, i.e. above grasp z?"""
    grasp = np.array([0.5, 0.0, 0.48, 0.0, 1.0, 0.0, 0.0])
    assert handout.lift_check(0.4801, grasp)
    assert not handout.lift_check(0.4799, grasp)


def test_guess_is_exact_only_for_a_6_cm_box():
    """Is grasp z - 0.05 the real start of a 6 cm box only, demanding 4.0 cm of a 4 cm box and 8.0 of a 12 cm?"""
    assert experiments.exact_guess_box_height(PLANNER) == pytest.approx(0.06, abs=1e-6)
    four, six, twelve = (experiments.guessed_start(PLANNER, h) for h in (0.02, 0.03, 0.06))
    assert six.guess_error == pytest.approx(0.0, abs=1e-9)
    assert four.rise_needed == pytest.approx(0.04, abs=1e-6)
    assert twelve.rise_needed == pytest.approx(0.08, abs=1e-6)
    assert four.passes(0.045) and not four.passes(0.035)  # a 4.5 cm rise counts, short of the lab's 5 cm
    assert not twelve.passes(0.06) and twelve.passes(0.085)  # a real 6 cm lift does not count


def test_metric_of_a_box_resting_on_the_table():
    """Untouched on the table, does the handout count 4 contacts and 1.96 N, but score 0 (under its 5 N)?"""
    count = experiments.resting_box_contacts()
    assert count.by_partner == {"table_top": 4}
    assert count.handout["n_contacts"] == 4
    assert count.handout["total_force"] == pytest.approx(0.2 * 9.81, abs=0.005)
    assert count.handout["quality_score"] == 0


def test_metric_of_a_box_squeezed_on_the_table():
    """Squeezed while it stands on the table, does the handout count 12 contacts (4 table, 4 per pad) and score 1?"""
    count = experiments.squeezed_box_contacts(PLANNER)
    assert count.by_partner == {"table_top": 4, "finger_left_pad": 4, "finger_right_pad": 4}
    assert count.handout["n_contacts"] == 12
    assert count.handout["quality_score"] == pytest.approx(1.0)


def test_handout_quality_saturates_on_one_pad():
    """Does one pad alone make 4 box-box contacts, so that the handout's min(1, n / 4) is 1 from either pad?"""
    count = experiments.squeezed_box_contacts(PLANNER)
    for pad in ("finger_left_pad", "finger_right_pad"):
        assert count.by_partner[pad] == 4
        assert min(1.0, count.by_partner[pad] / 4) == 1.0


def test_handout_pick_runs_its_own_code_unchanged():
    """Does the module's execute_pick print the handout's steps and return the handout's verdict?"""
    model, data = load_scene()
    position = data.xpos[scene_ids(model).object_body].copy()
    pre, grasp, _ = PLANNER(position, object_size(model))
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        lifted = handout.execute_pick(handout.GripperController(model, data), pre, grasp)
    assert lifted is True
    assert "Step 5: Lift object..." in out.getvalue()
