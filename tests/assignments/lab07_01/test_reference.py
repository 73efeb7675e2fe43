"""autograder.assignments.lab07_01.reference: the same code as the notebook's solution cells, and it really grasps."""

from __future__ import annotations

import inspect

import nbformat
import numpy as np
import pytest

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01.cases import variant_dict
from autograder.assignments.lab07_01.recorders import record_pick
from autograder.core import registry
from autograder.core.recording import Inputs
from autograder.core.verdict import judge
from grasplab.variants import sample_variant
from helpers import definitions

N_SCENES = 100
LAB = registry.get("lab07_01")


def test_notebook_solutions_are_the_reference_module():
    """Is every function and class in the notebook's solution cells identical to the lab's reference module?"""
    nb = nbformat.read(LAB.source, as_version=4)
    module = definitions(inspect.getsource(reference))
    seen = set()
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if cell.cell_type != "code" or not (meta.get("solution") or meta.get("grade_id") == "side_multiple"):
            continue
        for name, dump in definitions(cell.source).items():
            where = f"notebook cell {meta['grade_id']}"
            assert dump == module.get(name), (f"{where} defines {name} unlike "
                                              "autograder/assignments/lab07_01/reference.py")
            seen.add(name)
    assert seen == set(module), f"defined in only one of the two: {sorted(set(module) ^ seen)}"


@pytest.mark.slow  # a statistical run over many simulated scenes: the whole suite, not the fast lane
def test_reference_pick_is_robust():
    """Does the reference top-grasp pick, opening to its planned width, lift and hold the box, between both
    fingers and off the table, in at least 98 of 100 randomized scenes (judged from a replay, as grading does)?"""
    controller = {name: late.make({}) for name, late in LAB.late_files.items()}
    failures = []
    for seed in range(N_SCENES):
        variant = sample_variant(np.random.default_rng(seed))
        pre, grasp, width = reference.generate_top_grasp(variant.position, np.array(variant.half_size))
        cases = {"pick": [{"variant": variant_dict(variant), "pre": pre.tolist(), "grasp": grasp.tolist(),
                           "width": width}]}
        evidence = record_pick(reference.execute_pick, Inputs(cases, files=controller))
        grade_ids = ("pick_lift", "pick_hold", "pick_contacts", "pick_table")
        verdicts = [judge(gid, cases, evidence, LAB.judges) for gid in grade_ids]
        if not all(v.passed for v in verdicts):
            failures.append((seed, variant, [v.message for v in verdicts if not v.passed]))
    rate = 1 - len(failures) / N_SCENES
    assert rate >= 0.98, f"success rate {rate:.0%}; failed scenes: {failures}"


def test_side_grasps_point_at_the_box():
    """Do the side grasps from all four faces aim the gripper's +z axis at the box centre from that face,
    close horizontally across it, and lie within the wrist's reach?"""
    from grasplab.kinematics import arm_targets, quat_to_mat
    from grasplab.scene import load_scene

    model, _ = load_scene()
    pos, size = np.array([0.5, 0.0, 0.45]), np.array([0.02, 0.03, 0.05])
    for axis, outward, jaw in (("x", [1, 0, 0], 1), ("-x", [-1, 0, 0], 1), ("y", [0, 1, 0], 0), ("-y", [0, -1, 0], 0)):
        pre, grasp, width = reference.generate_side_grasp(pos, size, axis)
        rot = quat_to_mat(grasp[3:])
        to_box = (pos - grasp[:3]) / np.linalg.norm(pos - grasp[:3])
        assert rot[:, 2] @ to_box > 0.999, axis
        assert to_box @ np.array(outward) < -0.999, axis
        assert abs(abs(rot[:, 0][jaw]) - 1) < 1e-9, axis
        assert abs(width - (2 * size[jaw] + 0.01)) < 1e-12
        assert abs(np.linalg.norm(grasp[3:]) - 1) < 1e-12
        assert arm_targets(model, grasp).in_range and arm_targets(model, pre).in_range, axis


def test_multiple_grasps_all_succeed_on_the_default_box(scene, capsys):
    """Does test_multiple_grasps pick the default box from the top and from each of the four faces, twice each?"""
    model, data = scene
    results = reference.test_multiple_grasps(model, data, model.body("target_object").id, n_trials=2)
    assert [r["approach"] for r in results] == ["top", "top", "x", "x", "-x", "-x", "y", "y", "-y", "-y"]
    assert all(r["success"] and r["quality"] > 0.5 for r in results), results
