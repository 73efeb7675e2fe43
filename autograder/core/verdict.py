"""Verdicts: what a judge says of one graded cell, and the checks every judge shares.

A judge is a function ``judge(cases, evidence) -> measured`` that raises :class:`Fail` with the
message the student sees. :func:`judge` turns it into a :class:`Verdict` and never lets
malformed evidence crash the grader.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Verdict:
    """The judgement of one graded cell.

    Attributes:
        grade_id: the cell.
        passed: whether it earns its points.
        message: what was measured against what is allowed (empty when it passed).
        measured: the numbers behind the verdict, for feedback.
    """

    grade_id: str
    passed: bool
    message: str = ""
    measured: dict = field(default_factory=dict)


class Fail(Exception):
    """Raised inside a judge with the message the student sees."""


def vector(value, length: int, what: str) -> np.ndarray:
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise Fail(f"{what} must be {length} numbers; got {type(value).__name__}") from exc
    if array.shape != (length,) or not np.all(np.isfinite(array)):
        raise Fail(f"{what} must be {length} finite numbers; got shape {array.shape}")
    return array


def number(value, what: str) -> float:
    try:
        result = float(np.asarray(value, dtype=float).reshape(()))
    except (TypeError, ValueError) as exc:
        raise Fail(f"{what} must be a number; got {type(value).__name__}") from exc
    if not np.isfinite(result):
        raise Fail(f"{what} must be finite; got {result}")
    return result


XYZW_HINT = ("Read in the order [x, y, z, w] it would be right: MuJoCo orders a quaternion [w, x, y, z], the scalar "
             "part first.")
TURNED_HINT = ("It is turned by about 180 deg, which is what a quaternion with its parts in the wrong order often "
               "gives: MuJoCo's order is [w, x, y, z], the scalar part first.")
TURNED_DEG = 170.0  # an orientation error above this many degrees counts as turned about 180 deg


def quaternion_order_hint(quat, is_right: Callable[[np.ndarray], bool], angle: float | None = None) -> str:
    """A hint for a wrong quaternion ``quat`` (4,): '' unless it is right once read as [x, y, z, w] (``is_right``
    of the reordered one) or its error ``angle`` (rad) is near 180 deg."""
    q = np.asarray(quat, dtype=float).reshape(-1)
    if q.shape == (4,) and is_right(np.roll(q, 1)):
        return XYZW_HINT
    if angle is not None and np.degrees(angle) > TURNED_DEG:
        return TURNED_HINT
    return ""


def error_of(record: dict) -> str:
    """The student's error text of a failed call record ('an error' when it has none)."""
    return record.get("error", "an error")


def value_of(record, what: str):
    """The value of a call record, or Fail with the student's error."""
    if not isinstance(record, dict) or "ok" not in record:
        raise Fail(f"the evidence of {what} is unreadable")
    if not record["ok"]:
        raise Fail(f"{what} raised {error_of(record)}")
    return record.get("value")


def judge(grade_id: str, cases: dict, evidence, judges: Mapping[str, Callable]) -> Verdict:
    """The verdict of one graded cell by ``judges[grade_id]``; unreadable evidence fails, it never crashes."""
    try:
        measured = judges[grade_id](cases, evidence)
    except Fail as exc:
        return Verdict(grade_id, False, str(exc))
    except Exception as exc:  # noqa: BLE001 - malformed evidence must score zero, not crash
        return Verdict(grade_id, False, f"the evidence of this test is unreadable ({type(exc).__name__})")
    return Verdict(grade_id, True, "", measured)
