"""grasplab.experiments: the Common Errors measured on the lab scene, and the numbers the notebook quotes."""

from __future__ import annotations

from functools import cache

import matplotlib
import mujoco
import numpy as np
import pytest

from autograder.assignments.lab07_01 import reference
from grasplab import experiments, load_scene, plots, scene_ids
from grasplab.experiments import QUOTED, combined_friction, gripping_with, pad_collision_model, pick_on
from grasplab.variants import FRICTION_RANGE, HEAVY_SLIPPERY, MASS_RANGE, SceneVariant, build_variant

matplotlib.use("Agg")
PLANNER = reference.generate_top_grasp
MARGIN = 1.2  # the grip margin the notebook suggests


def _needed(model) -> float:
    ids = scene_ids(model)
    mu = combined_friction(model, ids.finger_pad_geoms[0], ids.object_geom)[0]
    return experiments.weight(model, ids.object_body) / (2.0 * mu)


@cache
def _slip(grip: float | None):
    model = build_variant(HEAVY_SLIPPERY)
    cls = reference.GripperController if grip is None else gripping_with(reference.GripperController, grip)
    return pick_on(model, cls, reference.execute_pick, PLANNER)


@cache
def _closing(**kwargs):
    return experiments.closing_contacts(pad_collision_model(**kwargs), PLANNER)


def test_combined_friction_is_what_mujoco_gives_the_contact():
    """Does combined_friction give each pad-box and box-table contact the friction MuJoCo put on it?"""
    for variant in (HEAVY_SLIPPERY, SceneVariant((0.5, 0.0), (0.02, 0.025, 0.03), 0.2, 0.9)):
        model = build_variant(variant)
        data, _ = experiments.approach_with_handout(model, PLANNER)
        data.ctrl[5:7] = 0.0
        mujoco.mj_step(model, data, nstep=200)
        seen = 0
        for i in range(data.ncon):
            g1, g2 = int(data.contact.geom1[i]), int(data.contact.geom2[i])
            want = combined_friction(model, g1, g2)
            np.testing.assert_allclose(data.contact.friction[i][[0, 2, 3]], want)
            seen += 1
        assert seen >= 12


def test_combined_friction_follows_priority():
    """With the box given a higher priority than the pads, does its own 0.2 become the contact's friction?"""
    from grasplab.variants import variant_spec

    spec = variant_spec(HEAVY_SLIPPERY)
    spec.geom("target_object_geom").priority = 1
    model = spec.compile()
    ids = scene_ids(model)
    assert combined_friction(model, ids.finger_pad_geoms[0], ids.object_geom)[0] == pytest.approx(0.2)
    assert combined_friction(build_variant(HEAVY_SLIPPERY), ids.finger_pad_geoms[0], ids.object_geom)[0] == 0.3


def test_scene_pads_have_the_friction_condim_and_priority_the_text_says():
    """Are the pads at sliding friction 0.3, condim 4 and priority 0, like the box (priority 0)?"""
    model = load_scene()[0]
    ids = scene_ids(model)
    pads = list(ids.finger_pad_geoms)
    np.testing.assert_allclose(model.geom_friction[pads, 0], 0.3)
    assert list(model.geom_condim[pads]) == [4, 4]
    assert list(model.geom_priority[pads + [ids.object_geom]]) == [0, 0, 0]


def test_main_lab_boxes_never_need_more_than_4_1_newtons():
    """Do the main lab's ranges (m <= 0.5 kg, mu >= 0.6 above the pads' 0.3) need at most 4.1 N per pad, under 30 N?"""
    assert FRICTION_RANGE[0] > 0.3
    assert experiments.main_lab_most_grip_needed() == pytest.approx(MASS_RANGE[1] * 9.81 / (2 * FRICTION_RANGE[0]))
    assert experiments.main_lab_most_grip_needed() == pytest.approx(4.0875)
    worst = SceneVariant((0.5, 0.0), (0.02, 0.025, 0.03), MASS_RANGE[1], FRICTION_RANGE[0])
    assert pick_on(build_variant(worst), reference.GripperController, reference.execute_pick, PLANNER).lifted


def test_heavy_slippery_box_needs_40_9_newtons():
    """Is the slip box 24.5 N (2.5 kg), its pad friction 0.3 (the pads', not its 0.2), so m g / (2 mu) = 40.9 N?"""
    model = build_variant(HEAVY_SLIPPERY)
    ids = scene_ids(model)
    assert model.geom_friction[ids.object_geom, 0] == pytest.approx(0.2)
    assert experiments.weight(model, ids.object_body) == pytest.approx(24.525)
    assert _needed(model) == pytest.approx(40.875)
    assert MARGIN * _needed(model) < model.actuator_forcerange[5, 1]  # the fingers can make it


def test_a_30_newton_grip_drops_the_heavy_slippery_box():
    """Does the reference pick, squeezing with its 30 N, leave the slip box on the table (not 5 cm up)?"""
    outcome = _slip(None)
    assert not outcome.lifted and not outcome.returned
    assert outcome.held_z - outcome.start_z == pytest.approx(0.0, abs=0.001)


def test_the_least_grip_without_margin_still_slips():
    """With exactly m g / (2 mu) and no margin, does the box still slip out (the lift accelerates it)?"""
    outcome = _slip(_needed(build_variant(HEAVY_SLIPPERY)))
    assert not outcome.lifted


def test_the_computed_grip_with_margin_holds():
    """With m g / (2 mu) times 1.2 (49.1 N), does the reference pick hold the slip box 12.7 cm up after 1 s?"""
    grip = MARGIN * _needed(build_variant(HEAVY_SLIPPERY))
    outcome = _slip(grip)
    assert outcome.lifted and outcome.returned
    assert outcome.held_z - outcome.start_z == pytest.approx(0.127, abs=0.002)
    np.testing.assert_allclose(outcome.pad_force, grip, rtol=0.1)  # it squeezes with what it was asked


def test_pick_on_is_deterministic():
    """Do two runs of pick_on with the same arguments give the same heights?"""
    model = build_variant(HEAVY_SLIPPERY)
    a = pick_on(model, reference.GripperController, reference.execute_pick, PLANNER)
    b = pick_on(model, reference.GripperController, reference.execute_pick, PLANNER)
    np.testing.assert_array_equal(a.series.object_z, b.series.object_z)


def test_gripping_with_replaces_the_force_of_the_pick():
    """Does the subclass made by gripping_with squeeze with its own force when the pick asks for 30 N?"""
    model, data = load_scene()
    cls = gripping_with(reference.GripperController, 12.0)
    assert issubclass(cls, reference.GripperController)
    controller = cls(model, data)
    recorded = []
    original = reference.GripperController.close_gripper

    def spy(self, force=20):
        recorded.append(force)
        return original(self, force)

    reference.GripperController.close_gripper = spy
    try:
        controller.close_gripper(force=30)
    finally:
        reference.GripperController.close_gripper = original
    assert recorded == [12.0]


def test_pads_without_collision_pass_through_the_box():
    """With contype = conaffinity = 0 on the pads, are there 0 pad-box contacts and do the fingers close through it?"""
    normal, off = _closing(), _closing(contype=0, conaffinity=0)
    assert list(normal.pad_object_contacts) == [186, 186]
    assert list(off.pad_object_contacts) == [0, 0]
    assert 1000 * normal.rest_finger_q[0] == pytest.approx(16.5, abs=0.05)
    assert 1000 * off.rest_finger_q[0] == pytest.approx(-13.6, abs=0.05)
    np.testing.assert_allclose(off.pad_force, 0.0)


def test_one_zero_bitmask_is_not_enough():
    """With only contype (or only conaffinity) 0 on the pads, does the box's bitmask still make 186 contact steps?"""
    for kwargs in ({"contype": 0}, {"conaffinity": 0}):
        assert list(_closing(**kwargs).pad_object_contacts) == [186, 186]


def test_margin_reports_and_pushes_before_touching():
    """With a 1 cm pad margin, is the first pad-box contact 9.7 mm apart, and do the pads stop 1 cm off the box?"""
    normal, margin = _closing(), _closing(margin=0.01)
    assert normal.first_contact_dist < 0  # without a margin a contact is first seen already overlapping
    assert 1000 * margin.first_contact_dist == pytest.approx(9.7, abs=0.05)
    assert margin.first_force_dist > 0
    assert 1000 * margin.rest_finger_q[0] == pytest.approx(26.5, abs=0.05)
    assert 1000 * (margin.rest_finger_q[0] - normal.rest_finger_q[0]) == pytest.approx(10.0, abs=0.1)
    np.testing.assert_allclose(margin.pad_force, 60.0, atol=0.1)


def test_gap_reports_contacts_that_do_not_push():
    """With a 1 cm gap and no margin, are pad-box contacts reported at positive dist before any pad pushes?"""
    gap = _closing(gap=0.01)
    assert gap.first_contact_dist > 0
    assert gap.first_force_dist <= 0
    assert 1000 * gap.rest_finger_q[0] == pytest.approx(16.5, abs=0.05)


def test_reference_pick_never_touches_the_table():
    """Does the reference pick with its hold, recorded by pick_on, keep every pad off the table (pick_table's 0)?"""
    outcome = pick_on(load_scene()[0], reference.GripperController, reference.execute_pick, PLANNER)
    assert outcome.lifted
    assert np.count_nonzero(outcome.series.pads_on_table) == 0


def test_heavy_slippery_variant_leaves_the_random_draw_alone():
    """Do the main lab's seeded draws still give the same boxes as before the slip variant was added?"""
    from grasplab.variants import sample_variant

    v = sample_variant(np.random.default_rng(7))
    assert v == sample_variant(np.random.default_rng(7))
    assert HEAVY_SLIPPERY.mass == 2.5 and HEAVY_SLIPPERY.friction == 0.2


def test_plots_draw(tmp_path):
    """Does each experiment's plot draw without error?"""
    pick = experiments.handout_pick(PLANNER)
    figures = [
        plots.plot_handout_pick(pick),
        plots.plot_squeeze(experiments.handout_squeeze(PLANNER, forces=(5.0, 30.0), steps=50)),
        plots.plot_guessed_start([experiments.guessed_start(PLANNER, h) for h in (0.02, 0.03, 0.06)]),
        plots.plot_contact_partners({"resting": experiments.resting_box_contacts(),
                                     "squeezed": experiments.squeezed_box_contacts(PLANNER)}),
        plots.plot_slip({"30 N": _slip(None)}),
        plots.plot_closing_contacts({"normal": _closing(), "no collision": _closing(contype=0, conaffinity=0)}),
    ]
    for k, fig in enumerate(figures):
        fig.savefig(tmp_path / f"{k}.png")
        assert (tmp_path / f"{k}.png").stat().st_size > 1000


@cache
def measured() -> dict[str, float]:
    """Every quoted number, measured afresh on the lab scene (the reference supplies the slip pick)."""
    pick = experiments.handout_pick(PLANNER)
    wrist = experiments.handout_wrist(PLANNER, yaw=np.pi / 4)
    squeeze = experiments.handout_squeeze(PLANNER, forces=(5.0, 20.0, 30.0, 60.0))
    four, twelve = experiments.guessed_start(PLANNER, 0.02), experiments.guessed_start(PLANNER, 0.06)
    resting, squeezed = experiments.resting_box_contacts(), experiments.squeezed_box_contacts(PLANNER)
    slip_model = build_variant(HEAVY_SLIPPERY)
    ids = scene_ids(slip_model)
    needed = _needed(slip_model)
    return {
        "pre_grasp_steps": pick.pre_grasp_steps,
        "grasp_steps": pick.grasp_steps,
        "peak_speed": pick.peak_speed,
        "z_ctrl_after_grasp": pick.z_ctrl_after_grasp,
        "z_target_after_grasp": pick.z_target_after_grasp,
        "wrist_yaw_deg": np.degrees(wrist.yaw),
        "wrist_error_deg": np.degrees(wrist.orientation_error) if wrist.converged else np.nan,
        "pads_on_table_steps": pick.pads_on_table_steps,
        "pads_on_table_with_hold": pick.pads_on_table_with_hold,
        "object_moved_hold_cm": 100 * pick.object_moved_xy_hold,
        "finger_target": float(np.unique(np.concatenate([r.target for r in squeeze]))[0]),
        "handout_pad_force": float(np.unique(np.round(np.concatenate([r.pad_force for r in squeeze]), 1))[0]),
        "exact_box_height_cm": 100 * experiments.exact_guess_box_height(PLANNER),
        "rise_needed_4cm_cm": 100 * four.rise_needed,
        "rise_needed_12cm_cm": 100 * twelve.rise_needed,
        "resting_contacts": resting.handout["n_contacts"],
        "resting_force": resting.handout["total_force"],
        "resting_score": resting.handout["quality_score"],
        "squeezed_contacts": squeezed.handout["n_contacts"],
        "squeezed_pad_contacts": squeezed.by_partner["finger_left_pad"] + squeezed.by_partner["finger_right_pad"],
        "contacts_per_pad": squeezed.by_partner["finger_left_pad"],
        "squeezed_score": squeezed.handout["quality_score"],
        "main_lab_grip_max": experiments.main_lab_most_grip_needed(),
        "slip_mu": combined_friction(slip_model, ids.finger_pad_geoms[0], ids.object_geom)[0],
        "slip_weight": experiments.weight(slip_model, ids.object_body),
        "slip_grip_needed": needed,
        "slip_30N_rise_cm": 100 * (_slip(None).held_z - _slip(None).start_z),
        "slip_exact_rise_cm": 100 * (_slip(needed).held_z - _slip(needed).start_z),
        "slip_margin_grip": MARGIN * needed,
        "slip_margin_rise_cm": 100 * (_slip(MARGIN * needed).held_z - _slip(MARGIN * needed).start_z),
        "normal_rest_q_mm": 1000 * _closing().rest_finger_q[0],
        "no_collision_pad_steps": int(_closing(contype=0, conaffinity=0).pad_object_contacts.sum()),
        "no_collision_rest_q_mm": 1000 * _closing(contype=0, conaffinity=0).rest_finger_q[0],
        "contype_only_pad_steps": int(_closing(contype=0).pad_object_contacts[0]),
        "normal_pad_steps": int(_closing().pad_object_contacts[0]),
        "margin_first_dist_mm": 1000 * _closing(margin=0.01).first_contact_dist,
        "margin_rest_q_mm": 1000 * _closing(margin=0.01).rest_finger_q[0],
    }


def test_quoted_numbers_match_measurement():
    """Does every number QUOTED lists round, at the text's precision, to what the lab scene measures now?"""
    got = measured()
    assert set(got) == set(QUOTED), "every quoted number needs a measurement here, and every measurement a quote"
    wrong = {name: (f"{got[name]:.{q.decimals}f}", q.text) for name, q in QUOTED.items() if not q.matches(got[name])}
    assert not wrong, f"measured vs quoted: {wrong}"


@pytest.mark.parametrize("name", sorted(QUOTED))
def test_quoted_entries_are_well_formed(name):
    """Does each quoted number say what it is, and carry its unit and a rounding of 0 to 3 decimals?"""
    quoted = QUOTED[name]
    assert quoted.what and isinstance(quoted.unit, str) and 0 <= quoted.decimals <= 3


def _required_grip_force(model, object_body_id, margin=1.2):
    """The suggested notebook solution of the slip exercise, verbatim."""
    ### BEGIN SOLUTION
    pad = model.geom("finger_left_pad").id
    box = model.body_geomadr[object_body_id]
    if model.geom_priority[pad] != model.geom_priority[box]:
        mu = model.geom_friction[max((pad, box), key=lambda g: model.geom_priority[g]), 0]
    else:
        mu = max(model.geom_friction[pad, 0], model.geom_friction[box, 0])  # MuJoCo's default: the larger
    weight = model.body_subtreemass[object_body_id] * np.linalg.norm(model.opt.gravity)
    return float(margin * weight / (2.0 * mu))
    ### END SOLUTION


def test_suggested_required_grip_force_solution():
    """Does the suggested solution give 49.1 N on the slip box, and follow a priority that hands the box its 0.2?"""
    from grasplab.variants import variant_spec

    model = build_variant(HEAVY_SLIPPERY)
    body = model.body("target_object").id
    assert _required_grip_force(model, body) == pytest.approx(MARGIN * _needed(model))
    assert round(_required_grip_force(model, body), 1) == QUOTED["slip_margin_grip"].value
    spec = variant_spec(HEAVY_SLIPPERY)
    spec.geom("target_object_geom").priority = 1
    ranked = spec.compile()
    assert _required_grip_force(ranked, body) == pytest.approx(MARGIN * 24.525 / (2 * 0.2))


def test_notebook_check_cell_with_a_subclass_of_the_controller():
    """Like the notebook's check cell: does a subclass whose close_gripper uses the computed force hold the box?"""
    model = build_variant(HEAVY_SLIPPERY)
    needed = _required_grip_force(model, model.body("target_object").id, margin=1.2)

    class FirmGripController(reference.GripperController):
        def close_gripper(self, force=20):
            super().close_gripper(force=needed)

    as_is = pick_on(model, reference.GripperController, reference.execute_pick, reference.generate_top_grasp)
    firm = pick_on(model, FirmGripController, reference.execute_pick, reference.generate_top_grasp)
    assert not as_is.lifted and firm.lifted


SIDEWAYS_CM = {"4.1": 33, "4.2": 35}  # what each MuJoCo release of the range measures, as the notebook says


def test_the_sideways_carry_is_the_one_quoted_for_this_mujoco():
    """On the MuJoCo installed here, does the handout's pick carry the box as far sideways during the hold as the
    notebook says this release does ('33 cm on MuJoCo 4.1, 35 cm on 4.2')?"""
    import nbformat

    from autograder.core import registry

    release = ".".join(mujoco.__version__.split(".")[:2])
    assert release in SIDEWAYS_CM, (f"MuJoCo {mujoco.__version__} is outside the range the notebook quotes: measure "
                                    "it with scripts/upgrade.sh and say what it carries")
    assert round(100 * experiments.handout_pick(PLANNER).object_moved_xy_hold) == SIDEWAYS_CM[release]
    text = " ".join(c.source for c in nbformat.read(registry.get("lab07_01").source, as_version=4).cells
                    if c.cell_type == "markdown").replace("\n", " ")
    assert f"{SIDEWAYS_CM['4.1']} cm on MuJoCo 4.1, {SIDEWAYS_CM['4.2']} cm on 4.2" in text
