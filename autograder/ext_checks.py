"""Hidden tests of the extensions assignment under plain nbgrader: one function per graded cell.

Each check records evidence of the student's code on their hidden cases
(:mod:`autograder.ext_harness`), judges it (:mod:`autograder.ext_judge`) and raises
``AssertionError`` with the judge's message when the cell fails. Cells that share a recording
(the three perception cells) record once per student function. Nothing is printed when a check
passes.
"""

from __future__ import annotations

from autograder import ext_harness, ext_judge, reference
from autograder.ext_cases import make_cases

_EVIDENCE: dict[tuple[str, object], dict] = {}  # keyed by the function itself, so that it stays alive


def _record(kind: str, fn) -> dict:
    key = (kind, fn)
    if key not in _EVIDENCE:
        cases = make_cases()
        if kind in ("holds", "gentle"):
            _EVIDENCE[key] = ext_harness.record_reactive_picks(fn, reference.GripperController, cases, kind)
        elif kind in ("epsilon", "degenerate"):
            _EVIDENCE[key] = ext_harness.record_closure(fn, cases, kind)
        else:
            _EVIDENCE[key] = getattr(ext_harness, f"record_{kind}")(fn, cases)
    return _EVIDENCE[key]


def _check(grade_id: str, kind: str, fn) -> None:
    verdict = ext_judge.judge(grade_id, make_cases(), _record(kind, fn))
    if not verdict.passed:
        raise AssertionError(verdict.message)


def check_synthesis_candidates(generate_candidates) -> None:
    """Are there top grasps at 2+ jaw directions and heights, and side grasps from +-x and +-y, aimed at the object?"""
    _check("synthesis_candidates", "synthesis_candidates", generate_candidates)


def check_synthesis_feasible(is_feasible) -> None:
    """Does is_feasible agree with the oracle on reach, jaw width and the table, on hidden grasps?"""
    _check("synthesis_feasible", "synthesis_feasible", is_feasible)


def check_synthesis_ranking(rank_grasps) -> None:
    """Does the top-ranked grasp lift at least 5 of 6 hidden objects, with only feasible grasps ranked?"""
    _check("synthesis_ranking", "synthesis_ranking", rank_grasps)


def check_perception_position(estimate_object_pose) -> None:
    """Is the estimated centre within 5 mm on hidden boxes?"""
    _check("perception_position", "perception", estimate_object_pose)


def check_perception_yaw(estimate_object_pose) -> None:
    """Is the estimated yaw within 5 degrees, modulo the box's symmetry?"""
    _check("perception_yaw", "perception", estimate_object_pose)


def check_perception_size(estimate_object_pose) -> None:
    """Are the estimated half-sizes within 3 mm?"""
    _check("perception_size", "perception", estimate_object_pose)


def check_closure_contacts(grasp_contacts) -> None:
    """Are exactly the gripper's contacts on a held box, cylinder and capsule found, with inward normals?"""
    _check("closure_contacts", "closure_contacts", grasp_contacts)


def check_closure_cone(friction_cone) -> None:
    """Are the cone's m edges unit along the normal, mu sideways, and evenly spread?"""
    _check("closure_cone", "closure_cone", friction_cone)


def check_closure_wrenches(contact_wrenches) -> None:
    """Is each contact's block of wrenches its cone's edges with their scaled torques?"""
    _check("closure_wrenches", "closure_wrenches", contact_wrenches)


def check_closure_epsilon(closure) -> None:
    """Are force closure and the Ferrari-Canny epsilon right on hidden full-rank wrench sets?"""
    _check("closure_epsilon", "epsilon", closure)


def check_closure_degenerate(closure) -> None:
    """Do degenerate wrench sets give (False, 0.0, rank, reason), never an error?"""
    _check("closure_degenerate", "degenerate", closure)


def check_reactive_slip(slip_speed) -> None:
    """Is slip_speed the object's speed relative to gripper_base?"""
    _check("reactive_slip", "reactive_slip", slip_speed)


def check_reactive_holds(reactive_pick) -> None:
    """Does reactive_pick hold slippery, heavy boxes that the open-loop pick drops?"""
    _check("reactive_holds", "holds", reactive_pick)


def check_reactive_gentle(reactive_pick) -> None:
    """On boxes that never slip, does reactive_pick keep the grip near 30 N and still hold them?"""
    _check("reactive_gentle", "gentle", reactive_pick)
