"""Hidden tests of Lab 07-01 under plain nbgrader: one function per graded cell.

Each check records evidence of the student's code on their hidden cases (with
:mod:`autograder.harness`), judges it (with :mod:`autograder.judge`) in the same process, and
raises ``AssertionError`` with the judge's message when the cell fails. The batch grader
(``python -m autograder grade``) does the same two halves in two processes: recording in a
sandboxed kernel, judging outside it. A check prints nothing to stderr when it passes.
"""

from __future__ import annotations

from autograder import harness, judge, reference
from autograder.casegen import make_cases

_EVIDENCE: dict[tuple[str, object], dict] = {}  # keyed by the function itself, so that it stays alive


def _evidence(kind: str, fn) -> dict:
    key = (kind, fn)
    if key not in _EVIDENCE:
        cases = make_cases()
        if kind == "pick":
            _EVIDENCE[key] = harness.record_pick(fn, reference.GripperController, cases)
        else:
            _EVIDENCE[key] = getattr(harness, f"record_{kind}")(fn, cases)
    return _EVIDENCE[key]


def _check(grade_id: str, kind: str, fn) -> None:
    verdict = judge.judge(grade_id, make_cases(), _evidence(kind, fn))
    if not verdict.passed:
        raise AssertionError(verdict.message)


def check_pose_position(generate_top_grasp) -> None:
    """Are the pre-grasp and grasp positions right on hidden boxes?"""
    _check("pose_position", "pose", generate_top_grasp)


def check_pose_orientation(generate_top_grasp) -> None:
    """Do both poses point the gripper straight down (q and -q alike)?"""
    _check("pose_orientation", "pose", generate_top_grasp)


def check_pose_width(generate_top_grasp) -> None:
    """Is the opening the box's x-extent plus 1 cm of clearance?"""
    _check("pose_width", "pose", generate_top_grasp)


def check_control_reach(controller_cls) -> None:
    """Does move_to_pose reach hidden poses, report it truthfully, and refuse unreachable ones?"""
    _check("control_reach", "control_reach", controller_cls)


def check_control_width(controller_cls) -> None:
    """Do set_gripper_width and open_gripper give the commanded opening, and is it readable?"""
    _check("control_width", "control_width", controller_cls)


def check_control_force(controller_cls) -> None:
    """Does close_gripper squeeze with the commanded force, within 10 %?"""
    _check("control_force", "control_force", controller_cls)


def check_pick_lift(execute_pick) -> None:
    """Does execute_pick lift the object 5 cm above its start, and say so?"""
    _check("pick_lift", "pick", execute_pick)


def check_pick_hold(execute_pick) -> None:
    """Is the object still held 5 cm up for 1 s after execute_pick returns?"""
    _check("pick_hold", "pick", execute_pick)


def check_pick_contacts(execute_pick) -> None:
    """Is the lifted object held between both fingers?"""
    _check("pick_contacts", "pick", execute_pick)


def check_pick_table(execute_pick) -> None:
    """Does the pick lift the object without the fingers ever touching the table?"""
    _check("pick_table", "pick", execute_pick)


def check_metrics_contacts(evaluate_grasp_quality) -> None:
    """Are exactly the gripper's contacts with the object counted and located?"""
    _check("metrics_contacts", "metrics", evaluate_grasp_quality)


def check_metrics_force(evaluate_grasp_quality) -> None:
    """Is total_force the summed contact force of the grasp contacts?"""
    _check("metrics_force", "metrics", evaluate_grasp_quality)


def check_metrics_span(evaluate_grasp_quality) -> None:
    """Is contact_span the diagonal of the box around the grasp contacts?"""
    _check("metrics_span", "metrics", evaluate_grasp_quality)


def check_metrics_score(evaluate_grasp_quality) -> None:
    """Is quality_score computed from the grasp contacts as the handout defines it?"""
    _check("metrics_score", "metrics", evaluate_grasp_quality)
