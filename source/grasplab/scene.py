"""Finding, loading and naming the parts of the lab's MuJoCo scenes."""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np

DEFAULT_SCENE = "gripper-table"


class SceneIds(NamedTuple):
    """Ids of the named parts of the lab scene."""

    gripper_body: int
    object_body: int
    object_geom: int
    table_geom: int
    finger_pad_geoms: tuple[int, int]


def scene_path(name: str = DEFAULT_SCENE) -> Path:
    """Absolute path of the scene ``assets/mujoco/<name>.xml``, from any working directory."""
    path = Path(str(resources.files("grasplab.assets") / "mujoco" / f"{name}.xml"))
    if not path.is_file():
        known = sorted(p.stem for p in path.parent.glob("*.xml"))
        raise FileNotFoundError(f"no scene named {name!r} in {path.parent}; known scenes: {known}")
    return path


def load_scene(name: str = DEFAULT_SCENE) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Compile a scene by name and return ``(model, data)`` after one ``mj_forward``."""
    model = mujoco.MjModel.from_xml_path(str(scene_path(name)))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def scene_ids(model: mujoco.MjModel) -> SceneIds:
    """Look up the ids of gripper_base, target_object, its geom, the table top and the pads."""
    return SceneIds(
        gripper_body=model.body("gripper_base").id,
        object_body=model.body("target_object").id,
        object_geom=model.geom("target_object_geom").id,
        table_geom=model.geom("table_top").id,
        finger_pad_geoms=(model.geom("finger_left_pad").id, model.geom("finger_right_pad").id),
    )


def object_size(model: mujoco.MjModel) -> np.ndarray:
    """Half-sizes (3,) in metres of ``target_object_geom``."""
    return model.geom_size[model.geom("target_object_geom").id].copy()
