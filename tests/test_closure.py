"""Force closure: the reference's wrench cones on hand-computed cases and degenerate grasps, and epsilon
against the push a simulated grasp withstands (the extensions' closure oracle)."""

from __future__ import annotations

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
