"""Pinhole geometry of the scene's named cameras: intrinsics, projection, depth to points."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np


class CameraIntrinsics(NamedTuple):
    """Pinhole intrinsics of a rendered image.

    Attributes:
        fx, fy: focal lengths in pixels.
        cx, cy: principal point in pixels (column, row), row 0 at the top of the image.
        width, height: image size in pixels.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int


def camera_intrinsics(model: mujoco.MjModel, camera: str, width: int, height: int) -> CameraIntrinsics:
    """Intrinsics of ``camera`` rendered at ``width`` x ``height`` pixels (square pixels)."""
    fovy = np.radians(model.cam_fovy[model.camera(camera).id])
    f = 0.5 * height / np.tan(0.5 * fovy)
    return CameraIntrinsics(f, f, 0.5 * width, 0.5 * height, width, height)


def camera_pose(model: mujoco.MjModel, data: mujoco.MjData, camera: str) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) and rotation (3, 3) of ``camera``; it looks along its -z axis."""
    cam = model.camera(camera).id
    return data.cam_xpos[cam].copy(), data.cam_xmat[cam].reshape(3, 3).copy()


def project_points(
    model: mujoco.MjModel, data: mujoco.MjData, camera: str, points: np.ndarray, width: int, height: int
) -> np.ndarray:
    """Pixel coordinates (N, 2) as (column, row) of world points (N, 3) seen by ``camera``."""
    k = camera_intrinsics(model, camera, width, height)
    pos, rot = camera_pose(model, data, camera)
    local = (np.atleast_2d(points) - pos) @ rot  # camera frame: x right, y up, z backwards
    depth = -local[:, 2]
    return np.stack([k.cx + k.fx * local[:, 0] / depth, k.cy - k.fy * local[:, 1] / depth], axis=1)


def depth_to_points(
    model: mujoco.MjModel, data: mujoco.MjData, camera: str, depth: np.ndarray
) -> np.ndarray:
    """World points (H, W, 3), m, of a depth image (H, W) of ``camera`` (distance along its view axis)."""
    height, width = depth.shape
    k = camera_intrinsics(model, camera, width, height)
    cols, rows = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    local = np.stack([(cols - k.cx) / k.fx * depth, -(rows - k.cy) / k.fy * depth, -depth], axis=-1)
    pos, rot = camera_pose(model, data, camera)
    return local @ rot.T + pos
