"""grasplab: the student library of Lab 07-01, "Basic Grasping in Simulation".

Importing it selects OSMesa for offscreen rendering (unless ``MUJOCO_GL`` is already set), so
import grasplab before anything imports mujoco.
"""

from grasplab import _gl  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from grasplab.scene import SceneIds, load_scene, object_size, scene_ids, scene_path

__all__ = ["SceneIds", "load_scene", "object_size", "scene_ids", "scene_path"]
__version__ = "0.1.0"
