"""The lab's MJCF scenes and grasplab.scene."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

import grasplab
from grasplab.scene import scene_ids, scene_path
from helpers import REPO

ASSETS = REPO / "assets"
SCENES = sorted(ASSETS.rglob("*.xml"))


def test_there_are_scenes():
    """Does assets/ hold the lab scene at the path the layout promises?"""
    assert ASSETS / "mujoco" / "gripper-table.xml" in SCENES


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.name)
def test_scene_compiles_and_steps_without_warnings(path):
    """Does every scene compile and simulate 2 s with no MuJoCo warning and finite state?"""
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=int(2.0 / model.opt.timestep))
    counts = {mujoco.mjtWarning(i).name: data.warning[i].number for i in range(len(data.warning))}
    assert not any(counts.values()), counts
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))


def test_box_rests_still_on_the_table(scene):
    """Does the box stay put (under 1 mm, under 1 mm/s) when left alone for 2 s?"""
    model, data = scene
    ids = scene_ids(model)
    start = data.xpos[ids.object_body].copy()
    mujoco.mj_step(model, data, nstep=1000)
    assert np.linalg.norm(data.xpos[ids.object_body] - start) < 1e-3
    assert np.linalg.norm(data.cvel[ids.object_body]) < 1e-3


def test_gripper_points_down_at_joint_zero(scene):
    """Is xquat(gripper_base) = [0, 1, 0, 0] with every joint at zero?"""
    model, data = scene
    np.testing.assert_allclose(data.body("gripper_base").xquat, [0, 1, 0, 0], atol=1e-12)


def test_names_and_actuators_follow_the_handout(scene):
    """Are the handout's names present, and do finger actuators say 'finger' and arm ones not?"""
    model, _ = scene
    for name in ("gripper_base", "target_object", "table"):
        model.body(name)
    model.geom("target_object_geom")
    names = [model.actuator(i).name for i in range(model.nu)]
    assert [n for n in names if "finger" in n] == ["finger_left", "finger_right"]
    assert [n for n in names if "finger" not in n] == ["gantry_x", "gantry_y", "gantry_z", "wrist_yaw", "wrist_pitch"]
    assert all(model.actuator_biastype[i] == mujoco.mjtBias.mjBIAS_AFFINE for i in range(model.nu)), \
        "every actuator is a position servo"


def test_stable_grasp_physics_options(scene):
    """Does the scene use elliptic cones, a high impratio, implicitfast and condim-4 pads?"""
    model, _ = scene
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio >= 5
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for pad in scene_ids(model).finger_pad_geoms:
        assert model.geom_condim[pad] == 4


def test_jaw_opens_to_at_least_10_cm(scene):
    """Can the jaw open to 0.1 m, and are the fingers force-limited?"""
    model, _ = scene
    for name in ("finger_left_joint", "finger_right_joint"):
        assert model.jnt_range[model.joint(name).id, 1] >= 0.05
    for name in ("finger_left", "finger_right"):
        act = model.actuator(name).id
        assert model.actuator_forcelimited[act] and model.actuator_forcerange[act, 1] > 0


def test_cameras_and_offscreen_buffer(scene):
    """Are there named cameras and an offscreen buffer of at least 640 x 480?"""
    model, _ = scene
    assert {model.camera(i).name for i in range(model.ncam)} >= {"front", "side", "top"}
    assert model.vis.global_.offwidth >= 640 and model.vis.global_.offheight >= 480


def test_scene_loads_from_any_directory(tmp_path, monkeypatch):
    """Does load_scene find the scene when the working directory is elsewhere?"""
    monkeypatch.chdir(Path(__file__).resolve().parent)  # a known start; monkeypatch restores the one before it
    monkeypatch.chdir(tmp_path)
    model, _ = grasplab.load_scene()
    assert model.nbody > 5
    assert scene_path().is_absolute()


def test_unknown_scene_names_the_known_ones():
    """Does asking for a missing scene say which scenes exist?"""
    with pytest.raises(FileNotFoundError, match="gripper-table"):
        scene_path("no-such-scene")


SEEN_BY_MUJOCO = r"""
import importlib.abc, os, sys
seen = []
class Watch(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "mujoco" and not seen:
            seen.append(os.environ.get("MUJOCO_GL"))
        return None
sys.meta_path.insert(0, Watch())
import grasplab
print(repr(seen[0] if seen else "mujoco never imported"), repr(os.environ.get("MUJOCO_GL")))
"""


@pytest.mark.parametrize(("preset", "seen"), [(None, "osmesa"), ("egl", "egl")], ids=["unset", "user-set"])
def test_osmesa_is_selected_before_mujoco(preset, seen):
    """In a fresh interpreter on Linux without a display, is MUJOCO_GL already osmesa at the moment grasplab's
    import first imports mujoco, and is a value the user set kept as it is?"""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    if preset is not None:
        env["MUJOCO_GL"] = preset
    out = subprocess.run([sys.executable, "-c", SEEN_BY_MUJOCO], env=env, capture_output=True, text=True,
                         timeout=120, check=True).stdout.split()
    assert out == [repr(seen), repr(seen)]
