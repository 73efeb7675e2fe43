"""grasplab.variants: randomized boxes."""

from __future__ import annotations

import mujoco
import numpy as np

from grasplab import variants
from grasplab.scene import scene_ids


def test_samples_stay_in_the_lab_ranges():
    """Do 200 sampled variants stay inside every documented range?"""
    rng = np.random.default_rng(0)
    for _ in range(200):
        v = variants.sample_variant(rng)
        assert variants.X_RANGE[0] <= v.xy[0] <= variants.X_RANGE[1]
        assert variants.Y_RANGE[0] <= v.xy[1] <= variants.Y_RANGE[1]
        assert all(variants.HALF_XY_RANGE[0] <= s <= variants.HALF_XY_RANGE[1] for s in v.half_size[:2])
        assert variants.HALF_Z_RANGE[0] <= v.half_size[2] <= variants.HALF_Z_RANGE[1]
        assert variants.MASS_RANGE[0] <= v.mass <= variants.MASS_RANGE[1]
        assert variants.FRICTION_RANGE[0] <= v.friction <= variants.FRICTION_RANGE[1]


def test_built_variant_has_the_sampled_box():
    """Does the compiled model carry the variant's size, mass, friction and position?"""
    v = variants.sample_variant(np.random.default_rng(3))
    model = variants.build_variant(v)
    ids = scene_ids(model)
    np.testing.assert_allclose(model.geom_size[ids.object_geom], v.half_size)
    assert abs(model.body_mass[ids.object_body] - v.mass) < 1e-9
    assert abs(model.geom_friction[ids.object_geom, 0] - v.friction) < 1e-9
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.xpos[ids.object_body], v.position)


def test_variant_box_rests_on_the_table():
    """Does a variant's box sit on the table top and stay there for 1 s?"""
    v = variants.sample_variant(np.random.default_rng(7))
    model = variants.build_variant(v)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=500)
    z = data.xpos[scene_ids(model).object_body, 2]
    assert abs(z - v.position[2]) < 1e-3
