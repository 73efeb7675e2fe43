"""Randomized variants of the lab scene: where the box stands, how big, heavy and slippery.

Variants are built with ``MjSpec`` from the lab scene, so every variant is a complete, freshly
compiled model and nothing is edited after compilation.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from grasplab.scene import DEFAULT_SCENE, scene_path

TABLE_TOP_Z = 0.4  # m, height of the table surface in the lab scene
X_RANGE = (0.38, 0.62)  # m, box centre on the table
Y_RANGE = (-0.15, 0.15)  # m
HALF_XY_RANGE = (0.015, 0.04)  # m, box half-sizes along x and y
HALF_Z_RANGE = (0.02, 0.06)  # m, box half-height
MASS_RANGE = (0.05, 0.5)  # kg
FRICTION_RANGE = (0.6, 1.2)  # sliding friction coefficient


@dataclass(frozen=True)
class SceneVariant:
    """One box on the table.

    Attributes:
        xy: (2,) box centre on the table, m.
        half_size: (3,) box half-sizes, m.
        mass: kg.
        friction: sliding friction coefficient of the box.
    """

    xy: tuple[float, float]
    half_size: tuple[float, float, float]
    mass: float
    friction: float

    @property
    def position(self) -> np.ndarray:
        """Box centre (3,) in metres when it rests on the table."""
        return np.array([self.xy[0], self.xy[1], TABLE_TOP_Z + self.half_size[2]])


def sample_variant(rng: np.random.Generator, *, friction_range=FRICTION_RANGE) -> SceneVariant:
    """Draw a variant uniformly from the lab's ranges."""
    sx, sy = rng.uniform(*HALF_XY_RANGE, size=2)
    return SceneVariant(
        xy=(float(rng.uniform(*X_RANGE)), float(rng.uniform(*Y_RANGE))),
        half_size=(float(sx), float(sy), float(rng.uniform(*HALF_Z_RANGE))),
        mass=float(rng.uniform(*MASS_RANGE)),
        friction=float(rng.uniform(*friction_range)),
    )


def build_variant(variant: SceneVariant, name: str = DEFAULT_SCENE) -> mujoco.MjModel:
    """Compile the scene ``name`` with its box replaced by ``variant``."""
    spec = mujoco.MjSpec.from_file(str(scene_path(name)))
    body = spec.body("target_object")
    geom = spec.geom("target_object_geom")
    body.pos = variant.position
    geom.size = np.asarray(variant.half_size, dtype=float)
    geom.mass = variant.mass
    friction = np.array(geom.friction, dtype=float)
    friction[0] = variant.friction
    geom.friction = friction
    return spec.compile()
