"""grasplab.sweep: failure modes from watched picks, parallel runs, and rates with Wilson intervals."""

from __future__ import annotations

import contextlib
import io

import mujoco
import numpy as np
import pytest

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.assignments.lab07_01_extensions.study import reference_sweep
from grasplab import sweep
from grasplab.variants import SceneVariant, build_variant

BOX = SceneVariant((0.5, 0.0), (0.02, 0.03, 0.03), 0.2, 0.9)


def _watch(pick_with, *, variant=BOX, controller_cls=reference.GripperController) -> sweep.TrialResult:
    """observe_pick of ``pick_with(controller, pre, grasp)`` on ``variant``."""
    model = build_variant(variant)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    controller = controller_cls(model, data)
    pre, grasp, _ = reference.generate_top_grasp(variant.position, np.array(variant.half_size))
    with contextlib.redirect_stdout(io.StringIO()):
        return sweep.observe_pick(model, data, controller, lambda: pick_with(controller, pre, grasp),
                                  approach="top", variant=variant)


def _lift_then_open(controller, pre, grasp):
    reference.execute_pick(controller, pre, grasp)
    controller.open_gripper(0.1)
    mujoco.mj_step(controller.model, controller.data, nstep=500)


def _into_the_table(controller, pre, grasp):
    low = np.array(grasp, dtype=float)
    low[0] -= 0.1  # beside the box
    low[2] = 0.41  # the pads reach 5 cm below gripper_base: 4 cm into the table
    controller.move_to_pose(low, n_steps=300)


class _Stuck(reference.GripperController):
    def move_to_pose(self, target_pose, n_steps=500):
        super().move_to_pose(target_pose, n_steps=20)
        return False


@pytest.mark.parametrize(("pick", "controller_cls", "mode"), [
    (reference.execute_pick, reference.GripperController, ""),
    (lambda c, pre, grasp: None, reference.GripperController, "missed"),
    (_lift_then_open, reference.GripperController, "slipped"),
    (_into_the_table, reference.GripperController, "collided"),
    (reference.execute_pick, _Stuck, "did not converge"),
], ids=["success", "missed", "slipped", "collided", "did-not-converge"])
def test_each_failure_mode_is_recognized(pick, controller_cls, mode):
    """Does observe_pick call a good pick a success, and each kind of bad pick by its failure mode?"""
    result = _watch(pick, controller_cls=controller_cls)
    assert result.mode == mode and result.success == (mode == "")


@pytest.mark.parametrize(("args", "mode"), [
    ((0.05, 0.05, 0, 0), ""),
    ((0.0, 0.0, 3, 2), "collided"),
    ((0.0, 0.12, 0, 1), "did not converge"),
    ((0.0, 0.02, 0, 0), "slipped"),
    ((0.0, 0.009, 0, 0), "missed"),
    ((0.06, 0.06, 9, 9), ""),
], ids=["lifted", "table-first", "move-before-slip", "slipped", "below-slip-rise", "lifted-despite-all"])
def test_failure_mode_takes_the_first_match(args, mode):
    """Does failure_mode call a lift a success whatever else happened, and else pick collided, did not converge,
    slipped, missed in that order?"""
    assert sweep.failure_mode(*args) == mode


def test_the_watch_leaves_no_callback_and_no_wrapper_behind():
    """After a watched pick, are MuJoCo's control callback and the controller's move_to_pose as before?"""
    model = build_variant(BOX)
    data = mujoco.MjData(model)
    controller = reference.GripperController(model, data)
    before = controller.move_to_pose
    sweep.observe_pick(model, data, controller, lambda: None, approach="top", variant=BOX)
    assert mujoco.get_mjcb_control() is None and controller.move_to_pose == before


def test_wilson_interval_matches_a_hand_computed_case():
    """Is the Wilson 95 % interval of 8 of 10 the textbook (0.490, 0.943), and sane at 0 and n?"""
    low, high = sweep.wilson_interval(8, 10)
    assert low == pytest.approx(0.4902, abs=1e-4) and high == pytest.approx(0.9433, abs=1e-4)
    assert sweep.wilson_interval(0, 20)[0] == 0.0 and sweep.wilson_interval(20, 20)[1] == pytest.approx(1.0)


def test_rates_and_failure_counts_group_by_field():
    """Are rates and failure counts grouped by approach and by shape as the results say?"""
    results = [sweep.TrialResult("top", "box", 0.5, True, "", 0.1),
               sweep.TrialResult("top", "capsule", 0.5, False, "slipped", 0.0),
               sweep.TrialResult("+x", "box", 0.5, False, "missed", 0.0)]
    rates = {r.group: (r.successes, r.trials) for r in sweep.success_rates(results, "approach")}
    assert rates == {"top": (1, 2), "+x": (0, 1)}
    counts = sweep.failure_counts(results, "shape")
    assert counts["capsule"]["slipped"] == 1 and counts["box"]["missed"] == 1 and sum(counts["box"].values()) == 1


def test_two_workers_give_the_same_results_as_one():
    """Does a sweep on both cores return, in order, exactly what one core returns?"""
    sweep.set_tools(controller_cls=reference.GripperController, execute_grasp=reference_ext.execute_grasp,
                    generate_candidates=reference_ext.generate_candidates, rank_grasps=reference_ext.rank_grasps)
    specs = sweep.make_specs(1, seed=5)[::3]
    one = sweep.run_sweep(sweep.pick_trial, specs, workers=1, progress=False)
    two = sweep.run_sweep(sweep.pick_trial, specs, workers=2, progress=False)
    assert one == two and len(one) == len(specs) == 12


def test_the_reference_sweep_has_over_1000_trials_across_every_factor():
    """Does the study's default plan hold >= 1000 trials over 4 approaches, 3 shapes and 3 friction bands?"""
    specs = sweep.make_specs(28)
    assert len(specs) == 1008
    assert {s.approach for s in specs} == set(sweep.APPROACHES) and {s.variant.shape for s in specs} == {
        "box", "cylinder", "capsule"}
    frictions = np.array([s.variant.friction for s in specs])
    assert frictions.min() < 0.5 and frictions.max() > 0.8


def test_a_small_reference_sweep_mostly_lifts():
    """Do 36 reference trials (one per approach, shape and band) lift at least 80 % and classify the rest?"""
    results = reference_sweep(1, seed=2, workers=2)
    assert len(results) == 36
    assert sum(r.success for r in results) >= 0.8 * len(results)
    assert all(r.mode in sweep.FAILURE_MODES for r in results if not r.success)


def test_the_sweep_is_off_while_nbgrader_runs(monkeypatch):
    """Is the sweep off under nbgrader (NBGRADER_EXECUTION) and with GRASPLAB_SWEEP=off, on otherwise?"""
    monkeypatch.delenv("NBGRADER_EXECUTION", raising=False)
    monkeypatch.delenv("GRASPLAB_SWEEP", raising=False)
    assert sweep.sweep_enabled()
    monkeypatch.setenv("NBGRADER_EXECUTION", "autograde")
    assert not sweep.sweep_enabled()
    monkeypatch.delenv("NBGRADER_EXECUTION")
    monkeypatch.setenv("GRASPLAB_SWEEP", "off")
    assert not sweep.sweep_enabled()


def test_the_plot_draws_groups_that_never_fail():
    """Does plot_sweep draw a group with a 100 % rate (its interval touching 1) without complaint?"""
    import matplotlib

    matplotlib.use("Agg")
    results = [sweep.TrialResult("top", "box", 0.9, True, "", 0.1)] * 20 + [
        sweep.TrialResult("+x", "capsule", 0.4, False, "slipped", 0.0)]
    figure = sweep.plot_sweep(results)
    assert len(figure.axes) == 3 and [t.get_text() for t in figure.axes[0].get_xticklabels()] == [
        "top\n(n=20)", "+x\n(n=1)"]


def test_without_fork_the_sweep_runs_on_one_core(monkeypatch):
    """Where processes cannot fork (Windows), does run_sweep still run every trial, in order, in this process?"""
    import multiprocessing

    monkeypatch.setattr(multiprocessing, "get_all_start_methods", lambda: ["spawn"])
    specs = sweep.make_specs(1, seed=3)[:4]
    results = sweep.run_sweep(lambda spec: sweep.TrialResult(spec.approach, spec.variant.shape, 0.5, True, "", 0.1),
                              specs, workers=2, progress=False)
    assert [r.approach for r in results] == [s.approach for s in specs]
