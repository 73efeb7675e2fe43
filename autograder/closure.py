"""Grasp stability oracle: contact wrench cones, force closure and the Ferrari-Canny epsilon metric.

A contact at point ``p`` with inward unit normal ``n`` and friction coefficient ``mu`` can push
with any force in its friction cone. The cone is linearized into ``m`` edge forces
``f_j = n + mu (cos(a_j) t1 + sin(a_j) t2)``, each of unit normal component. An edge's wrench
is ``[f_j, (p - c) x f_j / L]`` (6,), with ``c`` the object's centre and ``L`` a characteristic
length that makes torques (N m) comparable with forces (N). The grasp is force closure when the
origin lies strictly inside the convex hull of all edge wrenches; the Ferrari-Canny L1 metric
epsilon is then the distance from the origin to the nearest facet of that hull (0 otherwise).
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np
from scipy.spatial import ConvexHull, QhullError

RANK_TOL = 1e-9  # singular values below this (relative) do not count as a dimension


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


def grasp_contacts(model: mujoco.MjModel, data: mujoco.MjData, object_body_id: int) -> list[Contact]:
    """The contacts between the object and any other body except the world (the table), from MuJoCo."""
    contacts = []
    for i in range(data.ncon):
        con = data.contact[i]
        b1, b2 = model.geom_bodyid[con.geom1], model.geom_bodyid[con.geom2]
        if object_body_id not in (b1, b2):
            continue
        other = b2 if b1 == object_body_id else b1
        if model.body_rootid[other] == 0:  # the table and anything else fixed to the world
            continue
        normal = np.array(con.frame[:3])  # points from geom1 to geom2
        if b1 == object_body_id:
            normal = -normal
        contacts.append(Contact(np.array(con.pos), normal, float(con.friction[0])))
    return contacts


def friction_cone(normal: np.ndarray, mu: float, m: int = 8) -> np.ndarray:
    """The ``m`` edge forces (m, 3) of the linearized cone about the unit ``normal``."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    angles = 2 * np.pi * np.arange(m) / m
    return n + mu * (np.cos(angles)[:, None] * t1 + np.sin(angles)[:, None] * t2)


def contact_wrenches(contacts: list[Contact], center: np.ndarray, *, m: int = 8, length: float = 0.05) -> np.ndarray:
    """Edge wrenches (len(contacts) * m, 6) of all contacts about ``center``; torques divided by ``length`` m."""
    if length <= 0:
        raise ValueError(f"length={length} must be a positive characteristic length in metres, e.g. the object's size")
    rows = []
    for contact in contacts:
        edges = friction_cone(contact.normal, contact.mu, m)
        arm = np.asarray(contact.position, dtype=float) - np.asarray(center, dtype=float)
        rows.append(np.hstack([edges, np.cross(arm, edges) / length]))
    return np.vstack(rows) if rows else np.zeros((0, 6))


def closure(wrenches: np.ndarray) -> Closure:
    """Force closure and epsilon of the edge wrenches (k, 6); degenerate sets get a reason, never an error."""
    w = np.asarray(wrenches, dtype=float).reshape(-1, 6)
    if len(w) == 0:
        return Closure(False, 0.0, 0, "there are no contacts")
    singular = np.linalg.svd(w, compute_uv=False)
    rank = int(np.sum(singular > RANK_TOL * max(1.0, singular[0])))
    if rank < 6:
        return Closure(False, 0.0, rank,
                       f"the contact wrenches span only {rank} of the 6 wrench dimensions, so some wrench "
                       "(e.g. a torque about the line through two point contacts) cannot be resisted")
    try:
        hull = ConvexHull(w)
    except QhullError:
        return Closure(False, 0.0, rank, "the contact wrenches are too nearly flat to enclose the origin")
    offsets = hull.equations[:, -1]  # facet: normal . x + offset <= 0 inside, with unit normals
    if np.any(offsets >= -1e-12):
        return Closure(False, 0.0, rank, "the origin is not strictly inside the hull of the contact wrenches")
    return Closure(True, float(np.min(-offsets)), rank, "")


def grasp_closure(model: mujoco.MjModel, data: mujoco.MjData, object_body_id: int, *, m: int = 8,
                  length: float = 0.05) -> Closure:
    """Closure of the object's current grasp, about its centre of mass."""
    contacts = grasp_contacts(model, data, object_body_id)
    return closure(contact_wrenches(contacts, data.xipos[object_body_id], m=m, length=length))
