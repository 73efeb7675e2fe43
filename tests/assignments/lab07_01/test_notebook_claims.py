"""What the lab notebook tells students about the handout's bugs: each number it quotes is measured here."""

from __future__ import annotations

import re

import mujoco
import nbformat
import numpy as np
import pytest

from autograder.assignments.lab07_01 import reference
from autograder.core import registry
from grasplab.experiments import QUOTED
from grasplab.kinematics import arm_joint_ids, arm_targets, quat_to_mat
from grasplab.scene import load_scene
from grasplab.variants import SceneVariant, build_variant

LAB = registry.get("lab07_01")


def _markdown() -> str:
    """All markdown of the instructor notebook, as one string."""
    nb = nbformat.read(LAB.source, as_version=4)
    return "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")


def _reach(model, data, geoms: tuple[str, ...]) -> float:
    """How far (m) the farthest of ``geoms`` reaches past gripper_base's origin along the gripper's +z (approach)
    axis, in the pose of ``data``."""
    base = model.body("gripper_base").id
    approach = data.xmat[base].reshape(3, 3)[:, 2]
    reach = []
    for name in geoms:
        geom = model.geom(name).id
        axes = data.geom_xmat[geom].reshape(3, 3)
        centre = (data.geom_xpos[geom] - data.xpos[base]) @ approach
        reach.append(centre + sum(abs(model.geom_size[geom][k] * (axes[:, k] @ approach)) for k in range(3)))
    return float(max(reach))


def _palm_gap_at_the_handouts_side_grasp(half_x: float) -> float:
    """Signed distance (m) from the palm to a box of half-size ``half_x`` along x, with gripper_base where the handout
    puts it for a side grasp from +X (0.3 * (half_x + 0.1) from the centre), turned to face the box. Below 0 the palm
    is inside the box."""
    variant = SceneVariant(xy=(0.5, 0.0), half_size=(half_x, 0.02, 0.03), mass=0.2, friction=1.0)
    model = build_variant(variant)
    data = mujoco.MjData(model)
    quat = reference.generate_side_grasp(variant.position, np.array(variant.half_size), "x")[1][3:]
    targets = arm_targets(model, np.concatenate([variant.position + [0.3 * (half_x + 0.1), 0, 0], quat]))
    assert targets.in_range, "the side-grasp pose is outside the gantry's reach"
    data.qpos[[model.jnt_qposadr[j] for j in arm_joint_ids(model)]] = targets.q
    mujoco.mj_forward(model, data)
    palm, box = model.geom("palm").id, model.geom("target_object_geom").id
    return float(mujoco.mj_geomDistance(model, data, palm, box, 0.1, None))


def test_the_handouts_plus_x_quaternion_sends_the_approach_axis_out_of_the_box():
    """Does the handout's +X side-grasp quaternion [0.707, 0, 0.707, 0] turn the gripper's +z axis to +X, away
    from a box it approaches from the +X side, as the notebook says?"""
    approach = quat_to_mat(np.array([0.707, 0.0, 0.707, 0.0]) / np.linalg.norm([0.707, 0.707]))[:, 2]
    assert np.allclose(approach, [1.0, 0.0, 0.0], atol=1e-9)
    text = _markdown()
    assert "$[0.707, 0, 0.707, 0]$" in text and "to **+X**" in text


def test_the_handouts_side_stand_off_puts_the_palm_in_boxes_over_the_quoted_width():
    """Does the handout's side grasp (gripper_base 0.3 * (half-size + 0.1) from the centre) put the palm inside a box
    just wider than the width the notebook quotes, and clear of one just narrower, measured in the scene?"""
    model, data = load_scene()
    reach = _reach(model, data, ("palm",))
    half = (0.03 - reach) / 0.7  # where 0.3 * (s + 0.1) - reach = s: the palm's face on the box's face
    assert _palm_gap_at_the_handouts_side_grasp(half - 0.002) > 0
    assert _palm_gap_at_the_handouts_side_grasp(half + 0.002) < 0
    assert f"more than {200 * half:.1f} cm across" in _markdown()


_UNIT_FORMS = {"deg": ("°", " deg"), "": ("",), "contacts": (" contacts",), "steps": (" steps",)}


def _quoted_forms(quoted) -> list[str]:
    """The ways the notebook may write ``quoted``: its number followed by its unit."""
    forms = _UNIT_FORMS.get(quoted.unit, (f" {quoted.unit}",))
    return [quoted.text + unit for unit in forms]


def _mentions(text: str, phrase: str) -> bool:
    """Does ``text`` hold ``phrase`` as a number of its own (not the tail of a longer number)?"""
    return re.search(r"(?<![\d.])" + re.escape(phrase) + r"(?![\d])", text) is not None


@pytest.mark.parametrize("name", sorted(QUOTED))
def test_the_notebook_quotes_each_measured_number_with_its_unit(name):
    """Does the notebook's text quote this measured number of the handout's faults, with its unit, so that the
    text and tests/grasplab/test_experiments.py's measurement cannot drift apart?"""
    text = _markdown().replace("\N{MINUS SIGN}", "-")
    forms = _quoted_forms(QUOTED[name])
    assert any(_mentions(text, form) for form in forms), f"the notebook never writes {forms} ({QUOTED[name].what})"


def test_the_fingers_reach_5_cm_and_clear_the_table_for_the_flattest_box():
    """Do the pads reach the 5 cm below gripper_base that Step 2 quotes, so that with gripper_base 2 cm above the
    top of the flattest box the lab draws (4 cm tall) the fingertips stay above the table?"""
    from grasplab.variants import HALF_Z_RANGE, TABLE_TOP_Z

    model, data = load_scene()
    reach = _reach(model, data, ("finger_left_pad", "finger_right_pad"))
    assert abs(reach - 0.05) < 1e-6
    flattest_top = TABLE_TOP_Z + 2 * HALF_Z_RANGE[0]
    tips = flattest_top + 0.02 - reach
    assert tips - TABLE_TOP_Z > 0.005, f"the fingertips would be {100 * (tips - TABLE_TOP_Z):.1f} cm above the table"
    assert "The fingers reach 5 cm below `gripper_base`" in _markdown().replace("\n  ", " ")
