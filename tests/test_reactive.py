"""Reactive grasping: slip detection, and the reactive pick against the main lab's open-loop pick."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.stats import fisher_exact

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.assignments.lab07_01_extensions.oracles import reactive
from grasplab.variants import SceneVariant, build_variant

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
