"""The 3D view (grasplab.viewer) and the timeline slider (grasplab.timeline) of a recorded pick, in the kernel."""

from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest

from autograder.assignments.lab07_01 import reference
from grasplab import object_size, timeline, viewer
from grasplab.plots import PickRecorder
from grasplab.timeline import PickTimeline, timeline_steps
from grasplab.viewer import (
    ESM,
    GraspView3D,
    geom_descriptions,
    geom_poses,
    recording_poses,
    recording_steps,
    shown_geoms,
    viewer_available,
)


@pytest.fixture(scope="module")
def pick():
    """(model, recording) of the reference top pick of the default box."""
    import grasplab

    model, data = grasplab.load_scene()
    position = data.xpos[model.body("target_object").id].copy()
    pre, grasp, _ = reference.generate_top_grasp(position, object_size(model))
    controller = reference.GripperController(model, data)
    with PickRecorder(model, data) as recording:
        assert reference.execute_pick(controller, pre, grasp)
    return model, recording


def test_every_visible_geom_is_described(scene):
    """Does the view describe each visible geom of the scene with its MuJoCo type, size and colour?"""
    model, _ = scene
    described = geom_descriptions(model)
    assert [d["name"] for d in described] == [model.geom(g).name for g in shown_geoms(model)]
    assert {"target_object_geom", "finger_left_pad", "finger_right_pad", "table_top", "floor"} <= {
        d["name"] for d in described}
    box = next(d for d in described if d["name"] == "target_object_geom")
    assert box["type"] == "box" and np.allclose(box["size"], object_size(model))  # half-sizes, m
    assert all(len(d["rgba"]) == 4 and d["rgba"][3] > 0 for d in described)


def test_poses_are_mujocos_geom_frames(scene):
    """Is each geom's pose (12 floats) its world position followed by its row-major rotation from MuJoCo?"""
    model, data = scene
    poses = geom_poses(model, data)
    ids = shown_geoms(model)
    assert poses.shape == (len(ids), 12) and poses.dtype == np.float32
    assert np.allclose(poses[:, :3], data.geom_xpos[ids], atol=1e-6)
    assert np.allclose(poses[:, 3:], data.geom_xmat[ids], atol=1e-6)


@pytest.mark.parametrize(("count", "steps"), [(1, 150), (2, 150), (149, 150), (1671, 150), (1000, 7)])
def test_steps_are_evenly_spaced_and_keep_both_ends(count, steps):
    """Are at most about ``steps`` states picked, evenly spaced, always with the first and the last?"""
    class Fake:
        states = [np.zeros(1)] * count

    picked = recording_steps(Fake(), steps)
    assert picked[0] == 0 and picked[-1] == count - 1
    assert len(picked) <= steps + 1 and len(set(picked)) == len(picked)
    gaps = np.diff(picked)
    assert gaps.size < 2 or gaps[:-1].min() == gaps.max()


def test_an_empty_recording_says_how_to_record():
    """Does a view of nothing recorded say to run the pick inside a PickRecorder?"""
    class Empty:
        states: list = []

    with pytest.raises(ValueError, match="PickRecorder"):
        recording_steps(Empty(), 10)


def test_recorded_poses_follow_the_lifted_box(pick):
    """Over the recorded pick, does the box's pose start at rest and end lifted with the pads around it?"""
    model, recording = pick
    picked = recording_steps(recording, 50)
    poses = recording_poses(model, recording, picked)
    names = [model.geom(g).name for g in shown_geoms(model)]
    box, pad = names.index("target_object_geom"), names.index("finger_left_pad")
    assert poses.shape == (len(picked), len(names), 12)
    assert poses[-1, box, 2] - poses[0, box, 2] > 0.05
    assert np.linalg.norm(poses[-1, pad, :3] - poses[-1, box, :3]) < 0.05


def test_widget_carries_geoms_poses_and_camera(pick):
    """Does the widget hold every geom once, every step's poses as one float32 buffer, and a camera on the box?"""
    model, recording = pick
    view = GraspView3D.from_recording(model, recording, steps=40)
    n = len(shown_geoms(model))
    assert len(view.geoms) == n and view.steps == len(recording_steps(recording, 40))
    assert len(view.poses) == view.steps * n * 12 * 4
    assert np.allclose(np.frombuffer(view.poses, "<f4").reshape(view.steps, n, 12),
                       recording_poses(model, recording, recording_steps(recording, 40)))
    assert set(view.camera) == {"azimuth", "elevation", "distance", "target"} and view.view.distance > 0


def test_bundle_is_in_the_package_and_loads_nothing_from_the_network():
    """Is the 3D view's script (three.js bundled, with its licence) inside the package, importing no URL?"""
    source = ESM.read_text(encoding="utf-8")
    assert (ESM.parent / "THREE_LICENSE").read_text(encoding="utf-8").startswith("The MIT License")
    assert "Three.js Authors" in source and "export{" in source.replace(" ", "")
    assert not re.search(r"""(import\s*\(?|from)\s*["'](https?:)?//""", source), "the bundle must not import a URL"


def test_without_anywidget_the_view_says_how_to_install_it(monkeypatch, pick):
    """With anywidget missing, does asking for the 3D view say how to install it, while the timeline still works?"""
    model, recording = pick
    monkeypatch.setattr(viewer, "AnyWidget", None)
    ok, why = viewer_available()
    assert not ok and "pip install anywidget" in why and "requirements.txt" in why
    with pytest.raises(ImportError, match="pip install anywidget"):
        GraspView3D.from_recording(model, recording)
    line = PickTimeline(model, recording, steps=10)
    assert line.view is None and "pip install anywidget" in line.widget.children[-1].value


def test_timeline_readout_matches_the_recorded_series(pick):
    """Are the timeline's forces and heights the recorder's own series, at the same steps?"""
    model, recording = pick
    every = 20
    steps = timeline_steps(model, recording, np.arange(0, len(recording.states), every))
    series = recording.series(every=every)
    assert np.allclose([s.pad_force for s in steps], series.pad_force)
    assert np.allclose([s.height for s in steps], series.object_height)
    assert np.allclose([s.time for s in steps], series.time)


def test_slider_moves_the_frame_readout_and_3d_pose(pick):
    """When the slider moves, do the frame, the force and height readout and the 3D view's step follow it?"""
    model, recording = pick
    line = PickTimeline(model, recording, steps=30, width=160, height=120)
    first_frame, first_text = bytes(line.image.value), line.readout.value
    assert line.can_render and first_frame.startswith(b"\x89PNG")
    line.slider.value = line.slider.max
    assert line.view.step == line.slider.max
    assert bytes(line.image.value) != first_frame and line.readout.value != first_text
    last = line.steps[-1]
    assert f"left {last.pad_force[0]:.1f} N" in line.readout.value
    assert f"object height {last.height * 1000:.0f} mm" in line.readout.value


def test_without_rendering_the_slider_still_shows_force_and_height(monkeypatch, pick):
    """With no OpenGL, does the timeline say why there are no frames, and still follow the slider?"""
    model, recording = pick
    monkeypatch.setattr(timeline, "rendering_available", lambda: (False, "no OpenGL here (test)"))
    line = PickTimeline(model, recording, steps=10, view3d=False)
    assert line.view is None and bytes(line.image.value) == b"" and line.image.layout.display == "none"
    assert "no OpenGL here (test)" in line.note.value
    before = line.readout.value
    line.slider.value = 9
    assert line.readout.value != before and "grip force" in line.readout.value


def test_replaying_does_not_touch_the_live_simulation(pick):
    """Does building the views leave the recorded states (and the user's MjData) alone?"""
    model, recording = pick
    copy = [s.copy() for s in recording.states]
    PickTimeline(model, recording, steps=5, width=64, height=48)
    assert all(np.array_equal(a, b) for a, b in zip(copy, recording.states, strict=True))
    assert isinstance(recording.data, mujoco.MjData)
