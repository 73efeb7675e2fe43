"""What the perception part is graded on: the images a scene gives, and how far an estimate is from the truth.

The gripper is parked in a corner, out of the ``top`` camera's view; the camera renders a depth
image (m) and a segmentation image (geom ids). Errors compare an estimate with the variant the
scene was built from, with the box's symmetry taken out: a box turned by pi is the same box,
and so is a box turned by pi/2 with its x and y half-sizes swapped.
"""

from __future__ import annotations

from dataclasses import replace
from typing import NamedTuple

import mujoco
import numpy as np

from grasplab.render import GraspRenderer
from grasplab.variants import SceneVariant, build_variant

CAMERA = "top"
IMAGE_SIZE = (1280, 960)  # pixels, width x height
PARKED = (-0.35, 0.35)  # gantry x and y joint positions that keep the gripper out of view


class View(NamedTuple):
    """One scene and what the camera sees of it.

    Attributes:
        model, data: the scene, gripper parked.
        depth: (H, W) m along the camera's view axis.
        segmentation: (H, W) geom id per pixel, -1 for background.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    depth: np.ndarray
    segmentation: np.ndarray


class PoseErrors(NamedTuple):
    """How far an estimate is from the truth: position m, yaw rad (modulo symmetry), size m (worst axis)."""

    position: float
    yaw: float
    size: float


def observe(variant: SceneVariant) -> View:
    """Build ``variant``, park the gripper and render the camera's depth and segmentation images."""
    model = build_variant(variant)
    data = mujoco.MjData(model)
    for joint, value in zip(("gantry_x_joint", "gantry_y_joint"), PARKED, strict=True):
        data.qpos[model.jnt_qposadr[model.joint(joint).id]] = value
    mujoco.mj_forward(model, data)
    with GraspRenderer(model, width=IMAGE_SIZE[0], height=IMAGE_SIZE[1], camera=CAMERA) as renderer:
        return View(model, data, renderer.depth(data), renderer.segmentation(data))


def decoy_variant(variant: SceneVariant) -> SceneVariant:
    """The decoy's object: another box, elsewhere on the table, turned another way."""
    return replace(variant, xy=(0.25, -0.3), half_size=(0.05, 0.045, 0.015), yaw=variant.yaw + 1.0)


def decoy(variant: SceneVariant) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """A scene with the same camera, table and parked gripper, but another box elsewhere.

    The student's estimate gets this model and data with the true scene's images, so reading the
    object's pose or size from the model (instead of the images) gives a wrong answer.
    """
    model = build_variant(decoy_variant(variant))
    data = mujoco.MjData(model)
    for joint, value in zip(("gantry_x_joint", "gantry_y_joint"), PARKED, strict=True):
        data.qpos[model.jnt_qposadr[model.joint(joint).id]] = value
    mujoco.mj_forward(model, data)
    return model, data


def pose_errors(variant: SceneVariant, position: np.ndarray, yaw: float, half_size: np.ndarray,
                yaw_tol: float = np.radians(5.0)) -> PoseErrors:
    """Errors of an estimate of ``variant``'s box, either reading of the box counting.

    The box reads the same turned by 90 degrees with x and y swapped. When the estimate's yaw is
    within ``yaw_tol`` (rad) of one reading, that reading says which of its sizes is x, and the sizes
    are compared that way. When the yaw is wrong anyway, the sizes are judged on their own: the
    closer reading counts, so a wrong yaw does not also cost the size.
    """
    position = np.asarray(position, dtype=float).reshape(3)
    half_size = np.asarray(half_size, dtype=float).reshape(3)
    readings = []
    for turn, order in ((0.0, [0, 1, 2]), (np.pi / 2, [1, 0, 2])):
        yaw_error = abs((float(yaw) + turn - variant.yaw + np.pi / 2) % np.pi - np.pi / 2)
        readings.append((yaw_error, float(np.abs(half_size[order] - np.array(variant.half_size)).max())))
    yaw_error, size_error = min(readings)
    if not yaw_error <= yaw_tol:
        size_error = min(size for _, size in readings)
    return PoseErrors(float(np.linalg.norm(position - variant.position)), yaw_error, size_error)
