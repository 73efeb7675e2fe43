"""autograder.core.verdict: the checks every judge shares (numbers, vectors, call records, the quaternion-order hint)
and how a judge's result or failure becomes a Verdict."""

from __future__ import annotations

import re

import numpy as np
import pytest

from autograder.core.verdict import (
    TURNED_HINT,
    XYZW_HINT,
    Fail,
    Verdict,
    error_of,
    judge,
    number,
    quaternion_order_hint,
    value_of,
    vector,
)


def _exact(message: str) -> str:
    return "^" + re.escape(message) + "$"


def test_a_verdict_defaults_to_no_message_and_its_own_empty_measurements():
    """Does a Verdict given only its cell and outcome carry an empty message and an empty dict of its own?"""
    first, second = Verdict("pose_a", True), Verdict("pose_b", False)
    assert (first.message, first.measured) == ("", {})
    assert first.measured is not second.measured


def test_vector_flattens_numbers_into_floats():
    """Is a 2 x 2 nested list of ints read as the 4 floats [1, 2, 3, 4], in row order?"""
    got = vector([[1, 2], [3, 4]], 4, "grasp_pose")
    assert got.dtype == np.float64 and got.tolist() == [1.0, 2.0, 3.0, 4.0]


@pytest.mark.parametrize(("value", "message"), [
    ("down", "grasp_pose must be 3 numbers; got str"),
    ({"x": 1}, "grasp_pose must be 3 numbers; got dict"),
    ([1.0, 2.0], "grasp_pose must be 3 finite numbers; got shape (2,)"),
    ([1.0, float("nan"), 3.0], "grasp_pose must be 3 finite numbers; got shape (3,)"),
    ([1.0, 2.0, float("-inf")], "grasp_pose must be 3 finite numbers; got shape (3,)"),
    (None, "grasp_pose must be 3 finite numbers; got shape (1,)"),
])
def test_vector_refuses_what_is_not_so_many_finite_numbers(value, message):
    """Is a value that is no numbers, too short, or not finite a Fail naming what it must be, in exactly those words?"""
    with pytest.raises(Fail, match=_exact(message)):
        vector(value, 3, "grasp_pose")


def test_number_reads_any_single_number_as_a_float():
    """Are an int, a NumPy scalar and a 1 x 1 array each read as that one number, a Python float?"""
    assert [number(v, "width") for v in (2, np.float32(0.5), np.array([[3.25]]))] == [2.0, 0.5, 3.25]
    assert type(number(2, "width")) is float


@pytest.mark.parametrize(("value", "message"), [
    ("wide", "width must be a number; got str"),
    ([0.1, 0.2], "width must be a number; got list"),
    (float("inf"), "width must be finite; got inf"),
    (None, "width must be finite; got nan"),
])
def test_number_refuses_what_is_not_one_finite_number(value, message):
    """Is a string, a list or a non-finite value a Fail saying so, in exactly those words?"""
    with pytest.raises(Fail, match=_exact(message)):
        number(value, "width")


def _is_identity(q) -> bool:
    return q.tolist() == [1.0, 0.0, 0.0, 0.0]


def test_the_hint_spots_a_quaternion_written_x_y_z_w():
    """Is [0, 0, 0, 1] (the identity written [x, y, z, w]) given the order hint when the identity is right, and a
    quaternion right in neither order given no hint?"""
    assert quaternion_order_hint([0.0, 0.0, 0.0, 1.0], _is_identity) == XYZW_HINT
    assert quaternion_order_hint([0.0, 1.0, 0.0, 0.0], _is_identity) == ""


def test_the_hint_spots_a_quaternion_turned_by_about_180_degrees():
    """Is an error of more than 170 degrees given the turned hint, and one of exactly 170 degrees none?"""
    assert quaternion_order_hint([0.0, 1.0, 0.0, 0.0], _is_identity, angle=np.pi) == TURNED_HINT
    assert quaternion_order_hint([0.0, 1.0, 0.0, 0.0], _is_identity, angle=np.radians(170.0)) == ""
    assert quaternion_order_hint([0.0, 1.0, 0.0, 0.0], _is_identity, angle=np.radians(170.001)) == TURNED_HINT


def test_the_hint_does_not_reorder_what_is_no_quaternion():
    """Is a value of 3 numbers never read as a reordered quaternion, even by a check that accepts anything?"""
    assert quaternion_order_hint([0.0, 0.0, 1.0], lambda q: True) == ""


def test_error_of_gives_the_students_error_or_a_generic_one():
    """Is the error text of a failed call record its 'error', and 'an error' when it has none?"""
    assert error_of({"ok": False, "error": "ValueError: bad size"}) == "ValueError: bad size"
    assert error_of({"ok": False}) == "an error"


def test_value_of_a_call_that_returned_is_its_value():
    """Is the value of a call record that returned its 'value', and None when it holds none?"""
    assert value_of({"ok": True, "value": [1, 2]}, "plan") == [1, 2]
    assert value_of({"ok": True}, "plan") is None


@pytest.mark.parametrize(("record", "message"), [
    ({"ok": False, "error": "ZeroDivisionError: division by zero"}, "plan raised ZeroDivisionError: division by zero"),
    ({"ok": False}, "plan raised an error"),
    ({"value": 1}, "the evidence of plan is unreadable"),
    ("ok", "the evidence of plan is unreadable"),
])
def test_value_of_a_failed_or_unreadable_record_fails(record, message):
    """Does a call that raised fail with the student's error, and a record that is no dict or lacks 'ok' fail as
    unreadable, in exactly those words?"""
    with pytest.raises(Fail, match=_exact(message)):
        value_of(record, "plan")


def _judges():
    def measured(cases, evidence):
        return {"gap": evidence["gap"], "allowed": cases["allowed"]}

    def failed(cases, evidence):
        raise Fail("the gap is 3 mm, over the 1 mm allowed")

    def crashed(cases, evidence):
        return evidence["missing"]

    return {"pose_a": measured, "pose_b": failed, "pose_c": crashed}


def test_judge_passes_with_what_the_judge_measured():
    """Does a judge that returns give a passing verdict of its cell, no message, and what it measured?"""
    verdict = judge("pose_a", {"allowed": 1.0}, {"gap": 0.5}, _judges())
    assert verdict == Verdict("pose_a", True, "", {"gap": 0.5, "allowed": 1.0})


def test_judge_fails_with_the_judges_message():
    """Does a judge that raises Fail give a failing verdict with exactly its message and nothing measured?"""
    assert judge("pose_b", {}, {}, _judges()) == Verdict("pose_b", False, "the gap is 3 mm, over the 1 mm allowed")


def test_judge_turns_any_other_error_into_a_failing_verdict():
    """Does a judge that crashes on malformed evidence (a KeyError), or a cell no judge claims, give a failing verdict
    that names only the exception's type, never a crash?"""
    assert judge("pose_c", {}, {}, _judges()) == Verdict(
        "pose_c", False, "the evidence of this test is unreadable (KeyError)")
    assert judge("pose_z", {}, {}, _judges()).message == "the evidence of this test is unreadable (KeyError)"
