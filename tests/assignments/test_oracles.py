"""The judges' oracles against numbers worked out by hand, and properties every right answer has.

The metric values come from states whose contacts follow from geometry and statics (a box at
rest on a flat palm: four corner contacts carrying its weight); the closure numbers from wrench
sets whose hull is known in closed form; the seeds and the rounding from fixed values. None of
the expected values below is computed by the code under test.
"""

from __future__ import annotations

import copy
import hashlib
import hmac

import mujoco
import numpy as np
import pytest
import test_boundaries as boundaries
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from autograder.assignments.lab07_01 import judges as lab_judges
from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01.cases import make_cases as make_lab_cases
from autograder.assignments.lab07_01_extensions import judges as ext_judges
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from autograder.assignments.lab07_01_extensions.oracles import synthesis
from autograder.core import registry, secret
from autograder.core.verdict import Fail
from autograder.engine import assemble, quality
from grasplab.grasps import Contact

G = 9.81  # m/s^2, MuJoCo's default gravity


# -- grasp metrics on states worked out by hand ------------------------------------------------

PALM_Z = 0.2  # m, the palm's centre; its top face is 1 cm higher


def resting(shape: str, size: str, mass: float, on: str = "palm") -> tuple[mujoco.MjModel, mujoco.MjData]:
    """An object of ``mass`` kg settled (4 s) on the gripper's flat palm, or on the table far from the gripper."""
    x = 0.0 if on == "palm" else 0.5
    xml = f"""
    <mujoco>
      <option timestep="0.002" cone="elliptic" impratio="10"/>
      <worldbody>
        <geom name="table_top" type="box" size="0.1 0.1 0.01" pos="0.5 0 {PALM_Z}"/>
        <body name="gripper_base" pos="0 0 {PALM_Z}">
          <geom name="palm" type="box" size="0.1 0.1 0.01"/>
        </body>
        <body name="target_object" pos="{x} 0 {PALM_Z + 0.06}">
          <freejoint/>
          <geom name="target_object_geom" type="{shape}" size="{size}" mass="{mass}"/>
        </body>
      </worldbody>
    </mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=2000)
    return model, data


# (shape, size, mass, where) -> n_contacts, total_force N, contact_span m, quality_score, by hand:
# a box at rest on a flat face touches it at its 4 bottom corners, which carry its weight m g and
# span the diagonal of its footprint; a sphere touches at one point; a box on the table touches no gripper.
HAND_METRICS = [
    (("box", "0.02 0.03 0.02", 2.0, "palm"), 4, 2.0 * G, float(np.hypot(0.04, 0.06)), (2.0 * G / 50) * 1.0),
    (("box", "0.02 0.03 0.02", 6.0, "palm"), 4, 6.0 * G, float(np.hypot(0.04, 0.06)), 1.0),  # 58.9 N: force term 1
    (("box", "0.05 0.01 0.02", 0.3, "palm"), 4, 0.3 * G, float(np.hypot(0.10, 0.02)), 0.0),  # 2.9 N: under 5 N
    (("sphere", "0.02", 2.0, "palm"), 1, 2.0 * G, 0.0, 0.0),  # one contact: no span, no score
    (("box", "0.02 0.03 0.02", 2.0, "table"), 0, 0.0, 0.0, 0.0),  # the table's contacts do not count
]


@pytest.mark.parametrize(("state", "n", "force", "span", "score"), HAND_METRICS,
                         ids=["box-2kg", "box-6kg", "light-box", "sphere", "on-table"])
def test_grasp_metrics_of_a_box_resting_on_the_palm(state, n, force, span, score):
    """Does the metrics oracle give the contact count, force, span and score worked out by hand for an object at
    rest on the gripper's palm (or on the table)?"""
    model, data = resting(*state)
    got = reference.evaluate_grasp_quality(model, data, model.body("target_object").id)
    assert got["n_contacts"] == n
    assert got["total_force"] == pytest.approx(force, rel=1e-6, abs=1e-9)
    assert got["contact_span"] == pytest.approx(span, rel=1e-9, abs=1e-12)
    assert got["quality_score"] == pytest.approx(score, rel=1e-6, abs=1e-9)


# -- closure on wrench sets with a known hull --------------------------------------------------


def _cross_polytope(a: float) -> np.ndarray:
    """The 12 wrenches +-a e_i of 6-D space: its facets lie a / sqrt(6) from the origin."""
    return np.vstack([a * np.eye(6), -a * np.eye(6)])


def _cube(a: float) -> np.ndarray:
    """The 64 corners (+-a, ..., +-a): its facets lie a from the origin."""
    return a * np.array(np.meshgrid(*[[-1.0, 1.0]] * 6)).reshape(6, -1).T


@pytest.mark.parametrize(("wrenches", "closed", "epsilon", "rank"), [
    (_cross_polytope(1.0), True, 1 / np.sqrt(6), 6),
    (_cross_polytope(3.0), True, 3 / np.sqrt(6), 6),
    (_cube(0.5), True, 0.5, 6),
    (_cross_polytope(1.0) + [2.0, 0, 0, 0, 0, 0], False, 0.0, 6),  # shifted off the origin
    (_cross_polytope(1.0)[:, :] * [1, 1, 1, 1, 1, 0], False, 0.0, 5),  # no torque about z
    (np.zeros((0, 6)), False, 0.0, 0),
], ids=["cross", "cross-x3", "cube", "shifted", "flat", "empty"])
def test_closure_epsilon_of_hulls_known_in_closed_form(wrenches, closed, epsilon, rank):
    """Does the closure oracle give the epsilon (distance from the origin to the nearest facet) and rank of wrench
    sets whose hull is known by hand?"""
    got = reference_ext.closure(wrenches)
    assert (got.force_closure, got.rank) == (closed, rank)
    assert got.epsilon == pytest.approx(epsilon, rel=1e-9, abs=1e-12)


def test_contact_wrenches_of_a_hand_made_contact():
    """Is the wrench of a frictionless contact at (0, 0.05, 0) pushing up, about the origin with length 0.05, the
    force (0, 0, 1) and the torque (1, 0, 0)?"""
    w = reference_ext.contact_wrenches([Contact(np.array([0.0, 0.05, 0.0]), np.array([0.0, 0.0, 1.0]), 0.0)],
                                       np.zeros(3), m=4, length=0.05)
    np.testing.assert_allclose(w, np.tile([0, 0, 1, 1, 0, 0], (4, 1)), atol=1e-12)


def test_a_two_finger_pinch_spans_five_dimensions():
    """Is a pinch of two frictional contacts on the x axis short of force closure with rank 5 (nothing resists a
    torque about the line through the two contacts)?"""
    pinch = [Contact(np.array([0.03, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]), 0.5),
             Contact(np.array([-0.03, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), 0.5)]
    got = reference_ext.closure(reference_ext.contact_wrenches(pinch, np.zeros(3), m=8, length=0.05))
    assert (got.force_closure, got.epsilon, got.rank) == (False, 0.0, 5)


# -- seeds and rounding: fixed values ----------------------------------------------------------


def test_a_known_secret_gives_a_known_seed(monkeypatch):
    """Is the seed of ('lab07_01', 's1', 'pose') under the secret 'known-course-secret' the first 8 bytes,
    little-endian, of HMAC-SHA256 over 'lab07_01|s1|pose', i.e. 710643096402714767, in every process?"""
    monkeypatch.setenv("GRASPLAB_COURSE_SECRET", "known-course-secret")
    assert secret.case_seed("lab07_01", "pose", student="s1") == 710643096402714767
    digest = hmac.new(b"known-course-secret", b"lab07_01|s1|pose", hashlib.sha256).hexdigest()
    assert digest.startswith("8fe02a8b21b6dc09")


# value -> the nearest half point, a half-way value rounded up
ROUNDING = [(0.0, 0.0), (0.24, 0.0), (0.2499999, 0.0), (0.25, 0.5), (0.26, 0.5), (0.5, 0.5), (0.74, 0.5),
            (0.7499999, 0.5), (0.75, 1.0), (1.0, 1.0), (2.5 - 1e-9, 2.5), (2.5 + 1e-9, 2.5), (2.25, 2.5),
            (2.2499999, 2.0), (7.333, 7.5), (9.1667, 9.0), (9.75, 10.0), (10.0, 10.0)]


def check_round_half(module) -> None:
    """``module.round_half`` gives every value of ROUNDING its half point."""
    got = [(value, module.round_half(value)) for value, _ in ROUNDING]
    assert got == ROUNDING


def test_round_half_at_its_edges():
    """Does Code Quality round to the nearest half point, a quarter exactly rounding up (0.25 -> 0.5, 0.75 -> 1.0)
    and anything below a quarter down (0.24 -> 0, 0.74 -> 0.5)?"""
    check_round_half(quality)


# -- properties every right answer has ---------------------------------------------------------

LAB_CASES = make_lab_cases("properties")
DOWN = np.array([0.0, 1.0, 0.0, 0.0])


def _mul(a, b) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _about(axis, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.array([np.cos(angle / 2), *(np.sin(angle / 2) * axis)])


def _orientation_passes(quat) -> bool:
    values = []
    for case in LAB_CASES["pose"]:
        pre, grasp, width = reference.generate_top_grasp(np.array(case["position"]), np.array(case["half_size"]),
                                                         case["gripper_height"])
        pre, grasp = np.array(pre, dtype=float), np.array(grasp, dtype=float)
        pre[3:] = grasp[3:] = quat
        values.append({"ok": True, "value": [pre.tolist(), grasp.tolist(), float(width)]})
    try:
        lab_judges.pose_orientation(LAB_CASES, {"outputs": values})
    except Fail:
        return False
    return True


axes = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1)


@settings(max_examples=40, deadline=None)
@given(axis=axes, angle=st.floats(0.0, 0.3))
def test_a_quaternion_and_its_negative_get_one_verdict(axis, angle):
    """Does the orientation judge give q and -q (the same rotation) the same verdict, near pointing down or not?"""
    q = _mul(DOWN, _about(axis, angle))
    assert _orientation_passes(q) == _orientation_passes(-q)


@settings(max_examples=30, deadline=None)
@given(axis=axes, angle=st.floats(0.0, 0.0099), half_turns=st.integers(0, 3))
def test_a_down_grasp_turned_by_half_turns_about_its_approach_passes(axis, angle, half_turns):
    """Does a grasp within the tolerance of pointing down pass however many half turns it is turned about its own
    approach axis (+z: the jaw is symmetric), with either sign?"""
    q = _mul(_mul(DOWN, _about(axis, angle)), _about([0, 0, 1], np.pi * half_turns))
    assert _orientation_passes(q) and _orientation_passes(-q)


@pytest.fixture(scope="module")
def ext_objects():
    ctx = boundaries.ext_context()  # the boundary tables' hidden objects, drawn once per session
    return [(v, synthesis.build_variant(v), grasps) for v, grasps in zip(ctx.objects[:2], ctx.candidates[:2],
                                                                         strict=True)]


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_candidate_negated_or_turned_about_its_approach_is_still_right(ext_objects, data):
    """Is a reference candidate still right with its quaternions negated, and (a top grasp) turned by 180 deg about
    its approach axis (the jaw is symmetric)?"""
    v, model, grasps = data.draw(st.sampled_from(ext_objects))
    g = data.draw(st.sampled_from(grasps))
    def turned(q):
        return type(g)(np.r_[g.pre_grasp[:3], q(g.pre_grasp[3:])], np.r_[g.grasp[:3], q(g.grasp[3:])], g.width,
                       g.approach)

    negated = turned(lambda q: -np.asarray(q))
    assert ext_judges._candidate_problem(v, negated, model) == ""
    if g.approach == "top":
        half_turn = _about([0, 0, 1], np.pi)
        assert ext_judges._candidate_problem(v, turned(lambda q: _mul(q, half_turn)), model) == ""


LAB = registry.get("lab07_01")


def _reshaped(nb, drop_meta: set[int], repeat: set[int]):
    """``nb`` with the nbgrader metadata of the cells ``drop_meta`` removed and the cells ``repeat`` handed in
    twice."""
    nb = copy.deepcopy(nb)
    cells = []
    for i, cell in enumerate(nb.cells):
        if i in drop_meta:
            cell.metadata.pop("nbgrader", None)
        cells.append(cell)
        if i in repeat:
            twin = copy.deepcopy(cell)
            twin.pop("id", None)
            cells.append(twin)
    nb.cells = cells
    return nb


@settings(max_examples=6, deadline=None)
@given(mutant=st.integers(-1, 3), drop_meta=st.sets(st.integers(0, 40), max_size=4),
       repeat=st.sets(st.integers(0, 40), max_size=2))
def test_assembling_an_assembled_notebook_changes_nothing(mutant, drop_meta, repeat):
    """Is assembly idempotent: does assembling the notebook that assembly made give the same cells again, whatever
    the submission's shape (a mutant or the reference, metadata dropped, cells handed in twice)?"""
    nb = _reshaped(LAB.submission(None if mutant < 0 else LAB.mutants[mutant]), drop_meta, repeat)
    once = assemble.assemble(LAB, nb, skip_drawing=False).notebook
    twice = assemble.assemble(LAB, once, skip_drawing=False).notebook
    assert [(c.cell_type, c.source) for c in twice.cells] == [(c.cell_type, c.source) for c in once.cells]


def test_deleting_the_course_cells_changes_nothing():
    """Does a submission with every course cell deleted (tests, markdown, instructions: only the answers left)
    assemble to the same notebook as the whole one, with no note, since the course's cells always run as
    released?"""
    whole = LAB.submission(None)
    answers_only = copy.deepcopy(whole)
    answers_only.cells = [c for c in whole.cells if c.metadata.get("nbgrader", {}).get("solution")]
    assert len(answers_only.cells) < len(whole.cells)
    full, cut = assemble.assemble(LAB, whole), assemble.assemble(LAB, answers_only)
    assert [(c.cell_type, c.source) for c in cut.notebook.cells] == [(c.cell_type, c.source)
                                                                       for c in full.notebook.cells]
    assert cut.notes == full.notes == () and cut.graded == full.graded
