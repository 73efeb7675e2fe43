"""Plain records that the extensions pass between functions: a grasp, a contact, a closure verdict.

They hold data only. How to make a good grasp, or what a contact can resist, is the lab's work.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Grasp(NamedTuple):
    """One way to pick an object up.

    Attributes:
        pre_grasp: (7,) pose ``[x, y, z, qw, qx, qy, qz]`` of ``gripper_base`` to wait at, m.
        grasp: (7,) pose to close the jaw at, m.
        width: m, the jaw opening to approach with.
        approach: where the gripper comes from: ``'top'``, ``'+x'``, ``'-x'``, ``'+y'`` or ``'-y'``.
    """

    pre_grasp: np.ndarray
    grasp: np.ndarray
    width: float
    approach: str


class Contact(NamedTuple):
    """One contact on the object.

    Attributes:
        position: (3,) world point, m.
        normal: (3,) unit normal pointing into the object.
        mu: sliding friction coefficient.
    """

    position: np.ndarray
    normal: np.ndarray
    mu: float


APPROACHES = ("top", "+x", "-x", "+y", "-y")


class Closure(NamedTuple):
    """The stability of a grasp.

    Attributes:
        force_closure: whether the contacts can resist every wrench.
        epsilon: Ferrari-Canny L1 metric (0 unless force closure), in units of the edge forces.
        rank: how many of the 6 wrench dimensions the edge wrenches span.
        reason: why it is not force closure ('' when it is).
    """

    force_closure: bool
    epsilon: float
    rank: int
    reason: str
