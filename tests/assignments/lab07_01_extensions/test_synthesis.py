"""Grasp synthesis: the reference's candidates, feasibility and ranking, tried in simulation."""

from __future__ import annotations

import json
from collections import OrderedDict
from dataclasses import replace

import numpy as np
import pytest
from scipy.stats import fisher_exact

from autograder.assignments.lab07_01_extensions import cases as ext_cases
from autograder.assignments.lab07_01_extensions import judges as ext_judges
from autograder.assignments.lab07_01_extensions import ranking_candidates
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.assignments.lab07_01_extensions.oracles import synthesis
from autograder.assignments.lab07_01_extensions.recorders import RANKING_FILE, record_synthesis_ranking
from autograder.core.recording import Inputs, variant_from
from autograder.core.secret import case_rng
from grasplab.grasps import Grasp
from grasplab.kinematics import quat_to_mat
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


def test_synthesis_objects_cover_their_ranges():
    """Over 200 draws of each shape and 60 of any shape, is every synthesis object on its ranges and do the draws
    cover them: a box with one half-side of 1.5-3.5 cm and one of 3-6.5 cm, either way round, half-height 2-6
    cm; a cylinder or capsule of radius 1.5-4 cm and half-height from max(2 cm, 1.3 radius) to 7 cm; centre x 0.4-0.6
    m, y -0.12-0.12 m; mass 0.3-1 kg; friction 0.4-0.8; any yaw; and does a draw of any shape give each shape?"""
    rng = np.random.default_rng(5)
    drawn = {shape: [synthesis.sample_object(rng, shape) for _ in range(200)] for shape in SHAPES}
    for shape, objects in drawn.items():
        assert {v.shape for v in objects} == {shape}
    boxes = np.array([v.half_size for v in drawn["box"]])
    narrow_first = (boxes[:, 0] >= 0.015) & (boxes[:, 0] <= 0.035) & (boxes[:, 1] >= 0.03) & (boxes[:, 1] <= 0.065)
    long_first = (boxes[:, 1] >= 0.015) & (boxes[:, 1] <= 0.035) & (boxes[:, 0] >= 0.03) & (boxes[:, 0] <= 0.065)
    assert np.all(narrow_first | long_first)
    assert np.any(boxes[:, 0] < 0.03) and np.any(boxes[:, 1] < 0.03)  # both ways round
    assert boxes[:, :2].min() < 0.017 and boxes[:, :2].max() > 0.063
    assert 0.02 <= boxes[:, 2].min() < 0.021 and 0.059 < boxes[:, 2].max() <= 0.06
    for shape in ("cylinder", "capsule"):
        round_ = np.array([v.half_size for v in drawn[shape]])
        radius = round_[:, 0]
        assert np.all(round_[:, 1] == radius) and 0.015 <= radius.min() < 0.016 and 0.039 < radius.max() <= 0.04
        assert np.all(round_[:, 2] >= np.maximum(0.02, 1.3 * radius)) and np.all(round_[:, 2] <= 0.07)
        assert round_[:, 2].min() < 0.025 and round_[:, 2].max() > 0.068
    every = [v for objects in drawn.values() for v in objects]
    ranges = {"x": ([v.xy[0] for v in every], 0.4, 0.6), "y": ([v.xy[1] for v in every], -0.12, 0.12),
              "mass": ([v.mass for v in every], 0.3, 1.0), "friction": ([v.friction for v in every], 0.4, 0.8),
              "yaw": ([v.yaw for v in every], -np.pi, np.pi)}
    for what, (values, low, high) in ranges.items():
        margin = 0.05 * (high - low)
        assert low <= min(values) < low + margin and high - margin < max(values) <= high, what
    assert {synthesis.sample_object(rng).shape for _ in range(60)} == set(SHAPES)


def test_a_trial_says_whether_the_grasp_lifted_and_how_far(counted_trials):
    """Does a trial of the reference's first top grasp of a 300 g box say it lifted (True, a bool), the box about
    15 cm up (execute_grasp lifts by 15 cm), and of the same grasp with the jaw open only 2 cm, narrower than the
    4 cm box, that it did not (False), the box where it was? Both are simulated here, with the trial memo empty,
    so no outcome of an earlier trial in this process answers for them."""
    box = SceneVariant((0.5, 0.0), (0.02, 0.03, 0.03), 0.3, 0.8)
    grasp = synthesis.candidates_of(box)[0]
    lifted = synthesis.try_grasp(box, grasp)
    assert lifted.lifted is True and 0.12 < lifted.rise < 0.16
    dropped = synthesis.try_grasp(box, grasp._replace(width=0.02))
    assert dropped.lifted is False and abs(dropped.rise) < 0.01
    assert len(counted_trials) == 2


def test_candidates_are_made_for_the_objects_yaw_and_shape():
    """Are the candidates of a box turned by 0.3 rad made for its yaw (the first top grasp's jaw closing along the
    box's own x, (cos 0.3, sin 0.3, 0), and 2 x 2 cm + 1 cm = 5 cm wide), and those of a cylinder for its shape
    (every side grasp standing 2 cm out from its 2.5 cm radius, whatever its yaw)?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.03, 0.03), 0.3, 0.8, yaw=0.3)
    first = synthesis.candidates_of(box)[0]
    jaw = quat_to_mat(first.grasp[3:])[:, 0]
    assert abs(jaw @ [np.cos(0.3), np.sin(0.3), 0.0]) == pytest.approx(1.0) and first.width == pytest.approx(0.05)
    cylinder = SceneVariant((0.5, 0.0), (0.025, 0.025, 0.05), 0.3, 0.8, shape="cylinder", yaw=0.7)
    sides = [g for g in synthesis.candidates_of(cylinder) if g.approach != "top"]
    assert [round(float(np.linalg.norm(g.grasp[:2] - cylinder.xy)), 9) for g in sides] == [0.045] * 4


def test_as_grasp_gives_floats_and_says_what_a_grasp_is():
    """Does as_grasp turn integer poses and width into floats and keep the approach as text, and refuse a malformed
    grasp or one holding an infinity in exactly these words?"""
    g = synthesis.as_grasp(([0, 0, 1, 0, 1, 0, 0], [0, 0, 1, 0, 1, 0, 0], 1, "top"))
    assert (g.pre_grasp.dtype, g.grasp.dtype, type(g.width), g.approach) == (np.float64, np.float64, float, "top")
    with pytest.raises(ValueError) as malformed:
        synthesis.as_grasp((np.zeros(7), np.zeros(7), 0.05))
    assert str(malformed.value) == "a grasp must be Grasp(pre_grasp (7,), grasp (7,), width, approach)"
    for bad in ((np.full(7, np.inf), np.zeros(7), 0.05, "top"), (np.zeros(7), np.zeros(7), float("nan"), "top")):
        with pytest.raises(ValueError) as infinite:
            synthesis.as_grasp(bad)
        assert str(infinite.value) == "a grasp holds a NaN or an infinite number"


def test_each_infeasibility_is_told_in_words_and_numbers():
    """Does infeasible_because say which rule a grasp breaks, in full: a width outside (0, 0.12] m (the jaw's two 6 cm
    fingers: 0 is outside, 0.12 inside), a pose beyond the gantry's reach, pre-grasp first, with its joint targets to
    3 places (x, y, z less the gantry's home (0.5, 0, 0.8), then yaw and pitch), an orientation that needs a wrist
    roll (tilted 0.01 rad about the jaw's normal), or the table?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.03, 0.03), 0.3, 0.8)
    model = build_variant(box)
    good = _top(box, box.position[2] + box.half_size[2] + 0.02, 0.05)  # gripper_base at z 0.48, pre-grasp at 0.58
    jaw = "is outside the jaw's range (0, 0.120] m"
    away = np.array([0.51234, 0, 0, 0, 0, 0, 0])
    rolled = np.r_[0.0, np.cos(0.005), 0.0, np.sin(0.005)]  # down, then turned 0.01 rad about the gripper's y
    reach = "pose is outside the gantry's joint ranges (targets"
    for grasp, want in ((good._replace(width=0.12), ""), (good._replace(width=0.0), f"its width 0.000 m {jaw}"),
                        (good._replace(width=0.1201), f"its width 0.120 m {jaw}"),
                        (good._replace(pre_grasp=good.pre_grasp + away, grasp=good.grasp + away),
                         f"its pre-grasp {reach} [0.512, 0.0, -0.22, 0.0, 0.0])"),
                        (good._replace(grasp=good.grasp + away), f"its grasp {reach} [0.512, 0.0, -0.32, 0.0, 0.0])"),
                        (good._replace(pre_grasp=np.r_[good.pre_grasp[:3], rolled]),
                         "its pre-grasp orientation needs a wrist roll the gantry does not have"),
                        (good._replace(grasp=np.r_[good.grasp[:3], rolled]),
                         "its grasp orientation needs a wrist roll the gantry does not have"),
                        (_top(box, 0.42, 0.05),
                         "at its grasp pose, with the jaw open to its width, a gripper geom touches the table")):
        assert synthesis.infeasible_because(model, grasp) == want


class _Lowest:
    """A stand-in generator: every uniform draw at its low end, and random() the given number."""

    def __init__(self, draw: float):
        self.draw = draw

    def uniform(self, low, high):
        return low

    def random(self):
        return self.draw


def test_a_box_has_its_long_side_along_x_on_exactly_half_the_draws():
    """Does a box put its long side along x when rng.random() is at least 0.5 (0.5 itself, the first of the upper
    half of [0, 1)), and along y just below 0.5, so that each way has exactly half the draws? With every uniform draw
    at its low end, is it the box of half-sizes (3, 1.5, 2) cm or (1.5, 3, 2) cm at (0.4, -0.12), 0.3 kg, friction
    0.4, yaw -pi?"""
    along_x = synthesis.sample_object(_Lowest(0.5), "box")
    assert along_x == SceneVariant((0.4, -0.12), (0.03, 0.015, 0.02), 0.3, 0.4, "box", -np.pi)
    along_y = synthesis.sample_object(_Lowest(np.nextafter(0.5, 0.0)), "box")
    assert along_y == SceneVariant((0.4, -0.12), (0.015, 0.03, 0.02), 0.3, 0.4, "box", -np.pi)


def test_a_grasp_pose_must_hold_exactly_7_numbers():
    """Does as_grasp read a grasp pose given as one row (1, 7) as its 7 numbers, and refuse one of 8 numbers, in
    exactly those words?"""
    pose = [0.5, 0.0, 0.5, 0.0, 1.0, 0.0, 0.0]
    g = synthesis.as_grasp((pose, [pose], 0.05, "top"))
    assert g.grasp.shape == (7,) and g.grasp.tolist() == pose
    with pytest.raises(ValueError) as long:
        synthesis.as_grasp((pose, [*pose, 0.0], 0.05, "top"))
    assert str(long.value) == "a grasp must be Grasp(pre_grasp (7,), grasp (7,), width, approach)"


def test_a_wrist_roll_of_exactly_1e_6_rad_is_allowed_and_one_float_more_is_not():
    """Is a pre-grasp that needs a wrist roll of exactly 1e-6 rad (tilted 1e-6 rad about the jaw's normal: half-angle
    5e-7 in its quaternion) feasible, and one needing 1e-6 rad and one float more (half-angle a float past 5e-7) not?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.03, 0.03), 0.3, 0.8)
    model = build_variant(box)
    good = _top(box, box.position[2] + box.half_size[2] + 0.02, 0.05)
    for half_angle, want in ((5e-7, ""), (np.nextafter(5e-7, 1.0),
                                          "its pre-grasp orientation needs a wrist roll the gantry does not have")):
        rolled = np.r_[0.0, np.cos(half_angle), 0.0, np.sin(half_angle)]
        assert synthesis.infeasible_because(model, good._replace(pre_grasp=np.r_[good.pre_grasp[:3], rolled])) == want


@pytest.fixture
def counted_trials(monkeypatch) -> list:
    """An empty trial memo, and the list of every trial simulated from now on."""
    simulated: list = []
    real = synthesis.simulate_grasp
    monkeypatch.setattr(synthesis, "_TRIALS", OrderedDict())
    monkeypatch.setattr(synthesis, "simulate_grasp", lambda v, g: simulated.append((v, g)) or real(v, g))
    return simulated


def test_a_trial_is_simulated_once_per_content(counted_trials):
    """Is a trial of one object and grasp simulated once however often it is asked for (an equal copy included), with
    the outcome of a fresh simulation, while a grasp or an object that differs in one bit is simulated anew?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.025, 0.03), 0.2, 1.0)
    grasp = synthesis.candidates_of(box)[0]
    first = synthesis.try_grasp(box, grasp)
    assert synthesis.try_grasp(replace(box), grasp._replace(grasp=grasp.grasp.copy())) == first
    assert len(counted_trials) == 1 and first == synthesis.simulate_grasp(box, grasp)
    synthesis.try_grasp(box, grasp._replace(width=float(np.nextafter(grasp.width, 1.0))))
    synthesis.try_grasp(replace(box, mass=float(np.nextafter(box.mass, 1.0))), grasp)
    assert len(counted_trials) == 4  # the fresh simulation above, and the two that differ


def test_a_zero_and_a_minus_zero_are_different_trials():
    """Does the trial memo tell 0.0 from -0.0 (equal numbers, but not the same bits), so that it only ever hands back
    the outcome of exactly the content it simulated?"""
    box = SceneVariant((0.5, 0.0), (0.02, 0.025, 0.03), 0.2, 1.0)
    grasp = synthesis.candidates_of(box)[0]
    assert synthesis.trial_key(box, grasp) != synthesis.trial_key(replace(box, xy=(0.5, -0.0)), grasp)


def test_the_memo_keeps_only_the_latest_trials(counted_trials, monkeypatch):
    """Does the memo forget the oldest trial once it holds TRIALS_KEPT (2 here), and simulate it again when asked?"""
    monkeypatch.setattr(synthesis, "TRIALS_KEPT", 2)
    box = SceneVariant((0.5, 0.0), (0.02, 0.025, 0.03), 0.2, 1.0)
    a, b, c = synthesis.candidates_of(box)[:3]
    for grasp in (a, b, c, c, b, a):
        synthesis.try_grasp(box, grasp)
    assert [id(g) for _, g in counted_trials] == [id(a), id(b), id(c), id(a)] and len(synthesis._TRIALS) == 2


def test_the_judge_reuses_the_trials_the_case_generator_made(counted_trials):
    """After the case generator chose a student's synthesis objects (trying the reference's top grasp on each), does
    the judge score a ranking that puts those grasps first, read back from its JSON record, with no new simulation,
    and find all 6 lifted?"""
    objects = ext_cases._synthesis_objects(case_rng(ext_cases.ASSIGNMENT, "synthesis", student="memo"))
    cases = json.loads(json.dumps({"synthesis": objects}))
    generated = len(counted_trials)
    inputs = Inputs(cases, files={RANKING_FILE: ranking_candidates(cases)})
    evidence = json.loads(json.dumps(record_synthesis_ranking(reference_ext.rank_grasps, inputs)))
    assert ext_judges.synthesis_ranking(cases, evidence) == {"lifted": 6, "objects": 6}
    assert generated >= 6 and len(counted_trials) == generated
