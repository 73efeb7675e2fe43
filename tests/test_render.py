"""grasplab.render, grasplab.camera and grasplab.filmstrip."""

from __future__ import annotations

import resource

import mujoco
import numpy as np
import pytest

from grasplab import render
from grasplab.camera import camera_intrinsics, depth_to_points, project_points
from grasplab.filmstrip import filmstrip
from grasplab.render import GraspRenderer, RenderingUnavailable
from grasplab.scene import scene_ids

TRIAD_POSE = np.array([0.5, 0.0, 0.62, 0.0, 1.0, 0.0, 0.0])  # in front of the camera, pointing down


def _colour_near(image, uv, radius=2):
    u, v = int(round(uv[0])), int(round(uv[1]))
    return image[v - radius : v + radius + 1, u - radius : u + radius + 1].reshape(-1, 3)


def test_frames_are_640x480_and_not_blank(scene):
    """Is a rendered frame 640 x 480 RGB with real content (many distinct colours)?"""
    model, data = scene
    with GraspRenderer(model) as renderer:
        image = renderer.render(data)
    assert image.shape == (480, 640, 3) and image.dtype == np.uint8
    assert image.std() > 10
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 100


def test_triad_axes_show_in_their_colours(scene):
    """Where a triad's x, y and z axes are projected, are the pixels red, green and blue?"""
    model, data = scene
    with GraspRenderer(model, show_contacts=False) as renderer:
        plain = renderer.render(data, show_gripper_frame=False)
        image = renderer.render(data, poses=[TRIAD_POSE], show_gripper_frame=False)
    rot = np.diag([1.0, -1.0, -1.0])  # the pose's axes in world coordinates
    for axis in (0, 2):  # the y axis points at the camera: see the side-camera test
        tip = TRIAD_POSE[:3] + 0.7 * 0.06 * rot[:, axis]
        pixels = _colour_near(image, project_points(model, data, "front", tip, 640, 480)[0])
        dominant = pixels[:, axis].astype(int) - np.delete(pixels, axis, axis=1).max(axis=1)
        assert dominant.max() > 150, f"axis {axis}: no saturated colour near its projection"
    assert np.abs(image.astype(int) - plain).sum() > 0


def test_y_axis_is_green_where_it_faces_the_camera(scene):
    """Seen end-on from the side camera, is the y axis green?"""
    model, data = scene
    with GraspRenderer(model, camera="side", show_contacts=False) as renderer:
        image = renderer.render(data, poses=[TRIAD_POSE], show_gripper_frame=False)
    tip = TRIAD_POSE[:3] + 0.7 * 0.06 * np.array([0.0, -1.0, 0.0])
    pixels = _colour_near(image, project_points(model, data, "side", tip, 640, 480)[0])
    assert (pixels[:, 1].astype(int) - np.maximum(pixels[:, 0], pixels[:, 2])).max() > 150


def test_projection_matches_segmentation(scene):
    """Does project_points land the box centre's top on pixels the segmentation calls the box?"""
    model, data = scene
    ids = scene_ids(model)
    top = data.xpos[ids.object_body] + [0, 0, model.geom_size[ids.object_geom, 2] - 0.005]
    with GraspRenderer(model, camera="front") as renderer:
        seg = renderer.segmentation(data)
    u, v = project_points(model, data, "front", top, 640, 480)[0]
    assert seg[int(v), int(u)] == ids.object_geom


def test_depth_to_points_recovers_the_box_top(scene):
    """Do the top camera's depth pixels on the box back-project to the box's top face height?"""
    model, data = scene
    ids = scene_ids(model)
    data.qpos[model.joint("gantry_x_joint").qposadr[0]] = -0.3  # move the gantry out of the view
    mujoco.mj_forward(model, data)
    with GraspRenderer(model, camera="top") as renderer:
        depth = renderer.depth(data)
        seg = renderer.segmentation(data)
    points = depth_to_points(model, data, "top", depth)[seg == ids.object_geom]
    assert len(points) > 50
    top = data.xpos[ids.object_body, 2] + model.geom_size[ids.object_geom, 2]
    assert abs(np.median(points[:, 2]) - top) < 2e-3
    np.testing.assert_allclose(np.median(points[:, :2], axis=0), data.xpos[ids.object_body, :2], atol=3e-3)
    k = camera_intrinsics(model, "top", 640, 480)
    assert k.cx == 320 and k.cy == 240


def test_contacts_change_the_frame(scene):
    """Does show_contacts draw something where the box touches the table?"""
    model, data = scene
    with GraspRenderer(model, show_contacts=True) as on, GraspRenderer(model, show_contacts=False) as off:
        assert np.abs(on.render(data).astype(int) - off.render(data)).sum() > 0


def test_close_is_idempotent_and_safe_after_failed_init(monkeypatch, scene):
    """Can close() run twice, and after an __init__ that failed, without error?"""
    model, _ = scene
    renderer = GraspRenderer(model)
    renderer.close()
    renderer.close()

    def broken(*args, **kwargs):
        raise mujoco.FatalError("gladLoadGL error")

    monkeypatch.setattr(mujoco, "Renderer", broken)
    with pytest.raises(RenderingUnavailable, match="libosmesa6"):
        GraspRenderer(model, width=320, height=240)  # a size with no released context to reuse


def test_missing_osmesa_is_reported_with_the_fix(monkeypatch):
    """When OpenGL cannot start, does rendering_available say to install libosmesa6?"""
    monkeypatch.setattr(mujoco, "Renderer", lambda *a, **k: (_ for _ in ()).throw(RuntimeError("no GL")))
    render.rendering_available.cache_clear()
    try:
        ok, message = render.rendering_available()
    finally:
        render.rendering_available.cache_clear()
    assert not ok and "apt-get install libosmesa6" in message


def test_rerunning_a_render_cell_does_not_leak(scene):
    """Does opening and closing a renderer 40 times keep memory flat (no GL contexts left behind)?"""
    model, data = scene

    def cell():
        with GraspRenderer(model) as renderer:
            renderer.render(data)

    for _ in range(5):
        cell()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for _ in range(40):
        cell()
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert grown_mb < 40, f"peak memory grew {grown_mb:.0f} MB over 40 renderer lifetimes"


def test_filmstrip_has_a_labelled_panel_per_phase():
    """Does filmstrip make one titled panel per frame, in order?"""
    frames = {name: np.zeros((48, 64, 3), np.uint8) for name in ("pre-grasp", "grasp", "closed", "lifted")}
    fig = filmstrip(frames, title="t")
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == list(frames)


def test_filmstrip_refuses_no_frames():
    """Does an empty filmstrip raise an error that shows what to pass?"""
    with pytest.raises(ValueError, match="pre-grasp"):
        filmstrip({})


def test_a_released_context_is_reused_for_the_same_model_and_size(scene):
    """Does a second renderer of the same model and size reuse the first one's context and draw the same frame?"""
    model, data = scene
    with GraspRenderer(model, width=160, height=120) as first:
        inner, image = first._renderer, first.render(data)
    with GraspRenderer(model, width=160, height=120) as second:
        assert second._renderer is inner
        np.testing.assert_array_equal(second.render(data), image)
    with GraspRenderer(model, width=80, height=60) as other:
        assert other._renderer is not inner and other.size == (80, 60)


def test_render_scale_shrinks_frames_and_rejects_nonsense(scene, monkeypatch):
    """Does GRASPLAB_RENDER_SCALE=0.5 halve the frame, and does a bad value say what to set?"""
    model, data = scene
    monkeypatch.setenv("GRASPLAB_RENDER_SCALE", "0.5")
    with GraspRenderer(model, width=640, height=480) as renderer:
        assert renderer.render(data).shape == (240, 320, 3)
    monkeypatch.setenv("GRASPLAB_RENDER_SCALE", "2")
    with pytest.raises(ValueError, match=r"GRASPLAB_RENDER_SCALE='2' must be a number in \(0, 1\]"):
        GraspRenderer(model)


def test_rendering_can_be_switched_off(monkeypatch):
    """With GRASPLAB_RENDERING=off, does rendering_available say no, and why?"""
    monkeypatch.setenv("GRASPLAB_RENDERING", "off")
    render.rendering_available.cache_clear()
    try:
        ok, why = render.rendering_available()
        assert not ok and "GRASPLAB_RENDERING=off" in why
    finally:
        render.rendering_available.cache_clear()
