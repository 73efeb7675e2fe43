"""Grasp synthesis: the reference's candidates, feasibility and ranking, tried in simulation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import fisher_exact

from autograder.assignments.lab07_01_extensions import cases as ext_cases
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.assignments.lab07_01_extensions.oracles import synthesis
from autograder.core.recording import variant_from
from grasplab.grasps import Grasp
from grasplab.variants import SHAPES, SceneVariant, build_variant

N_OBJECTS = 45


def _ranked(variant):
    model = build_variant(variant)
    candidates = synthesis.candidates_of(variant)
    return candidates, reference_ext.rank_grasps(model, candidates, variant.position, np.array(variant.half_size),
                                                 variant.yaw, variant.shape)


@pytest.mark.slow  # a statistical run over many simulated scenes: the whole suite, not the fast lane
def test_top_ranked_grasp_beats_a_random_feasible_one():
    """On 45 randomized objects (15 of each shape), does the top-ranked grasp lift significantly more often
    than a random feasible candidate? Every feasible candidate is tried, so the random rate is exact for these
    objects; the comparison is a one-sided Fisher exact test (p < 0.01)."""
    rng = np.random.default_rng(7)
    best, tried, lifted = 0, 0, 0
    for i in range(N_OBJECTS):
        variant = synthesis.sample_object(rng, SHAPES[i % 3])
        candidates, ranked = _ranked(variant)
        best += synthesis.try_grasp(variant, ranked[0]).lifted
        for grasp in ranked:  # the feasible candidates, in any order
            tried += 1
            lifted += synthesis.try_grasp(variant, grasp).lifted
    p = fisher_exact([[best, N_OBJECTS - best], [lifted, tried - lifted]], alternative="greater").pvalue
    rates = f"top-ranked {best}/{N_OBJECTS}, random feasible {lifted}/{tried}, p={p:.2g}"
    assert best >= 0.95 * N_OBJECTS and lifted <= 0.85 * tried and p < 0.01, rates


@pytest.mark.parametrize("shape", SHAPES)
def test_every_shape_gets_all_kinds_of_candidates(shape):
    """For each shape, are there 12 top and 4 side candidates, some of them feasible, all aimed at the object?"""
    from autograder.assignments.lab07_01_extensions.judges import _candidate_problem

    variant = synthesis.sample_object(np.random.default_rng(3), shape)
    candidates, ranked = _ranked(variant)
    assert [g.approach for g in candidates].count("top") == 12
    assert {g.approach for g in candidates} == {"top", "+x", "-x", "+y", "-y"}
    assert ranked and all(_candidate_problem(variant, g) == "" for g in candidates)


def test_hidden_synthesis_objects_cover_every_shape():
    """Do a student's hidden synthesis objects include a box, a cylinder and a capsule?"""
    cases = ext_cases.make_cases("someone")
    assert {variant_from({"variant": o}).shape for o in cases["synthesis"]} == set(SHAPES)


def _top(variant: SceneVariant, z: float, width: float) -> Grasp:
    down = reference_ext.top_quat(variant.yaw)
    return Grasp(np.r_[variant.position[:2], z + 0.1, down], np.r_[variant.position[:2], z, down], width, "top")


def test_each_feasibility_rule_rejects_its_grasp():
    """Does the oracle reject a grasp for each rule alone: too wide, out of reach, into the table?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.03, 0.03), 0.3, 0.8)
    model = build_variant(box)
    top = box.position[2] + box.half_size[2]
    good = _top(box, top + 0.02, 0.05)
    assert reference_ext.is_feasible(model, good) and synthesis.infeasible_because(model, good) == ""
    too_wide = good._replace(width=0.13)
    far = good._replace(pre_grasp=good.pre_grasp + [0.5, 0, 0, 0, 0, 0, 0], grasp=good.grasp + [0.5, 0, 0, 0, 0, 0, 0])
    into_table = _top(box, 0.42, 0.05)  # the pads reach 5 cm below gripper_base, the table top is at 0.40 m
    for grasp, words in ((too_wide, "outside the jaw's range"), (far, "outside the gantry's joint ranges"),
                         (into_table, "touches the table")):
        assert not reference_ext.is_feasible(model, grasp)
        assert words in synthesis.infeasible_because(model, grasp)


def test_a_malformed_grasp_is_refused_with_its_shape():
    """Does as_grasp refuse a grasp with a 6-vector pose or a NaN, saying what a grasp must be?"""
    with pytest.raises(ValueError, match=r"pre_grasp \(7,\)"):
        synthesis.as_grasp((np.zeros(6), np.zeros(7), 0.05, "top"))
    with pytest.raises(ValueError, match="NaN"):
        synthesis.as_grasp((np.zeros(7), np.full(7, np.nan), 0.05, "top"))
