"""Kinematics of the lab's Cartesian gantry and wrist.

The arm has five joints in this order: x, y and z slides, then a wrist yaw about world z and a
wrist pitch about the yawed x axis. The wrist pivot is the origin of ``gripper_base``, so the
slides alone place the gripper and the two wrist joints alone orient it:

    R(gripper_base) = Rz(yaw) @ Rx(pitch) @ R_down,    R_down = diag(1, -1, -1)

This module is scene geometry, not a lab answer: it turns a 7-vector pose into the five joint
targets that the arm's position servos expect.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

ARM_JOINTS = (
    "gantry_x_joint",
    "gantry_y_joint",
    "gantry_z_joint",
    "wrist_yaw_joint",
    "wrist_pitch_joint",
)
R_DOWN = np.diag([1.0, -1.0, -1.0])


class ArmTargets(NamedTuple):
    """Joint targets for the arm, plus how far the pose is from what the wrist can reach.

    Attributes:
        q: (5,) joint positions: x, y, z slides in metres, yaw and pitch in radians.
        roll_residual: rad, the part of the requested orientation the two-axis wrist cannot
            make (0 for every top and side grasp).
        in_range: True when every joint target is inside its joint range.
    """

    q: np.ndarray
    roll_residual: float
    in_range: bool


def quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion ``[qw, qx, qy, qz]``."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float) / np.linalg.norm(quat))
    return mat.reshape(3, 3)


def mat_to_quat(mat: np.ndarray) -> np.ndarray:
    """Unit quaternion ``[qw, qx, qy, qz]`` (4,) of a rotation matrix (3, 3), with qw >= 0."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.asarray(mat, dtype=float).reshape(9))
    return quat if quat[0] >= 0 else -quat


def quat_angle(q1: np.ndarray, q2: np.ndarray) -> float:
    """Angle in radians (0..pi) of the rotation between two unit quaternions; q and -q agree."""
    q1 = np.asarray(q1, dtype=float) / np.linalg.norm(q1)
    q2 = np.asarray(q2, dtype=float) / np.linalg.norm(q2)
    return float(2.0 * np.arccos(np.clip(abs(np.dot(q1, q2)), 0.0, 1.0)))


def home_position(model: mujoco.MjModel) -> np.ndarray:
    """World position (3,) in metres of ``gripper_base`` when every joint is at zero.

    That is where ``mj_kinematics`` puts the body at ``qpos0``: each body's offset from its parent
    (``body_pos``, ``body_quat``) composed from the world down, with no joint moved. Composing the
    chain directly gives the same numbers without making an ``MjData`` (a few milliseconds for this
    scene), which matters because every :func:`arm_targets` call needs it.
    """
    chain = []
    body = model.body("gripper_base").id
    while body != 0:
        chain.append(body)
        body = int(model.body_parentid[body])
    pos, quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    offset, turned = np.zeros(3), np.zeros(4)
    for body in reversed(chain):
        mujoco.mju_rotVecQuat(offset, model.body_pos[body], quat)
        pos = pos + offset
        mujoco.mju_mulQuat(turned, quat, model.body_quat[body])
        quat = turned.copy()
    return pos


def arm_joint_ids(model: mujoco.MjModel) -> np.ndarray:
    """Joint ids (5,) of the arm joints in the order x, y, z, yaw, pitch."""
    return np.array([model.joint(name).id for name in ARM_JOINTS])


def arm_targets(model: mujoco.MjModel, pose: np.ndarray) -> ArmTargets:
    """Joint targets that put ``gripper_base`` at ``pose``.

    Args:
        model: the lab scene (or a variant of it).
        pose: (7,) ``[x, y, z, qw, qx, qy, qz]``, metres and a unit quaternion.

    Returns:
        ArmTargets with the five joint positions. Orientations the wrist cannot make exactly
        are projected onto the nearest one it can, and ``roll_residual`` says by how much.
    """
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (7,):
        raise ValueError(f"pose must have shape (7,) as [x, y, z, qw, qx, qy, qz]; got {pose.shape}")
    wrist = quat_to_mat(pose[3:]) @ R_DOWN  # = Rz(yaw) @ Rx(pitch)
    yaw = np.arctan2(wrist[1, 0], wrist[0, 0])
    pitch = np.arctan2(wrist[2, 1], wrist[2, 2])
    roll_residual = float(np.arcsin(np.clip(abs(wrist[2, 0]), 0.0, 1.0)))
    q = np.concatenate([pose[:3] - home_position(model), [yaw, pitch]])
    ranges = model.jnt_range[arm_joint_ids(model)]
    in_range = bool(np.all(q >= ranges[:, 0] - 1e-9) and np.all(q <= ranges[:, 1] + 1e-9))
    return ArmTargets(q=q, roll_residual=roll_residual, in_range=in_range)
