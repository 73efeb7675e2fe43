"""Watching every simulation step of a pick, whoever steps it.

MuJoCo calls the control callback once per ``mj_step``, after collision detection, so a tracer
installed there sees each step's contacts even when the student's code steps in C with
``nstep``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np


@dataclass
class PickTrace:
    """What a tracer saw.

    Attributes:
        n_steps: steps taken while tracing.
        finger_table_steps: steps in which a finger pad touched the table.
        object_z: (n_steps,) object centre height after each step's kinematics, m.
    """

    n_steps: int = 0
    finger_table_steps: int = 0
    object_z: list[float] = field(default_factory=list)


class StepTracer:
    """Context manager that records a :class:`PickTrace` of ``model`` (only that model)."""

    def __init__(self, model: mujoco.MjModel, object_body: int, pads: tuple[int, int], table: int):
        self.model = model
        self.trace = PickTrace()
        self._object_body = object_body
        self._pads = np.array(pads)
        self._table = table
        self._previous = None

    def _callback(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if model._address != self.model._address:
            return
        trace = self.trace
        trace.n_steps += 1
        trace.object_z.append(float(data.xpos[self._object_body, 2]))
        if data.ncon:
            geoms = data.contact.geom[: data.ncon]
            pad = np.isin(geoms, self._pads)
            table = geoms == self._table
            if np.any((pad[:, 0] & table[:, 1]) | (pad[:, 1] & table[:, 0])):
                trace.finger_table_steps += 1

    def __enter__(self) -> StepTracer:
        self._previous = mujoco.get_mjcb_control()
        mujoco.set_mjcb_control(self._callback)
        return self

    def __exit__(self, *exc) -> None:
        mujoco.set_mjcb_control(self._previous)
