"""The robustness study of the reference solutions: at least 1000 randomized picks, on every core.

Approaches (the main lab's top grasp, side grasps from +x and +y, and the synthesized best
grasp) times shapes (box, cylinder, capsule) times friction bands, each trial classified as a
success or one of the failure modes of :mod:`grasplab.sweep`. It is never part of grading.
"""

from __future__ import annotations

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from grasplab import sweep
from grasplab.sweep import TrialResult


def reference_sweep(trials_per_group: int = 28, seed: int = 0, *, workers: int | None = None,
                    progress: bool = False) -> list[TrialResult]:
    """Run the reference's picks on ``4 * 3 * 3 * trials_per_group`` trials (1008 by default)."""
    sweep.set_tools(controller_cls=reference.GripperController, execute_grasp=reference_ext.execute_grasp,
                    generate_candidates=reference_ext.generate_candidates, rank_grasps=reference_ext.rank_grasps)
    return sweep.run_sweep(sweep.pick_trial, sweep.make_specs(trials_per_group, seed), workers=workers,
                           progress=progress)
