"""grasplab.kinematics: pose to joint targets of the gantry and wrist."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasplab.kinematics import arm_joint_ids, arm_targets, home_position, mat_to_quat, quat_angle, quat_to_mat


def _place(model, data, q):
    data.qpos[model.jnt_qposadr[arm_joint_ids(model)]] = q
    mujoco.mj_kinematics(model, data)
    body = model.body("gripper_base").id
    return data.xpos[body].copy(), data.xquat[body].copy()


@pytest.mark.parametrize("quat", [
    [0, 1, 0, 0],  # down
    [0.5, 0.5, -0.5, -0.5],  # side grasp from +X
    [2 ** -0.5, 2 ** -0.5, 0, 0],  # side grasp from +Y
    [0, np.cos(0.4), np.sin(0.4), 0],  # down, yawed
])
def test_targets_put_the_gripper_at_the_pose(scene, quat):
    """Do the joint targets of a reachable pose reproduce that pose exactly?"""
    model, data = scene
    pose = np.concatenate([[0.45, 0.1, 0.6], np.array(quat) / np.linalg.norm(quat)])
    targets = arm_targets(model, pose)
    assert targets.in_range and targets.roll_residual < 1e-9
    pos, q = _place(model, data, targets.q)
    np.testing.assert_allclose(pos, pose[:3], atol=1e-9)
    assert quat_angle(q, pose[3:]) < 1e-6


def test_out_of_reach_is_flagged(scene):
    """Is a pose beyond the x slide's range reported as out of range?"""
    model, _ = scene
    assert not arm_targets(model, np.array([1.6, 0, 0.7, 0, 1, 0, 0])).in_range


def test_bad_pose_shape_says_what_to_pass(scene):
    """Does a 3-vector pose raise an error naming the 7-vector layout?"""
    model, _ = scene
    with pytest.raises(ValueError, match="qw, qx, qy, qz"):
        arm_targets(model, np.zeros(3))


def test_quaternion_helpers_round_trip():
    """Do quat_to_mat and mat_to_quat invert each other, and does quat_angle treat q and -q alike?"""
    q = np.array([0.3, -0.5, 0.7, 0.1])
    q /= np.linalg.norm(q)
    assert quat_angle(mat_to_quat(quat_to_mat(q)), q) < 1e-7
    assert quat_angle(q, -q) < 1e-7
    assert abs(quat_angle([1, 0, 0, 0], [0, 1, 0, 0]) - np.pi) < 1e-7


def test_home_is_above_the_table(scene):
    """Is the gripper's home position above the table, clear of the box?"""
    model, _ = scene
    assert home_position(model)[2] > 0.7


def _kinematics_home(model) -> np.ndarray:
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return data.body("gripper_base").xpos.copy()


@pytest.mark.parametrize("seed", range(4))
def test_home_position_is_where_mj_kinematics_puts_the_gripper_at_qpos0(seed):
    """Does the composed home position equal mj_kinematics' ``gripper_base`` position with every joint at qpos0,
    in the scene and in variants, also when the gantry and wrist bodies are moved and turned?"""
    from grasplab.variants import build_variant, sample_variant

    rng = np.random.default_rng(seed)
    model = build_variant(sample_variant(rng))
    for name in ("gantry_x", "gantry_y", "gantry_z", "wrist_yaw_link", "wrist_pitch_link", "gripper_base"):
        body = model.body(name).id
        model.body_pos[body] += rng.uniform(-0.05, 0.05, 3)
        quat = rng.normal(size=4)
        model.body_quat[body] = quat / np.linalg.norm(quat)
    np.testing.assert_allclose(home_position(model), _kinematics_home(model), rtol=0, atol=1e-12)


def test_home_position_of_the_lab_scene(scene):
    """Is the home position of the unmodified scene the one mj_kinematics computes, to 1e-12 m?"""
    model, _ = scene
    np.testing.assert_allclose(home_position(model), _kinematics_home(model), rtol=0, atol=1e-12)
