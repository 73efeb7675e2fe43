"""Perception oracle: a box's position, yaw and half-sizes from one depth and one segmentation image.

The object's pixels (from the segmentation) become world points (``grasplab.camera``). The box's
top face is the highest of them; its height above the table gives the half-height, and the
smallest rectangle around the top face's points gives the centre, the yaw and the half-sizes
along x and y. Nothing is read from the model but the camera and the table's height.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np
from scipy.spatial import ConvexHull

from grasplab.camera import camera_intrinsics, depth_to_points

TOP_FACE_BAND = 0.002  # m: points this close below the highest one belong to the top face


class BoxEstimate(NamedTuple):
    """What the images say about the box.

    Attributes:
        position: (3,) centre, m.
        yaw: rad in (-pi/2, pi/2], the angle of the box's x axis (half_size[0]) from the world x axis.
        half_size: (3,) half-sizes along the box's own x, y and z, m.
    """

    position: np.ndarray
    yaw: float
    half_size: np.ndarray


def table_height(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Height (m) of the table's top surface."""
    geom = model.geom("table_top").id
    return float(data.geom_xpos[geom, 2] + model.geom_size[geom, 2])


def min_area_rectangle(xy: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """Centre (2,), angle (rad, in (-pi/2, pi/2]) and half-extents (2,) of the smallest rectangle around (N, 2)."""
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


def estimate_box(model: mujoco.MjModel, data: mujoco.MjData, depth: np.ndarray, segmentation: np.ndarray,
                 camera: str, geom_id: int, *, pixel_m: float | None = None) -> BoxEstimate:
    """The box seen as ``geom_id`` in ``segmentation`` (H, W), with ``depth`` (H, W) m, from ``camera``.

    Half a pixel (``pixel_m``, m) is added to each measured half-extent: the outermost pixel
    centres lie about half a pixel inside the true edge. By default it is the top face's distance
    from the camera over the focal length.
    """
    mask = segmentation == geom_id
    if mask.sum() < 10:
        raise ValueError(f"the camera {camera!r} sees only {int(mask.sum())} pixels of geom {geom_id}; "
                         "move the gripper out of its view or use another camera")
    points = depth_to_points(model, data, camera, depth)[mask]
    top_z = float(points[:, 2].max())
    on_top = points[:, 2] > top_z - TOP_FACE_BAND
    top = points[on_top]
    if pixel_m is None:  # a pixel's footprint on the top face: its distance over the focal length
        k = camera_intrinsics(model, camera, depth.shape[1], depth.shape[0])
        pixel_m = float(np.median(depth[mask][on_top])) / k.fy
    centre, yaw, half_xy = min_area_rectangle(top[:, :2])
    half_xy = half_xy + pixel_m / 2
    half_z = (top_z - table_height(model, data)) / 2
    position = np.array([centre[0], centre[1], top_z - half_z])
    return BoxEstimate(position, yaw, np.array([half_xy[0], half_xy[1], half_z]))
