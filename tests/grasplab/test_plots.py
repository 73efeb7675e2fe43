"""grasplab.plots: time series recorded while a controller runs, and the plots made of them."""

from __future__ import annotations

import matplotlib
import mujoco
import nbformat
import numpy as np
import pytest
from PIL import Image

from autograder.assignments.lab07_01 import reference
from autograder.core import registry
from grasplab import object_size
from grasplab.plots import (
    LIFT_THRESHOLD,
    PickRecorder,
    compare_approaches,
    least_grip_force,
    plot_grip_force,
    plot_object_height,
    plots_enabled,
    save_gif,
)
from grasplab.render import GraspRenderer

matplotlib.use("Agg")
LAB = registry.get("lab07_01")
COMMANDED = 30.0  # N, the grip force of the reference pick


def _top_grasp(model, data):
    position = data.xpos[model.body("target_object").id].copy()
    return reference.generate_top_grasp(position, object_size(model))


def _recorded_pick(scene, *, close: bool = True):
    model, data = scene
    pre, grasp, _ = _top_grasp(model, data)
    controller = reference.GripperController(model, data)
    if not close:
        controller.close_gripper = lambda force=20: None
    with PickRecorder(model, data) as recording:
        lifted = reference.execute_pick(controller, pre, grasp)
    return recording, lifted


def test_force_series_reaches_the_commanded_grip_within_ten_percent(scene):
    """Once the box is held, does each pad's recorded normal force stay within 10 % of the commanded 30 N?"""
    recording, lifted = _recorded_pick(scene)
    series = recording.series()
    assert lifted
    holding = series.time > series.time[-1] - 0.5  # the last half second of the 1 s hold
    for side in range(2):
        steady = series.pad_force[holding, side]
        assert np.all(np.abs(steady - COMMANDED) < 0.1 * COMMANDED), (side, steady.min(), steady.max())
    before = series.time < series.events()["grip"]
    assert np.all(series.pad_force[before] == 0.0), "no pad force before the pads touch the box"


def test_a_softer_squeeze_is_recorded_as_softer(scene):
    """Closed with 12 N instead, does the recorded force settle at 12 N within 10 %, not at 30?"""
    model, data = scene
    pre, grasp, _ = _top_grasp(model, data)
    controller = reference.GripperController(model, data)
    controller.open_gripper(0.1)
    assert controller.move_to_pose(pre) and controller.move_to_pose(grasp, n_steps=300)
    with PickRecorder(model, data) as recording:
        controller.close_gripper(force=12)
        mujoco.mj_step(model, data, nstep=300)
    steady = recording.series().pad_force[-50:]
    assert np.all(np.abs(steady - 12.0) < 1.2), (steady.min(), steady.max())


def test_height_series_crosses_the_threshold_for_the_reference(scene):
    """Does the reference pick's height start at the box's rest height and end above start + 5 cm, after
    lift-off, which comes after the grip?"""
    model, data = scene
    start = float(data.xpos[model.body("target_object").id][2])
    recording, _ = _recorded_pick(scene)
    series = recording.series()
    assert series.object_height[0] == pytest.approx(start, abs=1e-9)
    assert series.threshold == pytest.approx(start + LIFT_THRESHOLD)
    assert series.object_height[-1] > series.threshold and series.object_height.max() < start + 0.2
    events = series.events()
    assert 0 < events["grip"] < events["lift-off"] < series.time[-1]
    extent = 2 * object_size(model)[0]  # the box's x-extent, which the closed jaw spans
    assert series.width[0] == pytest.approx(0.0, abs=1e-6) and extent - 0.005 < series.width[-1] < extent


def test_a_pick_that_never_closes_never_crosses_and_feels_no_force(scene):
    """Without closing the jaw, does the series show no grip force and a box that stays below the threshold?"""
    recording, lifted = _recorded_pick(scene, close=False)
    series = recording.series()
    assert not lifted
    assert series.object_height.max() < series.threshold
    assert "grip" not in series.events() and series.pad_force.max() < 1.0


def test_recording_changes_nothing_and_samples_every_step(scene):
    """Does a recorded pick end in exactly the state of an unrecorded one, with one sample per step (plus the start)?"""
    model, data = scene
    recording, _ = _recorded_pick((model, data))
    other = mujoco.MjData(model)
    mujoco.mj_forward(model, other)
    pre, grasp, _ = _top_grasp(model, other)
    reference.execute_pick(reference.GripperController(model, other), pre, grasp)
    assert np.array_equal(other.qpos, data.qpos) and np.array_equal(other.qvel, data.qvel)
    steps = int(round(data.time / model.opt.timestep))
    assert len(recording.states) == steps + 1
    assert recording.series(every=10).time.shape == ((steps + 1 + 9) // 10,)


def test_only_its_own_data_is_recorded_and_an_earlier_callback_keeps_running(scene):
    """Are steps of another MjData left out, does a callback set before still run, and is it restored after?"""
    model, data = scene
    calls = []

    def earlier(m, d):
        calls.append(d.time)

    mujoco.set_mjcb_control(earlier)
    try:
        other = mujoco.MjData(model)
        with PickRecorder(model, data) as recording:
            mujoco.mj_step(model, other, nstep=20)
            mujoco.mj_step(model, data, nstep=5)
        assert len(recording.states) == 6
        assert len(calls) == 25
        assert mujoco.get_mjcb_control() is earlier
    finally:
        mujoco.set_mjcb_control(None)


def test_least_grip_force_is_weight_over_twice_the_friction(scene):
    """Is the least holding force m g / (2 mu), with mu the larger friction of box and pads (0.9 for the default)?"""
    model, _ = scene
    assert least_grip_force(model) == pytest.approx(0.2 * 9.81 / (2 * 0.9), rel=1e-6)


def test_plots_draw_the_series_and_the_threshold(scene):
    """Do the plots hold one line per pad, the threshold at 5 cm, and one bar per approach with hatching
    for a pick that was not lifted?"""
    recording, _ = _recorded_pick(scene)
    series = recording.series()
    force = plot_grip_force(series, least=1.1, commanded=COMMANDED)
    lines = force.axes[0].get_lines()
    assert [line.get_label() for line in lines][:2] == ["left pad", "right pad"]
    assert np.array_equal(lines[0].get_ydata(), series.pad_force[:, 0])
    height = plot_object_height(series).axes[0]
    threshold = next(line for line in height.get_lines() if line.get_label().startswith("success"))
    assert np.allclose(threshold.get_ydata(), 100 * LIFT_THRESHOLD)
    dropped = series._replace(object_height=np.full_like(series.object_height, series.object_height[0]))
    both = compare_approaches({"top": series, "dropped": dropped}, {"top": 5.4, "dropped": 0.0},
                              value_label="contact span (cm)")
    bars = both.axes[1].patches
    assert [b.get_height() for b in bars] == [5.4, 0.0]
    assert not bars[0].get_hatch() and bars[1].get_hatch() == "//"
    with pytest.raises(ValueError, match="at least one recorded pick"):
        compare_approaches({})


def test_gif_of_the_recording_is_an_animation(scene, tmp_path):
    """Are frames rendered from the recording at the asked rate, and written as an animated GIF of their size?"""
    recording, _ = _recorded_pick(scene)
    model, data = scene
    with GraspRenderer(model, width=80, height=60) as renderer:
        frames = recording.frames(renderer, fps=5)
    assert len(frames) == int(np.ceil(len(recording.states) / 100))  # 1 / (5 fps * 2 ms) = every 100 steps
    path = save_gif(frames, tmp_path / "pick.gif", fps=5)
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.size == (80, 60) and gif.n_frames > 5
    with pytest.raises(ValueError, match="at least one frame"):
        save_gif([], tmp_path / "none.gif")


def test_plots_are_off_when_rendering_is(monkeypatch):
    """Does GRASPLAB_RENDERING=off switch plots off (graded runs draw nothing), and are they on otherwise?"""
    monkeypatch.setenv("GRASPLAB_RENDERING", "off")
    assert not plots_enabled()
    monkeypatch.delenv("GRASPLAB_RENDERING")
    assert plots_enabled()


def test_notebook_plot_cells_are_guarded_and_left_out_of_graded_runs():
    """Does every instructor cell that uses grasplab.plots check plots_enabled(), and is it skipped when graded?"""
    nb = nbformat.read(LAB.source, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    plotting = {c.metadata["nbgrader"]["grade_id"]: c.source for c in code if "grasplab.plots" in c.source}
    assert {"pick_forceplot", "pick_heightplot", "pick_animation", "side_compare", "handout_controller_run",
            "handout_squeeze_run", "handout_guess_run", "handout_metric_run", "slip_check",
            "contacts_experiment"} == set(plotting)
    for grade_id, source in plotting.items():
        assert "if plots_enabled()" in source or "and plots_enabled()" in source, grade_id
        assert grade_id in LAB.skipped
