"""grasplab.variants: randomized boxes, cylinders and capsules."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasplab import variants
from grasplab.scene import scene_ids
from grasplab.variants import SHAPES, SceneVariant, build_variant, sample_variant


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


@pytest.mark.parametrize("shape", SHAPES)
def test_each_shape_rests_upright_where_it_was_put(shape):
    """Does a yawed box, cylinder or capsule compile, keep its bounding box, and rest still on the table?"""
    variant = SceneVariant((0.52, -0.04), (0.025, 0.025, 0.05), 0.2, 0.9, shape, 0.6)
    model = build_variant(variant)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    geom = model.geom("target_object_geom").id
    aabb_half = model.geom_aabb[geom][3:]  # the geom's own bounding box, half-extents
    np.testing.assert_allclose(aabb_half, variant.half_size, atol=1e-9)
    mujoco.mj_step(model, data, nstep=500)
    body = model.body("target_object").id
    np.testing.assert_allclose(data.xpos[body], variant.position, atol=1e-3)
    np.testing.assert_allclose(abs(data.xquat[body] @ variant.quat), 1.0, atol=1e-6)


def test_sampled_shapes_are_valid_and_defaults_draw_as_before():
    """Do mixed-shape samples build, and do the default draws still give the main lab's boxes?"""
    rng = np.random.default_rng(3)
    seen = set()
    for _ in range(30):
        variant = sample_variant(rng, shapes=SHAPES, yaw_range=(-np.pi / 2, np.pi / 2))
        seen.add(variant.shape)
        build_variant(variant)
    assert seen == set(SHAPES)
    a, b = sample_variant(np.random.default_rng(7)), sample_variant(np.random.default_rng(7), shapes=("box",))
    assert a == b and a.shape == "box" and a.yaw == 0.0


def test_impossible_shapes_say_what_to_change():
    """Are an oval cylinder and a capsule shorter than its radius refused with the rule they break?"""
    with pytest.raises(ValueError, match="radius"):
        SceneVariant((0.5, 0.0), (0.02, 0.03, 0.05), 0.2, 0.9, "cylinder")
    with pytest.raises(ValueError, match="must exceed its radius"):
        SceneVariant((0.5, 0.0), (0.03, 0.03, 0.02), 0.2, 0.9, "capsule")
    with pytest.raises(ValueError, match="is not one of"):
        SceneVariant((0.5, 0.0), (0.03, 0.03, 0.05), 0.2, 0.9, "torus")
