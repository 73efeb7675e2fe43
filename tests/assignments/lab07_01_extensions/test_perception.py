"""Perception: the reference estimates a box's pose and size from the top camera's depth and segmentation
images (the extensions' perception oracle renders them and measures the errors)."""

from __future__ import annotations

import contextlib
import io

import mujoco
import numpy as np
import pytest

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01_extensions.oracles.perception import decoy, decoy_variant, observe, pose_errors
from autograder.assignments.lab07_01_extensions.reference import estimate_object_pose, min_area_rectangle
from grasplab.variants import SceneVariant, sample_variant


def _estimate(view):
    return estimate_object_pose(view.model, view.data, view.depth, view.segmentation, "top",
                                view.model.geom("target_object_geom").id)


def test_rectangle_of_a_known_square():
    """Is the smallest rectangle around a turned square that square: its centre, angle and half-side?"""
    angle = 0.3
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * 0.02
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    centre, found, half = min_area_rectangle(corners @ rot.T + [0.5, 0.1])
    np.testing.assert_allclose(centre, [0.5, 0.1], atol=1e-12)
    np.testing.assert_allclose(half, [0.02, 0.02], atol=1e-12)
    assert abs((found - angle + np.pi / 4) % (np.pi / 2) - np.pi / 4) < 1e-9


def test_randomized_boxes_within_5_mm_5_deg_3_mm():
    """On 20 randomized, turned boxes, is the estimate within 5 mm, 5 degrees and 3 mm of the truth?"""
    rng = np.random.default_rng(0)
    worst = np.zeros(3)
    for _ in range(20):
        variant = sample_variant(rng, yaw_range=(-np.pi / 2, np.pi / 2))
        worst = np.maximum(worst, pose_errors(variant, *_estimate(observe(variant))))
    assert worst[0] <= 0.005 and np.degrees(worst[1]) <= 5.0 and worst[2] <= 0.003, worst


def test_the_estimate_feeds_the_main_labs_planner_and_picks():
    """Does the main lab's top grasp, planned from the estimate alone, lift boxes 5 cm?"""
    rng = np.random.default_rng(4)
    lifted = 0
    for _ in range(5):
        variant = sample_variant(rng)  # the main lab's planner grasps along x: boxes without yaw
        view = observe(variant)
        model, data = view.model, view.data
        position, _, half_size = _estimate(view)
        pre, grasp, _ = reference.generate_top_grasp(position, half_size)
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)
        with contextlib.redirect_stdout(io.StringIO()):
            lifted += bool(reference.execute_pick(reference.GripperController(model, data), pre, grasp))
    assert lifted == 5


def test_an_unseen_box_says_what_to_do():
    """If the gripper hides the box, is the error telling the student to move it or change camera?"""
    variant = sample_variant(np.random.default_rng(1))
    view = observe(variant)
    with pytest.raises(ValueError, match="move the gripper out of its view"):
        _estimate(view._replace(segmentation=np.full_like(view.segmentation, -1)))


def test_either_reading_of_a_box_counts_and_blame_stays_where_it_belongs():
    """Is a box read turned by 90 deg with swapped sizes right; a near-square box with sizes within noise right;
    a yaw in degrees wrong in yaw only; a yaw 90 deg off with unswapped sizes wrong in size only?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.035, 0.04), 0.2, 0.8, yaw=0.5)
    right = pose_errors(box, box.position, 0.5 + np.pi / 2, np.array([0.035, 0.02, 0.04]))
    assert right.yaw < 1e-9 and right.size < 1e-9
    square = SceneVariant((0.5, 0.0), (0.03, 0.0302, 0.04), 0.2, 0.8, yaw=0.3)
    noisy = pose_errors(square, square.position, 0.3, np.array([0.0305, 0.0297, 0.04]))
    assert noisy.yaw < 1e-9 and noisy.size == pytest.approx(0.0005)
    degrees = pose_errors(box, box.position, np.degrees(0.5), np.array(box.half_size))
    assert degrees.yaw > np.radians(5) and degrees.size < 1e-9
    turned = pose_errors(box, box.position, 0.5 + np.pi / 2, np.array(box.half_size))
    assert turned.yaw < 1e-9 and turned.size == pytest.approx(0.015)


def test_the_decoy_is_another_box_elsewhere_turned_another_way():
    """Is the decoy the box of half-sizes 5 x 4.5 x 1.5 cm at (0.25, -0.3) on the table, turned 1 rad further than the
    true box, of the true box's mass, friction and shape, and does its scene hold it there with the gripper parked at
    gantry x -0.35, y 0.35 (gripper_base at (0.15, 0.35, 0.8), its home less 0.35 m in x and plus 0.35 m in y)?"""
    true = SceneVariant((0.5, 0.05), (0.02, 0.03, 0.025), 0.2, 0.8, yaw=0.5)
    other = decoy_variant(true)
    assert (other.xy, other.half_size, other.yaw) == ((0.25, -0.3), (0.05, 0.045, 0.015), 1.5)
    assert (other.mass, other.friction, other.shape) == (0.2, 0.8, "box")
    model, data = decoy(true)
    np.testing.assert_allclose(data.body("target_object").xpos, [0.25, -0.3, 0.4 + 0.015], atol=1e-12)
    np.testing.assert_allclose(data.body("target_object").xquat, [np.cos(0.75), 0.0, 0.0, np.sin(0.75)], atol=1e-12)
    np.testing.assert_allclose(data.body("gripper_base").xpos, [0.15, 0.35, 0.8], atol=1e-12)
    assert model.geom("target_object_geom").size.tolist() == [0.05, 0.045, 0.015]


def test_the_default_yaw_tolerance_is_5_deg():
    """Does pose_errors' yaw tolerance default to 5 deg: with x and y swapped, a yaw 5.5 deg off is a wrong yaw, so
    the sizes are judged on their own (right), while 4.5 deg off the yaw picks the reading and the sizes are 15 mm
    off?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.035, 0.04), 0.2, 0.8, yaw=0.5)
    swapped = np.array([0.035, 0.02, 0.04])
    wrong = pose_errors(box, box.position, 0.5 + np.radians(5.5), swapped)
    assert wrong.yaw == pytest.approx(np.radians(5.5)) and wrong.size == pytest.approx(0.0, abs=1e-12)
    close = pose_errors(box, box.position, 0.5 + np.radians(4.5), swapped)
    assert close.yaw == pytest.approx(np.radians(4.5)) and close.size == pytest.approx(0.015)


def test_a_yaw_exactly_at_the_tolerance_is_within_it():
    """Is a yaw exactly yaw_tol off within it: with yaw_tol=0, an exactly right yaw (error exactly 0) still says which
    size is x, so x and y swapped are 15 mm off?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.035, 0.04), 0.2, 0.8, yaw=0.5)
    got = pose_errors(box, box.position, 0.5, np.array([0.035, 0.02, 0.04]), yaw_tol=0.0)
    assert got.yaw == 0.0 and got.size == pytest.approx(0.015)


def test_errors_of_an_estimate_given_as_columns():
    """Does pose_errors read a position and half-sizes of any shape holding 3 numbers, e.g. columns (3, 1): a centre
    3 mm along x and 4 mm along y off is 5 mm off, and one half-size 1 mm too long is 1 mm off?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.035, 0.04), 0.2, 0.8)
    column = (box.position + [0.003, 0.004, 0.0]).reshape(3, 1)
    got = pose_errors(box, column, 0.0, np.array([[0.021], [0.035], [0.04]]))
    assert got == pytest.approx((0.005, 0.0, 0.001))


def test_the_camera_renders_1280_by_960_with_the_gripper_parked_out_of_view():
    """Does observe render the top camera's depth and segmentation images 1280 pixels wide and 960 high, with the
    gripper parked at gantry x -0.35, y 0.35 (gripper_base at (0.15, 0.35, 0.8)), so that only the floor, the table
    top and the box are seen?"""
    view = observe(SceneVariant((0.5, 0.05), (0.02, 0.03, 0.025), 0.2, 0.8, yaw=0.5))
    assert view.depth.shape == (960, 1280) and view.segmentation.shape == (960, 1280)
    np.testing.assert_allclose(view.data.body("gripper_base").xpos, [0.15, 0.35, 0.8], atol=1e-12)
    seen = {view.model.geom(int(i)).name for i in np.unique(view.segmentation) if i >= 0}
    assert seen == {"floor", "table_top", "target_object_geom"}


def test_an_estimate_given_as_text_is_read_as_numbers():
    """Does pose_errors read the position and half-sizes as float() reads them, text such as "0.503" too: a centre
    3 mm along x and 4 mm along y off is 5 mm off, and one half-size 1 mm too long is 1 mm off?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.035, 0.04), 0.2, 0.8)
    got = pose_errors(box, ["0.503", "0.004", "0.44"], 0.0, ["0.021", "0.035", "0.04"])
    assert got == pytest.approx((0.005, 0.0, 0.001))


def test_a_yaw_a_quarter_turn_or_0_7_rad_off_is_that_far_off_to_the_last_bit():
    """Is a box turned by 0.7 or 0.9 rad, read a quarter turn further (yaw + pi/2, x and y swapped), exactly right
    (yaw error 0.0, size error 0.0), and a box turned by 1 rad read at 0.3 rad exactly 0.7 rad off, 1.0 - 0.3 with no
    rounding added? (0.7 and 0.9 rad are yaws where adding pi/2 in another order, or turning the other way, is off in
    the last bits.)"""
    swapped = np.array([0.035, 0.02, 0.04])
    for yaw in (0.7, 0.9):
        box = SceneVariant((0.5, 0.0), (0.02, 0.035, 0.04), 0.2, 0.8, yaw=yaw)
        assert pose_errors(box, box.position, yaw + np.pi / 2, swapped) == (0.0, 0.0, 0.0)
    box = SceneVariant((0.5, 0.0), (0.02, 0.035, 0.04), 0.2, 0.8, yaw=1.0)
    assert pose_errors(box, box.position, 0.3, np.array(box.half_size)).yaw == 0.7
