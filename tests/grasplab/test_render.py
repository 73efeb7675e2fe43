"""grasplab.render, grasplab.camera and grasplab.filmstrip."""

from __future__ import annotations

import gc
import os
from collections.abc import Iterator
from typing import NamedTuple

import mujoco
import numpy as np
import pytest

from autograder.assignments.lab07_01 import reference
from grasplab import render
from grasplab.camera import camera_intrinsics, depth_to_points, project_points
from grasplab.filmstrip import filmstrip
from grasplab.render import CLOSEUP, GraspRenderer, RenderingUnavailable
from grasplab.scene import load_scene, object_size, scene_ids
from grasplab.variants import SceneVariant, build_variant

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


def _open_gl_contexts() -> int:
    """How many mujoco.Renderer objects alive in this process still hold a GL context."""
    gc.collect()
    return sum(isinstance(o, mujoco.Renderer) and getattr(o, "_gl_context", None) is not None
               for o in gc.get_objects())


def _open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


def test_rerunning_a_render_cell_does_not_leak(scene):
    """Does opening and closing a renderer 40 times leave no GL context, renderer or file descriptor behind (at
    most the one context kept for reuse), while a renderer left open is counted?"""
    model, data = scene

    def cell():
        with GraspRenderer(model) as renderer:
            renderer.render(data)

    cell()
    contexts, fds = _open_gl_contexts(), _open_fds()
    assert contexts <= 1  # the kept spare
    for _ in range(40):
        cell()
    assert _open_gl_contexts() == contexts
    assert _open_fds() <= fds
    left_open = GraspRenderer(model, width=96, height=64)  # another size: no spare to reuse
    try:
        assert _open_gl_contexts() == contexts + 1, "the count does not see an open context"
    finally:
        left_open.close()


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


# --- the close-up camera and the contact decorations, on real picks --------------------------------------------

PICKED_PHASES = ("grasp", "closed", "lifted")
BOXES = {  # name -> half-sizes (3,) m; None is the lab scene's own box
    "default": None,
    "small": (0.015, 0.015, 0.02),  # the smallest box the variants draw
    "large": (0.04, 0.04, 0.06),  # the largest
}
PICKS = [("default", "top"), ("small", "top"), ("large", "top"), ("default", "x"), ("small", "y")]


class Frame(NamedTuple):
    """What the close-up saw at one phase of a pick.

    Attributes:
        box_fraction: share of the frame's pixels whose geom is target_object_geom.
        force_pixels: pixels of the contact-force colour, decorations on.
        force_pixels_off: the same with show_contacts=False.
        ncon: contacts in the state.
    """

    box_fraction: float
    force_pixels: int
    force_pixels_off: int
    ncon: int


def _scene_with(box: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    if BOXES[box] is None:
        return load_scene()
    model = build_variant(SceneVariant(xy=(0.5, 0.0), half_size=BOXES[box], mass=0.2, friction=0.9))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _pick_phases(model: mujoco.MjModel, data: mujoco.MjData, approach: str) -> Iterator[str]:
    """Run the reference pick step by step (as execute_pick does), yielding each phase's name."""
    position = data.xpos[model.body("target_object").id].copy()
    if approach == "top":
        pre_grasp, grasp, _ = reference.generate_top_grasp(position, object_size(model))
    else:
        pre_grasp, grasp, _ = reference.generate_side_grasp(position, object_size(model), approach)
    controller = reference.GripperController(model, data)
    controller.open_gripper(0.1)
    assert controller.move_to_pose(pre_grasp, n_steps=600)
    yield "pre-grasp"
    assert controller.move_to_pose(grasp, n_steps=300)
    yield "grasp"
    controller.close_gripper(force=30)
    yield "closed"
    lifted = np.array(grasp, dtype=float)
    lifted[2] += 0.15
    controller.move_to_pose(lifted, n_steps=500)
    mujoco.mj_step(model, data, nstep=500)
    yield "lifted"


def _force_colour_pixels(model: mujoco.MjModel, image: np.ndarray, tolerance: float = 60.0) -> int:
    """Pixels of ``image`` (H, W, 3) uint8 within ``tolerance`` (RGB distance, 0..255) of vis.rgba.contactforce."""
    target = 255.0 * np.asarray(model.vis.rgba.contactforce[:3], dtype=float)
    return int((np.linalg.norm(image.astype(float) - target, axis=-1) < tolerance).sum())


def _look(model: mujoco.MjModel, data: mujoco.MjData, on: GraspRenderer, off: GraspRenderer) -> Frame:
    geom = model.geom("target_object_geom").id
    box_fraction = float((on.segmentation(data, camera=CLOSEUP) == geom).mean())
    return Frame(box_fraction, _force_colour_pixels(model, on.render(data, camera=CLOSEUP)),
                 _force_colour_pixels(model, off.render(data, camera=CLOSEUP)), data.ncon)


@pytest.fixture(scope="module")
def closeups() -> dict[tuple[str, str], dict[str, Frame]]:
    """(box, approach) -> phase -> Frame, from one real reference pick per case; each pick lifted its box."""
    seen = {}
    for box, approach in PICKS:
        model, data = _scene_with(box)
        body = model.body("target_object").id
        start_z = float(data.xpos[body, 2])
        with GraspRenderer(model) as on, GraspRenderer(model, show_contacts=False) as off:
            seen[box, approach] = {phase: _look(model, data, on, off) for phase in _pick_phases(model, data, approach)}
        assert data.xpos[body, 2] > start_z + 0.05, f"the reference pick of the {box} box ({approach}) did not lift it"
    return seen


@pytest.mark.parametrize(("box", "approach"), PICKS)
def test_the_box_fills_the_closeup(closeups, box, approach):
    """In the close-up of a real pick, does the box cover at least 10 % of the frame at grasp, closed and lifted?"""
    fractions = {phase: round(closeups[box, approach][phase].box_fraction, 3) for phase in PICKED_PHASES}
    assert min(fractions.values()) >= 0.10, f"{box} box, {approach} grasp: box covers {fractions} of the close-up"


@pytest.mark.parametrize(("box", "approach"), PICKS)
def test_contact_forces_show_in_the_closed_and_lifted_closeups(closeups, box, approach):
    """Are the contact-force arrows of a 30 N grip drawn large, in their colour, once the jaw has closed?"""
    frames = closeups[box, approach]
    for phase in ("closed", "lifted"):
        assert frames[phase].force_pixels > 800, f"{phase}: only {frames[phase].force_pixels} force-coloured pixels"
        assert frames[phase].force_pixels_off == 0, f"{phase}: the force colour shows with show_contacts=False"


def test_the_force_colour_is_absent_without_contacts(scene):
    """With the jaw open around a box that touches nothing, does the close-up show no force-coloured pixel?"""
    model, data = scene
    phases = _pick_phases(model, data, "top")
    while next(phases) != "grasp":
        pass
    body = model.body("target_object").id
    data.qpos[model.jnt_qposadr[model.body_jntadr[body]] + 2] += 0.005  # lift the box 5 mm off the table
    mujoco.mj_forward(model, data)
    assert data.ncon == 0
    with GraspRenderer(model) as renderer:
        image = renderer.render(data, camera=CLOSEUP)
    assert _force_colour_pixels(model, image) == 0
    assert image.std() > 10  # the frame itself is not blank


def test_closeup_follows_the_gripper(scene):
    """As the gripper comes down, does a CLOSEUP renderer's frame change and show the box far larger than the front?"""
    model, data = scene
    geom = model.geom("target_object_geom").id
    with GraspRenderer(model) as front, GraspRenderer(model, camera=CLOSEUP) as closeup:
        high = closeup.render(data)
        data.qpos[model.jnt_qposadr[model.joint("gantry_z_joint").id]] = -0.2  # pads 9 cm above the box
        mujoco.mj_forward(model, data)
        low = closeup.render(data)
        far = (front.segmentation(data) == geom).mean()
        near = (closeup.segmentation(data) == geom).mean()
    assert low.shape == high.shape == (480, 640, 3)
    assert np.abs(low.astype(int) - high).mean() > 5
    assert near > 5 * far, f"the box covers {near:.3f} of the close-up and {far:.4f} of the front view"


def test_closeup_needs_the_lab_names():
    """On a model without gripper_base or target_object_geom, does the close-up say what is missing?"""
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='0.1'/></worldbody></mujoco>")
    with GraspRenderer(model, width=64, height=48) as renderer, pytest.raises(ValueError, match="gripper_base"):
        renderer.render(mujoco.MjData(model), camera=CLOSEUP)
