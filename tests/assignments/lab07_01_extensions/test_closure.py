"""Force closure: the reference's wrench cones on hand-computed cases and degenerate grasps, and epsilon
against the push a simulated grasp withstands (the extensions' closure oracle)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from scipy.stats import spearmanr

from autograder.assignments.lab07_01_extensions.oracles.closure import grasp_closure, held, slip_force
from autograder.assignments.lab07_01_extensions.reference import (
    closure,
    contact_wrenches,
    friction_cone,
    grasp_contacts,
)
from grasplab.grasps import Contact
from grasplab.variants import SceneVariant, sample_variant

A, B, MU, L = 0.03, 0.01, 0.5, 0.05  # half-width across the jaw, contact offset along y, friction, length


def _box_grasp(mu: float) -> list[Contact]:
    """Two contacts on each jaw face, at y = +-B, pushing inwards along x."""
    left = [Contact(np.array([-A, s * B, 0.0]), np.array([1.0, 0.0, 0.0]), mu) for s in (1, -1)]
    right = [Contact(np.array([A, s * B, 0.0]), np.array([-1.0, 0.0, 0.0]), mu) for s in (1, -1)]
    return left + right


def test_cross_polytope_epsilon_is_one_over_root_six():
    """For the 12 wrenches +-e_i, is epsilon the hand-computed facet distance 1/sqrt(6)?"""
    result = closure(np.vstack([np.eye(6), -np.eye(6)]))
    assert result.force_closure and result.rank == 6
    assert result.epsilon == pytest.approx(1 / np.sqrt(6), rel=1e-9)


def test_two_finger_pinch_is_degenerate_not_a_crash():
    """Do two antipodal point contacts give rank 5 (no torque about their line), no closure and epsilon 0?"""
    pinch = [Contact(np.array([-A, 0, 0]), np.array([1.0, 0, 0]), MU),
             Contact(np.array([A, 0, 0]), np.array([-1.0, 0, 0]), MU)]
    wrenches = contact_wrenches(pinch, np.zeros(3), length=L)
    np.testing.assert_allclose(wrenches[:, 3], 0.0, atol=1e-15)  # by hand: (p x f)_x = 0 for p on the x axis
    result = closure(wrenches)
    assert (result.force_closure, result.epsilon, result.rank) == (False, 0.0, 5)
    assert "span only 5 of the 6" in result.reason


def test_four_contact_box_grasp_by_hand():
    """Is the 4-contact grasp force closure, with epsilon under the hand bound B*mu/L and linear in mu?"""
    result = closure(contact_wrenches(_box_grasp(MU), np.zeros(3), length=L))
    assert result.force_closure and result.rank == 6
    # By hand: the largest torque about the jaw axis per unit normal force is B * mu, so no facet is farther.
    assert 0.9 * B * MU / L < result.epsilon <= B * MU / L
    double = closure(contact_wrenches(_box_grasp(2 * MU), np.zeros(3), length=L))
    assert double.epsilon == pytest.approx(2 * result.epsilon, rel=0.02)
    frictionless = closure(contact_wrenches(_box_grasp(0.0), np.zeros(3), length=L))
    assert not frictionless.force_closure and frictionless.rank == 2


def test_cone_edges_have_unit_normal_part_and_friction_radius():
    """Does every cone edge push 1 along the normal and mu sideways?"""
    normal = np.array([0.0, 0.6, 0.8])
    edges = friction_cone(normal, 0.4, m=6)
    np.testing.assert_allclose(edges @ normal, 1.0)
    np.testing.assert_allclose(np.linalg.norm(edges - normal, axis=1), 0.4)


def test_empty_and_bad_input_say_what_is_wrong():
    """Do no contacts give a reason, and a non-positive length an error naming the argument?"""
    assert closure(np.zeros((0, 6))).reason == "there are no contacts"
    with pytest.raises(ValueError, match="length=0 must be a positive characteristic length"):
        contact_wrenches(_box_grasp(MU), np.zeros(3), length=0)


def test_simulated_grasp_is_force_closure():
    """Is the reference's grasp of the default box force closure from MuJoCo's own contacts?"""
    model, data = held(SceneVariant((0.5, 0.0), (0.02, 0.025, 0.03), 0.1, 0.9), grip=30.0)
    result = grasp_closure(model, data, model.body("target_object").id)
    assert result.force_closure and result.epsilon > 0


def test_epsilon_ranks_grasps_like_the_force_they_withstand():
    """Over 20 simulated grasps, does epsilon rank-correlate (Spearman >= 0.7) with the push that makes them slip?"""
    rng = np.random.default_rng(1)
    eps, slip = [], []
    for _ in range(20):
        mu = float(rng.uniform(0.3, 0.75))
        half = (float(rng.uniform(0.015, 0.035)), float(rng.uniform(0.015, 0.04)), float(rng.uniform(0.02, 0.05)))
        model, data = held(SceneVariant((0.5, 0.0), half, 0.1, mu))
        eps.append(grasp_closure(model, data, model.body("target_object").id).epsilon)
        slip.append(slip_force(model, data))
    rho = spearmanr(eps, slip).statistic
    assert rho >= 0.7, (rho, eps, slip)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_flat_pads_hold_faces_better_than_lines_and_lines_better_than_points(seed):
    """Held by the reference with 20 N, are a box (face contacts), a cylinder (lines) and a capsule (points on
    its cap) each force closure from MuJoCo's contacts on both pads, with epsilon falling in that order?"""
    eps = {}
    for shape in ("box", "cylinder", "capsule"):
        variant = sample_variant(np.random.default_rng(seed), shapes=(shape,))
        model, data = held(variant, grip=20.0)
        body = model.body("target_object").id
        normals = np.array([c.normal for c in grasp_contacts(model, data, body)])
        assert normals[:, 0].max() > 0.5 and normals[:, 0].min() < -0.5  # pushed from both sides
        result = grasp_closure(model, data, body)
        assert result.force_closure and result.rank == 6, (shape, result)
        eps[shape] = result.epsilon
    assert eps["box"] > eps["cylinder"] > eps["capsule"] > 0, eps


def test_a_capsule_touched_at_three_points_is_degenerate():
    """When the pads touch a capsule's cap at only 3 points, is the grasp reported as rank 5, not closure, with why?"""
    model, data = held(sample_variant(np.random.default_rng(0), shapes=("capsule",)), grip=20.0)
    result = grasp_closure(model, data, model.body("target_object").id)
    assert (result.force_closure, result.epsilon, result.rank) == (False, 0.0, 5) and "span only 5" in result.reason


# -- the closure oracle on scenes built by hand ------------------------------------------------


def _fingers(offsets, radius: float = 0.008) -> tuple[mujoco.MjModel, mujoco.MjData, int]:
    """A free 6 cm cube at (0, 0, 0.5) pinched along x by sphere fingers on slides, one on each side per (y, z)
    offset in ``offsets``; each sphere sinks 1 mm into its face, so MuJoCo puts a contact at (+-0.0295, y, 0.5 + z)
    with its normal along x. Friction 0.5 everywhere."""
    fingers = "".join(f'<body pos="{side * (0.03 + radius - 0.001)} {y} {0.5 + z}"><joint type="slide" axis="1 0 0"/>'
                      f'<geom type="sphere" size="{radius}" friction="{MU}"/></body>'
                      for side in (1, -1) for y, z in offsets)
    model = mujoco.MjModel.from_xml_string(f"""<mujoco><worldbody>
      <body name="target_object" pos="0 0 0.5"><freejoint/>
        <geom type="box" size="0.03 0.03 0.03" friction="{MU}"/></body>
      {fingers}</worldbody></mujoco>""")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, model.body("target_object").id


def test_the_oracle_builds_its_cones_from_m_edges():
    """For two fingers pinching on the x axis, does the rank follow the number of cone edges m worked out by hand:
    one edge n + mu t1 per contact (t1 along z) spans 2 wrench directions, the two edges n +- mu t1 span 3 (fx, fz
    and the torque about y hold them all), and the default 8 edges span 5 (all but the torque about the x axis)?"""
    model, data, body = _fingers([(0.0, 0.0)])
    assert len(grasp_contacts(model, data, body)) == 2
    assert [grasp_closure(model, data, body, m=m).rank for m in (1, 2)] == [2, 3]
    assert grasp_closure(model, data, body).rank == 5


def test_the_oracles_default_cone_has_8_edges():
    """Is a four-finger grasp's epsilon unchanged when the fingers are turned 45 deg about the jaw axis, as it must be
    with 8-edge cones (turning an 8-edge cone about its normal by 45 deg gives the same cone), while with 9 edges it
    changes?"""
    flat = _fingers([(B, 0.0), (-B, 0.0)])
    c, s = B * np.cos(np.pi / 4), B * np.sin(np.pi / 4)
    turned = _fingers([(c, s), (-c, -s)])
    assert grasp_closure(*turned).epsilon == pytest.approx(grasp_closure(*flat).epsilon, rel=1e-9)
    assert grasp_closure(*turned, m=9).epsilon != pytest.approx(grasp_closure(*flat, m=9).epsilon, rel=1e-3)


def test_the_oracles_torques_are_divided_by_the_length():
    """Is the epsilon of four fingers at y = +-1 cm under the hand bound B mu / L (the largest torque about the jaw
    axis per unit push, over L) and within 10 % of it, for the default L = 5 cm and for L = 10 cm, and do the torques
    vanish for an enormous L, leaving only the 3 force directions?"""
    model, data, body = _fingers([(B, 0.0), (-B, 0.0)])
    for length, got in ((0.05, grasp_closure(model, data, body)), (0.1, grasp_closure(model, data, body, length=0.1))):
        assert got.force_closure and 0.9 * B * MU / length < got.epsilon <= B * MU / length, (length, got)
    assert grasp_closure(model, data, body, length=1e12).rank == 3


def test_the_held_grasp_squeezes_and_lifts_as_asked():
    """Does held leave the reference's jaw squeezing the box with the asked force per pad and lifted by the asked
    height: 10 N and 10 cm by default, 20 N and 5 cm when asked (the gripper within the 5 mm move_to_pose allows)?"""
    variant = SceneVariant((0.5, 0.0), (0.02, 0.025, 0.03), 0.1, 0.9)
    grasp_z = variant.position[2] + 0.03 + 0.02  # the main lab's top grasp: gripper_base 2 cm above the box
    for kwargs, grip, lift in (({}, 10.0, 0.1), ({"grip": 20.0, "lift": 0.05}, 20.0, 0.05)):
        model, data = held(variant, **kwargs)
        fingers = [i for i in range(model.nu) if "finger" in model.actuator(i).name]
        np.testing.assert_allclose(-data.actuator_force[fingers], grip, atol=0.5)
        assert abs(data.body("gripper_base").xpos[2] - (grasp_z + lift)) < 0.005
        assert abs(data.body("target_object").xpos[2] - (variant.position[2] + lift)) < 0.005


# -- the slip oracle on blocks whose motion is worked out by hand ------------------------------


def _pushed(joint: str = "") -> tuple[mujoco.MjModel, mujoco.MjData]:
    """A 20 g block 0.5 m below a fixed gripper_base: fixed (no joint), free or on a slide; it touches nothing."""
    model = mujoco.MjModel.from_xml_string(f"""<mujoco><option timestep="0.002"/><worldbody>
      <body name="gripper_base" pos="0 0 1"><geom type="sphere" size="0.01" contype="0" conaffinity="0"/></body>
      <body name="target_object" pos="0 0 0.5">{joint}
        <geom type="box" size="0.01 0.01 0.01" mass="0.02" contype="0" conaffinity="0"/></body>
    </worldbody></mujoco>""")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def test_the_push_grows_by_a_quarter_newton_every_25_steps_until_the_object_slides_3_mm():
    """On a vertical slide damped with b = 80 N s/m, the 20 g block creeps down at (F + m g) / b under a push F, so
    after n pushes of 25 steps (0.05 s), the i-th of 0.25 i N, it has slid 0.05 s / b * sum_i (0.25 i + 0.196) N:
    2.96 mm after the 5th push (1.25 N), 4.02 mm after the 6th. Is the slip force 1.5 N? (Pushed upwards, it would
    slide 3 mm only at 1.75 N; with 26 steps a push, already at 1.25 N.)"""
    assert slip_force(*_pushed('<joint type="slide" axis="0 0 1" damping="80"/>')) == 1.5


def test_a_free_block_slips_at_the_first_push():
    """Does a free block, which gravity alone drops g (0.05 s)^2 / 2 = 12 mm in the first 25 steps, slip at the first
    push of 0.25 N, whatever the size of the later steps?"""
    assert slip_force(*_pushed("<freejoint/>")) == 0.25


def test_a_block_that_cannot_move_is_pushed_to_the_limit():
    """Does a block fixed in place never slip: is the push raised in 400 steps of 0.25 N to exactly the 100 N limit
    and no further, also when any slide (slip_m=0) would count, since not moving is no slide at all?"""
    assert slip_force(*_pushed()) == 100.0
    assert slip_force(*_pushed(), slip_m=0.0) == 100.0
    assert slip_force(*_pushed(), step_n=10.0, limit_n=35.0) == 40.0
