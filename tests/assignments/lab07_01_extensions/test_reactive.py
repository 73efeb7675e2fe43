"""Reactive grasping: slip detection, and the reactive pick against the main lab's open-loop pick."""

from __future__ import annotations

import ctypes
import sys
from dataclasses import replace

import mujoco
import numpy as np
from scipy.stats import fisher_exact

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.assignments.lab07_01_extensions.oracles import reactive
from grasplab.variants import SceneVariant, build_variant, sample_variant

N_TRIALS = 20


def test_reactive_pick_holds_what_the_open_loop_pick_drops():
    """On 20 heavy boxes with friction 0.3-0.5, does the reactive pick hold >= 90 %, clearly more than open loop?"""
    rng = np.random.default_rng(11)
    variants = [reactive.sample_slippery(rng) for _ in range(N_TRIALS)]
    held = sum(reactive.pick_trial(v, reference_ext.reactive_pick) for v in variants)
    open_loop = sum(reactive.pick_trial(v, reference.execute_pick) for v in variants)
    p = fisher_exact([[held, N_TRIALS - held], [open_loop, N_TRIALS - open_loop]], alternative="greater").pvalue
    assert held >= 0.9 * N_TRIALS and open_loop <= N_TRIALS // 2 and p < 0.01, (held, open_loop, p)


def test_reactive_pick_stays_gentle_when_nothing_slips():
    """On a light, rough box, does the reactive pick hold it without any finger passing 36 N?"""
    rough = SceneVariant((0.5, 0.0), (0.02, 0.03, 0.03), 0.2, 1.0)
    held, peak = reactive.grip_trial(rough, reference_ext.reactive_pick)
    assert held and 25.0 < peak <= reactive.GRIP_GENTLE, (held, peak)


def test_slip_speed_is_relative_to_the_gripper():
    """Is the slip speed 0 when box and gripper move together, and the box's speed when only it moves?"""
    model = build_variant(SceneVariant((0.5, 0.0), (0.02, 0.03, 0.03), 0.2, 1.0))
    data = mujoco.MjData(model)
    box = model.body("target_object").id
    box_dof = model.jnt_dofadr[model.body_jntadr[box]]
    data.qvel[box_dof + 2] = 0.3  # the box rises at 0.3 m/s
    mujoco.mj_forward(model, data)
    assert abs(reference_ext.slip_speed(model, data, box) - 0.3) < 1e-9
    gantry_z = model.jnt_dofadr[model.joint("gantry_z_joint").id]
    data.qvel[gantry_z] = 0.3  # and now the gripper rises with it
    mujoco.mj_forward(model, data)
    assert abs(reference_ext.slip_speed(model, data, box)) < 1e-9


def test_slippery_and_grippy_boxes_are_the_main_labs_boxes_with_their_own_friction_and_mass():
    """Is a slippery box the main lab's box drawn with friction 0.3-0.5, then given a mass of its friction times 7-9
    kg (2.1-4.5 kg, not the 0.05-0.5 kg drawn with it), and a grippy box one drawn with friction 0.8-1.1, then given a
    fresh mass of 0.1-0.4 kg?"""
    for seed in range(40):
        drawn = sample_variant(np.random.default_rng(seed), friction_range=(0.3, 0.5))
        slippery = reactive.sample_slippery(np.random.default_rng(seed))
        assert slippery.mass != drawn.mass and slippery == replace(drawn, mass=slippery.mass)
        assert 7.0 <= slippery.mass / slippery.friction <= 9.0
        drawn = sample_variant(np.random.default_rng(seed), friction_range=(0.8, 1.1))
        grippy = reactive.sample_grippy(np.random.default_rng(seed))
        assert grippy.mass != drawn.mass and grippy == replace(drawn, mass=grippy.mass)
        assert 0.1 <= grippy.mass <= 0.4


def test_a_pick_that_does_nothing_lifts_nothing_and_grips_with_0_n():
    """Does a pick that does nothing leave the box where it was (not at least 5 cm up: pick_trial False, a bool) with
    no finger force in any step (0 N)?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.03, 0.03), 0.3, 0.8)
    def idle(controller, pre_grasp, grasp):
        return None

    assert reactive.pick_trial(box, idle) is False
    assert reactive.grip_trial(box, idle) == (False, 0.0)


def test_the_box_is_looked_at_after_a_1_s_hold():
    """Is the box's height taken after a hold of exactly 1 s: kicked up at 6 m/s from (0.35, 0.2), clear of the
    gripper, it is 6 - 9.81 / 2 = 1.1 m up after 1 s (lifted), though back on the table after 2 s?"""
    def kick(controller, pre_grasp, grasp):
        model, data = controller.model, controller.data
        data.qvel[model.jnt_dofadr[model.body_jntadr[model.body("target_object").id]] + 2] = 6.0

    assert reactive.pick_trial(SceneVariant((0.35, 0.2), (0.02, 0.03, 0.03), 0.3, 0.8), kick) is True


def test_a_trial_puts_back_the_control_callback_and_keeps_the_picks_output(capsys):
    """Does grip_trial leave MuJoCo's control callback as it found it (here a native one, which MuJoCo's compiler
    accepts), and keep what the pick writes, however it writes it, out of the output?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.03, 0.03), 0.3, 0.8)
    def chatty(controller, pre_grasp, grasp):
        print("moving")
        sys.stdout.write("still moving\n")

    before = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(lambda model, data: None)
    mujoco.set_mjcb_control(before)
    try:
        reactive.grip_trial(box, chatty)
        assert mujoco.get_mjcb_control() is before
    finally:
        mujoco.set_mjcb_control(None)
    assert capsys.readouterr().out == ""


def _hover_at(z: float):
    """A pick that turns gravity off and leaves the box at rest at (0.35, 0.2, z), clear of the gripper and table."""
    def hover(controller, pre_grasp, grasp):
        model, data = controller.model, controller.data
        model.opt.gravity[:] = 0.0
        joint = model.body_jntadr[model.body("target_object").id]
        data.qpos[model.jnt_qposadr[joint]:model.jnt_qposadr[joint] + 3] = [0.35, 0.2, z]
        data.qvel[model.jnt_dofadr[joint]:model.jnt_dofadr[joint] + 6] = 0.0

    return hover


def test_a_box_held_exactly_5_cm_up_is_not_lifted_and_one_float_higher_is():
    """Is a trial's 'lifted' the reference picks' own test, object_z > start_z + 0.05: does a box left at rest, without
    gravity, exactly 5 cm above its start (its height unchanged by the 1 s hold) count as not lifted, and one float
    higher as lifted?"""
    box = SceneVariant((0.35, 0.2), (0.02, 0.03, 0.03), 0.3, 0.8)
    limit = box.position[2] + 0.05
    assert reactive.pick_trial(box, _hover_at(limit)) is False
    assert reactive.pick_trial(box, _hover_at(np.nextafter(limit, np.inf))) is True
