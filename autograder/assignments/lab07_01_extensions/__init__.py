"""The extensions of Lab 07-01 (synthesis, perception, force closure, reactive grasping): the declaration.

Content lives beside it: ``reference``, ``cases``, ``recorders``, ``judges``, ``mutants``, the
``oracles`` the judges use, and ``study`` (the robustness sweep of the reference). The kernel
gets what only graders may compute as data (:func:`kernel_inputs`).
"""

from __future__ import annotations

import io
import json

import numpy as np

from autograder.assignments.lab07_01 import controller_source
from autograder.assignments.lab07_01.cases import variant_dict
from autograder.assignments.lab07_01_extensions import judges, mutants
from autograder.assignments.lab07_01_extensions.cases import grasp_dict, make_cases
from autograder.assignments.lab07_01_extensions.oracles import perception, synthesis
from autograder.assignments.lab07_01_extensions.recorders import CONTROLLER_FILE, PERCEPTION_FILE, RANKING_FILE
from autograder.core.assignment import Assignment, Criterion, GradedCell, LateFile, judged_cell
from autograder.core.recording import get_state, variant_from


def ranking_candidates(cases: dict) -> bytes:
    """The reference's candidate grasps of each synthesis object, for ``rank_grasps`` to order (as JSON).

    Staged only when the ranking cell starts, after the candidates cell is sealed: a student's
    ``generate_candidates`` must never find the reference's candidates to hand back.
    """
    return json.dumps([[grasp_dict(g) for g in synthesis.candidates_of(variant_from({"variant": obj}))]
                       for obj in cases["synthesis"]]).encode()


def kernel_inputs(cases: dict) -> dict[str, bytes]:
    """The cases and each perception scene's images (:func:`ranking_candidates` comes later).

    The perception scenes are rendered here, outside the kernel, whose ground truth they would reveal;
    the kernel gets the images and the state of a decoy scene (same camera, another box).
    """
    handed = dict(cases)
    arrays, decoys = {}, []
    for k, obj in enumerate(cases["perception"]):
        variant = variant_from({"variant": obj})
        view = perception.observe(variant)
        arrays[f"depth_{k}"], arrays[f"segmentation_{k}"] = view.depth, view.segmentation
        model, data = perception.decoy(variant)
        decoys.append({"variant": variant_dict(perception.decoy_variant(variant)), "state": get_state(model, data)})
    handed["perception_decoys"] = decoys
    images = io.BytesIO()
    np.savez_compressed(images, **arrays)
    return {"cases.json": json.dumps(handed).encode(), PERCEPTION_FILE: images.getvalue()}


def _cell(*args, **options) -> GradedCell:
    return judged_cell(judges, *args, **options)


ASSIGNMENT = Assignment(
    id="lab07_01_extensions",
    notebook="lab07_01_extensions.ipynb",
    title="Lab 07-01 Extensions",
    criteria=(
        Criterion("synthesis", "Grasp Synthesis", 25),
        Criterion("perception", "Unknown Objects", 25),
        Criterion("closure", "Grasp Stability", 25),
        Criterion("reactive", "Reactive Grasping", 25),
    ),
    cells=(
        _cell("synthesis_candidates", "candidates from the top and all four sides", "generate_candidates",
              "record_synthesis_candidates"),
        _cell("synthesis_feasible", "is_feasible agrees with the oracle", "is_feasible", "record_synthesis_feasible"),
        _cell("synthesis_ranking", "the top-ranked grasp lifts 5 of 6 objects", "rank_grasps",
              "record_synthesis_ranking", stage=(RANKING_FILE,)),
        _cell("perception_position", "centre within 5 mm", "estimate_object_pose", "record_perception", "perception"),
        _cell("perception_yaw", "yaw within 5 degrees", "estimate_object_pose", "record_perception", "perception"),
        _cell("perception_size", "half-sizes within 3 mm", "estimate_object_pose", "record_perception", "perception"),
        _cell("closure_contacts", "the gripper's contacts, normals inwards", "grasp_contacts",
              "record_closure_contacts"),
        _cell("closure_cone", "friction cone edges", "friction_cone", "record_closure_cone"),
        _cell("closure_wrenches", "contact wrenches", "contact_wrenches", "record_closure_wrenches"),
        _cell("closure_epsilon", "force closure and epsilon", "closure", "record_closure", "epsilon",
              options={"key": "epsilon"}),
        _cell("closure_degenerate", "degenerate sets give a clear result", "closure", "record_closure",
              "degenerate", options={"key": "degenerate"}),
        _cell("reactive_slip", "slip speed relative to the gripper", "slip_speed", "record_reactive_slip"),
        _cell("reactive_holds", "heavy, slippery boxes are held", "reactive_pick", "record_reactive_picks", "holds",
              options={"key": "holds"}, stage=(CONTROLLER_FILE,)),
        _cell("reactive_gentle", "the grip stays near 30 N when nothing slips", "reactive_pick",
              "record_reactive_picks", "gentle", options={"key": "gentle"}, stage=(CONTROLLER_FILE,)),
    ),
    package=__name__,
    make_cases=make_cases,
    record_budget_s=140.0,  # about 10x: the slowest honest cell (reactive_holds) of the honest table logs 13.9 s
    kernel_inputs=kernel_inputs,
    late_files={CONTROLLER_FILE: LateFile(controller_source), RANKING_FILE: LateFile(ranking_candidates)},
    skipped=("tools_selfcheck", "synthesis_selfcheck", "synthesis_render", "perception_view", "perception_selfcheck",
             "closure_selfcheck", "reactive_selfcheck", "sweep_study"),
    frame_cells=("synthesis_render",),
    mutants=mutants.MUTANTS,
)
